//! `PlanGrasps` requests: proto → the planner's own [`PlanRequest`].

use super::input::{gripper, metric, score_settings, support_plane};
use super::{enum_value, required};
use crate::grpc::proto;
use crate::service::{PlanCall, ServiceError};
use graspd_core::gripper::approach::ApproachCone;
use graspd_core::planner::{PlanRequest, RobotSettings, SamplerKind};

fn sampler(v: i32) -> Result<Option<SamplerKind>, ServiceError> {
    use proto::SamplerKind as P;
    Ok(match enum_value::<P>(v, "sampler")? {
        P::Unspecified => None,
        P::Antipodal => Some(SamplerKind::Antipodal),
        P::UniformPairs => Some(SamplerKind::UniformPairs),
    })
}

/// The robot-output settings: unset fields keep their defaults.
fn robot_settings(o: proto::RobotSettings) -> Result<RobotSettings, ServiceError> {
    Ok(RobotSettings {
        frame_id: o.frame_id,
        hand_frame: o.hand_frame,
        finger_joint_names: (!o.finger_joint_names.is_empty()).then_some(o.finger_joint_names),
        min_approach_distance: o.min_approach_distance,
        retreat_direction: if o.retreat_direction.is_empty() {
            None
        } else {
            Some(required::<3>(
                &o.retreat_direction,
                || "robot.retreat_direction".into(),
                "x, y, z",
            )?)
        },
        retreat_distance: o.retreat_distance,
        min_retreat_distance: o.min_retreat_distance,
    })
}

/// A `PlanGrasps` request over the planner's defaults: every field the message sets
/// replaces the default's.
pub fn plan_call(r: proto::PlanGraspsRequest) -> Result<PlanCall, ServiceError> {
    let mut q = PlanRequest::default();
    if let Some(g) = r.gripper {
        q.gripper = gripper(g, "gripper")?;
    }
    q.sampler = sampler(r.sampler)?.unwrap_or(q.sampler);
    if let Some(n) = r.candidates {
        q.candidates = n as usize;
    }
    if let Some(n) = r.attempts_per_candidate {
        q.attempts_per_candidate = n as usize;
    }
    q.metric = metric(r.metric, "metric")?.unwrap_or(q.metric);
    q.adaptive = r.adaptive.unwrap_or(q.adaptive);
    q.min_score = r.min_score.or(q.min_score);
    if let Some(n) = r.top {
        q.top = n as usize;
    }
    q.seed = r.seed.unwrap_or(q.seed);
    q.d_theta = r.d_theta.unwrap_or(q.d_theta);
    q.standoff = r.standoff.unwrap_or(q.standoff);
    if let Some(c) = r.approach_cone {
        q.approach_cone = Some(ApproachCone {
            direction: required::<3>(&c.direction, || "approach_cone.direction".into(), "x, y, z")?,
            max_angle: c.max_angle,
        });
    }
    if let Some(p) = r.support_plane {
        q.support_plane = support_plane(p, "support_plane")?;
    }
    q.nms_distance = r.nms_distance.unwrap_or(q.nms_distance);
    q.nms_angle = r.nms_angle.unwrap_or(q.nms_angle);
    q.score = score_settings(r.score, q.score, "score")?;
    q.include_failing = r.include_failing;
    if let Some(o) = r.robot {
        q.robot = robot_settings(o)?;
    }
    Ok(PlanCall {
        mesh_id: super::input::mesh_id(&r.mesh_id)?,
        request: q,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_overrides() {
        let id = "0123456789abcdef0123456789abcdef".to_string();
        let c = plan_call(proto::PlanGraspsRequest {
            mesh_id: id.clone(),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(c.request, PlanRequest::default());
        assert_eq!(c.mesh_id, id.as_str());
        let e = plan_call(proto::PlanGraspsRequest::default()).unwrap_err();
        assert_eq!(e.field(), Some("mesh_id"));
        let c = plan_call(proto::PlanGraspsRequest {
            mesh_id: id.clone(),
            candidates: Some(200),
            sampler: proto::SamplerKind::UniformPairs as i32,
            support_plane: Some(proto::SupportPlane {
                kind: proto::SupportPlaneKind::Custom as i32,
                point: vec![0.0, 0.0, 0.0],
                normal: vec![0.0, 0.0, 1.0],
            }),
            score: Some(proto::ScoreSettings {
                samples: Some(50),
                ..Default::default()
            }),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(c.request.candidates, 200);
        assert_eq!(c.request.sampler, SamplerKind::UniformPairs);
        assert_eq!(c.request.score.samples, 50);
        // The plan's own metric list is the base, not the score request's.
        assert_eq!(
            c.request.score.metrics,
            PlanRequest::default().score.metrics
        );
        let e = plan_call(proto::PlanGraspsRequest {
            approach_cone: Some(proto::ApproachCone {
                direction: vec![0.0, 0.0],
                max_angle: 1.0,
            }),
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(e.field(), Some("approach_cone.direction"));
    }
}
