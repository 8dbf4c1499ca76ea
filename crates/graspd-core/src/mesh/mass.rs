//! Mass properties of a closed triangle mesh by the divergence theorem (tetrahedron sums),
//! with a thin-shell fallback for meshes that enclose no volume.
//!
//! The mesh is split into its connected components (triangles sharing vertices), each summed
//! in its own frame and then combined, so that parts far apart (two 5 cm cubes 100 m apart)
//! lose no precision and are judged solid by their own size. For each triangle (a, b, c) of
//! a component, taken relative to a reference point r (the component's bounding-box centre, to
//! limit cancellation), the signed tetrahedron (r, a, b, c) contributes
//!
//! * volume `V_t = a · (b × c) / 6`,
//! * first moment `V_t (a + b + c) / 4`,
//! * second moment `∫ x xᵀ dV = V_t / 20 (a aᵀ + b bᵀ + c cᵀ + s sᵀ)`, `s = a + b + c`
//!   (the exact covariance of a tetrahedron with one vertex at the origin).
//!
//! Summed over a closed, outward-oriented surface these give the integrals over the enclosed
//! solid. With `C` the second moment about the centre of mass `g`
//! (`C = Σ - V g gᵀ`), the inertia tensor is `J = tr(C) I - C` for unit density; dividing by
//! the volume gives the inertia per kilogram (m²), independent of the density.
//!
//! A component encloses volume when its signed volume exceeds `1e-9 × d³` in magnitude (`d`
//! its bounding-box diagonal); an inward-facing one (a cavity's wall inside a body) counts
//! negative. The components' moments are combined about the common centre of mass by the
//! parallel-axis theorem, `C = Σ_k C_k + V_k (g_k − g)(g_k − g)ᵀ`. Components that enclose no
//! volume (open sheets) carry no mass in a solid; when no component encloses volume the whole
//! surface is used as a thin shell, combined the same way.
//!
//! The thin-shell fallback uses the triangle moments `A (a + b + c) / 3` and
//! `A / 12 (a aᵀ + b bᵀ + c cᵀ + s sᵀ)`, i.e. a uniform surface density.

use nalgebra::{Matrix3, Point3, Vector3};

/// Mass properties for uniform density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Enclosed volume, m³ (signed: negative if the surface faces inward).
    pub volume: f64,
    /// Surface area, m².
    pub area: f64,
    /// Centre of mass, m: of the solid, or of the surface if `solid` is false.
    pub center_of_mass: Point3<f64>,
    /// Inertia tensor about the centre of mass per kilogram of mass, m²
    /// (multiply by the mass in kg to get kg·m²): of the solid, or of a thin uniform shell if
    /// `solid` is false.
    pub inertia_per_kg: Matrix3<f64>,
    /// True if the solid formulas were used; false if the mesh encloses (almost) no volume
    /// and the surface (thin shell) was used instead.
    pub solid: bool,
}

/// The moments of one connected component, about its own centre of mass.
struct Part {
    /// Volume (m³, signed) or area (m²).
    mass: f64,
    /// Centre of mass (m).
    center: Vector3<f64>,
    /// Second moment about `center` (m⁵ or m⁴).
    second: Matrix3<f64>,
}

impl Part {
    /// From moments about `r`: mass, first moment and second moment.
    fn about_center(r: Vector3<f64>, mass: f64, first: Vector3<f64>, second: Matrix3<f64>) -> Part {
        let g = if mass != 0.0 {
            first / mass
        } else {
            Vector3::zeros()
        };
        Part {
            mass,
            center: r + g,
            second: second - g * g.transpose() * mass,
        }
    }
}

/// Combines parts about their common centre of mass (parallel-axis theorem): total mass,
/// centre, second moment about it.
fn combine(parts: &[&Part]) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    if mass == 0.0 || !mass.is_finite() {
        return (mass, Vector3::zeros(), Matrix3::zeros());
    }
    // The centre relative to the first part's, to keep the sums small.
    let origin = parts.first().map_or(Vector3::zeros(), |p| p.center);
    let offset: Vector3<f64> = parts
        .iter()
        .map(|p| (p.center - origin) * p.mass)
        .sum::<Vector3<f64>>()
        / mass;
    let g = origin + offset;
    let second = parts
        .iter()
        .map(|p| {
            let d = p.center - g;
            p.second + d * d.transpose() * p.mass
        })
        .sum();
    (mass, g, second)
}

/// Computes the mass properties of a triangle mesh (metres), component by component (see the
/// module docs). Out-of-range indices are skipped. When no component encloses volume (or the
/// enclosed volume is not positive) the thin-shell model is used (`solid == false`).
pub fn mass_properties(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> MassProperties {
    let valid: Vec<[u32; 3]> = triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&v| (v as usize) < vertices.len()))
        .collect();
    // Components: union-find over the vertices of each triangle.
    let mut parent: Vec<u32> = (0..vertices.len() as u32).collect();
    fn find(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            let up = parent[parent[v as usize] as usize];
            parent[v as usize] = up;
            v = up;
        }
        v
    }
    for t in &valid {
        let a = find(&mut parent, t[0]);
        for &v in &t[1..] {
            let b = find(&mut parent, v);
            if a != b {
                parent[b as usize] = a;
            }
        }
    }
    let mut groups: std::collections::BTreeMap<u32, Vec<[u32; 3]>> = Default::default();
    for t in &valid {
        let root = find(&mut parent, t[0]);
        groups.entry(root).or_default().push(*t);
    }

    let (mut solids, mut shells) = (Vec::new(), Vec::new());
    let (mut volume, mut area) = (0.0, 0.0);
    let mut raw_volume = 0.0;
    for tris in groups.values() {
        let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for t in tris {
            for &v in t {
                let p = vertices[v as usize].coords;
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
        }
        let (r, diag) = ((lo + hi) / 2.0, (hi - lo).norm());
        let (mut vol, mut first_v, mut second_v) = (0.0, Vector3::zeros(), Matrix3::zeros());
        let (mut ar, mut first_a, mut second_a) = (0.0, Vector3::zeros(), Matrix3::zeros());
        for t in tris {
            let [a, b, c] = t.map(|v| vertices[v as usize].coords - r);
            let s = a + b + c;
            let outer =
                a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose();
            let vt = a.dot(&b.cross(&c)) / 6.0;
            vol += vt;
            first_v += s * (vt / 4.0);
            second_v += outer * (vt / 20.0);
            let at = (b - a).cross(&(c - a)).norm() / 2.0;
            ar += at;
            first_a += s * (at / 3.0);
            second_a += outer * (at / 12.0);
        }
        raw_volume += vol;
        area += ar;
        if vol.abs() > 1e-9 * diag.powi(3) {
            volume += vol;
            solids.push(Part::about_center(r, vol, first_v, second_v));
        }
        shells.push(Part::about_center(r, ar, first_a, second_a));
    }

    let solid = volume > 0.0;
    let (mass, g, about_com) = if solid {
        combine(&solids.iter().collect::<Vec<_>>())
    } else {
        combine(&shells.iter().collect::<Vec<_>>())
    };
    let volume = if solids.is_empty() {
        raw_volume
    } else {
        volume
    };
    if mass <= 0.0 || !mass.is_finite() {
        let centre = vertices
            .iter()
            .fold(None::<(Vector3<f64>, Vector3<f64>)>, |acc, p| {
                let p = p.coords;
                Some(acc.map_or((p, p), |(lo, hi)| (lo.inf(&p), hi.sup(&p))))
            })
            .map_or(Vector3::zeros(), |(lo, hi)| (lo + hi) / 2.0);
        return MassProperties {
            volume,
            area,
            center_of_mass: Point3::from(centre),
            inertia_per_kg: Matrix3::zeros(),
            solid: false,
        };
    }
    let inertia = Matrix3::identity() * about_com.trace() - about_com;
    let inertia = (inertia + inertia.transpose()) / 2.0;
    MassProperties {
        volume,
        area,
        center_of_mass: Point3::from(g),
        inertia_per_kg: inertia / mass,
        solid,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An axis-aligned cube of side `a` centred at `c`, outward (or inward when `inward`).
    fn cube(a: f64, c: Vector3<f64>, inward: bool, base: u32) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let h = a / 2.0;
        let v: Vec<Point3<f64>> = (0..8)
            .map(|i| {
                let s = |bit: u32| if i & (1 << bit) != 0 { h } else { -h };
                Point3::from(c + Vector3::new(s(0), s(1), s(2)))
            })
            .collect();
        // Outward faces of the unit cube's corner numbering (x bit 0, y bit 1, z bit 2).
        let faces: [[u32; 4]; 6] = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut t = Vec::new();
        for f in faces {
            let (p, q) = ([f[0], f[1], f[2]], [f[0], f[2], f[3]]);
            for mut tri in [p, q] {
                if inward {
                    tri.swap(1, 2);
                }
                t.push(tri.map(|k| k + base));
            }
        }
        (v, t)
    }

    #[test]
    fn two_cubes_far_apart_are_two_solids_with_the_parallel_axis_inertia() {
        let a = 0.05;
        let (mut v, mut t) = cube(a, Vector3::new(-50.0, 3.0, 1.0), false, 0);
        let (v2, t2) = cube(a, Vector3::new(50.0, 3.0, 1.0), false, 8);
        v.extend(v2);
        t.extend(t2);
        let m = mass_properties(&v, &t);
        assert!(m.solid);
        assert!((m.volume - 2.0 * a.powi(3)).abs() < 1e-15, "{}", m.volume);
        assert!((m.center_of_mass - Point3::new(0.0, 3.0, 1.0)).norm() < 1e-12);
        // Each cube about its centre: a²/6 per kg on every axis; 50 m off the COM along x.
        let own = a * a / 6.0;
        let want = Matrix3::from_diagonal(&Vector3::new(own, own + 2500.0, own + 2500.0));
        assert!(
            (m.inertia_per_kg[(0, 0)] - own).abs() < 1e-12,
            "{}",
            m.inertia_per_kg
        );
        assert!(
            (m.inertia_per_kg - want).abs().max() < 1e-9,
            "{}",
            m.inertia_per_kg
        );
    }

    #[test]
    fn an_inward_facing_inner_cube_is_a_cavity() {
        let (a, b) = (0.1, 0.06);
        let c = Vector3::new(0.3, -0.2, 0.1);
        let (mut v, mut t) = cube(a, c, false, 0);
        let (v2, t2) = cube(b, c, true, 8);
        v.extend(v2);
        t.extend(t2);
        let m = mass_properties(&v, &t);
        assert!(m.solid);
        assert!((m.volume - (a.powi(3) - b.powi(3))).abs() < 1e-15);
        assert!((m.center_of_mass.coords - c).norm() < 1e-12);
        // I = (a⁵ − b⁵) / 6 per unit density about each axis.
        let want = (a.powi(5) - b.powi(5)) / 6.0 / (a.powi(3) - b.powi(3));
        for k in 0..3 {
            assert!((m.inertia_per_kg[(k, k)] - want).abs() < 1e-12);
        }
    }

    #[test]
    fn a_solid_and_an_open_sheet_weigh_only_the_solid() {
        let a = 0.04;
        let (mut v, mut t) = cube(a, Vector3::new(0.0, 0.0, 0.0), false, 0);
        // A square sheet 1 m away: no volume, no mass in the solid.
        let base = v.len() as u32;
        v.extend([
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.1, 0.0, 0.0),
            Point3::new(1.1, 0.1, 0.0),
        ]);
        t.push([base, base + 1, base + 2]);
        let m = mass_properties(&v, &t);
        assert!(m.solid);
        assert!((m.volume - a.powi(3)).abs() < 1e-15);
        assert!(m.center_of_mass.coords.norm() < 1e-12);
        assert!((m.inertia_per_kg[(2, 2)] - a * a / 6.0).abs() < 1e-12);
    }
}
