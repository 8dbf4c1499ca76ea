//! Grasps as users give them: two contact points (normals given or read from the mesh), or a
//! gripper tip pose plus an opening width, from which the contacts are found by closing the
//! fingers on the mesh.

use super::pads::close_pads;
use super::pose::{pose_from_matrix, tip_pose_from_contacts, PoseError};
use crate::gripper::Gripper;
use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// A grasp as a request gives it (JSON; lengths in metres). Unknown fields (the reference
/// data's `trials`, `report_metrics`, ...) are ignored.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct GraspSpec {
    /// Two contact points (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<Vec<[f64; 3]>>,
    /// Outward unit normals at the contacts; read from the mesh when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normals: Option<Vec<[f64; 3]>>,
    /// 4x4 row-major tip pose (origin at the grasp centre, y the closing axis, z the approach).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_pose: Option<[[f64; 4]; 4]>,
    /// Opening width before closing (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening: Option<f64>,
}

/// Where a resolved grasp's normals came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum NormalsFrom {
    /// Given in the request.
    Input,
    /// The face normals at the closest mesh points.
    Mesh,
    /// Found by closing the gripper's pads from the tip pose (where the pads touch).
    ClosingFingers,
}

/// A grasp ready to score: two contacts on the object, the tip pose and the opening.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// The contacts (outward normals).
    pub contacts: [Contact; 2],
    /// Tip pose in the object frame.
    pub tip_pose: Isometry3<f64>,
    /// Opening width before closing (m).
    pub opening: f64,
    /// Where the normals came from.
    pub normals_from: NormalsFrom,
    /// Notes for the user (e.g. a contact far from the surface).
    pub warnings: Vec<String>,
}

/// Why a grasp spec cannot be used; `field` names the offending part.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspError {
    /// Neither contacts nor a tip pose.
    #[error("a grasp needs either `contacts` (two points) or `tip_pose` (+ `opening`)")]
    Empty,
    /// Wrong number of points or normals.
    #[error("`{field}` must hold exactly 2 points, got {got}")]
    Count {
        /// Field name.
        field: &'static str,
        /// Number given.
        got: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("`{field}` holds a value that is not a finite number")]
    NonFinite {
        /// Field name.
        field: &'static str,
    },
    /// A zero normal.
    #[error("normal {0} has zero length")]
    ZeroNormal(usize),
    /// The two contacts coincide.
    #[error("the two contacts coincide")]
    Coincident,
    /// Bad tip pose or finger closure.
    #[error(transparent)]
    Pose(#[from] PoseError),
}

fn points(field: &'static str, v: &[[f64; 3]]) -> Result<[Vector3<f64>; 2], GraspError> {
    if v.len() != 2 {
        return Err(GraspError::Count {
            field,
            got: v.len(),
        });
    }
    if v.iter().flatten().any(|c| !c.is_finite()) {
        return Err(GraspError::NonFinite { field });
    }
    Ok([Vector3::from(v[0]), Vector3::from(v[1])])
}

/// Extra opening beyond the contact distance when a contact grasp gives none (m).
pub const DEFAULT_OPENING_MARGIN: f64 = 0.01;

impl GraspSpec {
    /// Resolves against `mesh`: contacts win over a tip pose when both are given (the pose is
    /// kept); `default_opening` (m, the gripper's full opening) is used when `opening` is
    /// absent (for contacts farther apart than that, their distance plus
    /// [`DEFAULT_OPENING_MARGIN`]). A tip pose alone is closed with `gripper`'s pads
    /// ([`close_pads`]): its contacts are where the pads touch.
    pub fn resolve(
        &self,
        mesh: &Mesh,
        default_opening: f64,
        gripper: &Gripper,
    ) -> Result<Grasp, GraspError> {
        let mut warnings = Vec::new();
        let pose = self.tip_pose.as_ref().map(pose_from_matrix).transpose()?;
        if let Some(o) = self.opening {
            if !(o.is_finite() && o > 0.0) {
                return Err(PoseError::Opening(o).into());
            }
        }
        if let Some(c) = &self.contacts {
            let p = points("contacts", c)?;
            let d = (p[1] - p[0]).norm();
            if d < 1e-9 {
                return Err(GraspError::Coincident);
            }
            let (normals, from) = match &self.normals {
                Some(n) => {
                    let n = points("normals", n)?;
                    for (i, v) in n.iter().enumerate() {
                        if v.norm() < 1e-12 {
                            return Err(GraspError::ZeroNormal(i));
                        }
                    }
                    (n, NormalsFrom::Input)
                }
                None => {
                    let mut n = [Vector3::zeros(); 2];
                    for i in 0..2 {
                        let sp = mesh.closest_point(&Point3::from(p[i]));
                        if sp.distance > 1e-3 {
                            warnings.push(format!(
                                "contact {i} is {:.1} mm from the surface; its normal is that of the closest surface point",
                                sp.distance * 1e3
                            ));
                        }
                        n[i] = sp.normal;
                    }
                    (n, NormalsFrom::Mesh)
                }
            };
            let contacts = [
                Contact::new(Point3::from(p[0]), normals[0]),
                Contact::new(Point3::from(p[1]), normals[1]),
            ];
            let tip_pose = pose
                .unwrap_or_else(|| tip_pose_from_contacts(&contacts[0].point, &contacts[1].point));
            // A gripper approaches fully open unless told otherwise.
            let opening = self.opening.unwrap_or(if default_opening >= d {
                default_opening
            } else {
                d + DEFAULT_OPENING_MARGIN
            });
            return Ok(Grasp {
                contacts,
                tip_pose,
                opening,
                normals_from: from,
                warnings,
            });
        }
        let tip_pose = pose.ok_or(GraspError::Empty)?;
        let opening = self.opening.unwrap_or(default_opening);
        // Closing from wider than the gripper opens is no grasp it can make (and past the
        // object's own size, its fingers start nowhere near it).
        if opening > gripper.max_opening * (1.0 + 1e-9) {
            return Err(PoseError::OverMaximum {
                opening,
                max: gripper.max_opening,
            }
            .into());
        }
        let contacts = close_pads(mesh, gripper, &tip_pose, opening)?.contacts();
        Ok(Grasp {
            contacts,
            tip_pose,
            opening,
            normals_from: NormalsFrom::ClosingFingers,
            warnings,
        })
    }
}

impl Grasp {
    /// The same grasp moved by the rigid motion `g` (contacts, normals and pose).
    pub fn transformed(&self, g: &Isometry3<f64>) -> Grasp {
        let mut out = self.clone();
        for c in out.contacts.iter_mut() {
            *c = Contact::new(g * c.point, g * c.normal);
        }
        out.tip_pose = g * self.tip_pose;
        out
    }
}
