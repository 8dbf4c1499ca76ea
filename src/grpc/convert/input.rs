//! Requests: proto → service (meshes, grippers, score settings, grasps).

use super::{enum_value, fixed, join, points, required};
use crate::grpc::proto;
use crate::service::{ListMeshesRequest, MeshId, ScoreRequest, ServiceError, UploadMeta};
use graspd_core::grasp::GraspSpec;
use graspd_core::gripper::SupportPlaneSpec;
use graspd_core::gripper::{Gripper, GripperChoice, GripperError, GripperPatch};
use graspd_core::mechanics::contact::ContactModel;
use graspd_core::mechanics::friction_cone::ConeKind;
use graspd_core::metrics::RobustMode;
use graspd_core::score::{Frame, Metric, ScoreSettings};

/// The upload header: empty strings are "not given".
pub fn upload_meta(h: proto::UploadMeshHeader) -> Result<UploadMeta, ServiceError> {
    let given = |s: String| Some(s).filter(|s| !s.is_empty());
    UploadMeta::parse(given(h.name), Some(&h.format), Some(&h.units))
}

/// A mesh id field.
pub fn mesh_id(id: &str) -> Result<MeshId, ServiceError> {
    Ok(id.parse()?)
}

/// `ListMeshes` paging: an empty token is the first page.
pub fn list_request(r: proto::ListMeshesRequest) -> ListMeshesRequest {
    ListMeshesRequest {
        page_size: r.page_size,
        page_token: Some(r.page_token).filter(|t| !t.is_empty()),
        name: r.name,
    }
}

/// A gripper: the present fields make a [`GripperChoice`] (a preset name alone is the
/// preset; a preset name with fields overrides them; otherwise every dimension must be
/// given), resolved and validated by the core; a bad dimension is named as `PATH.FIELD`.
pub fn gripper(g: proto::Gripper, path: &str) -> Result<Gripper, ServiceError> {
    let fields = GripperPatch {
        name: Some(g.name).filter(|n| !n.is_empty()),
        min_opening: g.min_opening,
        max_opening: g.max_opening,
        finger_length: g.finger_length,
        finger_width: g.finger_width,
        finger_thickness: g.finger_thickness,
        palm_width: g.palm_width,
        palm_thickness: g.palm_thickness,
        palm_depth: g.palm_depth,
        contact_depth: g.contact_depth,
        pregrasp_clearance: g.pregrasp_clearance,
        max_grip_force: g.max_grip_force,
    };
    let invalid = |e: GripperError| match e.field() {
        Some(f) => ServiceError::invalid(join(path, f), e.to_string()),
        None => ServiceError::invalid(path, e.to_string()),
    };
    let g = GripperChoice::from_fields(fields)
        .and_then(GripperChoice::resolve)
        .map_err(invalid)?;
    g.validate().map_err(invalid)?;
    Ok(g)
}

/// A metric; `METRIC_UNSPECIFIED` is `None` (the default).
pub fn metric(v: i32, field: &str) -> Result<Option<Metric>, ServiceError> {
    use proto::Metric as P;
    Ok(match enum_value::<P>(v, field)? {
        P::Unspecified => None,
        P::ForceClosure => Some(Metric::ForceClosure),
        P::GravityResistance => Some(Metric::GravityResistance),
        P::FerrariCanny => Some(Metric::FerrariCanny),
        P::FerrariCannyExact => Some(Metric::FerrariCannyExact),
        P::FerrariCannyL1 => Some(Metric::FerrariCannyL1),
        P::WrenchVolume => Some(Metric::WrenchVolume),
        P::RobustForceClosure => Some(Metric::RobustForceClosure),
        P::LiftProbability => Some(Metric::LiftProbability),
    })
}

fn cone(v: i32, field: &str) -> Result<Option<ConeKind>, ServiceError> {
    use proto::ConeKind as P;
    Ok(match enum_value::<P>(v, field)? {
        P::Unspecified => None,
        P::Pyramid => Some(ConeKind::Pyramid),
        P::Exact => Some(ConeKind::Exact),
    })
}

fn contact_model(v: i32, field: &str) -> Result<Option<ContactModel>, ServiceError> {
    use proto::ContactModel as P;
    Ok(match enum_value::<P>(v, field)? {
        P::Unspecified => None,
        P::Frictionless => Some(ContactModel::Frictionless),
        P::PointWithFriction => Some(ContactModel::PointWithFriction),
        P::SoftFinger => Some(ContactModel::SoftFinger),
    })
}

fn frame(v: i32, field: &str) -> Result<Option<Frame>, ServiceError> {
    use proto::Frame as P;
    Ok(match enum_value::<P>(v, field)? {
        P::Unspecified => None,
        P::CenterOfMass => Some(Frame::CenterOfMass),
        P::Origin => Some(Frame::Origin),
    })
}

fn robust_mode(v: i32, field: &str) -> Result<Option<RobustMode>, ServiceError> {
    use proto::RobustMode as P;
    Ok(match enum_value::<P>(v, field)? {
        P::Unspecified => None,
        P::Contacts => Some(RobustMode::Contacts),
        P::Pose => Some(RobustMode::Pose),
    })
}

/// Score settings over `base` (the defaults of the request they belong to): every field the
/// message sets replaces the base's. `path` is the message's JSON path (`settings`, `score`).
pub fn score_settings(
    p: Option<proto::ScoreSettings>,
    base: ScoreSettings,
    path: &str,
) -> Result<ScoreSettings, ServiceError> {
    let mut s = base;
    let Some(p) = p else { return Ok(s) };
    let f = |name: &str| join(path, name);
    if !p.metrics.is_empty() {
        s.metrics = p
            .metrics
            .iter()
            .enumerate()
            .map(|(i, &m)| {
                let field = format!("{}[{i}]", f("metrics"));
                metric(m, &field)?.ok_or_else(|| {
                    ServiceError::invalid(field, "METRIC_UNSPECIFIED is not a metric")
                })
            })
            .collect::<Result<_, _>>()?;
    }
    let set = |slot: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *slot = v;
        }
    };
    set(&mut s.mu, p.mu);
    set(&mut s.gamma, p.gamma);
    if let Some(n) = p.num_facets {
        s.num_facets = n as usize;
    }
    s.cone = cone(p.cone, &f("cone"))?.unwrap_or(s.cone);
    s.contact_model =
        contact_model(p.contact_model, &f("contact_model"))?.unwrap_or(s.contact_model);
    set(&mut s.mass, p.mass);
    set(&mut s.g, p.g);
    if let Some(d) = fixed::<3>(&p.gravity_direction, || f("gravity_direction"), "x, y, z")? {
        s.gravity_direction = d;
    }
    s.frame = frame(p.frame, &f("frame"))?.unwrap_or(s.frame);
    if let Some(n) = p.samples {
        s.samples = n as usize;
    }
    set(&mut s.sigma, p.sigma);
    set(&mut s.rotation_sigma, p.rotation_sigma);
    s.rfc_mode = robust_mode(p.rfc_mode, &f("rfc_mode"))?.unwrap_or(s.rfc_mode);
    if let Some(seed) = p.seed {
        s.seed = seed;
    }
    set(&mut s.exact_tolerance, p.exact_tolerance);
    set(&mut s.torque_scaling, p.torque_scaling);
    if p.no_grip_force_limit {
        s.grip_force_limit = None;
    } else if let Some(l) = p.grip_force_limit {
        s.grip_force_limit = Some(l);
    }
    set(&mut s.default_opening, p.default_opening);
    if let Some(g) = p.gripper {
        s.gripper = Some(gripper(g, &f("gripper"))?);
    }
    set(&mut s.standoff, p.standoff);
    set(&mut s.approach_d_theta, p.approach_d_theta);
    if let Some(plane) = p.support_plane {
        s.support_plane = support_plane(plane, &f("support_plane"))?;
    }
    if let Some(l) = p.lift {
        if let Some(n) = l.samples {
            s.lift.samples = n as usize;
        }
        set(&mut s.lift.sigma, l.sigma);
        set(&mut s.lift.rotation_sigma, l.rotation_sigma);
        set(&mut s.lift.shake_acceleration, l.shake_acceleration);
        set(
            &mut s.lift.shake_angular_acceleration,
            l.shake_angular_acceleration,
        );
        set(&mut s.lift.soft_radius, l.soft_radius);
    }
    Ok(s)
}

/// A support plane; `path` is its JSON path (`support_plane`, `score.support_plane`).
pub fn support_plane(p: proto::SupportPlane, path: &str) -> Result<SupportPlaneSpec, ServiceError> {
    use proto::SupportPlaneKind as K;
    let f = |name: &str| join(path, name);
    let kind = enum_value::<K>(p.kind, &f("kind"))?;
    if kind != K::Custom && !(p.point.is_empty() && p.normal.is_empty()) {
        return Err(ServiceError::invalid(
            path,
            "a point and a normal are given only with kind SUPPORT_PLANE_KIND_CUSTOM",
        ));
    }
    Ok(match kind {
        K::Unspecified | K::Auto => SupportPlaneSpec::Auto,
        K::None => SupportPlaneSpec::None,
        K::Custom => SupportPlaneSpec::Custom {
            point: required::<3>(&p.point, || f("point"), "x, y, z in m")?,
            normal: required::<3>(&p.normal, || f("normal"), "x, y, z")?,
        },
    })
}

/// A grasp; `path` is its JSON path (`grasps[3]`). Only shapes are checked here (lengths);
/// what the numbers mean is checked when the grasp is resolved on the mesh, per grasp.
pub fn grasp_spec(g: proto::Grasp, path: &str) -> Result<GraspSpec, ServiceError> {
    let tip_pose = fixed::<16>(
        &g.tip_pose,
        || join(path, "tip_pose"),
        "a 4x4 row-major matrix",
    )?
    .map(|m| std::array::from_fn(|r| std::array::from_fn(|c| m[4 * r + c])));
    Ok(GraspSpec {
        contacts: points(&g.contacts, || join(path, "contacts"))?,
        normals: points(&g.normals, || join(path, "normals"))?,
        tip_pose,
        opening: g.opening,
    })
}

/// A `ScoreGrasps` request.
pub fn score_request(r: proto::ScoreGraspsRequest) -> Result<ScoreRequest, ServiceError> {
    let grasps = r
        .grasps
        .into_iter()
        .enumerate()
        .map(|(i, g)| grasp_spec(g, &format!("grasps[{i}]")))
        .collect::<Result<_, _>>()?;
    Ok(ScoreRequest {
        mesh_id: Some(mesh_id(&r.mesh_id)?),
        grasps,
        settings: score_settings(r.settings, ScoreSettings::default(), "settings")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gripper_presets_and_overrides() {
        let g = gripper(
            proto::Gripper {
                name: "sawyer".into(),
                ..Default::default()
            },
            "gripper",
        )
        .unwrap();
        assert_eq!(g, Gripper::preset("sawyer").unwrap());
        let g = gripper(
            proto::Gripper {
                name: "sawyer".into(),
                max_grip_force: Some(30.0),
                ..Default::default()
            },
            "gripper",
        )
        .unwrap();
        assert_eq!(g.max_grip_force, Some(30.0));
        assert_eq!(g.max_opening, 0.075);
        let e = gripper(
            proto::Gripper {
                name: "custom".into(),
                max_opening: Some(0.1),
                ..Default::default()
            },
            "score.gripper",
        )
        .unwrap_err();
        assert_eq!(e.field(), Some("score.gripper"));
        let e = gripper(
            proto::Gripper {
                name: "sawyer".into(),
                palm_width: Some(f64::NAN),
                ..Default::default()
            },
            "gripper",
        )
        .unwrap_err();
        assert_eq!(e.field(), Some("gripper.palm_width"));
    }

    #[test]
    fn settings_over_a_base() {
        let base = ScoreSettings {
            samples: 7,
            ..ScoreSettings::default()
        };
        let s = score_settings(
            Some(proto::ScoreSettings {
                mu: Some(0.3),
                cone: proto::ConeKind::Exact as i32,
                no_grip_force_limit: true,
                ..Default::default()
            }),
            base.clone(),
            "settings",
        )
        .unwrap();
        assert_eq!(s.mu, 0.3);
        assert_eq!(s.samples, 7);
        assert_eq!(s.cone, ConeKind::Exact);
        assert_eq!(s.grip_force_limit, None);
        assert_eq!(
            score_settings(None, base.clone(), "settings").unwrap(),
            base
        );
        let e = score_settings(
            Some(proto::ScoreSettings {
                frame: 42,
                ..Default::default()
            }),
            base,
            "score",
        )
        .unwrap_err();
        assert_eq!(e.field(), Some("score.frame"));
    }

    #[test]
    fn tip_pose_rows() {
        let m: Vec<f64> = (0..16).map(f64::from).collect();
        let g = grasp_spec(
            proto::Grasp {
                tip_pose: m,
                ..Default::default()
            },
            "grasps[0]",
        )
        .unwrap();
        assert_eq!(g.tip_pose.unwrap()[1], [4.0, 5.0, 6.0, 7.0]);
    }
}
