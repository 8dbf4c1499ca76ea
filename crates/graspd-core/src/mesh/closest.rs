//! A fast closest-point query for the Monte Carlo hot path: parry's BVH traversal with a
//! lean point–triangle distance (Ericson, "Real-Time Collision Detection", §5.1.5) and a
//! plane-distance early-out.

use super::mesh::Mesh;
use nalgebra::{Point3, Vector3};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::TrianglePointLocation;

/// Closest point of triangle `(a, b, c)` to `p` (Ericson §5.1.5, Voronoi regions), with the
/// feature it lies on (parry's numbering: vertices
/// 0 = a, 1 = b, 2 = c; edges 0 = ab, 1 = bc, 2 = ac).
pub(crate) fn closest_on_triangle_located(
    p: &Point3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
) -> (Point3<f64>, TrianglePointLocation) {
    use TrianglePointLocation::{OnEdge, OnFace, OnVertex};
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, OnVertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, OnVertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return (a + ab * t, OnEdge(0, [1.0 - t, t]));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, OnVertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        return (a + ac * t, OnEdge(2, [1.0 - t, t]));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * t, OnEdge(1, [1.0 - t, t]));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (a + ab * v + ac * w, OnFace(0, [1.0 - v - w, v, w]))
}

impl Mesh {
    /// The closest surface point to `p` within `max_dist` (m) and its triangle's outward
    /// normal, or `None`. Unlike [`Mesh::closest_point`] it does not choose among the
    /// triangles sharing an edge or vertex (any one containing the point is returned).
    pub fn closest_point_fast(
        &self,
        p: &Point3<f64>,
        max_dist: f64,
    ) -> Option<(Point3<f64>, Vector3<f64>)> {
        if !p.coords.iter().all(|c| c.is_finite()) || max_dist.is_nan() {
            return None;
        }
        let v = self.vertices();
        let tris = self.triangles();
        let normals = self.triangle_normals();
        let (tri, (_, q)) = self.trimesh().bvh().find_best(
            max_dist,
            |node, _| node.aabb().distance_to_local_point(p, true),
            |leaf, best| {
                let t = tris.get(leaf as usize)?;
                let a = &v[t[0] as usize];
                // The plane distance bounds the triangle distance from below.
                if normals[leaf as usize].dot(&(p - a)).abs() >= best {
                    return None;
                }
                let (q, loc) =
                    closest_on_triangle_located(p, a, &v[t[1] as usize], &v[t[2] as usize]);
                Some(((p - q).norm(), (q, loc)))
            },
        )?;
        let (q, loc) = q;
        // The same tie-break as `closest_point` on edges and vertices.
        let tri = self.best_incident_triangle(tri, loc, &(p - q));
        Some((q, *normals.get(tri as usize)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_closest_point_matches_reference_query() {
        use rand::{Rng, SeedableRng};
        let mesh = Mesh::from_raw(crate::shapes::pawn(), &Default::default()).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..4000 {
            let (c, _, _) = mesh.sample_surface(&mut rng);
            let q = c + Vector3::new(
                rng.random_range(-0.012..0.012),
                rng.random_range(-0.012..0.012),
                rng.random_range(-0.003..0.003),
            );
            let b = mesh.closest_point(&q);
            let (f, nf) = mesh
                .closest_point_fast(&q, (q - c).norm() * (1.0 + 1e-9) + 1e-12)
                .unwrap();
            assert!(((q - f).norm() - b.distance).abs() < 1e-12);
            // The same normal (same tie-break on edges and vertices).
            if (f - b.point).norm() < 1e-12 {
                assert!((nf - b.normal).norm() < 1e-9, "fast normal differs");
            }
        }
    }

    #[test]
    fn triangle_regions() {
        let (a, b, c) = (
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        );
        let q = |x, y, z| closest_on_triangle_located(&Point3::new(x, y, z), &a, &b, &c).0;
        assert!((q(0.2, 0.2, 1.0) - Point3::new(0.2, 0.2, 0.0)).norm() < 1e-15);
        assert_eq!(q(-1.0, -1.0, 0.0), a);
        assert_eq!(q(2.0, -0.1, 0.0), b);
        assert_eq!(q(-0.1, 3.0, 0.0), c);
        assert!((q(0.5, -1.0, 0.0) - Point3::new(0.5, 0.0, 0.0)).norm() < 1e-15);
        assert!((q(1.0, 1.0, 0.0) - Point3::new(0.5, 0.5, 0.0)).norm() < 1e-15);
    }
}
