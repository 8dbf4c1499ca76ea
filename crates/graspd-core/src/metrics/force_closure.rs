//! Force closure: whether the contacts can resist every wrench (MLS §5.4).
//!
//! - [`line_test`]: the two-contact test of the report's course (Nguyen 1988): two contacts
//!   with friction are in force closure iff the segment between them lies inside both
//!   friction cones (half-angle `atan mu`).
//! - [`force_closure`]: the general test for `k` contacts: `G` has rank 6 and an internal
//!   force strictly inside every cone exists (`G f = 0`), i.e. the origin is strictly inside
//!   the grasp wrench space; solved as a margin LP/SOCP.

use crate::mechanics::contact::Contact;
use crate::mechanics::forces::closure_margin;
use crate::mechanics::friction_cone::FrictionCone;
use crate::mechanics::grasp_map::GraspMap;
use serde::Serialize;

/// Why a grasp is not in force closure.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ClosureFailure {
    /// The line between the contacts leaves contact `contact`'s friction cone.
    OutsideCone {
        /// Contact index (0-based).
        contact: usize,
        /// Angle between the line to the other contact and the inward normal (deg).
        angle_deg: f64,
        /// The cone's half-angle `atan mu` (deg).
        half_angle_deg: f64,
        /// By how much the line leaves the cone (deg).
        excess_deg: f64,
    },
    /// The grasp map has rank below 6: some wrench cannot be produced at all.
    RankDeficient {
        /// Rank of `G`.
        rank: usize,
        /// A unit wrench `[f; tau]` outside the range of `G`.
        unresisted: [f64; 6],
        /// A sentence for people.
        message: String,
    },
    /// No internal force lies strictly inside every friction cone.
    NoInternalForce {
        /// The best margin found (<= 0).
        margin: f64,
    },
    /// Coincident contacts, zero-length line.
    Degenerate,
}

impl ClosureFailure {
    /// A sentence for people.
    pub fn message(&self) -> String {
        match self {
            Self::OutsideCone { contact, angle_deg, half_angle_deg, excess_deg } => format!(
                "the line between the contacts leaves contact {contact}'s friction cone: {angle_deg:.1} deg from its normal, {excess_deg:.1} deg beyond the cone's half-angle of {half_angle_deg:.1} deg"
            ),
            Self::RankDeficient { message, .. } => message.clone(),
            Self::NoInternalForce { margin } => format!(
                "no squeezing force lies strictly inside every friction cone (margin {margin:.3e})"
            ),
            Self::Degenerate => "the contacts coincide".to_string(),
        }
    }
}

/// Result of a force-closure test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceClosure {
    /// In force closure.
    pub in_closure: bool,
    /// Why not, when not.
    pub failures: Vec<ClosureFailure>,
}

/// The course's two-contact test: for each contact, the angle between the inward normal and
/// the direction to the other contact must not exceed `atan mu`.
pub fn line_test(c: &[Contact; 2], mu: f64) -> ForceClosure {
    let half = mu.atan();
    let d = c[1].point - c[0].point;
    let len = d.norm();
    if len < 1e-12 {
        return ForceClosure {
            in_closure: false,
            failures: vec![ClosureFailure::Degenerate],
        };
    }
    let dir = d / len;
    let mut failures = Vec::new();
    for (i, towards) in [(0usize, dir), (1usize, -dir)] {
        let inward = -c[i].normal;
        let angle = inward.dot(&towards).clamp(-1.0, 1.0).acos();
        if angle > half {
            failures.push(ClosureFailure::OutsideCone {
                contact: i,
                angle_deg: angle.to_degrees(),
                half_angle_deg: half.to_degrees(),
                excess_deg: (angle - half).to_degrees(),
            });
        }
    }
    ForceClosure {
        in_closure: failures.is_empty(),
        failures,
    }
}

/// Whether the line test passes, without building reasons (the Monte Carlo hot path).
pub fn line_test_passes(
    p0: &nalgebra::Point3<f64>,
    n0: &nalgebra::Vector3<f64>,
    p1: &nalgebra::Point3<f64>,
    n1: &nalgebra::Vector3<f64>,
    cos_half: f64,
) -> bool {
    let d = p1 - p0;
    let len = d.norm();
    if len < 1e-12 {
        return false;
    }
    let n0n = n0.norm();
    let n1n = n1.norm();
    // inward normal of contact 0 is -n0; direction to contact 1 is d.
    -n0.dot(&d) >= cos_half * len * n0n && n1.dot(&d) >= cos_half * len * n1n
}

/// The general force-closure test for any number of contacts (see the module docs).
pub fn force_closure(map: &GraspMap, cone: &FrictionCone) -> ForceClosure {
    let rank = map.rank();
    let mut failures = Vec::new();
    if rank.rank < 6 {
        let u = rank.unresisted.unwrap_or_default();
        let (f, t) = (u.fixed_rows::<3>(0).norm(), u.fixed_rows::<3>(3).norm());
        let what = if t > f {
            let a = u.fixed_rows::<3>(3) / t;
            format!(
                "torque about the axis ({:.3}, {:.3}, {:.3})",
                a[0], a[1], a[2]
            )
        } else {
            let a = u.fixed_rows::<3>(0) / f.max(1e-300);
            format!("force along ({:.3}, {:.3}, {:.3})", a[0], a[1], a[2])
        };
        failures.push(ClosureFailure::RankDeficient {
            rank: rank.rank,
            unresisted: [u[0], u[1], u[2], u[3], u[4], u[5]],
            message: format!(
                "the grasp map has rank {} < 6: these contacts cannot resist {what}",
                rank.rank
            ),
        });
    }
    let margin = closure_margin(map, cone).unwrap_or(f64::NEG_INFINITY);
    if margin <= 1e-9 {
        failures.push(ClosureFailure::NoInternalForce {
            margin: margin.max(-1.0),
        });
    }
    ForceClosure {
        in_closure: failures.is_empty(),
        failures,
    }
}
