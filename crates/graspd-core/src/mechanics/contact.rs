//! Contacts: where a finger touches the object, its frame, and which wrenches it can apply.

use nalgebra::{Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The contact model (MLS §5.2, Table 5.2): which components of force and torque a finger
/// can transmit through the contact, expressed in the contact frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ContactModel {
    /// Frictionless point contact: only a normal force `f_z >= 0` (1 component).
    Frictionless,
    /// Point contact with Coulomb friction: `(f_x, f_y, f_z)` with `|f_xy| <= mu f_z` (3).
    PointWithFriction,
    /// Soft finger (the report's model): `(f_x, f_y, f_z, tau_z)` with `|f_xy| <= mu f_z`
    /// and `|tau_z| <= gamma f_z` (4).
    #[default]
    SoftFinger,
}

impl ContactModel {
    /// Number of wrench components transmitted (columns of the wrench basis `B_c`).
    pub fn dof(self) -> usize {
        match self {
            Self::Frictionless => 1,
            Self::PointWithFriction => 3,
            Self::SoftFinger => 4,
        }
    }
}

impl std::str::FromStr for ContactModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "frictionless" => Ok(Self::Frictionless),
            "point_with_friction" | "point" | "hard" => Ok(Self::PointWithFriction),
            "soft_finger" | "soft" => Ok(Self::SoftFinger),
            _ => Err(format!(
                "unknown contact model {s:?}: expected frictionless, point_with_friction or soft_finger"
            )),
        }
    }
}

/// A contact: a point on the object surface (m, object frame) and the surface's outward
/// unit normal there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact position (m).
    pub point: Point3<f64>,
    /// Outward unit surface normal.
    pub normal: Vector3<f64>,
}

impl Contact {
    /// A contact at `point` with outward normal `normal` (normalised here).
    pub fn new(point: Point3<f64>, normal: Vector3<f64>) -> Self {
        Self {
            point,
            normal: normal.normalize(),
        }
    }

    /// Rotation `R_oc` of the contact frame: z along the inward normal (into the object),
    /// x = normalise(world_up × z), y = z × x ("look_at_general" of the course code; when the
    /// normal is vertical, world y replaces world up).
    pub fn frame(&self) -> Matrix3<f64> {
        self.frame_with_up(&Vector3::z())
    }

    /// As [`Contact::frame`] with `up` in place of world +z (the friction pyramid's edges are
    /// placed about the normal relative to `up`; passing the anti-gravity direction keeps
    /// every metric invariant when object, grasp and gravity move together).
    pub fn frame_with_up(&self, up: &Vector3<f64>) -> Matrix3<f64> {
        look_at_up(&(-self.normal), up)
    }
}

/// A rotation whose z column is `direction` (normalised) and whose y column is as close to
/// world up (+z) as possible: x = normalise(up × z), y = z × x. Falls back to up = world y
/// when `direction` is vertical.
pub fn look_at(direction: &Vector3<f64>) -> Matrix3<f64> {
    look_at_up(direction, &Vector3::z())
}

/// As [`look_at`] with a given `up` (unit): x = normalise(up × z); when `direction` is
/// parallel to `up`, a fixed perpendicular of `up` replaces it.
pub fn look_at_up(direction: &Vector3<f64>, up: &Vector3<f64>) -> Matrix3<f64> {
    let z = direction.normalize();
    let mut c = up.cross(&z);
    if c.norm() < 1e-12 {
        // World y for the default up (the course code's fallback), else any perpendicular.
        let alt = if up.x.abs() < 1e-12 && up.y.abs() < 1e-12 {
            Vector3::y()
        } else {
            up.cross(&Vector3::z()).normalize()
        };
        c = alt.cross(&z);
    }
    let x = c.normalize();
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, z])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_rotation_with_z_inward() {
        for n in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(0.3, -0.4, 0.5),
        ] {
            let c = Contact::new(Point3::origin(), n);
            let r = c.frame();
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
            assert!((r.column(2) + c.normal).norm() < 1e-12);
        }
    }
}
