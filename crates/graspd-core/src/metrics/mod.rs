//! Grasp quality metrics (the report §I.B): force closure, gravity resistance, Ferrari-Canny
//! (sampled and exact, L2), the L1 wrench-space metrics (epsilon and volume), robust force
//! closure and lift probability.

pub mod ferrari_canny;
pub mod ferrari_canny_exact;
pub mod force_closure;
pub mod gravity;
mod hull6;
pub mod lift;
pub mod montecarlo;
pub mod robust;
pub mod stats;
pub mod wrench_space;

pub use ferrari_canny::{ferrari_canny_sampled, ferrari_canny_sampled_until, SampledFerrariCanny};
pub use ferrari_canny_exact::{ferrari_canny_exact, ferrari_canny_exact_bnb, ExactFerrariCanny};
pub use force_closure::{force_closure, line_test, ClosureFailure, ForceClosure};
pub use gravity::{gravity_resistance, FingerForce, GravityResistance};
pub use lift::{
    hold, lift_probability, lift_probability_until, lift_successes, nominal_lift, Hold,
    LiftFailures, LiftParams, LiftProbability,
};
pub use robust::{
    robust_force_closure, robust_force_closure_until, robust_successes, RobustForceClosure,
    RobustMode, RobustParams,
};
pub use wrench_space::{
    ferrari_canny_l1, primitive_wrenches, wrench_volume, L1Epsilon, WrenchVolume,
};
