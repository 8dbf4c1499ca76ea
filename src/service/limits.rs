//! Request limits and the per-request context (deadline, request id), checked by the
//! service before any compute so that both transports enforce them the same way.

use super::error::ServiceError;
use std::time::{Duration, Instant};

/// Caps on what one request may ask for. Each violation is answered before any compute
/// with [`ServiceError::TooLarge`] naming the limit (the field name here, which is also the
/// name of the `graspd serve` flag) and the value, or [`ServiceError::InvalidArgument`]
/// for a too-fine `d_theta`. The mesh caps (`max_mesh_bytes`, `max_triangles`) are in
/// [`graspd_core::mesh::MeshLimits`] (`ServiceConfig::mesh_limits`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RequestLimits {
    /// Monte Carlo samples per grasp of robust force closure (`settings.samples`,
    /// `score.samples`) and of lift probability (`lift.samples`).
    pub max_samples: usize,
    /// Candidates of one plan.
    pub max_candidates: usize,
    /// Finest approach ring step (rad): `d_theta` of a plan, `approach_d_theta` of scores.
    pub min_d_theta: f64,
    /// Grasps in one score request.
    pub max_grasps_per_request: usize,
    /// Largest JSON request body of the REST adapter (bytes).
    pub max_json_bytes: usize,
    /// Deepest nesting of arrays and objects in a REST JSON body. (gRPC messages are
    /// bounded by prost's decoding recursion limit, 100 nested messages, already.)
    pub max_json_depth: usize,
}

impl Default for RequestLimits {
    fn default() -> Self {
        Self {
            max_samples: graspd_core::score::MAX_SAMPLES,
            max_candidates: graspd_core::planner::MAX_CANDIDATES,
            min_d_theta: graspd_core::planner::MIN_D_THETA,
            max_grasps_per_request: 10_000,
            max_json_bytes: 32 << 20,
            max_json_depth: 64,
        }
    }
}

/// JSON values allowed per grasp a request may hold, in [`RequestLimits::max_json_values`]:
/// a tip-pose grasp is about 25 (16 numbers, 5 arrays, the opening, the object), a
/// contacts-and-normals grasp 17.
pub const JSON_VALUES_PER_GRASP: usize = 64;

/// JSON values allowed besides the grasps (the settings, a plan request's fields).
pub const JSON_VALUES_BESIDES_GRASPS: usize = 4096;

fn too_large(limit: &str, value: usize, max: usize) -> ServiceError {
    ServiceError::TooLarge {
        limit: limit.into(),
        value: value as u64,
        max: max as u64,
    }
}

impl RequestLimits {
    /// Most JSON values (scalars, arrays and objects) in one REST body:
    /// [`JSON_VALUES_PER_GRASP`] × `max_grasps_per_request` + [`JSON_VALUES_BESIDES_GRASPS`]
    /// (644,096 by default). A parsed value costs tens of bytes, so this bounds the memory of
    /// parsing a body to tens of MB whatever its shape; the byte cap (`max_json_bytes`) alone
    /// does not (a 31 MB body of a million tiny grasps parses to over 1 GB).
    pub fn max_json_values(&self) -> usize {
        JSON_VALUES_PER_GRASP
            .saturating_mul(self.max_grasps_per_request)
            .saturating_add(JSON_VALUES_BESIDES_GRASPS)
    }

    /// Checks the Monte Carlo sample count (`field` for the error message's context).
    pub(crate) fn check_samples(&self, samples: usize) -> Result<(), ServiceError> {
        if samples > self.max_samples {
            return Err(too_large("max_samples", samples, self.max_samples));
        }
        Ok(())
    }

    /// Checks an approach step.
    pub(crate) fn check_d_theta(&self, field: &str, d_theta: f64) -> Result<(), ServiceError> {
        // NaN and other malformed values are left to the request's own validation.
        if d_theta < self.min_d_theta {
            return Err(ServiceError::invalid(
                field,
                format!(
                    "{} rad is finer than the limit min_d_theta = {} rad",
                    graspd_core::number::Short(d_theta),
                    self.min_d_theta
                ),
            ));
        }
        Ok(())
    }

    /// Checks score settings.
    pub(crate) fn check_score_settings(
        &self,
        prefix: &str,
        s: &graspd_core::score::ScoreSettings,
    ) -> Result<(), ServiceError> {
        self.check_samples(s.samples)?;
        // Lift probability's samples are as costly as robust force closure's (more: each
        // closes and settles the pads), under the same cap.
        self.check_samples(s.lift.samples)?;
        self.check_d_theta(&format!("{prefix}.approach_d_theta"), s.approach_d_theta)
    }

    /// Checks a plan request.
    pub(crate) fn check_plan(
        &self,
        r: &graspd_core::planner::PlanRequest,
    ) -> Result<(), ServiceError> {
        if r.candidates > self.max_candidates {
            return Err(too_large(
                "max_candidates",
                r.candidates,
                self.max_candidates,
            ));
        }
        self.check_d_theta("d_theta", r.d_theta)?;
        self.check_score_settings("score", &r.score)
    }

    /// Checks the size of a score batch.
    pub(crate) fn check_grasps(&self, n: usize) -> Result<(), ServiceError> {
        if n > self.max_grasps_per_request {
            return Err(too_large(
                "max_grasps_per_request",
                n,
                self.max_grasps_per_request,
            ));
        }
        Ok(())
    }
}

/// What a transport knows about one request: its deadline (from gRPC's `grpc-timeout` or
/// REST's `?timeout_ms=`) and an id for the logs. The default has no deadline (the
/// service's `default_timeout` applies).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RequestContext {
    /// When the client stops waiting.
    pub deadline: Option<Instant>,
    /// The request's id (for logs; may be empty).
    pub request_id: String,
}

impl RequestContext {
    /// A context whose deadline is `timeout` from now.
    pub fn with_timeout(timeout: Duration) -> Self {
        Self {
            deadline: Instant::now().checked_add(timeout),
            request_id: String::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_name_themselves() {
        let l = RequestLimits::default();
        let e = l.check_samples(l.max_samples + 1).unwrap_err();
        assert!(e.to_string().contains("max_samples"), "{e}");
        let e = l.check_d_theta("d_theta", 1e-6).unwrap_err();
        assert!(e.to_string().contains("min_d_theta"), "{e}");
        assert!(l.check_d_theta("d_theta", f64::NAN).is_ok());
        let e = l.check_grasps(l.max_grasps_per_request + 1).unwrap_err();
        assert!(e.to_string().contains("max_grasps_per_request"), "{e}");
        let small = RequestLimits {
            max_samples: 1000,
            ..l
        };
        let mut settings = graspd_core::score::ScoreSettings::default();
        assert!(small.check_score_settings("settings", &settings).is_ok());
        settings.lift.samples = 5000;
        let e = small
            .check_score_settings("settings", &settings)
            .unwrap_err();
        assert!(e.to_string().contains("max_samples"), "{e}");
    }
}
