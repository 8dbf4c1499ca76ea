//! Geometric queries on a [`Mesh`] through parry3d's BVH.
//!
//! Normals returned here are always the unit outward normal of a triangle that contains the
//! returned point (for a closed, outward-oriented mesh). Queries with non-finite inputs
//! never panic: they report no result.

use nalgebra::{Point3, Vector3};
use parry3d_f64::query::{PointQuery, Ray, RayCast};
use parry3d_f64::shape::{CompositeShapeRef, FeatureId, TrianglePointLocation};

use super::mesh::Mesh;

/// The point of the surface closest to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Closest point on the surface (m).
    pub point: Point3<f64>,
    /// Unit outward normal of `triangle`.
    pub normal: Vector3<f64>,
    /// A triangle containing `point`. When the closest point is on an edge or a vertex, the
    /// incident triangle whose normal is most aligned with the query direction.
    pub triangle: u32,
    /// Unsigned distance from the query point to `point` (m).
    pub distance: f64,
}

/// Where a ray meets the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Ray parameter of the hit: `point = origin + toi * dir` (m if `dir` is a unit vector).
    pub toi: f64,
    /// Hit point (m).
    pub point: Point3<f64>,
    /// Unit outward normal of `triangle` (whichever side the ray came from).
    pub normal: Vector3<f64>,
    /// The triangle hit.
    pub triangle: u32,
}

impl Mesh {
    /// The closest point of the surface to `p` (the surface only: points inside the solid are
    /// projected onto the surface too).
    ///
    /// For a non-finite `p` this returns the centroid of triangle 0 with `distance = NaN`;
    /// use [`Mesh::try_closest_point`] to get `None` instead.
    pub fn closest_point(&self, p: &Point3<f64>) -> SurfacePoint {
        self.try_closest_point(p).unwrap_or_else(|| {
            let point = self
                .triangles()
                .first()
                .map(|t| {
                    let v = |k: usize| {
                        self.vertices()
                            .get(t[k] as usize)
                            .map_or(Vector3::zeros(), |q| q.coords)
                    };
                    Point3::from((v(0) + v(1) + v(2)) / 3.0)
                })
                .unwrap_or_else(Point3::origin);
            SurfacePoint {
                point,
                normal: self.normals.first().copied().unwrap_or_else(Vector3::z),
                triangle: 0,
                distance: f64::NAN,
            }
        })
    }

    /// The closest point of the surface to `p`, or `None` if `p` is not finite.
    pub fn try_closest_point(&self, p: &Point3<f64>) -> Option<SurfacePoint> {
        self.closest_point_within(p, f64::MAX)
    }

    /// The closest point of the surface to `p` if it is within `max_dist` (m), else `None`.
    /// A known bound (e.g. the distance to any surface point) prunes the BVH search: the
    /// hot path of robust force closure, which snaps perturbed contacts back to the surface.
    pub fn closest_point_within(&self, p: &Point3<f64>, max_dist: f64) -> Option<SurfacePoint> {
        if !p.coords.iter().all(|c| c.is_finite()) || max_dist.is_nan() {
            return None;
        }
        let (tri, (proj, location)) = CompositeShapeRef(&self.trimesh)
            .project_local_point_and_get_location(p, max_dist, false)?;
        let distance = (p - proj.point).norm();
        let triangle = self.best_incident_triangle(tri, location, &(p - proj.point));
        Some(SurfacePoint {
            point: proj.point,
            normal: self.normals.get(triangle as usize).copied()?,
            triangle,
            distance,
        })
    }

    /// When the projection lands on an edge or vertex, picks among the triangles sharing it
    /// the one whose normal best matches the offset `d` from the surface to the query point.
    pub(crate) fn best_incident_triangle(
        &self,
        tri: u32,
        location: TrianglePointLocation,
        d: &Vector3<f64>,
    ) -> u32 {
        let Some(idx) = self.triangles().get(tri as usize) else {
            return tri;
        };
        let (first, second) = match location {
            TrianglePointLocation::OnVertex(i) => (idx.get(i as usize).copied(), None),
            // Parry's edge numbering: 0 = AB, 1 = BC, 2 = AC.
            TrianglePointLocation::OnEdge(0, _) => (Some(idx[0]), Some(idx[1])),
            TrianglePointLocation::OnEdge(1, _) => (Some(idx[1]), Some(idx[2])),
            TrianglePointLocation::OnEdge(_, _) => (Some(idx[0]), Some(idx[2])),
            _ => return tri,
        };
        let Some(first) = first else { return tri };
        let len = d.norm();
        if len.is_nan() || len <= 0.0 {
            return tri;
        }
        let dir = d / len;
        let mut best = (
            tri,
            self.normals
                .get(tri as usize)
                .map_or(f64::MIN, |n| n.dot(&dir).abs()),
        );
        for &t in self.vertex_triangles(first) {
            if let Some(s) = second {
                if !self
                    .triangles()
                    .get(t as usize)
                    .is_some_and(|x| x.contains(&s))
                {
                    continue;
                }
            }
            if let Some(n) = self.normals.get(t as usize) {
                let score = n.dot(&dir).abs();
                if score > best.1 {
                    best = (t, score);
                }
            }
        }
        best.0
    }

    /// The first hit of the ray `origin + t * dir`, `0 <= t <= max_toi`, from either side of
    /// the surface (the mesh is treated as a surface, not a solid: a ray starting inside hits
    /// the inner side of the wall). `None` if nothing is hit or an input is not finite or
    /// `dir` is zero.
    pub fn cast_ray(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        max_toi: f64,
    ) -> Option<RayHit> {
        if !origin
            .coords
            .iter()
            .chain(dir.iter())
            .all(|c| c.is_finite())
            || dir.norm_squared() == 0.0
            || max_toi.is_nan()
            || max_toi < 0.0
        {
            return None;
        }
        let max_toi = max_toi.min(f64::MAX);
        let ray = Ray::new(*origin, *dir);
        let hit = self
            .trimesh
            .cast_local_ray_and_get_normal(&ray, max_toi, false)?;
        let n = self.triangles().len() as u32;
        let triangle = match hit.feature {
            FeatureId::Face(i) if n > 0 => i % n,
            _ => {
                self.closest_point(&ray.point_at(hit.time_of_impact))
                    .triangle
            }
        };
        Some(RayHit {
            toi: hit.time_of_impact,
            point: ray.point_at(hit.time_of_impact),
            normal: self.normals.get(triangle as usize).copied()?,
            triangle,
        })
    }

    /// Whether the segment from `a` to `b` touches the surface (false for non-finite input).
    pub fn intersects_segment(&self, a: &Point3<f64>, b: &Point3<f64>) -> bool {
        if !a
            .coords
            .iter()
            .chain(b.coords.iter())
            .all(|c| c.is_finite())
        {
            return false;
        }
        let d = b - a;
        if d.norm_squared() == 0.0 {
            return self.try_closest_point(a).is_some_and(|s| s.distance == 0.0);
        }
        self.trimesh
            .cast_local_ray(&Ray::new(*a, d), 1.0, false)
            .is_some()
    }

    /// Whether `p` is inside the solid (points on the surface count as inside), by parry's
    /// pseudo-normal test. Exact for a watertight, outward-oriented mesh; a best-effort guess
    /// (sign of the nearest pseudo-normal) otherwise. False for non-finite `p`.
    pub fn contains_point(&self, p: &Point3<f64>) -> bool {
        if !p.coords.iter().all(|c| c.is_finite()) {
            return false;
        }
        self.trimesh.contains_local_point(p)
    }
}
