//! Gravity resistance (the report §I.B.1): the contact forces of least norm that hold the
//! object against its weight, `f̂ = argmin ||f||² s.t. f ∈ FC, G f = -W_g` (eq. 2 with
//! `w = -W_g`). Lower is better; infinite when no forces in the cones hold the object.

use crate::mechanics::contact::ContactModel;
use crate::mechanics::forces::ForceProblem;
use crate::mechanics::wrench::force_at;
use nalgebra::{Point3, Vector3};
use serde::Serialize;

/// The forces one finger applies in the optimum (N; torsion N·m).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FingerForce {
    /// Normal (squeezing) force `f_z` (N).
    pub normal: f64,
    /// Tangential (friction) force `sqrt(f_x² + f_y²)` (N).
    pub tangential: f64,
    /// Torsional friction torque `tau_z` (N·m; 0 unless soft finger).
    pub torsion: f64,
    /// `||f_i||` of the finger's force vector (N, with torsion for soft fingers).
    pub magnitude: f64,
}

/// Result of [`gravity_resistance`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct GravityResistance {
    /// The headline value, `Σ_i ||f_i||` (N): the sum of the fingers' force magnitudes of
    /// the least-norm solution, the reading that reproduces the report's table (within
    /// -8..+2 %). Lower is better; infinite if infeasible.
    #[cfg_attr(feature = "openapi", schema(schema_with = crate::schema::number_or_inf))]
    #[serde(serialize_with = "crate::json::f64_or_inf")]
    pub value: f64,
    /// `||f||` of the least-norm solution (N), the literal objective's square root.
    #[cfg_attr(feature = "openapi", schema(schema_with = crate::schema::number_or_inf))]
    #[serde(serialize_with = "crate::json::f64_or_inf")]
    pub norm: f64,
    /// Per finger.
    pub fingers: Vec<FingerForce>,
    /// Normal force the gripper must apply (the largest finger normal force, N).
    #[cfg_attr(feature = "openapi", schema(schema_with = crate::schema::number_or_inf))]
    #[serde(serialize_with = "crate::json::f64_or_inf")]
    pub required_grip_force: f64,
    /// Whether `required_grip_force <= grip force limit`, when a limit is given.
    pub holds: Option<bool>,
}

/// Gravity resistance of the grasp whose force problem is `problem` (torques about
/// `problem.map().reference`), for an object of `mass` (kg) under gravity `g` (m/s²) along the
/// unit `direction`, acting at `point` (m; the centre of mass, or the origin for the report's
/// reading). `grip_limit` (N) decides `holds`.
pub fn gravity_resistance(
    problem: &ForceProblem,
    mass: f64,
    g: f64,
    direction: &Vector3<f64>,
    point: &Point3<f64>,
    grip_limit: Option<f64>,
) -> GravityResistance {
    let weight = direction.normalize() * (mass * g);
    let lever = point - problem.map().reference;
    let w = -force_at(&weight, &lever);
    match problem.solve(&w) {
        None => GravityResistance {
            value: f64::INFINITY,
            norm: f64::INFINITY,
            fingers: Vec::new(),
            required_grip_force: f64::INFINITY,
            holds: grip_limit.map(|_| false),
        },
        Some(sol) => {
            let model = problem.map().model;
            let dof = model.dof();
            let fingers: Vec<FingerForce> = (0..problem.map().contacts)
                .map(|i| {
                    let f = sol.forces.rows(i * dof, dof);
                    let (normal, tangential, torsion) = match model {
                        ContactModel::Frictionless => (f[0], 0.0, 0.0),
                        ContactModel::PointWithFriction => (f[2], f[0].hypot(f[1]), 0.0),
                        ContactModel::SoftFinger => (f[2], f[0].hypot(f[1]), f[3]),
                    };
                    FingerForce {
                        normal,
                        tangential,
                        torsion,
                        magnitude: f.norm(),
                    }
                })
                .collect();
            let required = fingers.iter().map(|f| f.normal).fold(0.0, f64::max);
            GravityResistance {
                value: fingers.iter().map(|f| f.magnitude).sum(),
                norm: sol.norm,
                required_grip_force: required,
                holds: grip_limit.map(|l| required <= l),
                fingers,
            }
        }
    }
}
