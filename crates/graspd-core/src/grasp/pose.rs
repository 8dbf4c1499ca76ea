//! Gripper tip poses and closing the fingers on a mesh.
//!
//! Convention (that of the reference data's `tip_pose`): a 4x4 rigid transform from the tip
//! frame to the object frame; origin at the grasp centre, y along the finger-closing axis
//! (from contact 0 to contact 1), z the approach direction, x = y × z.

use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use nalgebra::{
    Isometry3, Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};

/// Why a pose or a finger closure is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// The 3x3 block is not a rotation (within 1e-3) or the last row is not `0 0 0 1`.
    #[error("tip_pose is not a rigid transform: {0}")]
    NotRigid(String),
    /// The opening is not a positive finite width.
    #[error("opening must be a positive width in metres, got {}", crate::number::Short(*.0))]
    Opening(f64),
    /// The opening is wider than the gripper opens.
    #[error("opening {} m is over the gripper's maximum opening of {max} m", crate::number::Short(*opening))]
    OverMaximum {
        /// The opening asked for (m).
        opening: f64,
        /// The gripper's maximum opening (m).
        max: f64,
    },
    /// A finger closed without touching the object.
    #[error("finger {finger} closes on nothing: no surface between it and the grasp centre within the opening of {opening} m")]
    Missed {
        /// Finger index (0 at -y, 1 at +y).
        finger: usize,
        /// Opening width (m).
        opening: f64,
    },
    /// A finger would start inside the object or touches an inner face first.
    #[error("finger {finger} starts inside the object or meets a face from behind: open the gripper wider")]
    Inside {
        /// Finger index.
        finger: usize,
    },
}

/// Parses and checks a 4x4 row-major matrix as a rigid transform.
pub fn pose_from_matrix(m: &[[f64; 4]; 4]) -> Result<Isometry3<f64>, PoseError> {
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(PoseError::NotRigid(
            "an entry is not a finite number".into(),
        ));
    }
    let last = m[3];
    if last[0].abs() > 1e-9
        || last[1].abs() > 1e-9
        || last[2].abs() > 1e-9
        || (last[3] - 1.0).abs() > 1e-9
    {
        return Err(PoseError::NotRigid(format!(
            "last row is {last:?}, expected [0, 0, 0, 1]"
        )));
    }
    let r = Matrix3::from_fn(|i, j| m[i][j]);
    let err = (r.transpose() * r - Matrix3::identity()).norm();
    if err > 1e-3 || r.determinant() < 0.0 {
        return Err(PoseError::NotRigid(format!(
            "the rotation block is not orthonormal with determinant +1 (|RᵀR - I| = {err:.2e}, det = {:.3})",
            r.determinant()
        )));
    }
    // Quaternion extraction (Shepperd) is exact for a rotation and robust at 180 degrees, where
    // the iterative `Rotation3::from_matrix` can stall; it also re-normalises small errors.
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[0][3], m[1][3], m[2][3]),
        rot,
    ))
}

/// The 4x4 matrix of a pose, row-major.
pub fn pose_to_matrix(p: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let h: Matrix4<f64> = p.to_homogeneous();
    std::array::from_fn(|i| std::array::from_fn(|j| h[(i, j)]))
}

/// A tip pose for two contacts: origin at their midpoint, y from contact 0 to contact 1, and
/// z (approach) perpendicular to y and as close to straight down (world -z) as possible, i.e.
/// approaching from above; world x replaces down when y is vertical.
pub fn tip_pose_from_contacts(c0: &Point3<f64>, c1: &Point3<f64>) -> Isometry3<f64> {
    let y = (c1 - c0).normalize();
    let mut down = -Vector3::z();
    if y.cross(&down).norm() < 1e-6 {
        down = Vector3::x();
    }
    let z = (down - y * y.dot(&down)).normalize();
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    let mid = Point3::from((c0.coords + c1.coords) * 0.5);
    Isometry3::from_parts(
        Translation3::from(mid.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// Closes the fingers: finger 0 starts at `-opening/2` along the tip frame's y and moves to
/// `+y`, finger 1 the opposite way; each stops at its first surface hit. Returns the two
/// contacts (with the outward normals of the triangles hit).
pub fn close_fingers(
    mesh: &Mesh,
    pose: &Isometry3<f64>,
    opening: f64,
) -> Result<[Contact; 2], PoseError> {
    if !(opening.is_finite() && opening > 0.0) {
        return Err(PoseError::Opening(opening));
    }
    let y = pose.rotation * Vector3::y();
    let centre = Point3::from(pose.translation.vector);
    let half = opening / 2.0;
    let mut out = [Contact::new(centre, y); 2];
    for (finger, dir) in [(0usize, y), (1usize, -y)] {
        let start = centre - dir * half;
        let hit = mesh
            .cast_ray(&start, &dir, opening)
            .ok_or(PoseError::Missed { finger, opening })?;
        if hit.normal.dot(&dir) > 0.0 {
            return Err(PoseError::Inside { finger });
        }
        out[finger] = Contact::new(hit.point, hit.normal);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_turn_poses_round_trip() {
        for m in [
            [
                [-1.0, 0.0, 0.0, 0.1],
                [0.0, 1.0, 0.0, 0.2],
                [0.0, 0.0, -1.0, 0.3],
                [0.0, 0.0, 0.0, 1.0],
            ],
            [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, -1.0, 0.0, 0.0],
                [0.0, 0.0, -1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ],
            [
                [0.0, 1.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, -1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ],
        ] {
            let back = pose_to_matrix(&pose_from_matrix(&m).unwrap());
            for i in 0..4 {
                for j in 0..4 {
                    assert!((back[i][j] - m[i][j]).abs() < 1e-12, "{m:?} -> {back:?}");
                }
            }
        }
        let bad = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        assert!(
            pose_from_matrix(&bad).is_err(),
            "a reflection is not a rotation"
        );
    }
}
