//! The gripper as three boxes in the tip frame: [`GripperBox`], [`Part`], [`Gripper::boxes`].

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::spec::Gripper;

/// A part of the gripper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Part {
    /// The finger on the -y side (it touches contact 0).
    Finger0,
    /// The finger on the +y side (it touches contact 1).
    Finger1,
    /// The palm behind the fingers.
    Palm,
}

impl Part {
    /// The name in JSON and the proto: `finger0`, `finger1`, `palm`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Finger0 => "finger0",
            Self::Finger1 => "finger1",
            Self::Palm => "palm",
        }
    }
}

/// A solid box of the gripper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperBox {
    /// Which part this box is.
    pub part: Part,
    /// Pose of the box centre in the tip frame (translation in m).
    pub centre: Isometry3<f64>,
    /// Half extents along the box's own axes (m).
    pub half_extents: Vector3<f64>,
}

/// A [`GripperBox`] as the plan reports it: an axis-aligned box of the tip frame (the
/// gripper's boxes are never turned in it), for viewers and collision checks of its own.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PartBox {
    /// Which part this box is.
    pub part: Part,
    /// The box centre in the tip frame (m; x, y, z).
    pub centre: [f64; 3],
    /// Half extents along the tip frame's x, y and z (m).
    pub half_extents: [f64; 3],
}

impl From<&GripperBox> for PartBox {
    fn from(b: &GripperBox) -> Self {
        Self {
            part: b.part,
            centre: b.centre.translation.vector.into(),
            half_extents: b.half_extents.into(),
        }
    }
}

impl GripperBox {
    /// The 8 corners in the tip frame (m).
    pub fn corners(&self) -> [Point3<f64>; 8] {
        let h = self.half_extents;
        std::array::from_fn(|i| {
            let s = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            self.centre * Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
        })
    }

    /// Largest distance of a corner from the tip-frame origin (m).
    pub fn reach(&self) -> f64 {
        self.corners()
            .iter()
            .map(|c| c.coords.norm())
            .fold(0.0, f64::max)
    }
}

impl Gripper {
    /// The fingers and palm as boxes in the tip frame, at an `opening` (m, the separation of
    /// the fingers' inner faces; used as given, not clamped to the gripper's range) and swept
    /// back by a `standoff` (m; negative or NaN counts as 0):
    ///
    /// * finger 0: x in ±`finger_width`/2, y from `-opening/2 - finger_thickness` to
    ///   `-opening/2` (inner face at -opening/2), z from
    ///   `contact_depth - finger_length - standoff` to `contact_depth` (the fingertip);
    /// * finger 1: the mirror image on +y;
    /// * palm: x in ±`palm_thickness`/2, y in ±`palm_width`/2, z from
    ///   `contact_depth - finger_length - palm_depth - standoff` to
    ///   `contact_depth - finger_length` (right behind the fingers).
    ///
    /// A box translated along its own z axis sweeps a longer box, so each box, lengthened
    /// backwards (along -z only) by `standoff`, covers the whole straight approach path from
    /// `standoff` metres back to the final pose: the front faces stay where they are at the
    /// final pose. With `standoff = 0` these are the boxes at the final pose.
    pub fn boxes(&self, opening: f64, standoff: f64) -> [GripperBox; 3] {
        let s = if standoff > 0.0 { standoff } else { 0.0 };
        let half_open = opening / 2.0;
        let finger_front = self.contact_depth;
        let finger_back = self.contact_depth - self.finger_length - s;
        let finger_z = 0.5 * (finger_front + finger_back);
        let finger_half = Vector3::new(
            self.finger_width / 2.0,
            self.finger_thickness / 2.0,
            0.5 * (finger_front - finger_back),
        );
        let finger_y = half_open + self.finger_thickness / 2.0;
        let palm_front = self.contact_depth - self.finger_length;
        let palm_back = palm_front - self.palm_depth - s;
        let at = |x: f64, y: f64, z: f64| Isometry3::translation(x, y, z);
        [
            GripperBox {
                part: Part::Finger0,
                centre: at(0.0, -finger_y, finger_z),
                half_extents: finger_half,
            },
            GripperBox {
                part: Part::Finger1,
                centre: at(0.0, finger_y, finger_z),
                half_extents: finger_half,
            },
            GripperBox {
                part: Part::Palm,
                centre: at(0.0, 0.0, 0.5 * (palm_front + palm_back)),
                half_extents: Vector3::new(
                    self.palm_thickness / 2.0,
                    self.palm_width / 2.0,
                    0.5 * (palm_front - palm_back),
                ),
            },
        ]
    }

    /// The closed gripper in the tip frame: [`Gripper::boxes`] at the final pose (no standoff)
    /// with each finger moved so that its inner face is at the tip-frame y of `faces` (m;
    /// finger 0's face, on the -y side, then finger 1's), where the pads stopped when they
    /// closed on the object (the `pad_faces` of a planned grasp). The palm does not move.
    pub fn closed_boxes(&self, faces: [f64; 2]) -> [GripperBox; 3] {
        let mut boxes = self.boxes(0.0, 0.0);
        let half = self.finger_thickness / 2.0;
        for (b, y) in boxes.iter_mut().zip([faces[0] - half, faces[1] + half]) {
            b.centre.translation.vector.y = y;
        }
        boxes
    }

    /// Radius (m) of the smallest ball about the tip-frame origin (the grasp centre) that
    /// holds all of [`Gripper::boxes`]`(opening, standoff)`: the crop radius that makes
    /// [`CollisionChecker::local`](super::CollisionChecker::local) exact for every rotation
    /// of the tip frame about the grasp centre.
    pub fn reach(&self, opening: f64, standoff: f64) -> f64 {
        self.boxes(opening, standoff)
            .iter()
            .map(GripperBox::reach)
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_boxes_at_half_the_opening_are_the_boxes_at_that_opening() {
        for name in Gripper::PRESETS {
            let g = Gripper::preset(name).unwrap();
            for opening in [0.0, 0.013, g.max_opening] {
                let closed = g.closed_boxes([-opening / 2.0, opening / 2.0]);
                let open = g.boxes(opening, 0.0);
                for (c, o) in closed.iter().zip(&open) {
                    assert_eq!(c.part, o.part);
                    assert!(
                        (c.centre.translation.vector - o.centre.translation.vector).norm() < 1e-15
                    );
                    assert_eq!(c.half_extents, o.half_extents);
                }
            }
        }
    }

    #[test]
    fn part_names_are_those_of_the_json() {
        for p in [Part::Finger0, Part::Finger1, Part::Palm] {
            assert_eq!(serde_json::to_value(p).unwrap(), p.name());
        }
    }

    #[test]
    fn each_closed_finger_has_its_inner_face_at_its_pad_face() {
        let g = Gripper::preset("franka-hand").unwrap();
        let faces = [-0.011, 0.004];
        let b = g.closed_boxes(faces);
        assert!((b[0].centre.translation.vector.y + b[0].half_extents.y - faces[0]).abs() < 1e-15);
        assert!((b[1].centre.translation.vector.y - b[1].half_extents.y - faces[1]).abs() < 1e-15);
        assert_eq!(
            PartBox::from(&b[2]).centre,
            [0.0, 0.0, b[2].centre.translation.vector.z]
        );
    }
}
