//! Collision checking of gripper boxes against a mesh and a support plane:
//! [`CollisionChecker`], [`SupportPlane`], [`Collision`].
//!
//! A box collides with the mesh if it meets the surface (an exact box–triangle separating
//! axis test over the mesh's BVH, the test parry's `query::intersection_test` does for a
//! `Cuboid` against a `TriMesh`), or, when the mesh is watertight, if it lies inside the
//! solid. A box that misses the surface is wholly inside or wholly outside, so one point
//! decides: any point outside the mesh's bounding box is outside; otherwise the box centre
//! is tested with [`Mesh::contains_point`]. A box collides with the support plane if a
//! corner is more than [`PLANE_TOLERANCE`] below it.
//!
//! Cheap tests come first: the plane (closed form over the corners), then the box's
//! world-aligned bounding box against the mesh's, then the BVH descent, which prunes nodes
//! with a 6-axis box–box test (the node's axes and the gripper box's own axes).

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use parry3d_f64::partitioning::BvhNode;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, Triangle};
use serde::{Deserialize, Serialize};

use super::geometry::{GripperBox, Part};
use crate::mesh::Mesh;

/// A box corner counts as below the support plane only if deeper than this (m).
pub const PLANE_TOLERANCE: f64 = 1e-6;

/// Gripper boxes are grown by this much (m) on each side for the surface test, so that
/// rounding never hides a touching contact.
const SURFACE_MARGIN: f64 = 1e-9;

/// Where the support plane (table) is. (Its OpenAPI schema is in `crate::schema`.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SupportPlaneSpec {
    /// The plane under the mesh's lowest point, normal = up (anti-gravity).
    #[default]
    Auto,
    /// No support plane.
    None,
    /// A given plane: a point on it (m) and its upward normal.
    Custom {
        /// A point of the plane (m).
        point: [f64; 3],
        /// Upward normal.
        normal: [f64; 3],
    },
}

impl SupportPlaneSpec {
    /// The plane this names for `mesh` with "up" `up` (unit, anti-gravity); `None` for
    /// [`SupportPlaneSpec::None`] or a custom plane with a zero or non-finite normal.
    pub fn resolve(&self, mesh: &Mesh, up: &Vector3<f64>) -> Option<SupportPlane> {
        match self {
            Self::Auto => Some(SupportPlane::under(mesh, up)),
            Self::None => None,
            Self::Custom { point, normal } => {
                SupportPlane::new(Point3::from(*point), Vector3::from(*normal))
            }
        }
    }
}

/// The plane an object rests on (e.g. a table). Space below it is solid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SupportPlane {
    /// A point of the plane (m).
    pub point: Point3<f64>,
    /// Unit normal pointing up, away from the solid side.
    pub normal: Vector3<f64>,
}

impl SupportPlane {
    /// The plane through `point` with upward normal `normal` (normalised here). `None` if
    /// an input is not finite or `normal` is zero.
    pub fn new(point: Point3<f64>, normal: Vector3<f64>) -> Option<SupportPlane> {
        let len = normal.norm();
        let finite = point
            .coords
            .iter()
            .chain(normal.iter())
            .all(|c| c.is_finite());
        (finite && len > 0.0 && len.is_finite()).then(|| SupportPlane {
            point,
            normal: normal / len,
        })
    }

    /// The plane with upward normal `up` through the mesh's lowest vertex along `up`
    /// (the table the object stands on). A zero or non-finite `up` is taken as +z.
    pub fn under(mesh: &Mesh, up: &Vector3<f64>) -> SupportPlane {
        let normal = SupportPlane::new(Point3::origin(), *up).map_or_else(Vector3::z, |p| p.normal);
        let point = mesh
            .vertices()
            .iter()
            .min_by(|a, b| normal.dot(&a.coords).total_cmp(&normal.dot(&b.coords)))
            .copied()
            .unwrap_or_else(Point3::origin);
        SupportPlane { point, normal }
    }

    /// Signed height of `p` above the plane (m; negative below).
    pub fn height(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&(p - self.point))
    }
}

/// What a gripper box ran into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Obstacle {
    /// The object: its surface or, if the mesh is watertight, its inside.
    Mesh,
    /// The support plane.
    SupportPlane,
}

/// A collision found by [`CollisionChecker::collides`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Collision {
    /// The gripper part that collides.
    pub part: Part,
    /// What it collides with.
    pub with: Obstacle,
}

/// The surface triangles near a point, for local queries.
struct Crop {
    trimesh: TriMesh,
    centre: Point3<f64>,
    radius: f64,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

/// Collision checks of gripper boxes against one mesh and an optional support plane.
///
/// Build it once per mesh ([`CollisionChecker::new`]) or once per grasp with a local crop
/// ([`CollisionChecker::local`]), then call [`CollisionChecker::collides`] for each pose.
/// The answers do not depend on the crop: a box that is not wholly inside the crop ball is
/// checked against the full mesh. In release builds a call with the three boxes of
/// [`Gripper::boxes`](super::Gripper::boxes) takes about 0.1–0.7 µs (0.04–0.25 µs per box;
/// see `tests/integration/gripper.rs`, `approach_search_timing`).
pub struct CollisionChecker<'a> {
    mesh: &'a Mesh,
    crop: Option<Crop>,
    plane: Option<SupportPlane>,
    watertight: bool,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl std::fmt::Debug for CollisionChecker<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionChecker")
            .field("mesh", self.mesh)
            .field(
                "crop_triangles",
                &self.crop.as_ref().map(|c| c.trimesh.num_triangles()),
            )
            .field("plane", &self.plane)
            .field("watertight", &self.watertight)
            .finish()
    }
}

/// A gripper box placed in the object frame.
struct WorldBox {
    /// Centre (m).
    c: Vector3<f64>,
    /// Columns: the box axes.
    r: Matrix3<f64>,
    /// Half extents (m).
    h: Vector3<f64>,
    /// Half extents of its world-aligned bounding box (m).
    ext: Vector3<f64>,
}

impl WorldBox {
    fn new(b: &GripperBox, tip_pose: &Isometry3<f64>) -> Option<WorldBox> {
        let iso = tip_pose * b.centre;
        let r = iso.rotation.to_rotation_matrix().into_inner();
        let h = b.half_extents.abs();
        let ext = r.abs() * h;
        let c = iso.translation.vector;
        let finite = c
            .iter()
            .chain(r.iter())
            .chain(ext.iter())
            .all(|v| v.is_finite());
        finite.then_some(WorldBox { c, r, h, ext })
    }

    /// Whether the world-aligned bounding box overlaps `[lo, hi]`.
    fn overlaps(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> bool {
        (0..3).all(|i| self.c[i] + self.ext[i] >= lo[i] && self.c[i] - self.ext[i] <= hi[i])
    }

    /// Whether the box lies within `[lo, hi]` (its bounding box's extremes are corners).
    fn within(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> bool {
        (0..3).all(|i| self.c[i] - self.ext[i] >= lo[i] && self.c[i] + self.ext[i] <= hi[i])
    }

    /// Height of the lowest corner above the plane (m).
    fn lowest_above(&self, plane: &SupportPlane) -> f64 {
        let n = plane.normal;
        let down: f64 = (0..3)
            .map(|k| self.h[k] * n.dot(&self.r.column(k)).abs())
            .sum();
        n.dot(&(self.c - plane.point.coords)) - down
    }

    /// Squared distance from `p` to the farthest corner (m²).
    fn farthest_corner_sq(&self, p: &Point3<f64>) -> f64 {
        let d = self.c - p.coords;
        let q = self.r.tr_mul(&d);
        d.norm_squared() + self.h.norm_squared() + 2.0 * q.abs().dot(&self.h)
    }
}

impl<'a> CollisionChecker<'a> {
    /// A checker against the whole `mesh` and, if given, a support plane (its normal is
    /// normalised here; a plane with a zero or non-finite normal or point is ignored).
    /// Cheap: it borrows the mesh and its BVH, copies nothing, and can be shared across
    /// threads (`Send + Sync`) for all grasps on the mesh.
    pub fn new(mesh: &'a Mesh, plane: Option<SupportPlane>) -> CollisionChecker<'a> {
        let bb = &mesh.report().bounding_box;
        CollisionChecker {
            mesh,
            crop: None,
            plane: plane.and_then(|p| SupportPlane::new(p.point, p.normal)),
            watertight: mesh.is_watertight(),
            lo: Vector3::from(bb.min),
            hi: Vector3::from(bb.max),
        }
    }

    /// A checker that keeps only the triangles meeting the ball of `radius` (m) about
    /// `centre` for the surface test of boxes wholly inside that ball (e.g. the grasp centre
    /// and [`Gripper::reach`](super::Gripper::reach)); other boxes, and the inside test, use
    /// the full mesh, so the answers are those of [`CollisionChecker::new`].
    ///
    /// The crop costs a BVH build (about 0.6 µs per kept triangle), worth it only for a mesh
    /// much larger than the ball; it falls back to the full mesh ([`is_local`] false) if the
    /// ball is invalid, holds no triangle, or holds more than half of them.
    ///
    /// [`is_local`]: CollisionChecker::is_local
    pub fn local(
        mesh: &'a Mesh,
        centre: Point3<f64>,
        radius: f64,
        plane: Option<SupportPlane>,
    ) -> CollisionChecker<'a> {
        let mut checker = CollisionChecker::new(mesh, plane);
        checker.crop = Crop::new(mesh, centre, radius);
        checker
    }

    /// Whether a local crop is in use (false after a fallback to the full mesh).
    pub fn is_local(&self) -> bool {
        self.crop.is_some()
    }

    /// Triangles the surface test searches for boxes inside the crop (all triangles
    /// without a crop).
    pub fn surface_triangles(&self) -> usize {
        self.crop
            .as_ref()
            .map_or(self.mesh.triangles().len(), |c| c.trimesh.num_triangles())
    }

    /// The first collision of `boxes` (in the tip frame) placed at `tip_pose` (tip frame to
    /// object frame), or `None` if all are free. The support plane is checked for every box
    /// before the mesh. A box that cannot be placed (non-finite pose or sizes) is reported
    /// as colliding with the mesh: an unchecked pose is never called free.
    pub fn collides(&self, boxes: &[GripperBox], tip_pose: &Isometry3<f64>) -> Option<Collision> {
        let mut placed: [Option<WorldBox>; 3] = [None, None, None];
        let mut rest = Vec::new();
        for (i, b) in boxes.iter().enumerate() {
            let Some(w) = WorldBox::new(b, tip_pose) else {
                return Some(Collision {
                    part: b.part,
                    with: Obstacle::Mesh,
                });
            };
            if let Some(plane) = &self.plane {
                if w.lowest_above(plane) < -PLANE_TOLERANCE {
                    return Some(Collision {
                        part: b.part,
                        with: Obstacle::SupportPlane,
                    });
                }
            }
            match placed.get_mut(i) {
                Some(slot) => *slot = Some(w),
                None => rest.push(w),
            }
        }
        let worlds = placed.into_iter().flatten().chain(rest);
        boxes
            .iter()
            .zip(worlds)
            .find(|(_, w)| self.hits_mesh(w))
            .map(|(b, _)| Collision {
                part: b.part,
                with: Obstacle::Mesh,
            })
    }

    /// The index of a box of `boxes` at `tip_pose` that collides, if any: box `first`
    /// (when there is one) is checked before the others, which go in order. Whether one does
    /// is [`collides`](Self::collides)'s answer; checking first the box that collided at a
    /// neighbouring pose (the palm along a run of approach directions, say) stops the search
    /// before the free boxes' surface tests.
    pub fn colliding_box(
        &self,
        boxes: &[GripperBox],
        tip_pose: &Isometry3<f64>,
        first: usize,
    ) -> Option<usize> {
        std::iter::once(first)
            .filter(|&k| k < boxes.len())
            .chain((0..boxes.len()).filter(|&k| k != first))
            .find(|&k| {
                self.collides(std::slice::from_ref(&boxes[k]), tip_pose)
                    .is_some()
            })
    }

    /// What the single box `b` at `tip_pose` collides with, if anything (plane first).
    pub fn box_collides(&self, b: &GripperBox, tip_pose: &Isometry3<f64>) -> Option<Obstacle> {
        self.collides(std::slice::from_ref(b), tip_pose)
            .map(|c| c.with)
    }

    fn hits_mesh(&self, w: &WorldBox) -> bool {
        if !w.overlaps(&self.lo, &self.hi) {
            return false;
        }
        let surface = match &self.crop {
            Some(crop) if w.farthest_corner_sq(&crop.centre) <= crop.radius * crop.radius => {
                w.overlaps(&crop.lo, &crop.hi) && surface_hit(&crop.trimesh, w)
            }
            _ => surface_hit(self.mesh.trimesh(), w),
        };
        if surface {
            return true;
        }
        // Not touching the surface: wholly inside or wholly outside the solid.
        self.watertight
            && w.within(&self.lo, &self.hi)
            && self.mesh.contains_point(&Point3::from(w.c))
    }
}

impl Crop {
    /// `None` when there is nothing to gain: an invalid ball, no triangle in it, or more
    /// than half of the triangles in it.
    fn new(mesh: &Mesh, centre: Point3<f64>, radius: f64) -> Option<Crop> {
        if !(radius.is_finite() && radius > 0.0 && centre.coords.iter().all(|c| c.is_finite())) {
            return None;
        }
        // Slightly generous so that rounding never drops a triangle touching the ball.
        let keep = radius * (1.0 + 1e-9) + 1e-12;
        let bb = &mesh.report().bounding_box;
        let (lo, hi) = (Vector3::from(bb.min), Vector3::from(bb.max));
        let farthest = (centre.coords - lo).abs().sup(&(hi - centre.coords).abs());
        if farthest.norm_squared() <= keep * keep {
            return None; // the whole mesh is in the ball
        }
        let tm = mesh.trimesh();
        let (verts, idx) = (tm.vertices(), tm.indices());
        let near_node = |node: &BvhNode| {
            let (lo, hi) = (node.mins(), node.maxs());
            let d = (centre.coords - hi.coords).sup(&(lo.coords - centre.coords));
            d.sup(&Vector3::zeros()).norm_squared() <= keep * keep
        };
        let kept: Vec<[u32; 3]> = tm
            .bvh()
            .leaves(near_node)
            .filter_map(|leaf| {
                let t = *idx.get(leaf as usize)?;
                let p = |k: usize| verts.get(t[k] as usize).copied();
                let tri = Triangle::new(p(0)?, p(1)?, p(2)?);
                (tri.distance_to_local_point(&centre, true) <= keep).then_some(t)
            })
            .collect();
        if kept.is_empty() || 2 * kept.len() > idx.len() {
            return None;
        }
        let mut remap: HashMap<u32, u32> = HashMap::with_capacity(kept.len());
        let mut vertices = Vec::with_capacity(kept.len());
        let triangles: Vec<[u32; 3]> = kept
            .iter()
            .map(|t| {
                t.map(|v| {
                    *remap.entry(v).or_insert_with(|| {
                        vertices.push(verts[v as usize]);
                        (vertices.len() - 1) as u32
                    })
                })
            })
            .collect();
        let trimesh = TriMesh::new(vertices, triangles).ok()?;
        let aabb = trimesh.local_aabb();
        Some(Crop {
            centre,
            radius,
            lo: aabb.mins.coords,
            hi: aabb.maxs.coords,
            trimesh,
        })
    }
}

/// Whether the box meets a triangle of `tm`.
fn surface_hit(tm: &TriMesh, w: &WorldBox) -> bool {
    let h = w.h.add_scalar(SURFACE_MARGIN);
    let ext = w.ext.add_scalar(SURFACE_MARGIN);
    let node_overlaps = |node: &BvhNode| {
        let (lo, hi) = (node.mins().coords, node.maxs().coords);
        let ah = (hi - lo) * 0.5;
        let d = w.c - (lo + hi) * 0.5;
        (0..3).all(|i| d[i].abs() <= ah[i] + ext[i])
            && (0..3).all(|k| {
                let a = w.r.column(k);
                a.dot(&d).abs() <= h[k] + ah.dot(&a.abs())
            })
    };
    let (verts, idx) = (tm.vertices(), tm.indices());
    let rt = w.r.transpose();
    tm.bvh().leaves(node_overlaps).any(|leaf| {
        let Some(t) = idx.get(leaf as usize) else {
            return false;
        };
        let local = |k: usize| verts.get(t[k] as usize).map(|v| rt * (v.coords - w.c));
        match (local(0), local(1), local(2)) {
            (Some(a), Some(b), Some(c)) => triangle_meets_box(&a, &b, &c, &h),
            _ => false,
        }
    })
}

/// Exact overlap of a solid box centred at the origin with half extents `h` and the
/// triangle `v0 v1 v2` (separating axis test over the 13 axes of Akenine-Möller; touching
/// counts as overlap).
pub(crate) fn triangle_meets_box(
    v0: &Vector3<f64>,
    v1: &Vector3<f64>,
    v2: &Vector3<f64>,
    h: &Vector3<f64>,
) -> bool {
    for i in 0..3 {
        let lo = v0[i].min(v1[i]).min(v2[i]);
        let hi = v0[i].max(v1[i]).max(v2[i]);
        if lo > h[i] || hi < -h[i] {
            return false;
        }
    }
    let edges = [v1 - v0, v2 - v1, v0 - v2];
    let n = edges[0].cross(&edges[1]);
    if n.dot(v0).abs() > h.dot(&n.abs()) {
        return false;
    }
    for e in &edges {
        let axes = [
            Vector3::new(0.0, -e.z, e.y),
            Vector3::new(e.z, 0.0, -e.x),
            Vector3::new(-e.y, e.x, 0.0),
        ];
        for a in &axes {
            let (p0, p1, p2) = (a.dot(v0), a.dot(v1), a.dot(v2));
            let r = h.dot(&a.abs());
            if p0.min(p1).min(p2) > r || p0.max(p1).max(p2) < -r {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::triangle_meets_box;
    use nalgebra::{Isometry3, Point3, Vector3};
    use parry3d_f64::query::details::intersection_test_cuboid_triangle;
    use parry3d_f64::shape::{Cuboid, Triangle};
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_box_found_colliding_first_agrees_with_the_whole_check() {
        // The pawn on its base plane, the Franka hand at random poses around it: a box is
        // named exactly when the boxes collide, whichever is checked first, and the box
        // named collides on its own.
        use super::{CollisionChecker, SupportPlane};
        use crate::gripper::Gripper;
        use crate::mesh::{Mesh, RepairOptions};
        let pawn = Mesh::from_raw(crate::shapes::pawn(), &RepairOptions::default()).unwrap();
        let plane = SupportPlane::new(Point3::origin(), Vector3::z());
        let checker = CollisionChecker::new(&pawn, plane);
        let boxes = Gripper::preset("franka-hand").unwrap().boxes(0.06, 0.02);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut free, mut hit) = (0, 0);
        for _ in 0..400 {
            let mut r = || rng.random_range(-1.0..1.0);
            let pose = Isometry3::new(
                Vector3::new(0.06 * r(), 0.06 * r(), 0.05 + 0.06 * r()),
                Vector3::new(3.0 * r(), 3.0 * r(), 3.0 * r()),
            );
            let whole = checker.collides(&boxes, &pose).is_some();
            for first in 0..=boxes.len() {
                let named = checker.colliding_box(&boxes, &pose, first);
                assert_eq!(named.is_some(), whole, "{pose:?} first {first}");
                if let Some(k) = named {
                    assert!(checker.collides(&boxes[k..=k], &pose).is_some());
                }
            }
            if whole {
                hit += 1;
            } else {
                free += 1;
            }
        }
        assert!(free > 50 && hit > 50, "{free} {hit}");
    }

    #[test]
    fn triangle_box_test_matches_parry() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut hits = 0;
        for _ in 0..20_000 {
            let h = Vector3::new(
                rng.random_range(0.01..1.0),
                rng.random_range(0.01..1.0),
                rng.random_range(0.01..1.0),
            );
            let mut v = || {
                Vector3::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                )
            };
            let (a, b, c) = (v(), v(), v());
            let ours = triangle_meets_box(&a, &b, &c, &h);
            let tri = Triangle::new(Point3::from(a), Point3::from(b), Point3::from(c));
            let parry =
                intersection_test_cuboid_triangle(&Isometry3::identity(), &Cuboid::new(h), &tri);
            assert_eq!(ours, parry, "h {h:?} tri {a:?} {b:?} {c:?}");
            hits += usize::from(ours);
        }
        assert!(hits > 1000 && hits < 19_000, "{hits}");
    }
}
