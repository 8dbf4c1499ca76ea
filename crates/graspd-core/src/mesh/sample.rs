//! Uniform (area-weighted) random points on the surface of a [`Mesh`].

use nalgebra::{Point3, Vector3};

use super::mesh::Mesh;

impl Mesh {
    /// A point drawn uniformly over the surface area, with the unit outward normal and index
    /// of its triangle. Picks a triangle by binary search in the cumulative-area table, then a
    /// uniform point in it (`p = (1 - √u) a + √u (1 - v) b + √u v c`).
    pub fn sample_surface(&self, rng: &mut impl rand::Rng) -> (Point3<f64>, Vector3<f64>, u32) {
        let total = self.cumulative_area.last().copied().unwrap_or(0.0);
        let target = rng.random::<f64>() * total;
        let last = self.cumulative_area.len().saturating_sub(1);
        let t = self
            .cumulative_area
            .partition_point(|&c| c <= target)
            .min(last);
        let (u, v): (f64, f64) = (rng.random(), rng.random());
        let su = u.sqrt();
        let corners = self.triangles().get(t).map(|tri| {
            let p = |k: usize| {
                self.vertices()
                    .get(tri[k] as usize)
                    .map_or(Vector3::zeros(), |q| q.coords)
            };
            (p(0), p(1), p(2))
        });
        let point = match corners {
            Some((a, b, c)) => Point3::from(a * (1.0 - su) + b * (su * (1.0 - v)) + c * (su * v)),
            None => Point3::origin(),
        };
        let normal = self.normals.get(t).copied().unwrap_or_else(Vector3::z);
        (point, normal, t as u32)
    }
}
