//! The approach search (the report's Algorithm 1, with the full gripper geometry): the ring
//! of approach directions around the grasp axis, stepped by `d_theta`; a direction is valid
//! when it comes from above (`z · up <= 0`), lies in the optional approach cone, and the
//! gripper — both fingers at the pre-grasp opening, the palm, and the straight approach path
//! from `standoff` metres back — is free of the mesh and the support plane. The chosen
//! direction is the centre of the longest contiguous run of valid directions (the ring is
//! circular); the run's width is the clearance margin (rad).

use crate::grasp::Grasp;
use crate::gripper::{Collision, CollisionChecker, Gripper, GripperBox, SupportPlane};
use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A cone of allowed approach directions: `angle(z, direction) <= max_angle`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ApproachCone {
    /// Cone axis (unit after normalising; object frame).
    pub direction: [f64; 3],
    /// Half-angle (rad).
    pub max_angle: f64,
}

/// The ring of approach directions around a contact pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ring {
    /// Grasp centre (m).
    pub centre: Point3<f64>,
    /// Closing axis y (unit, contact 0 → contact 1).
    pub axis: Vector3<f64>,
    /// Direction of theta = 0: the most downward direction perpendicular to the axis.
    pub a: Vector3<f64>,
    /// Direction of theta = pi/2: `axis × a`.
    pub b: Vector3<f64>,
}

impl Ring {
    /// The ring of `contacts` with "down" = `-up`.
    pub fn new(contacts: &[Contact; 2], up: &Vector3<f64>) -> Self {
        let axis = (contacts[1].point - contacts[0].point).normalize();
        let down = -up.normalize();
        let mut a = down - axis * axis.dot(&down);
        if a.norm() < 1e-9 {
            // Vertical grasp axis: every approach is horizontal; pick any perpendicular.
            let e = if axis.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            a = e - axis * axis.dot(&e);
        }
        let a = a.normalize();
        let b = axis.cross(&a);
        let centre = Point3::from((contacts[0].point.coords + contacts[1].point.coords) * 0.5);
        Self { centre, axis, a, b }
    }

    /// Approach direction z at `theta`.
    pub fn direction(&self, theta: f64) -> Vector3<f64> {
        self.a * theta.cos() + self.b * theta.sin()
    }

    /// The tip pose at `theta`: origin at the centre, y the axis, z the approach, x = y × z.
    pub fn pose(&self, theta: f64) -> Isometry3<f64> {
        let z = self.direction(theta);
        let x = self.axis.cross(&z);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, self.axis, z]));
        Isometry3::from_parts(
            Translation3::from(self.centre.coords),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    /// The ring angle of an approach direction `z` (projected on the ring's plane).
    pub fn angle_of(&self, z: &Vector3<f64>) -> f64 {
        z.dot(&self.b)
            .atan2(z.dot(&self.a))
            .rem_euclid(std::f64::consts::TAU)
    }
}

/// Settings of the approach search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachParams {
    /// Angular step (rad).
    pub d_theta: f64,
    /// Straight approach path length checked behind the final pose (m).
    pub standoff: f64,
    /// Up (anti-gravity) direction, unit.
    pub up: Vector3<f64>,
    /// Optional cone of allowed approach directions.
    pub cone: Option<ApproachCone>,
}

/// The chosen approach.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Approach {
    /// Ring angle of the chosen direction (rad; 0 = most downward).
    pub theta: f64,
    /// Width of the valid run around it (rad).
    pub clearance: f64,
    /// Directions checked for collision.
    pub checked: usize,
    /// Fraction of the checked directions that were valid.
    pub valid_fraction: f64,
}

/// Validity of every ring direction, and the number of directions from above and in the cone
/// (those the gripper is checked at).
///
/// The same answer as checking every direction on its own ([`ring_validity_exhaustive`]),
/// found by deciding whole arcs at once (a coarse pass with inflated and eroded boxes, as
/// conservative advancement does for continuous collision): turning the tip frame about its
/// y axis (the grasp axis) by `δ` moves a box point at distance `r` from that axis by the
/// chord `2 r sin(δ/2) <= r δ`. So over an arc of half-width `Δ` about `θ_c`, each box stays
/// inside itself grown by `R Δ` at `θ_c` (`R`: its farthest corner from the axis) and holds
/// itself eroded by `R Δ` there. If the grown boxes are free, every direction of the arc is
/// free; if an eroded box collides (with the mesh, inside the solid, or below the plane), every
/// direction collides; otherwise the arc is halved, down to single directions checked as
/// they are. Arcs of 64 directions are decided in parallel.
pub fn ring_validity(
    ring: &Ring,
    checker: &CollisionChecker,
    boxes: &[GripperBox],
    p: &ApproachParams,
) -> (Vec<bool>, usize) {
    let (n, step, allowed) = ring_directions(ring, p);
    let checked = allowed.iter().filter(|&&a| a).count();
    let radii: Vec<f64> = boxes.iter().map(axis_radius).collect();
    let arcs: Vec<Vec<bool>> = (0..n.div_ceil(ARC))
        .into_par_iter()
        .map(|k| {
            let (i0, i1) = (k * ARC, ((k + 1) * ARC).min(n));
            let mut out = vec![false; i1 - i0];
            decide_arc(ring, checker, boxes, &radii, step, &allowed, i0, &mut out);
            out
        })
        .collect();
    (arcs.concat(), checked)
}

/// Directions per arc that [`ring_validity`] decides as one task.
const ARC: usize = 64;

/// Slack (m) added to the growth and erosion of [`decide_arc`]'s boxes for rounding (the
/// surface test's own margin is 1e-9 m).
const ARC_SLACK: f64 = 1e-8;

/// The number of ring directions, the step between them (rad) and whether each comes from
/// above and lies in the approach cone.
fn ring_directions(ring: &Ring, p: &ApproachParams) -> (usize, f64, Vec<bool>) {
    let n = ((std::f64::consts::TAU / p.d_theta).round() as usize).max(4);
    let step = std::f64::consts::TAU / n as f64;
    let cone = p
        .cone
        .map(|c| (Vector3::from(c.direction).normalize(), c.max_angle.cos()));
    let allowed = (0..n)
        .map(|i| {
            let z = ring.direction(i as f64 * step);
            z.dot(&p.up) <= 1e-12 && cone.is_none_or(|(d, cos_max)| z.dot(&d) >= cos_max)
        })
        .collect();
    (n, step, allowed)
}

/// The largest distance of a point of `b` from the tip frame's y axis (m): at a corner, the
/// distance from a line being convex.
fn axis_radius(b: &GripperBox) -> f64 {
    let h = b.half_extents.abs();
    let mut r: f64 = 0.0;
    for k in 0..8 {
        let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
        let q = b.centre * Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z);
        r = r.max(q.x.hypot(q.z));
    }
    r
}

/// Decides the directions `i0..i0 + out.len()` of the ring into `out` (see
/// [`ring_validity`]).
#[allow(clippy::too_many_arguments)]
fn decide_arc(
    ring: &Ring,
    checker: &CollisionChecker,
    boxes: &[GripperBox],
    radii: &[f64],
    step: f64,
    allowed: &[bool],
    i0: usize,
    out: &mut [bool],
) {
    let len = out.len();
    let here = &allowed[i0..i0 + len];
    if !here.iter().any(|&a| a) {
        out.fill(false);
        return;
    }
    if len == 1 {
        out[0] = checker
            .collides(boxes, &ring.pose(i0 as f64 * step))
            .is_none();
        return;
    }
    let half = (len - 1) as f64 / 2.0;
    let centre = ring.pose((i0 as f64 + half) * step);
    let margin = |r: f64| r * half * step + ARC_SLACK;
    let grown: Vec<GripperBox> = boxes
        .iter()
        .zip(radii)
        .map(|(b, &r)| GripperBox {
            half_extents: b.half_extents.abs().add_scalar(margin(r)),
            ..*b
        })
        .collect();
    if checker.collides(&grown, &centre).is_none() {
        out.copy_from_slice(here);
        return;
    }
    let eroded: Vec<GripperBox> = boxes
        .iter()
        .zip(radii)
        .filter_map(|(b, &r)| {
            let h = b.half_extents.abs().add_scalar(-margin(r));
            (h.min() > 0.0).then_some(GripperBox {
                half_extents: h,
                ..*b
            })
        })
        .collect();
    if !eroded.is_empty() && checker.collides(&eroded, &centre).is_some() {
        out.fill(false);
        return;
    }
    let (a, b) = out.split_at_mut(len / 2);
    decide_arc(ring, checker, boxes, radii, step, allowed, i0, a);
    decide_arc(ring, checker, boxes, radii, step, allowed, i0 + len / 2, b);
}

/// [`ring_validity`] with the gripper checked at every direction on its own: its reference.
pub fn ring_validity_exhaustive(
    ring: &Ring,
    checker: &CollisionChecker,
    boxes: &[GripperBox],
    p: &ApproachParams,
) -> (Vec<bool>, usize) {
    let (_, step, allowed) = ring_directions(ring, p);
    let checked = allowed.iter().filter(|&&a| a).count();
    let valid = allowed
        .par_iter()
        .enumerate()
        .with_min_len(64)
        .map(|(i, &a)| {
            a && checker
                .collides(boxes, &ring.pose(i as f64 * step))
                .is_none()
        })
        .collect();
    (valid, checked)
}

/// The longest run of `true` on a circular array: (start, length); `None` if all false.
pub fn longest_run(valid: &[bool]) -> Option<(usize, usize)> {
    let n = valid.len();
    if n == 0 || !valid.iter().any(|&v| v) {
        return None;
    }
    if valid.iter().all(|&v| v) {
        return Some((0, n));
    }
    // Start scanning just after a false entry so runs never wrap the scan.
    let first_false = valid.iter().position(|&v| !v).unwrap_or(0);
    let (mut best, mut cur_start, mut cur_len) = ((0, 0), 0, 0);
    for k in 1..=n {
        let i = (first_false + k) % n;
        if valid[i] {
            if cur_len == 0 {
                cur_start = i;
            }
            cur_len += 1;
            if cur_len > best.1 {
                best = (cur_start, cur_len);
            }
        } else {
            cur_len = 0;
        }
    }
    Some(best)
}

/// The length of the run of `true` containing index `i` (0 if `valid[i]` is false).
pub fn run_containing(valid: &[bool], i: usize) -> usize {
    let n = valid.len();
    if n == 0 || !valid[i % n] {
        return 0;
    }
    if valid.iter().all(|&v| v) {
        return n;
    }
    let mut len = 1;
    let mut j = i;
    while valid[(j + n - 1) % n] {
        j = (j + n - 1) % n;
        len += 1;
    }
    j = i;
    while valid[(j + 1) % n] {
        j = (j + 1) % n;
        len += 1;
    }
    len
}

/// Searches the approach ring of `contacts` (see the module docs).
pub fn search_approach(
    checker: &CollisionChecker,
    gripper: &Gripper,
    contacts: &[Contact; 2],
    p: &ApproachParams,
) -> Option<(Approach, Isometry3<f64>, f64)> {
    search_approach_preferring(checker, gripper, contacts, p, None)
}

/// [`search_approach`], except that when the ring angle `prefer` (rad) is collision-free the
/// approach is that angle itself, with the clearance of the free run holding it (the
/// planner prefers the pose its ranking metric judged the candidate at).
pub fn search_approach_preferring(
    checker: &CollisionChecker,
    gripper: &Gripper,
    contacts: &[Contact; 2],
    p: &ApproachParams,
    prefer: Option<f64>,
) -> Option<(Approach, Isometry3<f64>, f64)> {
    let distance = (contacts[1].point - contacts[0].point).norm();
    let opening = gripper.pregrasp_opening(distance)?;
    let ring = Ring::new(contacts, &p.up);
    let boxes = gripper.boxes(opening, p.standoff);
    let (valid, checked) = ring_validity(&ring, checker, &boxes, p);
    let n = valid.len();
    let step = std::f64::consts::TAU / n as f64;
    let preferred = prefer
        .map(|t| (t.rem_euclid(std::f64::consts::TAU) / step).round() as usize % n)
        .filter(|&i| valid[i]);
    let (theta, run) = match preferred {
        Some(i) => (i as f64 * step, run_containing(&valid, i)),
        None => {
            let (start, len) = longest_run(&valid)?;
            (((start + len / 2) % n) as f64 * step, len)
        }
    };
    let approach = Approach {
        theta,
        clearance: run as f64 * step,
        checked,
        valid_fraction: if checked == 0 {
            0.0
        } else {
            valid.iter().filter(|&&v| v).count() as f64 / checked as f64
        },
    };
    Some((approach, ring.pose(theta), opening))
}

/// Whether a given gripper pose collides, and the collision-free run of approach angles
/// around it (for checking grasps given as tip poses).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PoseCheck {
    /// The gripper at the pose (pre-grasp opening, with its approach path) hits something.
    pub collides: bool,
    /// What hit what, when it collides.
    pub collision: Option<Collision>,
    /// Ring angle of the pose's approach direction (rad).
    pub approach_angle: f64,
    /// Width of the collision-free run of ring angles containing the pose (rad; 0 if it
    /// collides).
    pub clearance_margin: f64,
}

/// Checks `grasp`'s tip pose with `gripper` at the grasp's opening (see [`PoseCheck`]).
pub fn check_pose(
    mesh: &Mesh,
    gripper: &Gripper,
    grasp: &Grasp,
    p: &ApproachParams,
    plane: Option<SupportPlane>,
) -> PoseCheck {
    let boxes = gripper.boxes(grasp.opening, p.standoff);
    let ring = Ring::new(&grasp.contacts, &p.up);
    let checker = CollisionChecker::new(mesh, plane);
    let collision = checker.collides(&boxes, &grasp.tip_pose);
    let theta = ring.angle_of(&(grasp.tip_pose.rotation * Vector3::z()));
    let mut margin = 0.0;
    if collision.is_none() {
        let (valid, _) = ring_validity(&ring, &checker, &boxes, p);
        let n = valid.len();
        let step = std::f64::consts::TAU / n as f64;
        let i = ((theta / step).round() as usize) % n;
        margin = run_containing(&valid, i) as f64 * step;
    }
    PoseCheck {
        collides: collision.is_some(),
        collision,
        approach_angle: theta,
        clearance_margin: margin,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_runs() {
        assert_eq!(longest_run(&[false, true, true, false, true]), Some((1, 2)));
        // Wraps: indices 4, 0, 1.
        assert_eq!(longest_run(&[true, true, false, false, true]), Some((4, 3)));
        assert_eq!(longest_run(&[false, false]), None);
        assert_eq!(longest_run(&[true, true]), Some((0, 2)));
        assert_eq!(run_containing(&[true, true, false, false, true], 0), 3);
        assert_eq!(run_containing(&[true, true, false, false, true], 2), 0);
    }
}
