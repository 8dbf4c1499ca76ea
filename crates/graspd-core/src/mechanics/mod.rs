//! The mechanics of a grasp (the report §I.A; Murray, Li & Sastry, "A Mathematical
//! Introduction to Robotic Manipulation", ch. 5): wrenches and adjoints ([`wrench`]), contacts
//! and their frames ([`contact`]), friction cones and their discretisation
//! ([`friction_cone`]), the grasp map ([`grasp_map`], eq. 1) and the least-norm contact-force
//! problem `contact_forces_exist` ([`forces`], eq. 2).
//!
//! SI units throughout: forces in newtons, torques in newton-metres, lengths in metres.

pub mod contact;
pub mod forces;
pub mod friction_cone;
pub mod grasp_map;
pub mod wrench;
