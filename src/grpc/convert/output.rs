//! Responses: service → proto (infallible).

use super::flat;
use crate::grpc::proto;
use crate::service::{ItemError, MeshInfo, MeshPage, PlanStreamEvent, PlanSummary, ScoreItem};
use graspd_core::grasp::NormalsFrom;
use graspd_core::gripper::{Collision, Gripper, Obstacle, SupportPlaneSpec};
use graspd_core::mesh::MeshReport;
use graspd_core::metrics::{
    ClosureFailure, ExactFerrariCanny, GravityResistance, LiftProbability, RobustForceClosure,
    RobustMode,
};
use graspd_core::planner::{EmptyReason, PlanPhase, PlanStats, PlannedGrasp};
use graspd_core::score::{ClosureOut, GraspScore};

/// A stored mesh.
pub fn mesh(m: MeshInfo) -> proto::Mesh {
    proto::Mesh {
        id: m.id.into(),
        name: m.name,
        format: m.format.name().to_string(),
        units: m.units.name().to_string(),
        size_bytes: m.size_bytes,
        created_unix_ms: m.created_unix_ms,
        report: Some(report(m.report)),
    }
}

fn report(r: MeshReport) -> proto::MeshReport {
    proto::MeshReport {
        triangles: r.triangles as u64,
        vertices: r.vertices as u64,
        components: r.components as u64,
        watertight: r.watertight,
        bounding_box: Some(proto::BoundingBox {
            min: r.bounding_box.min.to_vec(),
            max: r.bounding_box.max.to_vec(),
        }),
        area: r.area,
        volume: r.volume,
        center_of_mass: r.center_of_mass.to_vec(),
        inertia: flat(&r.inertia),
        warnings: r.warnings,
    }
}

/// A page of meshes.
pub fn mesh_page(p: MeshPage) -> proto::ListMeshesResponse {
    proto::ListMeshesResponse {
        meshes: p.meshes.into_iter().map(mesh).collect(),
        next_page_token: p.next_page_token,
    }
}

/// A gripper with every dimension set.
pub fn gripper(g: Gripper) -> proto::Gripper {
    proto::Gripper {
        name: g.name,
        min_opening: Some(g.min_opening),
        max_opening: Some(g.max_opening),
        finger_length: Some(g.finger_length),
        finger_width: Some(g.finger_width),
        finger_thickness: Some(g.finger_thickness),
        palm_width: Some(g.palm_width),
        palm_thickness: Some(g.palm_thickness),
        palm_depth: Some(g.palm_depth),
        contact_depth: Some(g.contact_depth),
        pregrasp_clearance: Some(g.pregrasp_clearance),
        max_grip_force: g.max_grip_force,
    }
}

fn robust_mode(m: RobustMode) -> proto::RobustMode {
    match m {
        RobustMode::Contacts => proto::RobustMode::Contacts,
        RobustMode::Pose => proto::RobustMode::Pose,
    }
}

fn normals_from(n: NormalsFrom) -> proto::NormalsFrom {
    match n {
        NormalsFrom::Input => proto::NormalsFrom::Input,
        NormalsFrom::Mesh => proto::NormalsFrom::Mesh,
        NormalsFrom::ClosingFingers => proto::NormalsFrom::ClosingFingers,
    }
}

fn failure(reason: ClosureFailure, message: String) -> proto::ClosureFailure {
    let mut f = proto::ClosureFailure {
        message,
        ..Default::default()
    };
    match reason {
        ClosureFailure::OutsideCone {
            contact,
            angle_deg,
            half_angle_deg,
            excess_deg,
        } => {
            f.kind = "outside_cone".into();
            f.contact = Some(contact as u32);
            f.angle_deg = Some(angle_deg);
            f.half_angle_deg = Some(half_angle_deg);
            f.excess_deg = Some(excess_deg);
        }
        ClosureFailure::RankDeficient {
            rank, unresisted, ..
        } => {
            f.kind = "rank_deficient".into();
            f.rank = Some(rank as u32);
            f.unresisted = unresisted.to_vec();
        }
        ClosureFailure::NoInternalForce { margin } => {
            f.kind = "no_internal_force".into();
            f.margin = Some(margin);
        }
        ClosureFailure::Degenerate => f.kind = "degenerate".into(),
    }
    f
}

fn closure(c: ClosureOut) -> proto::ForceClosureDetail {
    proto::ForceClosureDetail {
        line_test: c.line_test,
        general: c.general,
        failures: c
            .failures
            .into_iter()
            .map(|f| failure(f.reason, f.message))
            .collect(),
    }
}

fn gravity(g: GravityResistance) -> proto::GravityResistance {
    proto::GravityResistance {
        value: g.value,
        norm: g.norm,
        fingers: g
            .fingers
            .into_iter()
            .map(|f| proto::FingerForce {
                normal: f.normal,
                tangential: f.tangential,
                torsion: f.torsion,
                magnitude: f.magnitude,
            })
            .collect(),
        required_grip_force: g.required_grip_force,
        holds: g.holds,
    }
}

fn exact(e: ExactFerrariCanny) -> proto::ExactFerrariCanny {
    proto::ExactFerrariCanny {
        value: e.value,
        lower_bound: e.lower_bound,
        worst_wrench: e.worst_wrench.to_vec(),
        certified: e.certified,
        evaluations: e.evaluations as u64,
    }
}

fn robust(r: RobustForceClosure) -> proto::RobustForceClosure {
    proto::RobustForceClosure {
        p: r.p,
        ci95: r.ci95.to_vec(),
        successes: r.successes as u64,
        samples: r.samples as u64,
        mode: robust_mode(r.mode) as i32,
    }
}

fn lift(l: LiftProbability) -> proto::LiftProbability {
    proto::LiftProbability {
        p: l.p,
        ci95: l.ci95.to_vec(),
        successes: l.successes as u64,
        samples: l.samples as u64,
        failures: Some(proto::LiftFailures {
            collision: l.failures.collision as u64,
            missed: l.failures.missed as u64,
            slip: l.failures.slip as u64,
            thrown: l.failures.thrown as u64,
            load: l.failures.load as u64,
        }),
    }
}

fn collision(c: Collision) -> proto::Collision {
    let part = c.part.name();
    let with = match c.with {
        Obstacle::Mesh => "mesh",
        Obstacle::SupportPlane => "support_plane",
    };
    proto::Collision {
        part: part.into(),
        with: with.into(),
    }
}

/// The scores of one grasp.
pub fn grasp_score(s: GraspScore) -> proto::GraspScore {
    proto::GraspScore {
        index: s.index as u32,
        contacts: flat(&s.contacts),
        normals: flat(&s.normals),
        normals_from: normals_from(s.normals_from) as i32,
        tip_pose: flat(&s.tip_pose),
        opening: s.opening,
        force_closure: s.force_closure,
        force_closure_detail: s.force_closure_detail.map(closure),
        gravity_resistance: s.gravity_resistance,
        gravity: s.gravity.map(gravity),
        ferrari_canny: s.ferrari_canny,
        ferrari_canny_exact: s.ferrari_canny_exact,
        ferrari_canny_exact_detail: s.ferrari_canny_exact_detail.map(exact),
        robust_force_closure: s.robust_force_closure.map(robust),
        lift_probability: s.lift_probability.map(lift),
        ferrari_canny_l1: s.ferrari_canny_l1,
        ferrari_canny_l1_detail: s.ferrari_canny_l1_detail.map(|e| proto::L1Epsilon {
            value: e.value,
            in_closure: e.in_closure,
            worst_wrench: e.worst_wrench.to_vec(),
            evaluations: e.evaluations as u64,
            torque_scaling: e.torque_scaling,
        }),
        wrench_volume: s.wrench_volume,
        wrench_volume_detail: s.wrench_volume_detail.map(|v| proto::WrenchVolume {
            value: v.value,
            primitives: v.primitives as u64,
            vertices: v.vertices as u64,
            facets: v.facets as u64,
            torque_scaling: v.torque_scaling,
        }),
        collision: s.collision.map(|c| proto::PoseCheck {
            collides: c.collides,
            collision: c.collision.map(collision),
            approach_angle: c.approach_angle,
            clearance_margin: c.clearance_margin,
        }),
        warnings: s.warnings,
        timing_s: s
            .timing_s
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    }
}

fn item_error(e: ItemError) -> proto::ItemError {
    proto::ItemError {
        kind: e.kind.name().to_string(),
        field: e.field,
        message: e.message,
    }
}

/// One streamed score result.
pub fn score_item(i: ScoreItem) -> proto::ScoreGraspsResponse {
    use proto::score_grasps_response::Result as R;
    let result = match (i.score, i.error) {
        (_, Some(e)) => Some(R::Error(item_error(e))),
        (Some(s), None) => Some(R::Score(grasp_score(s))),
        (None, None) => None,
    };
    proto::ScoreGraspsResponse {
        index: i.index as u32,
        result,
    }
}

fn phase(p: PlanPhase) -> proto::PlanPhase {
    match p {
        PlanPhase::Sampled => proto::PlanPhase::Sampled,
        PlanPhase::Scored => proto::PlanPhase::Scored,
        PlanPhase::ApproachSearched => proto::PlanPhase::ApproachSearched,
    }
}

fn metric(m: graspd_core::score::Metric) -> proto::Metric {
    use graspd_core::score::Metric as M;
    match m {
        M::ForceClosure => proto::Metric::ForceClosure,
        M::GravityResistance => proto::Metric::GravityResistance,
        M::FerrariCanny => proto::Metric::FerrariCanny,
        M::FerrariCannyExact => proto::Metric::FerrariCannyExact,
        M::FerrariCannyL1 => proto::Metric::FerrariCannyL1,
        M::WrenchVolume => proto::Metric::WrenchVolume,
        M::RobustForceClosure => proto::Metric::RobustForceClosure,
        M::LiftProbability => proto::Metric::LiftProbability,
    }
}

fn empty_reason(r: Option<EmptyReason>) -> proto::EmptyReason {
    match r {
        None => proto::EmptyReason::Unspecified,
        Some(EmptyReason::NoCandidatesInReach) => proto::EmptyReason::NoCandidatesInReach,
        Some(EmptyReason::NoneInForceClosure) => proto::EmptyReason::NoneInForceClosure,
        Some(EmptyReason::AllApproachesCollide) => proto::EmptyReason::AllApproachesCollide,
        Some(EmptyReason::PadChecksFail) => proto::EmptyReason::PadChecksFail,
        Some(EmptyReason::Cancelled) => proto::EmptyReason::Cancelled,
    }
}

/// One planned grasp.
pub fn planned_grasp(g: PlannedGrasp) -> proto::PlannedGrasp {
    proto::PlannedGrasp {
        rank: g.rank as u32,
        candidate: g.candidate as u64,
        score: g.score,
        contacts: flat(&g.contacts),
        normals: flat(&g.normals),
        contact_distance: g.contact_distance,
        opening: g.opening,
        tip_pose: flat(&g.tip_pose),
        position: g.position.to_vec(),
        quaternion: g.quaternion.to_vec(),
        approach_direction: g.approach_direction.to_vec(),
        approach_angle: g.approach_angle,
        clearance_margin: g.clearance_margin,
        valid_fraction: g.valid_fraction,
        metrics: Some(grasp_score(g.metrics)),
        pad_faces: g.pad_faces.to_vec(),
        gripper_boxes: g
            .gripper_boxes
            .iter()
            .map(|b| proto::PartBox {
                part: b.part.name().into(),
                centre: b.centre.to_vec(),
                half_extents: b.half_extents.to_vec(),
            })
            .collect(),
        failed_checks: g
            .failed_checks
            .iter()
            .map(|c| c.name().to_string())
            .collect(),
        robot: Some(robot_grasp(g.robot)),
    }
}

fn robot_grasp(r: graspd_core::planner::RobotGrasp) -> proto::RobotGrasp {
    let pose = |p: graspd_core::planner::RobotPose| proto::RobotPose {
        position: p.position.to_vec(),
        orientation: p.orientation.to_vec(),
    };
    let motion = |m: graspd_core::planner::robot::HandMotion| proto::HandMotion {
        direction: m.direction.to_vec(),
        desired_distance: m.desired_distance,
        min_distance: m.min_distance,
    };
    let posture = |p: graspd_core::planner::robot::FingerPosture| proto::FingerPosture {
        joint_names: p.joint_names,
        positions: p.positions,
    };
    proto::RobotGrasp {
        frame_id: r.frame_id,
        hand_frame: r.hand_frame,
        hand_pose: Some(pose(r.hand_pose)),
        pre_grasp_pose: Some(pose(r.pre_grasp_pose)),
        approach: Some(motion(r.approach)),
        retreat: Some(motion(r.retreat)),
        pre_grasp_posture: Some(posture(r.pre_grasp_posture)),
        grasp_posture: Some(posture(r.grasp_posture)),
        grip_force: r.grip_force,
    }
}

fn stats(s: PlanStats) -> proto::PlanStats {
    proto::PlanStats {
        sampled: Some(proto::SampleStats {
            attempts: s.sampled.attempts as u64,
            kept: s.sampled.kept as u64,
        }),
        scored: s.scored as u64,
        samples_used: s.samples_used as u64,
        completed: s.completed as u64,
        in_force_closure: s.in_force_closure as u64,
        approach_searched: s.approach_searched as u64,
        suppressed: s.suppressed as u64,
        all_approaches_collide: s.all_approaches_collide as u64,
        sample_s: s.sample_s,
        score_s: s.score_s,
        approach_s: s.approach_s,
        total_s: s.total_s,
        pads_missed: s.pads_missed as u64,
        failed_checks: s.failed_checks as u64,
    }
}

fn summary(s: PlanSummary) -> proto::PlanSummary {
    proto::PlanSummary {
        grasps: s.grasps as u64,
        reason: empty_reason(s.reason) as i32,
        message: s.message,
        mesh_id: s.mesh_id.to_string(),
        metric: metric(s.metric) as i32,
        frame_id: s.frame_id,
        warnings: s.warnings,
        stats: Some(stats(s.stats)),
        gripper: Some(gripper(s.gripper)),
        support_plane: Some(support_plane(&s.support_plane)),
        cancelled: s.cancelled,
    }
}

/// A support plane (a plan's resolved one: `None` or `Custom`).
fn support_plane(p: &SupportPlaneSpec) -> proto::SupportPlane {
    use proto::SupportPlaneKind as K;
    match p {
        SupportPlaneSpec::Auto => proto::SupportPlane {
            kind: K::Auto as i32,
            ..Default::default()
        },
        SupportPlaneSpec::None => proto::SupportPlane {
            kind: K::None as i32,
            ..Default::default()
        },
        SupportPlaneSpec::Custom { point, normal } => proto::SupportPlane {
            kind: K::Custom as i32,
            point: point.to_vec(),
            normal: normal.to_vec(),
        },
    }
}

/// One plan stream event.
pub fn plan_event(e: PlanStreamEvent) -> proto::PlanGraspsEvent {
    use proto::plan_grasps_event::Event;
    let event = match e {
        PlanStreamEvent::Progress {
            phase: p,
            done,
            total,
        } => Event::Progress(proto::Progress {
            phase: phase(p) as i32,
            done: done as u64,
            total: total as u64,
        }),
        PlanStreamEvent::Grasp(g) => Event::Grasp(planned_grasp(*g)),
        PlanStreamEvent::Summary(s) => Event::Summary(summary(*s)),
    };
    proto::PlanGraspsEvent { event: Some(event) }
}
