//! Parallel-jaw grippers: dimensions, presets, box geometry and collision checking.
//!
//! * [`Gripper`]: the sizes of a two-finger gripper (m, N), built-in presets
//!   ([`Gripper::preset`], [`Gripper::PRESETS`]), JSON loading and validation
//!   ([`GripperError`]).
//! * [`Gripper::boxes`]: the two fingers and the palm as [`GripperBox`]es in the tip frame,
//!   optionally swept back along the approach path.
//! * [`Hand`]: how it mounts on a robot (the mounting frame, the TCP offset, the finger
//!   joints as functions of the opening).
//! * [`CollisionChecker`]: whether the boxes at a tip pose hit the object ([`Mesh`]) or the
//!   [`SupportPlane`] it rests on.
//!
//! Tip frame (that of the reference data's `tip_pose`): origin at the grasp centre (midpoint
//! of the two contacts), y along the closing axis (contact 0 at -y, contact 1 at +y), z the
//! approach direction (from the gripper into the object), x = y × z. SI units throughout.
//!
//! [`Mesh`]: crate::mesh::Mesh

pub mod approach;
mod choice;
mod collision;
mod error;
mod geometry;
mod hand;
mod presets;
mod spec;

pub use choice::{deserialize_gripper, deserialize_opt_gripper, GripperChoice, GripperPatch};
pub use collision::{
    Collision, CollisionChecker, Obstacle, SupportPlane, SupportPlaneSpec, PLANE_TOLERANCE,
};
pub use error::GripperError;
pub use geometry::{GripperBox, Part, PartBox};
pub use hand::{FingerLinkage, Hand};
pub use spec::{Gripper, DEFAULT_PREGRASP_CLEARANCE, MAX_GRIPPER_LENGTH};
