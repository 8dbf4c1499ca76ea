//! Consistent, outward face orientation.
//!
//! Triangles are grouped into patches by breadth-first search over manifold edges (edges
//! shared by exactly two triangles); a neighbour that traverses the shared edge in the same
//! direction as the current triangle is flipped. Each patch is then flipped as a whole if its
//! signed volume is negative. For closed patches that makes the normals point out of the
//! solid; for open patches the signed volume about the patch centroid is only a heuristic.
//!
//! Limitation: every closed shell is made outward on its own, so an inner shell bounding a
//! cavity (a hollow part modelled as two nested shells) also ends up facing outward and its
//! volume is added rather than subtracted.

use std::collections::VecDeque;

use nalgebra::{Point3, Vector3};

use super::topology::EdgeTable;

/// What orientation did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Oriented {
    /// Triangles whose vertex order was reversed.
    pub flipped: usize,
    /// Patches (manifold-connected pieces).
    pub patches: usize,
    /// Patches that are not closed (boundary or non-manifold edges, or non-orientable).
    pub open_patches: usize,
    /// Shared edges whose two triangles could not be made consistent (non-orientable).
    pub conflicts: usize,
}

/// Orients `triangles` in place (see the module docs).
pub(crate) fn orient(vertices: &[Point3<f64>], triangles: &mut [[u32; 3]]) -> Oriented {
    let n = triangles.len();
    let adjacency = EdgeTable::new(triangles).adjacency(n);
    // flip[t]: None = unvisited, Some(true) = reverse.
    let mut flip: Vec<Option<bool>> = vec![None; n];
    let mut out = Oriented::default();
    let mut queue = VecDeque::new();
    let mut patch: Vec<u32> = Vec::new();

    for seed in 0..n {
        if flip[seed].is_some() {
            continue;
        }
        out.patches += 1;
        patch.clear();
        let mut conflicts = 0usize;
        let mut open = false;
        flip[seed] = Some(false);
        queue.push_back(seed as u32);
        while let Some(t) = queue.pop_front() {
            patch.push(t);
            let t = t as usize;
            open |= adjacency.open[t];
            let ft = flip[t].unwrap_or(false);
            for &(nb, same) in adjacency.neighbours[t].iter().flatten() {
                // Same traversal direction means exactly one of the two must be reversed.
                let wanted = ft ^ same;
                match flip[nb as usize] {
                    None => {
                        flip[nb as usize] = Some(wanted);
                        queue.push_back(nb);
                    }
                    Some(f) if f != wanted => conflicts += 1,
                    Some(_) => {}
                }
            }
        }
        // Each conflicting edge was seen from both sides.
        let conflicts = conflicts.div_ceil(2);
        out.conflicts += conflicts;
        if open || conflicts > 0 {
            out.open_patches += 1;
        }
        if signed_volume(vertices, triangles, &patch, &flip) < 0.0 {
            for &t in &patch {
                if let Some(f) = flip[t as usize].as_mut() {
                    *f = !*f;
                }
            }
        }
    }

    for (tri, f) in triangles.iter_mut().zip(&flip) {
        if *f == Some(true) {
            tri.swap(1, 2);
            out.flipped += 1;
        }
    }
    out
}

/// Signed volume of a patch (with the pending flips) about its mean triangle centroid.
fn signed_volume(
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    patch: &[u32],
    flip: &[Option<bool>],
) -> f64 {
    let corners = |t: u32| -> Option<[Point3<f64>; 3]> {
        let tri = triangles.get(t as usize)?;
        Some([
            *vertices.get(tri[0] as usize)?,
            *vertices.get(tri[1] as usize)?,
            *vertices.get(tri[2] as usize)?,
        ])
    };
    let mut centre = Vector3::zeros();
    let mut count = 0usize;
    for &t in patch {
        if let Some([a, b, c]) = corners(t) {
            centre += (a.coords + b.coords + c.coords) / 3.0;
            count += 1;
        }
    }
    if count == 0 {
        return 0.0;
    }
    let centre = centre / count as f64;
    let mut volume = 0.0;
    for &t in patch {
        if let Some([a, b, c]) = corners(t) {
            let (a, b, c) = (a.coords - centre, b.coords - centre, c.coords - centre);
            let det = a.dot(&b.cross(&c));
            volume += if flip[t as usize] == Some(true) {
                -det
            } else {
                det
            };
        }
    }
    volume / 6.0
}
