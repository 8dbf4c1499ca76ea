//! Shared unit meshes for boxes and points, in f32 as stored in the GLB.

use std::collections::HashMap;

/// Geometry of one shared primitive: positions, per-vertex unit normals and CCW (outward)
/// triangle indices.
pub(crate) struct Geometry {
    pub(crate) positions: Vec<[f32; 3]>,
    pub(crate) normals: Vec<[f32; 3]>,
    pub(crate) indices: Vec<u32>,
}

/// The unit cube `[-0.5, 0.5]³` (edge 1, so a node scale of `2 * half_extents` gives the
/// box) with 24 vertices — four per face — so every face carries its own flat normal.
pub(crate) fn unit_cube() -> Geometry {
    let mut g = Geometry {
        positions: Vec::with_capacity(24),
        normals: Vec::with_capacity(24),
        indices: Vec::with_capacity(36),
    };
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = [0.0f32; 3];
            n[axis] = sign;
            // (u, v, n) right-handed, so (-,-), (+,-), (+,+), (-,+) runs CCW seen from outside.
            let (mut u, mut v) = ((axis + 1) % 3, (axis + 2) % 3);
            if sign < 0.0 {
                std::mem::swap(&mut u, &mut v);
            }
            let base = g.positions.len() as u32;
            for (su, sv) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0f32; 3];
                p[axis] = 0.5 * sign;
                p[u] = 0.5 * su;
                p[v] = 0.5 * sv;
                g.positions.push(p);
                g.normals.push(n);
            }
            g.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    g
}

fn normalize(p: [f64; 3]) -> [f64; 3] {
    let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    [p[0] / l, p[1] / l, p[2] / l]
}

/// The unit sphere (radius 1, so a node scale of `radius` gives the point marker) as an
/// icosahedron subdivided once: 42 vertices, 80 faces, smooth normals (= positions).
pub(crate) fn unit_icosphere() -> Geometry {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut verts: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .into_iter()
    .map(normalize)
    .collect();
    let faces: [[u32; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
    let mut midpoint = |a: u32, b: u32, verts: &mut Vec<[f64; 3]>| {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let (p, q) = (verts[a as usize], verts[b as usize]);
            verts.push(normalize([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
            verts.len() as u32 - 1
        })
    };
    let mut indices = Vec::with_capacity(80 * 3);
    for [a, b, c] in faces {
        let ab = midpoint(a, b, &mut verts);
        let bc = midpoint(b, c, &mut verts);
        let ca = midpoint(c, a, &mut verts);
        for tri in [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]] {
            indices.extend_from_slice(&tri);
        }
    }
    let positions: Vec<[f32; 3]> = verts.iter().map(|p| p.map(|c| c as f32)).collect();
    Geometry {
        normals: positions.clone(),
        positions,
        indices,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle's normal points away from the origin, and the geometry is closed
    /// (each undirected edge used exactly twice, once per direction).
    fn check_closed_outward(g: &Geometry) {
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in g.indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| g.positions[t[k] as usize].map(f64::from));
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let centroid = [0, 1, 2].map(|k| a[k] + b[k] + c[k]);
            assert!(n[0] * centroid[0] + n[1] * centroid[1] + n[2] * centroid[2] > 0.0);
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        // Positions (not indices) define closure for the cube, whose faces do not share
        // vertices, so only check directed-edge uniqueness there.
        assert!(edges.values().all(|&n| n == 1));
    }

    #[test]
    fn cube_is_unit_with_flat_normals() {
        let g = unit_cube();
        assert_eq!((g.positions.len(), g.indices.len()), (24, 36));
        for (p, n) in g.positions.iter().zip(&g.normals) {
            assert!(p.iter().all(|c| c.abs() == 0.5));
            // The normal's axis is the one where the position sits on the face.
            let k = n.iter().position(|c| *c != 0.0).unwrap();
            assert_eq!(p[k], 0.5 * n[k]);
        }
        check_closed_outward(&g);
    }

    #[test]
    fn icosphere_is_unit_and_closed() {
        let g = unit_icosphere();
        assert_eq!((g.positions.len(), g.indices.len()), (42, 240));
        for p in &g.positions {
            let r = p.iter().map(|c| c * c).sum::<f32>().sqrt();
            assert!((r - 1.0).abs() < 1e-6);
        }
        check_closed_outward(&g);
        let mut undirected: HashMap<(u32, u32), i32> = HashMap::new();
        for t in g.indices.chunks(3) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *undirected.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(undirected.values().all(|&n| n == 2));
    }
}
