//! Grasps: how users specify them, tip poses, and closing the fingers on a mesh.

pub mod pads;
pub mod pose;
mod spec;

pub use pads::{
    close_and_settle, close_pads, closed_width, ContactPatch, PadClosure, PadContact, Settled,
    FACE_ON_ANGLE, PATCH_TOLERANCE,
};
pub use pose::{
    close_fingers, pose_from_matrix, pose_to_matrix, tip_pose_from_contacts, PoseError,
};
pub use spec::{Grasp, GraspError, GraspSpec, NormalsFrom, DEFAULT_OPENING_MARGIN};
