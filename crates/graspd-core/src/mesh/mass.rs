//! Mass properties of a closed triangle mesh by the divergence theorem (tetrahedron sums),
//! with a thin-shell fallback for meshes that enclose no volume.
//!
//! For each triangle (a, b, c), taken relative to a reference point r (the bounding-box
//! centre, to limit cancellation), the signed tetrahedron (r, a, b, c) contributes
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

/// Computes the mass properties of a triangle mesh (metres). Out-of-range indices are
/// skipped. A mesh whose volume is not positive or is below `1e-9 × diagonal³` falls back to
/// the thin-shell model (`solid == false`).
pub fn mass_properties(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> MassProperties {
    let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
    for p in vertices {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let (r, diag) = if vertices.is_empty() {
        (Vector3::zeros(), 0.0)
    } else {
        ((lo + hi) / 2.0, (hi - lo).norm())
    };

    let mut volume = 0.0;
    let mut first_v = Vector3::zeros();
    let mut second_v = Matrix3::zeros();
    let mut area = 0.0;
    let mut first_a = Vector3::zeros();
    let mut second_a = Matrix3::zeros();
    for tri in triangles {
        let (Some(a), Some(b), Some(c)) = (
            vertices.get(tri[0] as usize),
            vertices.get(tri[1] as usize),
            vertices.get(tri[2] as usize),
        ) else {
            continue;
        };
        let (a, b, c) = (a.coords - r, b.coords - r, c.coords - r);
        let s = a + b + c;
        let outer = a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose();

        let vt = a.dot(&b.cross(&c)) / 6.0;
        volume += vt;
        first_v += s * (vt / 4.0);
        second_v += outer * (vt / 20.0);

        let at = (b - a).cross(&(c - a)).norm() / 2.0;
        area += at;
        first_a += s * (at / 3.0);
        second_a += outer * (at / 12.0);
    }

    let solid = volume > 0.0 && volume > 1e-9 * diag.powi(3);
    let (mass, first, second) = if solid {
        (volume, first_v, second_v)
    } else {
        (area, first_a, second_a)
    };
    if mass <= 0.0 || !mass.is_finite() {
        return MassProperties {
            volume,
            area,
            center_of_mass: Point3::from(r),
            inertia_per_kg: Matrix3::zeros(),
            solid: false,
        };
    }
    let g = first / mass;
    let about_com = second - g * g.transpose() * mass;
    let inertia = Matrix3::identity() * about_com.trace() - about_com;
    let inertia = (inertia + inertia.transpose()) / 2.0;
    MassProperties {
        volume,
        area,
        center_of_mass: Point3::from(r + g),
        inertia_per_kg: inertia / mass,
        solid,
    }
}
