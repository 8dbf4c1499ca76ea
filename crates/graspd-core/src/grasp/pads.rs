//! Closing the gripper's pads on a mesh: where the jaws really touch.
//!
//! Each finger is the box of [`Gripper::boxes`]; its *pad* is the finger's inner face
//! (`finger_width` across x, the finger's length along z, facing the other finger). Closing a
//! tip pose at an opening sweeps each finger box along the closing axis y, from the opening
//! toward the grasp centre, and stops it at its first touch of the mesh — an exact swept-box
//! test, not a ray through the pad centre: a box translated along its own axis first meets
//! the surface with its leading face, so the travel to a triangle is the least distance ahead
//! of the pad face over the part of the triangle inside the pad rectangle (the triangle
//! clipped to it), found best-first over the mesh's BVH. A finger travels at most to
//! `min_opening / 2` from the centre.
//!
//! The touch has a contact normal (the separating direction of the finger box and the surface
//! at the moment they meet). The pad meets the object **face-on** when that normal is within
//! [`FACE_ON_ANGLE`] of the pad's own normal — the pad's face bears on the object, whether on
//! a face parallel to it, on a curved surface, or on an edge of the object — and **on its
//! edge** otherwise: the rim of the pad bears on a surface tilted from it (the case a line
//! through the pad centre gets wrong by millimetres). A pad touched on two opposite rims at
//! once is cradled by a concave surface (the inside of a cup wall): it presses with its face,
//! and counts as face-on.
//!
//! What the pad touches is described by its **contact patch**: the object's surface within
//! [`PATCH_TOLERANCE`] of the pad face, inside the pad rectangle and facing the pad (each
//! nearby triangle clipped to that slab), with its area, centroid and its bounds across the
//! pad. A face-on pad presses anywhere within its patch's bounds; a pad on its edge presses
//! at the touched point. The patch is summed over the mesh's surface tree, whose nodes carry
//! their area, centroid and normal cone: a node wholly inside the pad's footprint and the slab,
//! facing the pad and inside the bounds found so far counts whole, so a flat face split into
//! thousands of triangles costs its rim's triangles, not all of them. The first touch is
//! searched to `RIM_EPS` (1 nm): on a face square to the pad every point ties.
//!
//! The contacts the mechanics use lie on the **squeeze line**: the pads push toward each
//! other along the closing axis, so the force between them runs along that axis through
//! where both can press — the centre of the overlap of their pressing regions seen along the
//! axis (a face-on pad's patch bounds, an edge pad's touched point). Each pad's contact is
//! that line's point on the pad, with the pad's normal (face-on) or the surface's contact
//! normal (edge); on a face-on pad, where the line meets the surface, or the pad face itself
//! where the line runs through a hole in the patch (a ring's end face). When the regions do
//! not overlap, the contacts are the regions' nearest points and the line between them
//! leaves the closing axis.
//!
//! Units: metres, m², radians.

use crate::gripper::{CollisionChecker, Gripper, GripperBox};
use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::partitioning::{BvhLeafCost, BvhNode};

use super::pose::PoseError;

/// Distance from the pad face (m) within which the object's surface counts as touching it:
/// the patch is the surface in the slab `[-0.5 mm, +0.5 mm]` about the face.
pub const PATCH_TOLERANCE: f64 = 0.0005;

/// Largest angle (rad) between the patch's mean normal and the pad's normal for a face-on
/// touch (10°).
pub const FACE_ON_ANGLE: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// The surface a pad touches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPatch {
    /// Area of the surface within [`PATCH_TOLERANCE`] of the pad face, inside the pad and
    /// facing it (m²); 0 when only a point or a line of the surface is that close.
    pub area: f64,
    /// Its area-weighted centroid (m, object frame; the touched point when the area is 0).
    pub centroid: Point3<f64>,
    /// Its extent across the pad (m, tip-frame x) and along it (m, tip-frame z).
    pub extent: [f64; 2],
    /// Where the pad presses, in the tip frame: `[x_min, x_max, z_min, z_max]` (m) — the
    /// patch's bounds when face-on, the touched point when on an edge.
    pub region: [f64; 4],
    /// Whether the pad meets the surface face-on (the contact normal within
    /// [`FACE_ON_ANGLE`] of the pad's normal) rather than on its edge.
    pub face_on: bool,
}

/// Where one pad touches the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadContact {
    /// The contact the mechanics use: face-on, where the squeeze line meets the surface
    /// (from its point on the pad face along the closing axis), with the pad's normal
    /// reversed (the object's outward normal); on an edge, the touch with the surface's
    /// contact normal there.
    pub contact: Contact,
    /// The first point of the surface the sweeping finger touched (m).
    pub touch: Point3<f64>,
    /// The contact patch.
    pub patch: ContactPatch,
    /// How far the finger travelled from the opening before it touched (m).
    pub travel: f64,
    /// The tip-frame y of the pad face at the touch (m).
    pub face_y: f64,
}

/// Both pads closed on the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadClosure {
    /// The tip pose the pads were closed at (tip frame to object frame).
    pub pose: Isometry3<f64>,
    /// Finger 0 (at -y) and finger 1 (at +y).
    pub pads: [PadContact; 2],
    /// Separation of the two pad faces at touch (m).
    pub closed_opening: f64,
    /// Whether the pads' pressing regions overlap seen along the closing axis (the squeeze
    /// line runs along the axis).
    pub aligned: bool,
    /// The pad rectangle in the tip frame: half-width across x, and the z range (m).
    pub pad_bounds: [f64; 3],
}

impl PadClosure {
    /// The two contacts, finger 0 first.
    pub fn contacts(&self) -> [Contact; 2] {
        [self.pads[0].contact, self.pads[1].contact]
    }

    /// How far each pad's contact lies inside its pad rectangle, across (tip-frame x) and
    /// along (z) the pad: the smallest distance to the rectangle's border (m; 0 on the rim).
    pub fn margins(&self) -> [f64; 2] {
        let inv = self.pose.inverse();
        std::array::from_fn(|i| {
            let q = inv * self.pads[i].contact.point;
            let [w, z0, z1] = self.pad_bounds;
            (w - q.x.abs()).min(q.z - z0).min(z1 - q.z).max(0.0)
        })
    }

    /// Whether friction (cones of half-angle `acos(cos_half)`) holds the object still in the
    /// squeeze: each pad's push along the closing axis lies in its contact's cone (no pad
    /// slides on the object), and the line between the contacts lies in both cones (the
    /// two pushes balance: the two-contact line test).
    pub fn squeeze_holds(&self, cos_half: f64) -> bool {
        let [a, b] = self.contacts();
        let y = self.pose.rotation * Vector3::y();
        let pushes = y.dot(&-a.normal) >= cos_half && (-y).dot(&-b.normal) >= cos_half;
        let line = (b.point - a.point).try_normalize(0.0);
        pushes
            && line
                .is_some_and(|u| u.dot(&-a.normal) >= cos_half && (-u).dot(&-b.normal) >= cos_half)
    }
}

/// Closes `gripper`'s pads at `tip_pose` (tip frame to object frame) from `opening` (m, the
/// separation of the pad faces before closing) on `mesh`; see the module docs.
///
/// # Errors
/// [`PoseError::Opening`] for an opening that is not positive and finite;
/// [`PoseError::Inside`] when a finger already overlaps the surface at the opening by more
/// than [`PATCH_TOLERANCE`] (within it, the pad's compliance, the pad touches from the start
/// with a travel of minus the overlap), or first meets a face from behind (open wider),
/// unless that finger's box shrunk by [`PATCH_TOLERANCE`] on every side is free of the mesh
/// (its rim grazes the surface and gives: the finger closes as that shrunk box);
/// [`PoseError::Missed`] when a finger reaches `min_opening` without touching anything.
pub fn close_pads(
    mesh: &Mesh,
    gripper: &Gripper,
    tip_pose: &Isometry3<f64>,
    opening: f64,
) -> Result<PadClosure, PoseError> {
    close_pads_touching(mesh, gripper, tip_pose, opening, None).map(|(c, _)| c)
}

/// One finger's sweep from the opening and its first touch (see the module docs). A finger
/// whose box overlaps the surface at the start, or first meets a face from behind, only
/// within the pads' compliance (the box shrunk by [`PATCH_TOLERANCE`] on every side is free
/// of the mesh, as the open-gripper check of [`lift_probability`] and the simulator of the
/// benchmarks take it) has its rim graze the surface: the compliant rim gives, and the finger
/// closes as that shrunk box.
///
/// [`lift_probability`]: crate::metrics::lift_probability
fn sweep_finger(
    mesh: &Mesh,
    tip_pose: &Isometry3<f64>,
    b: &GripperBox,
    finger: usize,
    opening: f64,
    travel_max: f64,
) -> Result<(Sweep, u32, SweepHit), PoseError> {
    let inside = |hit: &SweepHit| hit.s < -PATCH_TOLERANCE || hit.from_behind;
    let first = |b: &GripperBox| {
        let sweep = Sweep::new(tip_pose, b, finger, opening, travel_max);
        let (triangle, hit) = sweep
            .first_touch(mesh)
            .ok_or(PoseError::Missed { finger, opening })?;
        Ok((sweep, triangle, hit))
    };
    let (sweep, triangle, hit) = first(b)?;
    if !inside(&hit) {
        return Ok((sweep, triangle, hit));
    }
    let mut rim_given = *b;
    rim_given.half_extents -= Vector3::repeat(PATCH_TOLERANCE);
    let grazes = rim_given.half_extents.min() > 0.0
        && CollisionChecker::new(mesh, None)
            .box_collides(&rim_given, tip_pose)
            .is_none();
    if !grazes {
        return Err(PoseError::Inside { finger });
    }
    let (sweep, triangle, hit) = first(&rim_given)?;
    if inside(&hit) {
        return Err(PoseError::Inside { finger });
    }
    Ok((sweep, triangle, hit))
}

/// [`close_pads`] with the index of the triangle each pad first touched. With `touched`, the
/// triangles each pad's sweep first meets at `tip_pose` are known (a closing at the same pose,
/// [`closed_width_below`], found them, neither inside nor from behind): the pads' touches are
/// read from them rather than searched for again.
fn close_pads_touching(
    mesh: &Mesh,
    gripper: &Gripper,
    tip_pose: &Isometry3<f64>,
    opening: f64,
    touched: Option<[u32; 2]>,
) -> Result<(PadClosure, [u32; 2]), PoseError> {
    if !(opening.is_finite() && opening > 0.0) {
        return Err(PoseError::Opening(opening));
    }
    let boxes = gripper.boxes(opening, 0.0);
    let travel_max = ((opening - gripper.min_opening.max(0.0)) / 2.0).max(0.0);
    let close = |finger: usize, b: &GripperBox| -> Result<(PadContact, u32), PoseError> {
        let known = touched.and_then(|t| {
            let sweep = Sweep::new(tip_pose, b, finger, opening, travel_max);
            let hit = sweep.hit_triangle(mesh, t[finger])?;
            Some((sweep, t[finger], hit))
        });
        let (sweep, triangle, hit) = match known {
            Some(found) => found,
            None => sweep_finger(mesh, tip_pose, b, finger, opening, travel_max)?,
        };
        let travel = hit.s;
        let dir = tip_pose.rotation * Vector3::new(0.0, sweep.side, 0.0);
        // The object's outward contact normal: the pad's own (reversed) where the pad's face
        // bears on the surface, the touched triangle's where the pad's rim does.
        let touch_normal = if hit.rim {
            tip_pose.rotation * hit.normal.normalize()
        } else {
            -dir
        };
        let touch = tip_pose * hit.point;
        let point = [hit.point.x, hit.point.x, hit.point.z, hit.point.z];
        let found = sweep.patch(mesh, travel);
        // A pad touched near two opposite rims but not in between is cradled by a concave
        // surface (the inside of a cup, a groove): it presses across its face, as face-on.
        let cradled = found.as_ref().is_some_and(|p| p.cradled);
        let touch_normal = if cradled { -dir } else { touch_normal };
        let face_on = (-touch_normal).dot(&dir) >= FACE_ON_ANGLE.cos();
        let patch = match found.map(|p| (p.area, p.centroid, p.bounds)) {
            Some((area, centroid, bounds)) => ContactPatch {
                area,
                centroid: tip_pose * centroid,
                extent: [bounds[1] - bounds[0], bounds[3] - bounds[2]],
                region: if face_on { bounds } else { point },
                face_on,
            },
            None => ContactPatch {
                area: 0.0,
                centroid: touch,
                extent: [0.0, 0.0],
                region: point,
                face_on,
            },
        };
        Ok((
            PadContact {
                contact: Contact::new(touch, touch_normal),
                touch,
                patch,
                travel,
                face_y: sweep.face_y + sweep.side * travel,
            },
            triangle,
        ))
    };
    let ((pad0, t0), (pad1, t1)) = (close(0, &boxes[0])?, close(1, &boxes[1])?);
    let mut pads = [pad0, pad1];
    let closed_opening = opening - pads[0].travel - pads[1].travel;
    // The squeeze line: through the centre of the overlap of the pressing regions, or each
    // region's point nearest the other's centre when they do not overlap.
    let (a, b) = (pads[0].patch.region, pads[1].patch.region);
    let overlap = [
        a[0].max(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].min(b[3]),
    ];
    let aligned = overlap[0] <= overlap[1] && overlap[2] <= overlap[3];
    let centre = |r: &[f64; 4]| ((r[0] + r[1]) / 2.0, (r[2] + r[3]) / 2.0);
    let at = if aligned {
        let c = centre(&overlap);
        [c, c]
    } else {
        let clamp = |r: &[f64; 4], (x, z): (f64, f64)| (x.clamp(r[0], r[1]), z.clamp(r[2], r[3]));
        [clamp(&a, centre(&b)), clamp(&b, centre(&a))]
    };
    // A face-on pad presses where the squeeze line meets the surface: from the line's point
    // on the pad face, along the closing axis toward the object (a compliant pad tilted by
    // up to the face-on angle bears there). Where the line meets nothing within the reach of
    // that tilt (it runs through a hole or a groove of the patch: a ring's end face, two
    // ribs), the patch's pressure is centred there all the same, and the contact is the
    // line's point on the pad face: the squeeze stays on the line.
    let reach = PATCH_TOLERANCE
        + boxes[0].half_extents.x.max(boxes[0].half_extents.z) * FACE_ON_ANGLE.tan();
    for (pad, (x, z)) in pads.iter_mut().zip(at) {
        if pad.patch.face_on {
            let dir = pad.contact.normal;
            let inward = tip_pose.rotation * Vector3::new(0.0, -pad.face_y.signum(), 0.0);
            let start = tip_pose * Point3::new(x, pad.face_y, z) - inward * PATCH_TOLERANCE;
            let on_face = tip_pose * Point3::new(x, pad.face_y, z);
            let point = mesh
                .cast_ray(&start, &inward, PATCH_TOLERANCE + reach)
                .map_or(on_face, |hit| hit.point);
            pad.contact = Contact::new(point, dir);
        }
    }
    let b = &boxes[0];
    let closure = PadClosure {
        pose: *tip_pose,
        pads,
        closed_opening,
        aligned,
        pad_bounds: [
            b.half_extents.x,
            b.centre.translation.z - b.half_extents.z,
            b.centre.translation.z + b.half_extents.z,
        ],
    };
    Ok((closure, [t0, t1]))
}

/// A closure after the squeeze has settled the object between the pads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// The pads' touch at the settled configuration (its `pose` is the tip pose relative to
    /// the object there).
    pub closure: PadClosure,
    /// How far the object turned relative to the jaws while settling (rad).
    pub turned: f64,
    /// How far the object slid relative to the jaws, in the plane of the pads, while
    /// settling (m, the length of the path).
    pub slid: f64,
    /// Whether it settled: the width between the jaws reached a local minimum within the
    /// largest turn and slide, both pads bear on it face-on and friction holds the squeeze
    /// ([`PadClosure::squeeze_holds`]).
    pub stable: bool,
    /// A jump of the closed width along the descent's path larger than the `throw` of
    /// [`close_and_settle`] (m), or 0 when there is none: where a touched feature leaves its
    /// pad over the border with no other part of the object within that distance behind it,
    /// the jaws close freely by this much, one pad pushing the object with nothing opposite,
    /// before the pads meet it again. The descent stops at the first such jump (the object is
    /// thrown; `stable` is false). Found by bisecting each move the descent takes
    /// ([`JUMP_BISECTIONS`] halvings, where the width falls by more than `throw`): a width
    /// that falls continuously (a pad's rim sliding down a taper, a box turning flush)
    /// falls less with each halving, a jump does not.
    pub free_travel: f64,
}

/// Halvings of a settling move by which [`Settled::free_travel`] is resolved: a jump in the
/// closed width is told from a continuous fall over 1/16 of a move (6 mrad of the coarsest
/// turn, 0.125 mm of the coarsest slide; a continuous fall of 2 mm over either would take a
/// slope of 16:1 under a rim, or a lever of 0.3 m).
pub const JUMP_BISECTIONS: u32 = 4;

/// A jump of the closed width larger than `throw` (m) along the path `at(t)`, `t` in [0, 1],
/// whose ends have the closed widths `w0` and `w1`, or 0: the interval is halved where the
/// width falls by more than `throw` across it, [`JUMP_BISECTIONS`] times at most, and a fall
/// of more than `throw` across a smallest interval is a jump (the first found is returned).
/// Points of the path where the pads do not both close count as no information.
fn width_jump(
    mesh: &Mesh,
    gripper: &Gripper,
    opening: f64,
    at: impl Fn(f64) -> Isometry3<f64>,
    (w0, w1): (f64, f64),
    throw: f64,
    hints: [&[u32]; 2],
) -> f64 {
    let mut stack = vec![(0.0, w0, 1.0, w1, 0u32)];
    while let Some((a, wa, b, wb, depth)) = stack.pop() {
        let fall = wa - wb;
        if fall <= throw {
            continue;
        }
        if depth == JUMP_BISECTIONS {
            return fall;
        }
        let mid = (a + b) / 2.0;
        // The descent's hints (the triangles touched at the move's ends among them) bound
        // each pad's travel.
        let Ok((wm, _, _)) =
            closed_width_below(mesh, gripper, &at(mid), opening, f64::INFINITY, hints)
        else {
            continue;
        };
        stack.push((mid, wm, b, wb, depth + 1));
        stack.push((a, wa, mid, wm, depth + 1));
    }
    0.0
}

/// The separation of the pad faces once both fingers touch (m), or `None` when a finger
/// misses or starts inside: [`close_pads`] without the patches.
pub fn closed_width(
    mesh: &Mesh,
    gripper: &Gripper,
    tip_pose: &Isometry3<f64>,
    opening: f64,
) -> Option<f64> {
    // No bound: each sweep runs to its first touch.
    closed_width_below(mesh, gripper, tip_pose, opening, f64::INFINITY, [&[], &[]])
        .ok()
        .map(|(w, _, _)| w)
}

/// Why [`closed_width_below`] found no width below its bound: `Some((finger, triangle))`
/// when that finger's sweep met `triangle` too early for the width to get below it (a good
/// hint for closings nearby), `None` otherwise (the bounds from the hints alone showed it, a
/// finger missed or starts inside).
type NotBelow = Option<(usize, u32)>;

/// A closing of both pads: the separation of the pad faces (m), the triangle each pad first
/// touches, and the touched points (tip frame).
type Closing = (f64, [u32; 2], [Point3<f64>; 2]);

/// [`closed_width`] when it is less than `below` (m), with the triangles the pads first touch
/// and the touched points (tip frame), else why not: each finger's sweep stops as soon as it
/// meets the surface too early for the width to get below that.
///
/// `hints` names triangles per pad (those touched, or met too early, at neighbouring poses):
/// where a pad's sweep meets each of its hinted triangles bounds its travel from above (the
/// first touch is the least over all triangles), so when the two least bounds already keep
/// the width at `below` or more neither sweep runs, and finger 0's sweep stops once its
/// travel cannot make up for finger 1's bound. The answer is the same with any hints or none.
fn closed_width_below(
    mesh: &Mesh,
    gripper: &Gripper,
    tip_pose: &Isometry3<f64>,
    opening: f64,
    below: f64,
    hints: [&[u32]; 2],
) -> Result<Closing, NotBelow> {
    if !(opening.is_finite() && opening > 0.0) {
        return Err(None);
    }
    let boxes = gripper.boxes(opening, 0.0);
    let travel_max = ((opening - gripper.min_opening.max(0.0)) / 2.0).max(0.0);
    let sweeps =
        [0, 1].map(|finger| Sweep::new(tip_pose, &boxes[finger], finger, opening, travel_max));
    // Upper bounds of each pad's travel: the least of its sweep's touches of the hinted
    // triangles (one that cannot touch before the least so far is passed over).
    let (u0, u1) = (
        sweeps[0].hinted_travel(mesh, hints[0]),
        sweeps[1].hinted_travel(mesh, hints[1]),
    );
    if opening - u0 - u1 >= below {
        return Err(None);
    }
    // The width is below `below` when the two travels add up to more than `opening - below`.
    let mut need = opening - below;
    let mut width = opening;
    let mut touched = [0; 2];
    let mut points = [ORIGIN; 2];
    for (finger, sweep) in sweeps.iter().enumerate() {
        let (rest, within) = if finger == 0 { (u1, u0) } else { (0.0, u1) };
        let (triangle, hit) = match sweep.first_touch_beyond(mesh, need - rest, within) {
            Ok(Some(found)) => found,
            Ok(None) => return Err(None),
            Err(early) => return Err(Some((finger, early))),
        };
        if hit.s < -PATCH_TOLERANCE || hit.from_behind {
            return Err(None);
        }
        width -= hit.s;
        need -= hit.s;
        touched[finger] = triangle;
        points[finger] = hit.point;
    }
    if width < below {
        Ok((width, touched, points))
    } else {
        Err(None)
    }
}

/// Triangles per pad kept as hints through one settling descent: those the pads touched and
/// those that showed a move could not narrow the jaws (the latest first).
const DESCENT_HINTS: usize = 4;

/// Adds `triangle` to a descent's hints of one pad, as the latest, keeping the
/// [`DESCENT_HINTS`] latest.
fn remember(hints: &mut Vec<u32>, triangle: u32) {
    if let Some(k) = hints.iter().position(|&t| t == triangle) {
        hints.remove(k);
    } else if hints.len() >= DESCENT_HINTS {
        hints.pop();
    }
    hints.insert(0, triangle);
}

/// Turning steps of the settling descent (rad), coarse to fine.
const SETTLE_STEPS: [f64; 3] = [0.1, 0.05, 0.02];

/// Sliding steps of the settling descent (m), coarse to fine, one per turning step.
const SLIDE_STEPS: [f64; 3] = [0.002, 0.001, 0.0005];

/// The moves of the settling descent, in the tip frame: turns about x and z (the axes across
/// the closing axis), then slides along x and z (the plane of the pads). A move and its
/// opposite are neighbours (`k` and `k ^ 1`).
const MOVES: [(bool, Vector3<f64>); 8] = [
    (true, Vector3::new(1.0, 0.0, 0.0)),
    (true, Vector3::new(-1.0, 0.0, 0.0)),
    (true, Vector3::new(0.0, 0.0, 1.0)),
    (true, Vector3::new(0.0, 0.0, -1.0)),
    (false, Vector3::new(1.0, 0.0, 0.0)),
    (false, Vector3::new(-1.0, 0.0, 0.0)),
    (false, Vector3::new(0.0, 0.0, 1.0)),
    (false, Vector3::new(0.0, 0.0, -1.0)),
];

/// The squeeze of a parallel gripper settles a free object (Goldberg 1993, "Orienting
/// polygonal parts without sensors"): the jaws push it, turning and sliding it downhill on
/// its width between them, until the width is at a local minimum, where the squeeze holds it
/// still (an equilibrium at a larger width is unstable: the least move lets the jaws close
/// further). A turn that narrows the jaws by less than `resist` (m) per radian is absorbed by
/// the pads' compliance and does not drive the object (for [`lift_probability`]:
/// [`PATCH_TOLERANCE`] per radian; it also keeps the descent from wandering over the facets of
/// a curved mesh); a slide drives it only when it narrows the jaws by more than
/// `tan(FACE_ON_ANGLE)` per metre, a slope steeper than a face-on pad complies with (a pad
/// whose rim rests on a taper slides the object along it until the pad bears flat; one on
/// the side of a sphere rolls it out). This follows that descent from `tip_pose`: it moves
/// the jaws to the neighbouring configuration of least closed width, turning them about the
/// grasp centre (about the tip frame's x and z) in steps of 0.1, 0.05 and 0.02 rad or sliding
/// them along x and z in steps of 2, 1 and 0.5 mm, while a move narrows the jaws by more than
/// its resistance, then closes the pads there. The move undoing the last one (a slide, or a
/// turn about the tip frame's origin) is not tried: it gives back the wider configuration the
/// last one left. Nor is a slide after which both pads' touched points stay on their pads:
/// each pad still meets its touch, so the jaws cannot narrow. Pads that already bear face-on
/// on both sides, on one squeeze line inside both friction cones, are taken as settled where
/// they are (within the face-on angle of the width minimum). The object counts as squeezed
/// out (not stable) when it would turn by more than `max_turn` rad or slide farther than the
/// finger is wide, or when at the end the pads do not both bear on it face-on with friction
/// (coefficient `mu`) holding the squeeze, or when a move lets the jaws close freely by more
/// than `throw` (m; [`Settled::free_travel`]: a touched feature left its pad with nothing
/// behind it, and the object is thrown, not settled).
///
/// The slides are the difference from a descent that only turns (graspd before 2026-12-22):
/// against the MuJoCo simulator they lift lift probability's ROC AUC on every object where
/// pads end on a rim (BENCHMARKS.md, "Settling slides").
///
/// [`lift_probability`]: crate::metrics::lift_probability
///
/// # Errors
/// Those of [`close_pads`] at `tip_pose`; a moved configuration whose pads miss or start
/// inside the object is not taken.
#[allow(clippy::too_many_arguments)]
pub fn close_and_settle(
    mesh: &Mesh,
    gripper: &Gripper,
    tip_pose: &Isometry3<f64>,
    opening: f64,
    mu: f64,
    resist: f64,
    max_turn: f64,
    throw: f64,
) -> Result<Settled, PoseError> {
    let (first, touched) = close_pads_touching(mesh, gripper, tip_pose, opening, None)?;
    let cos_half = mu.atan().cos();
    // Pads that already bear face-on on both sides, on one squeeze line inside both friction
    // cones, are at the width minimum or within the face-on angle of it (the move that would
    // make them flush changes neither verdict): the object is settled where it is.
    if first.aligned && first.pads.iter().all(|p| p.patch.face_on) && first.squeeze_holds(cos_half)
    {
        return Ok(Settled {
            closure: first,
            turned: 0.0,
            slid: 0.0,
            stable: true,
            free_travel: 0.0,
        });
    }
    let slope = FACE_ON_ANGLE.tan();
    let max_slide = gripper.finger_width;
    let mut pose = *tip_pose;
    let mut width = first.closed_opening;
    // Each pad's first touch (tip frame), and whether a point lies on the pads' rectangle.
    let to_tip = tip_pose.inverse();
    let mut points = first.pads.map(|p| to_tip * p.touch);
    let [hw, z0, z1] = first.pad_bounds;
    let on_pad = |q: &Point3<f64>| q.x.abs() <= hw && q.z >= z0 && q.z <= z1;
    let [a, b] = first.contacts();
    let mut centre = Point3::from((a.point.coords + b.point.coords) / 2.0);
    let (mut turned, mut slid) = (0.0, 0.0);
    let mut level = 0;
    // The move that would undo the last one, when it gives back the configuration before it
    // (whose width is larger than the one the last move reached, so it cannot narrow the
    // jaws): after a slide, or a turn about the tip frame's origin (a turn keeps the point it
    // turns about).
    let mut undo: Option<usize> = None;
    // The move taken last: tried first, as the descent mostly goes on the way it went, so
    // that its width bounds the other moves' closings from the start.
    let mut last: Option<usize> = None;
    // Hints for each pad's closings: the triangles it touched and those that showed a move
    // could not narrow the jaws, latest first (a descent mostly meets the same few again).
    let mut hints: [Vec<u32>; 2] = touched.map(|t| vec![t]);
    // The triangles the pads first touch at `pose`.
    let mut at_pose = touched;
    while level < SETTLE_STEPS.len() {
        let (step, d) = (SETTLE_STEPS[level], SLIDE_STEPS[level]);
        // The neighbouring configuration of least closed width, if it narrows the jaws by
        // more than its move's resistance: each move is only closed far enough to know
        // whether it beats that and the best before it (of equals, the first in `MOVES` is
        // kept, whatever the order they are tried in).
        let mut best: Option<Neighbour> = None;
        let order = last
            .into_iter()
            .chain((0..MOVES.len()).filter(|&k| Some(k) != last));
        for k in order {
            let (turn, axis) = MOVES[k];
            if undo == Some(k) {
                continue;
            }
            // A slide keeps every point's distance ahead of the pads: while both touches stay
            // on their pads, each pad still meets its touch, so neither travels farther and
            // the jaws cannot narrow.
            if !turn && points.iter().all(|q| on_pad(&(q - axis * d))) {
                continue;
            }
            let (next, enough) = if turn {
                let q = nalgebra::UnitQuaternion::from_scaled_axis(pose.rotation * axis * step);
                (
                    Isometry3::rotation_wrt_point(q, centre) * pose,
                    width - resist * step - 1e-9,
                )
            } else {
                (
                    pose * nalgebra::Translation3::from(axis * d),
                    width - slope * d - 1e-9,
                )
            };
            let below = best.as_ref().map_or(enough, |b| {
                // An equal width wins over a best later in `MOVES`.
                let tie = if k < b.k { next_up(b.width) } else { b.width };
                tie.min(enough)
            });
            match closed_width_below(mesh, gripper, &next, opening, below, [&hints[0], &hints[1]]) {
                Ok((width, touched, points)) => {
                    best = Some(Neighbour {
                        width,
                        pose: next,
                        touched,
                        points,
                        k,
                    });
                }
                Err(Some((finger, triangle))) => remember(&mut hints[finger], triangle),
                Err(None) => {}
            }
        }
        match best {
            Some(Neighbour {
                width: w,
                pose: next,
                touched: t,
                points: q,
                k,
            }) => {
                at_pose = t;
                for (h, t) in hints.iter_mut().zip(t) {
                    remember(h, t);
                }
                // While both touched points stay on their pads the jaws cannot close past
                // them: the width can only jump where one leaves its pad.
                let inv_next = next.inverse();
                if !points.iter().all(|p| on_pad(&(inv_next * (pose * p)))) {
                    let (from, pivot) = (pose, centre);
                    let (turn, axis) = MOVES[k];
                    let at = |t: f64| {
                        if turn {
                            let q = nalgebra::UnitQuaternion::from_scaled_axis(
                                from.rotation * axis * (step * t),
                            );
                            Isometry3::rotation_wrt_point(q, pivot) * from
                        } else {
                            from * nalgebra::Translation3::from(axis * (d * t))
                        }
                    };
                    let jump = width_jump(
                        mesh,
                        gripper,
                        opening,
                        at,
                        (width, w),
                        throw,
                        [&hints[0], &hints[1]],
                    );
                    if jump > 0.0 {
                        return Ok(Settled {
                            closure: first,
                            turned,
                            slid,
                            stable: false,
                            free_travel: jump,
                        });
                    }
                }
                points = q;
                last = Some(k);
                let turn = MOVES[k].0;
                if turn {
                    turned += step;
                } else {
                    slid += d;
                }
                if turned > max_turn || slid > max_slide {
                    return Ok(Settled {
                        closure: first,
                        turned,
                        slid,
                        stable: false,
                        free_travel: 0.0,
                    });
                }
                let origin = pose * Point3::new(0.0, 0.0, 0.0);
                undo = (!turn || centre == origin).then_some(k ^ 1);
                pose = next;
                width = w;
                // The centre moves with the contacts; re-centre on the new grasp axis.
                centre = pose * Point3::new(0.0, 0.0, 0.0);
            }
            _ => {
                level += 1;
                undo = None;
            }
        }
    }
    let closure = if turned > 0.0 || slid > 0.0 {
        close_pads_touching(mesh, gripper, &pose, opening, Some(at_pose))?.0
    } else {
        first
    };
    let stable = closure.squeeze_holds(cos_half) && closure.pads.iter().all(|p| p.patch.face_on);
    Ok(Settled {
        closure,
        turned,
        slid,
        stable,
        free_travel: 0.0,
    })
}

/// The least `f64` above `x` (`f64::next_up`, stable since Rust 1.86, above this crate's
/// minimum version); `x` itself when it is not finite.
fn next_up(x: f64) -> f64 {
    if !x.is_finite() {
        x
    } else if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// A configuration next to the settling descent's current one: its closed width (m), tip
/// pose, the triangles the pads touch and the touched points (tip frame), and its move.
struct Neighbour {
    width: f64,
    pose: Isometry3<f64>,
    touched: [u32; 2],
    points: [Point3<f64>; 2],
    k: usize,
}

/// A contact patch as the sweep finds it (tip frame).
struct Patch {
    /// Area (m²).
    area: f64,
    /// Area-weighted centroid.
    centroid: Point3<f64>,
    /// `[x_min, x_max, z_min, z_max]` (m).
    bounds: [f64; 4],
    /// Whether the surface reaches the outer thirds of the pad on two opposite sides (across
    /// x or along z) but not the middle third between them.
    cradled: bool,
}

/// Numerical slack (m) for "on the pad's rim", and to which the first touch is searched.
const RIM_EPS: f64 = 1e-9;

/// One finger's sweep, in the tip frame: the pad rectangle `|x| <= half_width`,
/// `z.0 <= z <= z.1` moves along `side · y` (+1 for finger 0, -1 for finger 1) from the plane
/// `y = face_y`; `s = side · (y - face_y)` is how far ahead of the pad face a point is, so a
/// surface point inside the rectangle is touched after a travel of exactly its `s` (a box
/// translated along its own axis first meets anything with its leading face).
struct Sweep {
    pose: Isometry3<f64>,
    /// The tip frame's axes in the object frame (columns of the rotation) and their absolute
    /// values.
    axes: [Vector3<f64>; 3],
    abs_axes: [Vector3<f64>; 3],
    /// Object frame to tip frame: the transposed rotation.
    to_tip: nalgebra::Matrix3<f64>,
    face_y: f64,
    side: f64,
    half_width: f64,
    z: (f64, f64),
    /// Finger thickness: points with `s < -thickness` are behind the finger.
    thickness: f64,
    travel_max: f64,
}

/// The first surface point a sweep meets in one triangle.
#[derive(Debug, Clone, Copy)]
struct SweepHit {
    /// Travel to the touch (m; negative: the triangle overlaps the finger at the start).
    s: f64,
    /// The touched point (tip frame).
    point: Point3<f64>,
    /// Whether it is on the pad's rim (rather than inside its face).
    rim: bool,
    /// The triangle's outward normal (tip frame; not normalised, its length is twice the
    /// area).
    normal: Vector3<f64>,
    /// Whether the triangle faces away from the pad (the finger is behind the surface).
    from_behind: bool,
}

impl BvhLeafCost for SweepHit {
    fn cost(&self) -> f64 {
        self.s
    }
}

impl Sweep {
    fn new(
        pose: &Isometry3<f64>,
        b: &GripperBox,
        finger: usize,
        opening: f64,
        travel_max: f64,
    ) -> Self {
        let side = if finger == 0 { 1.0 } else { -1.0 };
        let r = pose.rotation.to_rotation_matrix();
        let axes: [Vector3<f64>; 3] = std::array::from_fn(|k| r.matrix().column(k).into());
        Sweep {
            pose: *pose,
            to_tip: r.matrix().transpose(),
            abs_axes: axes.map(|u| u.abs()),
            axes,
            face_y: -side * opening / 2.0,
            side,
            half_width: b.half_extents.x,
            z: (
                b.centre.translation.z - b.half_extents.z,
                b.centre.translation.z + b.half_extents.z,
            ),
            thickness: 2.0 * b.half_extents.y,
            travel_max,
        }
    }

    /// The interval of tip-frame coordinate `k` over a world box (centre `c`, half extents
    /// `h`).
    fn project(&self, k: usize, c: &Vector3<f64>, h: &Vector3<f64>) -> (f64, f64) {
        let m = self.axes[k].dot(&(c - self.pose.translation.vector));
        let r = self.abs_axes[k].dot(h);
        (m - r, m + r)
    }

    /// The intervals of tip-frame x and z and of `s` a world box (corners `lo`, `hi`) can
    /// hold, or `None` when it misses the pad's footprint.
    #[allow(clippy::type_complexity)]
    fn box_extent(
        &self,
        lo: &Point3<f64>,
        hi: &Point3<f64>,
    ) -> Option<([f64; 2], [f64; 2], (f64, f64))> {
        let (c, h) = ((lo.coords + hi.coords) * 0.5, (hi.coords - lo.coords) * 0.5);
        let (x0, x1) = self.project(0, &c, &h);
        let (z0, z1) = self.project(2, &c, &h);
        if x1 < -self.half_width || x0 > self.half_width || z1 < self.z.0 || z0 > self.z.1 {
            return None;
        }
        let (y0, y1) = self.project(1, &c, &h);
        let (a, b) = (
            self.side * (y0 - self.face_y),
            self.side * (y1 - self.face_y),
        );
        Some(([x0, x1], [z0, z1], (a.min(b), a.max(b))))
    }

    /// The first-touch search's cost of a BVH node: the least `s` it can hold plus
    /// [`RIM_EPS`], or `f64::MAX` when it cannot hold a touch better than `best` (or one at
    /// all: behind the finger, or outside the pad's footprint).
    fn node_cost(&self, node: &BvhNode, best: f64) -> f64 {
        let (lo, hi) = (node.mins().coords, node.maxs().coords);
        let (c, h) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let (y0, y1) = self.project(1, &c, &h);
        let (a, b) = (
            self.side * (y0 - self.face_y),
            self.side * (y1 - self.face_y),
        );
        let (s0, s1) = (a.min(b), a.max(b));
        if s1 < -self.thickness || s0 + RIM_EPS >= best {
            return f64::MAX;
        }
        let (x0, x1) = self.project(0, &c, &h);
        let (z0, z1) = self.project(2, &c, &h);
        if x1 < -self.half_width || x0 > self.half_width || z1 < self.z.0 || z0 > self.z.1 {
            return f64::MAX;
        }
        s0 + RIM_EPS
    }

    /// Whether every corner of triangle `i` of `mesh` lies below `y.0` or every one above
    /// `y.1` (tip-frame y, m) by more than [`RIM_EPS`]: from the corners' distances along the
    /// tip frame's y axis alone (a triangle this rejects is outside the slab whatever the
    /// rounding of [`Sweep::triangle`]'s transform, which is far below the slack).
    fn beyond_slab(&self, mesh: &Mesh, i: u32, y: (f64, f64)) -> bool {
        let tm = mesh.trimesh();
        let Some(t) = tm.indices().get(i as usize) else {
            return false;
        };
        let (o, axis) = (self.pose.translation.vector, self.axes[1]);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &k in t {
            let Some(p) = tm.vertices().get(k as usize) else {
                return false;
            };
            let d = axis.dot(&(p.coords - o));
            lo = lo.min(d);
            hi = hi.max(d);
        }
        hi < y.0 - RIM_EPS || lo > y.1 + RIM_EPS
    }

    /// Triangle `i` of `mesh` in the tip frame, with its outward normal (not normalised: its
    /// length is twice the area).
    #[inline(always)]
    fn triangle(&self, mesh: &Mesh, i: u32) -> Option<([Point3<f64>; 3], Vector3<f64>)> {
        let tm = mesh.trimesh();
        let t = tm.indices().get(i as usize)?;
        let o = self.pose.translation.vector;
        let v = |k: usize| {
            tm.vertices()
                .get(t[k] as usize)
                .map(|p| Point3::from(self.to_tip * (p.coords - o)))
        };
        let tri = [v(0)?, v(1)?, v(2)?];
        let n = (tri[1] - tri[0]).cross(&(tri[2] - tri[0]));
        Some((tri, n))
    }

    /// Clips the triangle to the pad's footprint (`|x| <= half_width`, `z` in range), and
    /// optionally to `s` in `s_range`, into `out`: returns the polygon's length (0 when
    /// empty).
    fn clip(
        &self,
        tri: &[Point3<f64>; 3],
        s_range: Option<(f64, f64)>,
        out: &mut Polygon,
    ) -> usize {
        let (planes, n) = self.planes(s_range);
        // Only the planes that cut the triangle cut what is left of it (a convex part of
        // it); one with the whole triangle outside leaves nothing.
        let mut cutting = [(0, 0.0, 0.0); 6];
        let mut m = 0;
        for &(axis, bound, sign) in &planes[..n] {
            let outside = tri
                .iter()
                .filter(|p| sign * (p[axis] - bound) < 0.0)
                .count();
            match outside {
                0 => {}
                3 => return 0,
                _ => {
                    cutting[m] = (axis, bound, sign);
                    m += 1;
                }
            }
        }
        out[..3].copy_from_slice(tri);
        if m == 0 {
            return 3;
        }
        // Ping-pong between `out` and a scratch buffer: each plane clips one into the other.
        let mut scratch = [ORIGIN; POLY];
        let mut len = 3;
        for (k, &(axis, bound, sign)) in cutting[..m].iter().enumerate() {
            len = if k % 2 == 0 {
                clip(out, len, &mut scratch, axis, bound, sign)
            } else {
                clip(&scratch, len, out, axis, bound, sign)
            };
            if len < 3 {
                return 0;
            }
        }
        if m % 2 == 1 {
            out[..len].copy_from_slice(&scratch[..len]);
        }
        len
    }

    /// The planes bounding the pad's footprint (`|x| <= half_width`, `z` in range) and, with
    /// `s_range`, the slab of `s` in it, each as `(axis, bound, sign)` for the half-space
    /// `sign · (p[axis] - bound) >= 0`, with how many there are (4 or 6).
    fn planes(&self, s_range: Option<(f64, f64)>) -> ([(usize, f64, f64); 6], usize) {
        let mut planes = [(0, -self.half_width, 1.0); 6];
        planes[1] = (0, self.half_width, -1.0);
        planes[2] = (2, self.z.0, 1.0);
        planes[3] = (2, self.z.1, -1.0);
        let mut n = 4;
        if let Some((s0, s1)) = s_range {
            // s = side (y - face_y): s in [s0, s1] as bounds on y.
            let (ya, yb) = (self.face_y + self.side * s0, self.face_y + self.side * s1);
            planes[4] = (1, ya.min(yb), 1.0);
            planes[5] = (1, ya.max(yb), -1.0);
            n = 6;
        }
        (planes, n)
    }

    /// [`Sweep::hit_triangle`] when the touch could be nearer than `best` (m of travel), else
    /// `None`: a triangle whose corners are all at least [`RIM_EPS`] beyond `best` ahead of the
    /// pad face is passed over from their distances alone (the part inside the footprint is no
    /// nearer; the slack keeps ties, decided by the full test, as they were).
    fn hit_triangle_below(&self, mesh: &Mesh, i: u32, best: f64) -> Option<SweepHit> {
        let tm = mesh.trimesh();
        let t = tm.indices().get(i as usize)?;
        let (o, ahead) = (self.pose.translation.vector, self.axes[1] * self.side);
        let mut nearest = f64::INFINITY;
        for &k in t {
            let p = tm.vertices().get(k as usize)?;
            nearest = nearest.min(ahead.dot(&(p.coords - o)));
        }
        // s = side (y - face_y) for a tip-frame y = axes[1] · (p - o).
        if nearest - self.side * self.face_y >= best + RIM_EPS {
            return None;
        }
        self.hit_triangle(mesh, i)
    }

    /// An upper bound of the first touch's travel (m): the least travel at which the sweep
    /// meets one of `triangles`, or the end of its travel (a triangle that cannot be met
    /// before the least so far is passed over).
    fn hinted_travel(&self, mesh: &Mesh, triangles: &[u32]) -> f64 {
        let mut u = self.travel_max;
        for &t in triangles {
            if let Some(hit) = self.hit_triangle_below(mesh, t, u) {
                u = u.min(hit.s);
            }
        }
        u
    }

    /// Where the sweep first meets triangle `i` of `mesh`, if within its travel.
    fn hit_triangle(&self, mesh: &Mesh, i: u32) -> Option<SweepHit> {
        let (tri, n) = self.triangle(mesh, i)?;
        let n2 = n.norm_squared();
        if n2 <= 0.0 || n2.is_nan() {
            return None;
        }
        let mut poly = [ORIGIN; POLY];
        let len = if tri.iter().all(|p| self.in_footprint(p)) {
            poly[..3].copy_from_slice(&tri);
            3
        } else {
            self.clip(&tri, None, &mut poly)
        };
        if len == 0 {
            return None;
        }
        let (mut best, mut s_min, mut s_max) = (0, f64::MAX, f64::MIN);
        for (k, p) in poly[..len].iter().enumerate() {
            let s = self.s_of(p);
            if s < s_min {
                (best, s_min) = (k, s);
            }
            s_max = s_max.max(s);
        }
        if s_max < -self.thickness || s_min > self.travel_max {
            return None;
        }
        let p = poly[best];
        let rim = p.x.abs() >= self.half_width - RIM_EPS
            || p.z <= self.z.0 + RIM_EPS
            || p.z >= self.z.1 - RIM_EPS;
        let toward = n.y * self.side;
        Some(SweepHit {
            s: s_min,
            point: p,
            rim,
            normal: n,
            from_behind: toward > 0.0 && toward * toward > 1e-18 * n2,
        })
    }

    /// How far ahead of the pad face a tip-frame point is (m).
    fn s_of(&self, p: &Point3<f64>) -> f64 {
        self.side * (p.y - self.face_y)
    }

    /// Whether a tip-frame point lies in the pad's footprint (its rectangle seen along y).
    fn in_footprint(&self, p: &Point3<f64>) -> bool {
        p.x.abs() <= self.half_width && p.z >= self.z.0 && p.z <= self.z.1
    }

    /// The first touch of the sweep on `mesh` (best-first over the BVH). Touches within
    /// [`RIM_EPS`] of the nearest found so far are not searched for (on a face parallel to
    /// the pad every point ties).
    fn first_touch(&self, mesh: &Mesh) -> Option<(u32, SweepHit)> {
        let bvh = mesh.trimesh().bvh();
        bvh.find_best(
            self.travel_max + RIM_EPS,
            |node, best| self.node_cost(node, best),
            |leaf, best| self.hit_triangle_below(mesh, leaf, best),
        )
    }

    /// [`Sweep::first_touch`] when it lies beyond `floor` (m of travel), else the triangle
    /// met at or before `floor`: the search stops at the first touch found there. `within`
    /// (m) bounds the first touch from above (a triangle met at that travel, or the travel's
    /// end): the search starts from it, passing over whatever lies beyond.
    fn first_touch_beyond(
        &self,
        mesh: &Mesh,
        floor: f64,
        within: f64,
    ) -> Result<Option<(u32, SweepHit)>, u32> {
        let early = std::cell::Cell::new(None);
        let found = mesh.trimesh().bvh().find_best(
            within + 2.0 * RIM_EPS,
            |node, best| {
                if early.get().is_some() {
                    f64::MAX
                } else {
                    self.node_cost(node, best)
                }
            },
            |leaf, best| {
                let hit = self.hit_triangle_below(mesh, leaf, best)?;
                if hit.s <= floor && early.get().is_none() {
                    early.set(Some(leaf));
                }
                Some(hit)
            },
        );
        match early.get() {
            Some(t) => Err(t),
            None => Ok(found),
        }
    }

    /// The contact patch when the pad face has travelled `travel`: the surface facing the pad
    /// within [`PATCH_TOLERANCE`] of its face. Over the mesh's surface tree: a node inside the
    /// pad's footprint and the slab whose normals all face the pad counts whole (its area and
    /// centroid), once the patch's bounds and thirds already cover its box; other nodes are
    /// opened down to their triangles, each clipped to the footprint and the slab.
    fn patch(&self, mesh: &Mesh, travel: f64) -> Option<Patch> {
        let tree = &mesh.surface_tree;
        let range = (travel - PATCH_TOLERANCE, travel + PATCH_TOLERANCE);
        let mut sum = PatchSum::new(self, range);
        // The sweep's direction in the object frame; a triangle faces the pad when its normal
        // is more than acos(1e-6) from it (as in `PatchSum::triangle`).
        let ahead = self.axes[1] * self.side;
        let facing = std::f64::consts::FRAC_PI_2 - 1e-6 - 1e-9;
        let mut whole: Vec<(usize, [f64; 4])> = Vec::new();
        let mut stack: Vec<usize> = Vec::with_capacity(64);
        if !tree.nodes.is_empty() {
            stack.push(0);
        }
        while let Some(i) = stack.pop() {
            let node = &tree.nodes[i];
            let Some(([x0, x1], [z0, z1], (s0, s1))) = self.box_extent(&node.mins, &node.maxs)
            else {
                continue;
            };
            if s1 < range.0 || s0 > range.1 {
                continue;
            }
            let inside = x0 >= -self.half_width
                && x1 <= self.half_width
                && z0 >= self.z.0
                && z1 <= self.z.1
                && s0 >= range.0
                && s1 <= range.1;
            if inside && node.axis.dot(&-ahead).clamp(-1.0, 1.0).acos() + node.spread < facing {
                whole.push((i, [x0, x1, z0, z1]));
            } else if node.count > 0 {
                let first = node.first as usize;
                for &t in &tree.order[first..first + node.count as usize] {
                    sum.triangle(self, mesh, t);
                }
            } else {
                stack.push(node.right as usize);
                stack.push(i + 1);
            }
        }
        for (i, bounds) in whole {
            if sum.covers(&bounds) {
                let node = &tree.nodes[i];
                sum.area += node.area;
                sum.centroid +=
                    self.to_tip * (node.moment - node.area * self.pose.translation.vector);
            } else {
                for &t in tree.triangles_of(i) {
                    sum.triangle(self, mesh, t);
                }
            }
        }
        sum.finish()
    }
}

/// The contact patch being summed (tip frame).
struct PatchSum {
    /// The footprint's and the slab's bounding planes, as [`Sweep::planes`] gives them.
    planes: [(usize, f64, f64); 6],
    /// The same as intervals of tip-frame x, z and y.
    box_bounds: [(f64, f64); 3],
    area: f64,
    /// Σ area · centroid.
    centroid: Vector3<f64>,
    min: Vector3<f64>,
    max: Vector3<f64>,
    /// Which thirds of the pad the touching surface reaches, across x and along z.
    across: [bool; 3],
    along: [bool; 3],
    /// The pad's `[-w, w]` across and `[z0, z1]` along.
    pad: [f64; 4],
}

impl PatchSum {
    fn new(sweep: &Sweep, range: (f64, f64)) -> Self {
        let (planes, _) = sweep.planes(Some(range));
        PatchSum {
            planes,
            box_bounds: [
                (planes[0].1, planes[1].1),
                (planes[2].1, planes[3].1),
                (planes[4].1, planes[5].1),
            ],
            area: 0.0,
            centroid: Vector3::zeros(),
            min: Vector3::repeat(f64::MAX),
            max: Vector3::repeat(f64::MIN),
            across: [false; 3],
            along: [false; 3],
            pad: [-sweep.half_width, sweep.half_width, sweep.z.0, sweep.z.1],
        }
    }

    /// Which thirds of `[a, b]` the interval `[lo, hi]` reaches.
    fn thirds(lo: f64, hi: f64, a: f64, b: f64) -> [bool; 3] {
        let t = (b - a) / 3.0;
        [lo <= a + t, hi >= a + t && lo <= b - t, hi >= b - t]
    }

    /// Whether surface within the tip-frame box `[x0, x1, z0, z1]` would change neither the
    /// bounds nor the thirds reached.
    fn covers(&self, b: &[f64; 4]) -> bool {
        let within = |seen: &[bool; 3], now: [bool; 3]| seen.iter().zip(now).all(|(s, n)| *s || !n);
        b[0] >= self.min.x
            && b[1] <= self.max.x
            && b[2] >= self.min.z
            && b[3] <= self.max.z
            && within(
                &self.across,
                Self::thirds(b[0], b[1], self.pad[0], self.pad[1]),
            )
            && within(
                &self.along,
                Self::thirds(b[2], b[3], self.pad[2], self.pad[3]),
            )
    }

    /// Adds the part of triangle `t` facing the pad inside its footprint and the slab.
    fn triangle(&mut self, sweep: &Sweep, mesh: &Mesh, t: u32) {
        // A triangle whose corners all lie beyond one side of the slab, by more than any
        // rounding of the full transform below could move them, has nothing in it: passed
        // over from the corners' tip-frame y alone.
        if sweep.beyond_slab(mesh, t, self.box_bounds[2]) {
            return;
        }
        let Some((tri, n)) = sweep.triangle(mesh, t) else {
            return;
        };
        // Only surface facing the pad can touch it (a face perpendicular to the pad that ends
        // at its edge lies in the slab too, but does not touch it): `n̂ · side y < -1e-6`.
        let toward = n.y * sweep.side;
        if toward >= 0.0 || toward * toward <= 1e-12 * n.norm_squared() {
            return;
        }
        // Which of the six bounding planes (footprint and slab) each vertex is outside of.
        // Bit k: outside `self.planes[k]`, i.e. `sign · (p[axis] - bound) < 0`, which for
        // sign +1 is `p[axis] < bound` and for -1 `p[axis] > bound`.
        let [x, z, y] = self.box_bounds;
        let outside = |p: &Point3<f64>| {
            (p.x < x.0) as u8
                | ((p.x > x.1) as u8) << 1
                | ((p.z < z.0) as u8) << 2
                | ((p.z > z.1) as u8) << 3
                | ((p.y < y.0) as u8) << 4
                | ((p.y > y.1) as u8) << 5
        };
        let masks = [outside(&tri[0]), outside(&tri[1]), outside(&tri[2])];
        if masks[0] & masks[1] & masks[2] != 0 {
            return;
        }
        let cutting = masks[0] | masks[1] | masks[2];
        let (lo, hi) = if cutting == 0 {
            let [a, b, c] = tri;
            let da = 0.5 * n.norm();
            self.area += da;
            self.centroid += da * (a.coords + b.coords + c.coords) / 3.0;
            (
                a.coords.inf(&b.coords).inf(&c.coords),
                a.coords.sup(&b.coords).sup(&c.coords),
            )
        } else {
            // Ping-pong between two buffers: each plane that cuts the triangle clips one into
            // the other (only those do: the rest holds all of it).
            let mut bufs = [[ORIGIN; POLY]; 2];
            bufs[0][..3].copy_from_slice(&tri);
            let (mut len, mut cur) = (3, 0);
            for (k, &(axis, bound, sign)) in self.planes.iter().enumerate() {
                if cutting & (1 << k) == 0 {
                    continue;
                }
                let [a, b] = &mut bufs;
                len = if cur == 0 {
                    clip(a, len, b, axis, bound, sign)
                } else {
                    clip(b, len, a, axis, bound, sign)
                };
                cur ^= 1;
                if len < 3 {
                    return;
                }
            }
            let poly = &bufs[cur][..len];
            // A planar polygon's area is |n̂ · Σ (p_k × p_k+1)| / 2 about any origin; with the
            // first vertex as origin the fan's terms (all of one sign: the polygon is convex)
            // give the centroid too. Summed against the unnormalised n, scaled once.
            let a0 = poly[0].coords;
            let (mut w, mut moment) = (0.0, Vector3::zeros());
            for k in 1..len - 1 {
                let (b, c) = (poly[k].coords - a0, poly[k + 1].coords - a0);
                let dw = n.dot(&b.cross(&c)).abs();
                w += dw;
                moment += dw * (a0 + (b + c) / 3.0);
            }
            let scale = 0.5 / n.norm();
            self.area += w * scale;
            self.centroid += moment * scale;
            let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
            for p in poly {
                lo = lo.inf(&p.coords);
                hi = hi.sup(&p.coords);
            }
            (lo, hi)
        };
        let (p, seen) = (self.pad, Self::thirds(lo.x, hi.x, self.pad[0], self.pad[1]));
        for (s, now) in self.across.iter_mut().zip(seen) {
            *s |= now;
        }
        for (s, now) in self
            .along
            .iter_mut()
            .zip(Self::thirds(lo.z, hi.z, p[2], p[3]))
        {
            *s |= now;
        }
        self.min = self.min.inf(&lo);
        self.max = self.max.sup(&hi);
    }

    fn finish(self) -> Option<Patch> {
        let bridges = |t: [bool; 3]| t[0] && t[2] && !t[1];
        (self.area > 0.0).then(|| Patch {
            area: self.area,
            centroid: Point3::from(self.centroid / self.area),
            bounds: [self.min.x, self.max.x, self.min.z, self.max.z],
            cradled: bridges(self.across) || bridges(self.along),
        })
    }
}

/// The origin, for filling polygon buffers (a constant: no per-call construction).
const ORIGIN: Point3<f64> = Point3::new(0.0, 0.0, 0.0);

/// Slots of a clipped triangle: a convex polygon gains at most one vertex per clipping
/// plane, so a triangle clipped by 6 planes has at most 9.
const POLY: usize = 9;

/// A convex polygon in a fixed array (its length is kept beside it).
type Polygon = [Point3<f64>; POLY];

/// Clips the convex polygon `src[..len]` to the half-space `sign * (p[axis] - bound) >= 0`
/// (Sutherland–Hodgman) into `dst`; returns the new length.
fn clip(src: &Polygon, len: usize, dst: &mut Polygon, axis: usize, bound: f64, sign: f64) -> usize {
    let mut n = 0;
    for i in 0..len {
        let (a, b) = (src[i], src[if i + 1 == len { 0 } else { i + 1 }]);
        let (da, db) = (sign * (a[axis] - bound), sign * (b[axis] - bound));
        if da >= 0.0 && n < POLY {
            dst[n] = a;
            n += 1;
        }
        if (da >= 0.0) != (db >= 0.0) && n < POLY {
            let t = da / (da - db);
            dst[n] = a + (b - a) * t;
            n += 1;
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::pose::close_fingers;
    use crate::mesh::{Mesh, RawMesh, RepairOptions};
    use crate::shapes::box_mesh;
    use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};

    fn mesh(raw: RawMesh) -> Mesh {
        Mesh::from_raw(raw, &RepairOptions::default()).unwrap()
    }

    /// A tip pose at `centre` closing along world `y_axis`, approaching along world `z_axis`.
    fn pose(centre: [f64; 3], y_axis: Vector3<f64>, z_axis: Vector3<f64>) -> Isometry3<f64> {
        let (y, z) = (y_axis.normalize(), z_axis.normalize());
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[y.cross(&z), y, z]));
        Isometry3::from_parts(
            Translation3::new(centre[0], centre[1], centre[2]),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    fn franka() -> Gripper {
        Gripper::preset("franka-hand").unwrap()
    }

    /// A box translated by `t`.
    fn moved(raw: RawMesh, t: Vector3<f64>) -> RawMesh {
        RawMesh {
            vertices: raw.vertices.iter().map(|p| p + t).collect(),
            triangles: raw.triangles,
        }
    }

    #[test]
    fn face_on_touch_of_a_box_side_has_the_overlap_as_its_patch() {
        // 5 x 4 x 6 cm box on z = 0; close across x at half height, from above.
        let m = mesh(box_mesh(Vector3::new(0.05, 0.04, 0.06)));
        let p = pose([0.0, 0.0, 0.03], Vector3::x(), -Vector3::z());
        let g = franka();
        let c = close_pads(&m, &g, &p, 0.07).unwrap();
        assert!((c.closed_opening - 0.05).abs() < 1e-9, "{c:?}");
        for (f, x) in [(0usize, -0.025f64), (1, 0.025)] {
            let pad = &c.pads[f];
            assert!((pad.travel - 0.01).abs() < 1e-9);
            assert!(pad.patch.face_on);
            assert!((pad.contact.normal - Vector3::new(x.signum(), 0.0, 0.0)).norm() < 1e-9);
            // Pad: 2 cm across (world y, inside the 4 cm face), z from 0.03 - 0.009 to
            // 0.03 + 0.045 in the finger, cut by the box top at 0.06: 2 cm x 3.9 cm.
            assert!(
                (pad.patch.area - 0.02 * 0.039).abs() < 1e-9,
                "{}",
                pad.patch.area
            );
            let want = Point3::new(x, 0.0, (0.021 + 0.06) / 2.0);
            assert!(
                (pad.contact.point - want).norm() < 1e-9,
                "{:?}",
                pad.contact.point
            );
            assert!((pad.patch.extent[0] - 0.02).abs() < 1e-9);
            assert!((pad.patch.extent[1] - 0.039).abs() < 1e-9);
        }
    }

    /// A box of `size` centred at (0, 0, 0.03), turned by `angle` about the world `axis`
    /// through its centre.
    fn turned_box(size: Vector3<f64>, axis: Vector3<f64>, angle: f64) -> Mesh {
        let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        let c = Vector3::new(0.0, 0.0, 0.03);
        // box_mesh stands on z = 0: its centre is at half its height.
        let raw = box_mesh(size);
        let mid = Vector3::new(0.0, 0.0, size.z / 2.0);
        mesh(RawMesh {
            vertices: raw
                .vertices
                .iter()
                .map(|p| Point3::from(r * (p.coords - mid) + c))
                .collect(),
            triangles: raw.triangles,
        })
    }

    /// Every point of a grid over the finger box of `pad` at its touch lies outside the solid
    /// or on its surface: the closed finger overlaps nothing.
    fn assert_closed_finger_is_free(
        m: &Mesh,
        g: &Gripper,
        p: &Isometry3<f64>,
        c: &PadClosure,
        opening: f64,
    ) {
        for (f, pad) in c.pads.iter().enumerate() {
            let b = g.boxes(opening, 0.0)[f];
            let shift = if f == 0 { pad.travel } else { -pad.travel };
            let at = p * Isometry3::translation(0.0, shift, 0.0) * b.centre;
            let h = b.half_extents;
            for i in 0..=8 {
                for j in 0..=8 {
                    for k in 0..=8 {
                        let q = Point3::new(
                            h.x * (i as f64 / 4.0 - 1.0),
                            h.y * (j as f64 / 4.0 - 1.0),
                            h.z * (k as f64 / 4.0 - 1.0),
                        );
                        let w = at * q;
                        assert!(
                            !m.contains_point(&w) || m.closest_point(&w).distance < 1e-7,
                            "finger {f} overlaps the object at {w:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_box_turned_about_the_approach_is_met_face_on_at_its_vertical_edges() {
        // Turned 25° about z: each pad's face meets a vertical edge of the box first, a few mm
        // before the faces the centre line reaches; the contact normal is the pad's.
        let m = turned_box(
            Vector3::new(0.05, 0.04, 0.06),
            Vector3::z(),
            25f64.to_radians(),
        );
        let p = pose([0.0, 0.0, 0.03], Vector3::x(), -Vector3::z());
        let g = franka();
        let c = close_pads(&m, &g, &p, 0.08).unwrap();
        let lines = close_fingers(&m, &p, 0.08).unwrap();
        // The box's corners are 0.025 cos 25° + 0.02 sin 25° from the centre along x.
        let corner = 0.025 * 25f64.to_radians().cos() + 0.02 * 25f64.to_radians().sin();
        for (f, s) in [(0usize, -1.0), (1, 1.0)] {
            let pad = &c.pads[f];
            assert!(pad.patch.face_on, "finger {f}: {pad:?}");
            assert!((pad.travel - (0.04 - corner)).abs() < 1e-7, "{pad:?}");
            assert!((pad.touch.x - s * corner).abs() < 1e-7, "{pad:?}");
            // The contact is where the squeeze line through the centre of the band within the
            // tolerance of the pad face meets the turned face: at most that far behind it.
            assert!(
                (pad.contact.point.x - s * corner).abs() <= PATCH_TOLERANCE + 1e-9,
                "{pad:?}"
            );
            assert!((pad.contact.normal - Vector3::new(s, 0.0, 0.0)).norm() < 1e-6);
            // The line model's contact is on a turned face, millimetres away.
            assert!((lines[f].point - pad.contact.point).norm() > 0.003);
            assert!((lines[f].normal - pad.contact.normal).norm() > 0.1);
        }
        assert_closed_finger_is_free(&m, &g, &p, &c, 0.08);
    }

    #[test]
    fn a_face_tilted_along_the_pad_is_met_by_the_pad_edge() {
        // A tall box turned 15° about the pad's width axis (world y), its edges far above and
        // below the pads: each tilted side face meets the pad's rim (the fingertip or the
        // finger's base end), with the face's normal; not face-on.
        let angle = 15f64.to_radians();
        let m = turned_box(Vector3::new(0.05, 0.04, 0.2), Vector3::y(), angle);
        let p = pose([0.0, 0.0, 0.03], Vector3::x(), -Vector3::z());
        let g = franka();
        let c = close_pads(&m, &g, &p, 0.08).unwrap();
        for pad in &c.pads {
            assert!(!pad.patch.face_on, "{pad:?}");
            let tilt = pad.contact.normal.x.abs().acos();
            assert!((tilt - angle).abs() < 1e-6, "{pad:?}");
            // The touch is on the pad's rim: at one end of the finger along the approach.
            let z_tip = (p.inverse() * pad.touch).z;
            let b = g.boxes(0.08, 0.0)[0];
            let (lo, hi) = (
                b.centre.translation.z - b.half_extents.z,
                b.centre.translation.z + b.half_extents.z,
            );
            assert!(
                (z_tip - lo).abs() < 1e-6 || (z_tip - hi).abs() < 1e-6,
                "touch at tip z {z_tip}, pad from {lo} to {hi}"
            );
        }
        assert_closed_finger_is_free(&m, &g, &p, &c, 0.08);
    }

    #[test]
    fn a_thin_plate_off_the_pad_centre_is_caught_by_the_pad_and_missed_by_the_line() {
        // A 2 mm plate across the closing axis, 4 cm wide along z, standing 6 mm beside the
        // pad's centre line (the pad is 2 cm wide: it reaches 1 cm either side).
        let plate = moved(
            box_mesh(Vector3::new(0.002, 0.004, 0.04)),
            Vector3::new(0.0, 0.007, 0.0),
        );
        let m = mesh(plate);
        // Close along world x from above; the tip frame's x is world y.
        let p = pose([0.0, 0.0, 0.02], Vector3::x(), -Vector3::z());
        let g = franka();
        assert!(matches!(
            close_fingers(&m, &p, 0.06),
            Err(PoseError::Missed { .. })
        ));
        let c = close_pads(&m, &g, &p, 0.06).unwrap();
        assert!((c.closed_opening - 0.002).abs() < 1e-9, "{c:?}");
        for pad in &c.pads {
            assert!(pad.patch.face_on);
            // The patch is the plate's side inside the pad: 4 mm (y 5..9 mm) by the pad's
            // overlap with the plate's height.
            assert!(
                (pad.patch.extent[0] - 0.004).abs() < 1e-9,
                "{:?}",
                pad.patch
            );
            assert!((pad.contact.point.y - 0.007).abs() < 1e-9);
        }
    }

    #[test]
    fn nothing_between_the_fingers_and_a_finger_inside_are_errors() {
        let m = mesh(box_mesh(Vector3::new(0.05, 0.04, 0.06)));
        let g = franka();
        // Beside the box: the fingers close on nothing.
        let p = pose([0.0, 0.2, 0.03], Vector3::x(), -Vector3::z());
        assert!(matches!(
            close_pads(&m, &g, &p, 0.07),
            Err(PoseError::Missed { .. })
        ));
        // Opening narrower than the box: the fingers start in it.
        let p = pose([0.0, 0.0, 0.03], Vector3::x(), -Vector3::z());
        assert!(matches!(
            close_pads(&m, &g, &p, 0.04),
            Err(PoseError::Inside { .. })
        ));
        assert!(matches!(
            close_pads(&m, &g, &p, f64::NAN),
            Err(PoseError::Opening(_))
        ));
        // Within the pads' compliance of the 5 cm faces (0.2 mm in on each side) the pads
        // touch from the start, with a travel of minus the overlap; beyond it (0.6 mm) they
        // start inside.
        let c = close_pads(&m, &g, &p, 0.0496).unwrap();
        for pad in &c.pads {
            assert!((pad.travel + 0.0002).abs() < 1e-9, "{}", pad.travel);
            assert!(pad.patch.face_on);
        }
        assert!(
            (c.closed_opening - 0.05).abs() < 1e-9,
            "{}",
            c.closed_opening
        );
        assert!(matches!(
            close_pads(&m, &g, &p, 0.0488),
            Err(PoseError::Inside { .. })
        ));
    }

    #[test]
    fn a_finger_grazing_a_post_within_the_compliance_closes_narrower() {
        // The 5 x 4 x 6 cm box, closed across x at half height, and a 1 x 2 x 6 cm post
        // beside finger 0 (x from -5 to -4 cm), reaching `graze` m into the finger's side
        // (world y = tip x; the finger spans |y| <= 1 cm).
        let with_post = |graze: f64| {
            let main = box_mesh(Vector3::new(0.05, 0.04, 0.06));
            let post = moved(
                box_mesh(Vector3::new(0.01, 0.02, 0.06)),
                Vector3::new(-0.045, 0.02 - graze, 0.0),
            );
            let n = main.vertices.len() as u32;
            mesh(RawMesh {
                vertices: main
                    .vertices
                    .iter()
                    .chain(&post.vertices)
                    .copied()
                    .collect(),
                triangles: main
                    .triangles
                    .iter()
                    .copied()
                    .chain(post.triangles.iter().map(|t| t.map(|i| i + n)))
                    .collect(),
            })
        };
        let g = franka();
        let p = pose([0.0, 0.0, 0.03], Vector3::x(), -Vector3::z());
        // 0.3 mm: the finger's rim gives; it closes on the box as a finger 0.5 mm smaller on
        // every side (1.9 cm across, its length cut by the box top: 3.85 cm of it).
        let c = close_pads(&with_post(0.0003), &g, &p, 0.07).unwrap();
        assert!((c.closed_opening - 0.05).abs() < 1e-9, "{c:?}");
        let widths = [0.019 * 0.0385, 0.02 * 0.039];
        for (pad, area) in c.pads.iter().zip(widths) {
            assert!((pad.travel - 0.01).abs() < 1e-9, "{pad:?}");
            assert!(pad.patch.face_on);
            assert!((pad.patch.area - area).abs() < 1e-9, "{}", pad.patch.area);
        }
        // 1 mm, twice the compliance: finger 0 starts inside the post.
        assert!(matches!(
            close_pads(&with_post(0.001), &g, &p, 0.07),
            Err(PoseError::Inside { finger: 0 })
        ));
    }

    #[test]
    fn a_ring_squeezed_across_its_end_faces_is_held_on_the_axis_through_its_hole() {
        // A ring (radii 8 and 30 mm, 30 mm high, on z = 0) closed along its axis, approached
        // along x with the grasp centre 18 mm off the axis: each pad (y from -10 to 10 mm, x
        // from -27 to +27 mm) lies on the end face all round the hole, and the centre of
        // its patch's bounds, on the axis, is over the hole.
        let ring = crate::shapes::revolve_closed_profile(
            &[(0.008, 0.0), (0.03, 0.0), (0.03, 0.03), (0.008, 0.03)],
            64,
        )
        .unwrap();
        let m = mesh(ring);
        let g = franka();
        let p = pose([0.018, 0.0, 0.015], Vector3::z(), Vector3::x());
        let c = close_pads(&m, &g, &p, 0.04).unwrap();
        assert!(c.aligned, "{c:?}");
        assert!((c.closed_opening - 0.03).abs() < 1e-9, "{c:?}");
        for (pad, (z, n)) in c.pads.iter().zip([(0.0, -1.0), (0.03, 1.0)]) {
            assert!(pad.patch.face_on, "{pad:?}");
            // On the axis, in the plane of the end face: the squeeze runs along the axis.
            let q = pad.contact.point;
            assert!(q.x.abs() < 1e-9 && q.y.abs() < 1e-9, "{q:?}");
            assert!((q.z - z).abs() < 1e-9, "{q:?}");
            assert!((pad.contact.normal - Vector3::new(0.0, 0.0, n)).norm() < 1e-9);
        }
        assert!(c.squeeze_holds(0.5f64.atan().cos()));
    }

    #[test]
    fn rigid_motion_moves_the_contacts_and_keeps_the_patch() {
        let m = mesh(crate::shapes::pawn());
        let g = franka();
        let p = pose([0.0, 0.0, 0.03], Vector3::new(1.0, 0.3, 0.0), -Vector3::z());
        let c = close_pads(&m, &g, &p, 0.08).unwrap();
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.05), Vector3::new(0.3, -0.5, 1.1));
        let c2 = close_pads(&m.transformed(&iso), &g, &(iso * p), 0.08).unwrap();
        for f in 0..2 {
            let (a, b) = (&c.pads[f], &c2.pads[f]);
            assert!((iso * a.contact.point - b.contact.point).norm() < 1e-7);
            assert!((iso * a.contact.normal - b.contact.normal).norm() < 1e-6);
            assert!((a.patch.area - b.patch.area).abs() < 1e-6 * a.patch.area.max(1e-9));
            assert!((a.travel - b.travel).abs() < 1e-7);
        }
    }

    /// The first touch by brute force: every triangle of the mesh, none skipped by a tree.
    fn brute_touch(m: &Mesh, sweep: &Sweep) -> Option<f64> {
        (0..m.triangles().len() as u32)
            .filter_map(|t| sweep.hit_triangle(m, t))
            .map(|h| h.s)
            .min_by(f64::total_cmp)
    }

    /// The patch at `travel` by brute force: every triangle of the mesh.
    fn brute_patch(m: &Mesh, sweep: &Sweep, travel: f64) -> Option<Patch> {
        let mut sum = PatchSum::new(sweep, (travel - PATCH_TOLERANCE, travel + PATCH_TOLERANCE));
        for t in 0..m.triangles().len() as u32 {
            sum.triangle(sweep, m, t);
        }
        sum.finish()
    }

    #[test]
    fn the_touch_and_patch_from_the_trees_are_those_of_every_triangle() {
        // Flat faces split into many triangles (the patch counts nodes whole) and a curved
        // surface, at tip poses turned a little off the faces and exactly square to them.
        use rand::{Rng, SeedableRng};
        let split = mesh(crate::shapes::box_mesh_subdivided(
            Vector3::new(0.05, 0.04, 0.06),
            23,
        ));
        let pawn = mesh(crate::shapes::pawn());
        let g = franka();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut compared = 0;
        for (m, centre) in [(&split, [0.0, 0.0, 0.03]), (&pawn, [0.0, 0.0, 0.03])] {
            for k in 0..40 {
                let tilt = if k % 4 == 0 { 0.0 } else { 0.15 };
                let mut r = || rng.random_range(-1.0..1.0) * tilt;
                let y = Vector3::new(1.0, r(), r());
                let z = Vector3::new(r(), r(), -1.0);
                let z = (z - y.normalize() * y.normalize().dot(&z)).normalize();
                let c = [
                    centre[0] + 0.01 * r(),
                    centre[1] + 0.01 * r(),
                    centre[2] + 0.01 * r(),
                ];
                let p = pose(c, y, z);
                let opening = 0.08;
                let boxes = g.boxes(opening, 0.0);
                let travel_max = (opening - g.min_opening) / 2.0;
                for (finger, b) in boxes[..2].iter().enumerate() {
                    let sweep = Sweep::new(&p, b, finger, opening, travel_max);
                    let s = brute_touch(m, &sweep);
                    let hit = sweep.first_touch(m).map(|(_, hit)| hit);
                    assert_eq!(hit.is_some(), s.is_some());
                    let (Some(hit), Some(s)) = (hit, s) else {
                        continue;
                    };
                    assert!((hit.s - s).abs() <= 2.0 * RIM_EPS, "{} vs {s}", hit.s);
                    let (got, want) = (sweep.patch(m, hit.s), brute_patch(m, &sweep, hit.s));
                    match (got, want) {
                        (Some(a), Some(b)) => {
                            assert!((a.area - b.area).abs() <= 1e-9 * b.area.max(1e-12));
                            assert!((a.centroid - b.centroid).norm() < 1e-9);
                            for (x, y) in a.bounds.iter().zip(b.bounds) {
                                assert!((x - y).abs() < 1e-12, "{:?} vs {:?}", a.bounds, b.bounds);
                            }
                            assert_eq!(a.cradled, b.cradled);
                            compared += 1;
                        }
                        (None, None) => {}
                        (a, b) => panic!("{:?} vs {:?}", a.map(|p| p.area), b.map(|p| p.area)),
                    }
                }
            }
        }
        assert!(compared > 100, "{compared}");
    }

    #[test]
    fn pads_read_from_the_triangles_a_closing_found_close_as_when_searched() {
        // The settling descent closes the pads at its last pose from the triangles its last
        // closing found there (with hints, so from a tighter bound): the same closure as the
        // pads' own search, on flat faces split into many triangles (every point of a face
        // square to the pad ties) and on the pawn, at poses square to the faces and tilted.
        use rand::{Rng, SeedableRng};
        let split = mesh(crate::shapes::box_mesh_subdivided(
            Vector3::new(0.05, 0.04, 0.06),
            23,
        ));
        let pawn = mesh(crate::shapes::pawn());
        let g = franka();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut compared = 0;
        for (m, centre) in [(&split, [0.0, 0.0, 0.03]), (&pawn, [0.0, 0.0, 0.03])] {
            for k in 0..80 {
                let tilt = if k % 4 == 0 { 0.0 } else { 0.15 };
                let mut r = || rng.random_range(-1.0..1.0) * tilt;
                let y = Vector3::new(1.0, r(), r());
                let z = Vector3::new(r(), r(), -1.0);
                let z = (z - y.normalize() * y.normalize().dot(&z)).normalize();
                let c = [
                    centre[0] + 0.01 * r(),
                    centre[1] + 0.01 * r(),
                    centre[2] + 0.01 * r(),
                ];
                let p = pose(c, y, z);
                let Ok(full) = close_pads(m, &g, &p, 0.08) else {
                    continue;
                };
                let turned = Isometry3::rotation_wrt_point(
                    UnitQuaternion::from_scaled_axis(p.rotation * Vector3::x() * 0.05),
                    p * Point3::origin(),
                ) * p;
                let near = close_pads_touching(m, &g, &turned, 0.08, None)
                    .map_or([vec![], vec![]], |(_, t)| t.map(|t| vec![t]));
                for hints in [[vec![], vec![]], near] {
                    let Ok((_, t, _)) =
                        closed_width_below(m, &g, &p, 0.08, f64::INFINITY, [&hints[0], &hints[1]])
                    else {
                        panic!("the pads close at {p:?}");
                    };
                    let (read, _) = close_pads_touching(m, &g, &p, 0.08, Some(t)).unwrap();
                    assert_eq!(read, full, "{p:?}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 200, "{compared}");
    }

    #[test]
    fn a_triangle_passed_over_as_beyond_the_slab_has_no_corner_in_it() {
        // The quick test from distances along the tip frame's y axis against the corners in
        // the tip frame, on the pawn at random poses and slabs.
        use rand::{Rng, SeedableRng};
        let pawn = mesh(crate::shapes::pawn());
        let g = franka();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut passed, mut kept) = (0, 0);
        for _ in 0..20 {
            let mut r = || rng.random_range(-1.0..1.0);
            let y = Vector3::new(1.0, 0.3 * r(), 0.3 * r()).normalize();
            let z = Vector3::new(0.3 * r(), 0.3 * r(), -1.0);
            let z = z - y * y.dot(&z);
            let p = pose([0.005 * r(), 0.005 * r(), 0.03 + 0.02 * r()], y, z);
            let sweep = Sweep::new(&p, &g.boxes(0.08, 0.0)[0], 0, 0.08, 0.03);
            let (y0, y1) = (0.01 * r(), 0.01 * r());
            let slab = (y0.min(y1), y0.max(y1));
            for t in 0..pawn.triangles().len() as u32 {
                let (tri, _) = sweep.triangle(&pawn, t).unwrap();
                if sweep.beyond_slab(&pawn, t, slab) {
                    let below = tri.iter().all(|q| q.y < slab.0);
                    let above = tri.iter().all(|q| q.y > slab.1);
                    assert!(below || above, "{tri:?} {slab:?}");
                    passed += 1;
                } else {
                    kept += 1;
                }
            }
        }
        assert!(passed > 1000 && kept > 1000, "{passed} {kept}");
    }

    /// A solid of revolution about z (metres): a 20 mm radius body to z = 30 mm, a taper to
    /// a 10 mm radius at z = 45 mm, and that radius to the top at 60 mm.
    fn stepped() -> Mesh {
        let profile = [
            (0.0, 0.0),
            (0.02, 0.0),
            (0.02, 0.03),
            (0.01, 0.045),
            (0.01, 0.06),
            (0.0, 0.06),
        ];
        mesh(crate::shapes::solid_of_revolution(&profile, 96).unwrap())
    }

    #[test]
    fn a_pad_whose_rim_rests_on_a_taper_slides_the_object_to_the_flat_beyond() {
        let m = stepped();
        let g = franka();
        // Closing along x from the side, the pads' width upright: the lower rims (z = 31 mm)
        // rest on the taper (33.7° from upright), above the body's top edge.
        let p = pose([0.0, 0.0, 0.041], Vector3::x(), Vector3::y());
        let first = close_pads(&m, &g, &p, 0.06).unwrap();
        assert!(first.pads.iter().all(|pad| !pad.patch.face_on), "{first:?}");
        let s = close_and_settle(&m, &g, &p, 0.06, 0.5, PATCH_TOLERANCE, 0.6, 0.002).unwrap();
        // The squeeze slides the object down between the pads (the jaws up it) until the pads
        // bear flat on the 10 mm radius: the rims at z = 45 mm or above, 14 mm up at least.
        assert!(s.stable, "{s:?}");
        assert!(s.closure.pads.iter().all(|pad| pad.patch.face_on));
        assert!(
            (s.closure.closed_opening - 0.020).abs() < 1e-4,
            "{}",
            s.closure.closed_opening
        );
        let up = (s.closure.pose.translation.vector - p.translation.vector).z;
        assert!((0.014 - 1e-9..=0.015 + 1e-9).contains(&up), "slid up {up}");
        assert!(
            s.slid >= up - 1e-9 && s.slid <= g.finger_width,
            "{}",
            s.slid
        );
        assert_eq!(s.turned, 0.0);
        // The rims slide along the taper, touching it all the way: the width falls
        // continuously, with no free travel of the jaws.
        assert_eq!(s.free_travel, 0.0);
    }

    #[test]
    fn pads_slipping_off_a_shoulder_close_freely_onto_the_neck() {
        // A 20 mm radius body with a 1 mm 45° bevel at its top edge (z = 30-31 mm), a flat
        // shoulder and a 10 mm neck above it.
        let profile = [
            (0.0, 0.0),
            (0.02, 0.0),
            (0.02, 0.03),
            (0.019, 0.031),
            (0.01, 0.031),
            (0.01, 0.06),
            (0.0, 0.06),
        ];
        let m = mesh(crate::shapes::solid_of_revolution(&profile, 96).unwrap());
        let g = franka();
        // The pads' width upright, their lower rims (z = 30.5 mm) on the bevel.
        let p = pose([0.0, 0.0, 0.0405], Vector3::x(), Vector3::y());
        let first = close_pads(&m, &g, &p, 0.06).unwrap();
        assert!(
            (first.closed_opening - 0.039).abs() < 2e-4,
            "{}",
            first.closed_opening
        );
        // Sliding the jaws up, the rims ride the bevel to its top edge (radius 19 mm), then
        // nothing is under the pads until the neck: the jaws close freely by 2 x 9 mm, and
        // the object is thrown, not settled.
        let s = close_and_settle(&m, &g, &p, 0.06, 0.5, PATCH_TOLERANCE, 0.6, 0.002).unwrap();
        assert!(!s.stable, "{s:?}");
        assert!(
            (s.free_travel - 0.018).abs() < 4e-4,
            "free travel {}",
            s.free_travel
        );
        // The widths either side of the edge, closed directly: 38 mm with the rims just
        // below it, the neck's 20 mm just above.
        let at = |dz: f64| Isometry3::translation(0.0, 0.0, dz) * p;
        let below = closed_width(&m, &g, &at(0.0004), 0.06).unwrap();
        let above = closed_width(&m, &g, &at(0.0006), 0.06).unwrap();
        assert!((below - 0.0382).abs() < 3e-4, "{below}");
        assert!((above - 0.020).abs() < 2e-4, "{above}");
        // A throw larger than the jump is none: the descent goes on to the neck.
        let s = close_and_settle(&m, &g, &p, 0.06, 0.5, PATCH_TOLERANCE, 0.6, 0.02).unwrap();
        assert_eq!(s.free_travel, 0.0);
        assert!(s.stable, "{s:?}");
        assert!(
            (s.closure.closed_opening - 0.020).abs() < 2e-4,
            "{}",
            s.closure.closed_opening
        );
    }

    #[test]
    fn a_pad_on_a_cone_slides_toward_the_apex_and_the_cone_squeezes_out() {
        // A cone of 20 mm base radius and 60 mm height (18.4° from upright), on its base.
        let m = mesh(
            crate::shapes::solid_of_revolution(&[(0.0, 0.0), (0.02, 0.0), (0.0, 0.06)], 96)
                .unwrap(),
        );
        let g = franka();
        let p = pose([0.0, 0.0, 0.025], Vector3::x(), Vector3::y());
        let s = close_and_settle(&m, &g, &p, 0.06, 0.5, PATCH_TOLERANCE, 0.6, 0.002).unwrap();
        // Every slide up narrows the jaws: the object slides out farther than the finger's
        // width, or the pads end on the tip, on their rims.
        assert!(!s.stable, "{s:?}");
        assert!(s.slid > 0.0);
    }

    /// The settling descent skips the turn undoing its last one about the tip frame's origin:
    /// that turn gives back the orientation it came from, and the same closed width.
    #[test]
    fn undoing_a_turn_about_the_tip_origin_gives_back_the_pose_and_its_width() {
        use rand::{Rng, SeedableRng};
        let pawn = mesh(crate::shapes::pawn());
        let g = franka();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let mut closed = 0;
        for _ in 0..200 {
            let mut r = || rng.random_range(-1.0..1.0);
            let y = Vector3::new(1.0, 0.3 * r(), 0.3 * r()).normalize();
            let z = Vector3::new(0.3 * r(), 0.3 * r(), -1.0);
            let z = z - y * y.dot(&z);
            let p = pose([0.005 * r(), 0.005 * r(), 0.03 + 0.02 * r()], y, z);
            let origin = p * Point3::new(0.0, 0.0, 0.0);
            for axis in [Vector3::x(), Vector3::z()] {
                for step in SETTLE_STEPS {
                    // As the descent turns: about the pose's own axis, at its own origin.
                    let turn = |q: &Isometry3<f64>, sign: f64| {
                        let t = UnitQuaternion::from_scaled_axis(q.rotation * axis * (sign * step));
                        Isometry3::rotation_wrt_point(t, q * Point3::new(0.0, 0.0, 0.0)) * q
                    };
                    // The origin stays put (to rounding) ...
                    let there = turn(&p, 1.0);
                    assert!((there * Point3::new(0.0, 0.0, 0.0) - origin).norm() < 1e-15);
                    // ... and turning back about it gives back the pose.
                    let back = turn(&there, -1.0);
                    assert!(back.rotation.angle_to(&p.rotation) < 1e-14);
                    assert!((back.translation.vector - p.translation.vector).norm() < 1e-15);
                    let (a, b) = (
                        closed_width(&pawn, &g, &p, 0.08),
                        closed_width(&pawn, &g, &back, 0.08),
                    );
                    match (a, b) {
                        (Some(a), Some(b)) => {
                            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
                            closed += 1;
                        }
                        (a, b) => assert_eq!(a.is_some(), b.is_some()),
                    }
                }
            }
        }
        assert!(closed > 300, "{closed}");
    }

    #[test]
    fn the_width_below_a_bound_is_the_closed_width_when_below_it() {
        use rand::{Rng, SeedableRng};
        let pawn = mesh(crate::shapes::pawn());
        let g = franka();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut below, mut above, mut named) = (0, 0, 0);
        for _ in 0..300 {
            let mut r = || rng.random_range(-1.0..1.0);
            let y = Vector3::new(1.0, 0.3 * r(), 0.3 * r()).normalize();
            let z = Vector3::new(0.3 * r(), 0.3 * r(), -1.0);
            let z = z - y * y.dot(&z);
            let p = pose([0.005 * r(), 0.005 * r(), 0.03 + 0.02 * r()], y, z);
            // The width the full closing of both pads gives (their own first-touch search).
            let full = close_pads(&pawn, &g, &p, 0.08)
                .ok()
                .map(|c| c.closed_opening);
            assert_eq!(closed_width(&pawn, &g, &p, 0.08), full);
            let Some(w) = full else {
                continue;
            };
            // Hints: the triangles touched here, at a pose turned by 0.1 rad, and unrelated
            // ones; none changes the answer.
            let turned = Isometry3::rotation_wrt_point(
                UnitQuaternion::from_scaled_axis(p.rotation * Vector3::x() * 0.1),
                p * Point3::origin(),
            ) * p;
            let hints = [
                None,
                close_pads_touching(&pawn, &g, &p, 0.08, None)
                    .ok()
                    .map(|(_, t)| t),
                close_pads_touching(&pawn, &g, &turned, 0.08, None)
                    .ok()
                    .map(|(_, t)| t),
                Some([0, 1]),
            ];
            for bound in [w - 0.003, w - 1e-7, w, w + 1e-7, w + 0.003, 0.1] {
                for hint in hints {
                    // One triangle per pad, and those with others after them.
                    let one = hint.map_or([vec![], vec![]], |h| h.map(|t| vec![t]));
                    let many = hint.map_or([vec![], vec![]], |h| h.map(|t| vec![t, 0, 1, 2]));
                    for h in [one, many] {
                        let answer = closed_width_below(&pawn, &g, &p, 0.08, bound, [&h[0], &h[1]]);
                        // A triangle named as meeting a pad too early is met by that pad's
                        // sweep, no earlier than its first touch.
                        if let Err(Some((f, t))) = answer {
                            let boxes = g.boxes(0.08, 0.0);
                            let sweep =
                                Sweep::new(&p, &boxes[f], f, 0.08, (0.08 - g.min_opening) / 2.0);
                            let first = sweep.first_touch(&pawn).map(|(_, hit)| hit.s);
                            let met = sweep.hit_triangle(&pawn, t).map(|hit| hit.s);
                            assert!(met.is_some() && first <= met, "{first:?} {met:?}");
                            named += 1;
                        }
                        let got = answer.ok().map(|(width, _, _)| width);
                        assert_eq!(got, (w < bound).then_some(w), "width {w}, bound {bound}");
                        if got.is_some() {
                            below += 1;
                        } else {
                            above += 1;
                        }
                    }
                }
            }
        }
        assert!(
            below > 100 && above > 100 && named > 100,
            "{below} {above} {named}"
        );
    }

    #[test]
    fn next_up_is_the_least_float_above() {
        for x in [
            0.0,
            -0.0,
            1e-300,
            0.04,
            1.0,
            -1.0,
            -1e-300,
            f64::MIN_POSITIVE,
            -5e-324,
        ] {
            let y = next_up(x);
            assert!(y > x, "{x} {y}");
            // Nothing lies between: the midpoint rounds to one of the two.
            let mid = x / 2.0 + y / 2.0;
            assert!(
                mid == x || mid == y || (x == 0.0 && mid == 0.0),
                "{x} {y} {mid}"
            );
        }
        assert_eq!(next_up(-0.0), 5e-324);
        assert_eq!(next_up(-5e-324), -0.0);
        assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn a_slide_keeping_both_touches_on_their_pads_never_narrows_the_jaws() {
        // The settling descent skips such slides; here every one is closed in full instead.
        use rand::{Rng, SeedableRng};
        let g = franka();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let (mut kept, mut left, mut narrowed) = (0, 0, 0);
        // The pawn (its base at z = 0) and a faceted sphere about the origin.
        for (m, height) in [
            (mesh(crate::shapes::pawn()), 0.03),
            (mesh(crate::shapes::icosphere(0.03, 3)), 0.0),
        ] {
            for _ in 0..150 {
                let mut r = || rng.random_range(-1.0..1.0);
                let y = Vector3::new(1.0, 0.3 * r(), 0.3 * r()).normalize();
                let z = Vector3::new(0.3 * r(), 0.3 * r(), -1.0);
                let z = z - y * y.dot(&z);
                let p = pose([0.005 * r(), 0.005 * r(), height + 0.02 * r()], y, z);
                let Ok(c) = close_pads(&m, &g, &p, 0.08) else {
                    continue;
                };
                let Ok((w, _, points)) =
                    closed_width_below(&m, &g, &p, 0.08, f64::INFINITY, [&[], &[]])
                else {
                    continue;
                };
                let [hw, z0, z1] = c.pad_bounds;
                let on_pad = |q: &Point3<f64>| q.x.abs() <= hw && q.z >= z0 && q.z <= z1;
                for (turn, axis) in MOVES {
                    if turn {
                        continue;
                    }
                    for d in SLIDE_STEPS {
                        let slid = p * nalgebra::Translation3::from(axis * d);
                        let after = closed_width(&m, &g, &slid, 0.08);
                        if points.iter().all(|q| on_pad(&(q - axis * d))) {
                            kept += 1;
                            if let Some(after) = after {
                                assert!(after >= w - 1e-12, "{after} < {w}");
                            }
                        } else {
                            left += 1;
                            narrowed += after.is_some_and(|a| a < w - 1e-9) as usize;
                        }
                    }
                }
            }
        }
        // Both kinds of slide occur, and one that moves a touch off its pad can narrow.
        assert!(
            kept > 300 && left > 300 && narrowed > 10,
            "{kept} {left} {narrowed}"
        );
    }
}
