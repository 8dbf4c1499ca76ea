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

/// Validity of every ring direction, and the number collision-checked.
pub fn ring_validity(
    ring: &Ring,
    checker: &CollisionChecker,
    boxes: &[GripperBox],
    p: &ApproachParams,
) -> (Vec<bool>, usize) {
    let n = ((std::f64::consts::TAU / p.d_theta).round() as usize).max(4);
    let step = std::f64::consts::TAU / n as f64;
    let cone = p
        .cone
        .map(|c| (Vector3::from(c.direction).normalize(), c.max_angle.cos()));
    let valid: Vec<(bool, bool)> = (0..n)
        .into_par_iter()
        .with_min_len(64)
        .map(|i| {
            let theta = i as f64 * step;
            let z = ring.direction(theta);
            if z.dot(&p.up) > 1e-12 {
                return (false, false);
            }
            if let Some((d, cos_max)) = cone {
                if z.dot(&d) < cos_max {
                    return (false, false);
                }
            }
            (checker.collides(boxes, &ring.pose(theta)).is_none(), true)
        })
        .collect();
    let checked = valid.iter().filter(|v| v.1).count();
    (valid.into_iter().map(|v| v.0).collect(), checked)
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
