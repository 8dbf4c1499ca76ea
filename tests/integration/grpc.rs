//! The gRPC adapter end to end: the real server in-process on free ports, the generated
//! tonic client, every RPC, error codes, streaming, cancellation, health and reflection.

use crate::common::in_process::{self, meshes_dir};
use futures::StreamExt;
use graspd::grpc::proto::grasp_planner_client::GraspPlannerClient;
use graspd::grpc::proto::{self, plan_grasps_event::Event, score_grasps_response::Result as Item};
use graspd::server::{OpsConfig, Running};
use std::time::{Duration, Instant};
use tonic::transport::Channel;
use tonic::{Code, Status};

type Client = GraspPlannerClient<Channel>;

/// A running server with the sample meshes preloaded, and a connected client.
struct Fixture {
    running: Running,
    client: Client,
    _store: tempfile::TempDir,
}

impl Fixture {
    async fn start() -> Self {
        let (running, store) =
            in_process::start(in_process::two_threads(), true, OpsConfig::default()).await;
        let client = Client::connect(format!("http://{}", running.grpc_addr))
            .await
            .unwrap();
        Self {
            running,
            client,
            _store: store,
        }
    }

    async fn stop(self) {
        drop(self.client);
        self.running.shutdown().await.unwrap();
    }

    async fn all_meshes(&self) -> Vec<proto::Mesh> {
        let mut c = self.client.clone();
        let r = c.list_meshes(proto::ListMeshesRequest::default()).await;
        r.unwrap().into_inner().meshes
    }

    async fn mesh_named(&self, name: &str) -> proto::Mesh {
        let req = proto::ListMeshesRequest {
            name: Some(name.into()),
            ..Default::default()
        };
        let page = self
            .client
            .clone()
            .list_meshes(req)
            .await
            .unwrap()
            .into_inner();
        assert_eq!(page.meshes.len(), 1, "{name}");
        page.meshes.into_iter().next().unwrap()
    }
}

fn header(name: &str) -> proto::UploadMeshRequest {
    proto::UploadMeshRequest {
        payload: Some(proto::upload_mesh_request::Payload::Header(
            proto::UploadMeshHeader {
                name: name.into(),
                ..Default::default()
            },
        )),
    }
}

fn chunk(b: &[u8]) -> proto::UploadMeshRequest {
    proto::UploadMeshRequest {
        payload: Some(proto::upload_mesh_request::Payload::Chunk(
            bytes::Bytes::copy_from_slice(b),
        )),
    }
}

/// Uploads `bytes` as `name` in chunks of `chunk_size` bytes.
async fn upload(
    client: &Client,
    name: &str,
    bytes: &[u8],
    chunk_size: usize,
) -> Result<proto::Mesh, Status> {
    let mut msgs = vec![header(name)];
    msgs.extend(bytes.chunks(chunk_size).map(chunk));
    upload_raw(client, msgs).await
}

async fn upload_raw(
    client: &Client,
    msgs: Vec<proto::UploadMeshRequest>,
) -> Result<proto::Mesh, Status> {
    let r = client.clone().upload_mesh(tokio_stream::iter(msgs)).await?;
    Ok(r.into_inner())
}

fn expect_code<T: std::fmt::Debug>(r: Result<T, Status>, code: Code) -> Status {
    let s = r.expect_err("expected an error");
    assert_eq!(s.code(), code, "{s:?}");
    s
}

fn metadata<'a>(s: &'a Status, key: &str) -> &'a str {
    s.metadata()
        .get(key)
        .unwrap_or_else(|| panic!("no {key} in {s:?}"))
        .to_str()
        .unwrap()
}

/// A 3 x 5 x 7 cm box as OBJ text (a mesh not among the preloaded ones).
fn new_box_obj() -> String {
    let (x, y, z) = (0.03, 0.05, 0.07);
    let mut s = String::new();
    for i in 0..8 {
        let v = |bit: usize, d: f64| if i >> bit & 1 == 1 { d / 2.0 } else { -d / 2.0 };
        s += &format!("v {} {} {}\n", v(0, x), v(1, y), v(2, z));
    }
    for f in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        s += &format!("f {} {} {} {}\n", f[0], f[1], f[2], f[3]);
    }
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mesh_rpcs_and_idempotent_chunked_uploads() {
    let fx = Fixture::start().await;
    let all = fx.all_meshes().await;
    assert_eq!(all.len(), 10, "the ten sample meshes are preloaded");

    // Paging: pages of 3 cover every mesh once, in id order.
    let mut paged = Vec::new();
    let mut token = String::new();
    loop {
        let req = proto::ListMeshesRequest {
            page_size: Some(3),
            page_token: token.clone(),
            name: None,
        };
        let page = fx
            .client
            .clone()
            .list_meshes(req)
            .await
            .unwrap()
            .into_inner();
        assert!(page.meshes.len() <= 3);
        paged.extend(page.meshes.into_iter().map(|m| m.id));
        if page.next_page_token.is_empty() {
            break;
        }
        token = page.next_page_token;
    }
    assert_eq!(paged, all.iter().map(|m| m.id.clone()).collect::<Vec<_>>());

    // GetMesh returns the listed metadata, with a full report.
    let pawn = fx.mesh_named("pawn.obj").await;
    let got = fx
        .client
        .clone()
        .get_mesh(proto::GetMeshRequest {
            mesh_id: pawn.id.clone(),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(got, pawn);
    assert_eq!(got.format, "obj");
    let report = got.report.unwrap();
    assert!(report.watertight && report.triangles > 0);
    assert_eq!(report.inertia.len(), 9);
    assert_eq!(report.center_of_mass.len(), 3);

    // The same file in 1 KiB chunks and in one chunk: the preloaded copy's id.
    let bytes = std::fs::read(meshes_dir().join("pawn.obj")).unwrap();
    let small = upload(&fx.client, "pawn.obj", &bytes, 1024).await.unwrap();
    let whole = upload(&fx.client, "pawn.obj", &bytes, bytes.len())
        .await
        .unwrap();
    assert_eq!(small.id, pawn.id);
    assert_eq!(whole.id, pawn.id);
    assert_eq!(fx.all_meshes().await.len(), 10);

    // A new mesh is stored, then deleted.
    let obj = new_box_obj();
    let m = upload(&fx.client, "new-box.obj", obj.as_bytes(), 100)
        .await
        .unwrap();
    assert_eq!(m.size_bytes, obj.len() as u64);
    let bb = m.report.unwrap().bounding_box.unwrap();
    assert!((bb.max[2] - bb.min[2] - 0.07).abs() < 1e-12);
    assert_eq!(fx.all_meshes().await.len(), 11);
    let del = proto::DeleteMeshRequest {
        mesh_id: m.id.clone(),
    };
    fx.client.clone().delete_mesh(del.clone()).await.unwrap();
    expect_code(fx.client.clone().delete_mesh(del).await, Code::NotFound);
    let get = proto::GetMeshRequest { mesh_id: m.id };
    expect_code(fx.client.clone().get_mesh(get).await, Code::NotFound);
    assert_eq!(fx.all_meshes().await.len(), 10);
    fx.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_uploads_store_one_mesh() {
    let fx = Fixture::start().await;
    let obj = new_box_obj();
    let uploads = (0..8).map(|i| {
        let (client, obj) = (fx.client.clone(), obj.clone());
        tokio::spawn(async move { upload(&client, "same.obj", obj.as_bytes(), 64 + i).await })
    });
    let ids: Vec<String> = futures::future::join_all(uploads)
        .await
        .into_iter()
        .map(|r| r.unwrap().unwrap().id)
        .collect();
    assert!(ids.iter().all(|id| id == &ids[0]), "{ids:?}");
    let all = fx.all_meshes().await;
    assert_eq!(all.len(), 11);
    assert_eq!(all.iter().filter(|m| m.id == ids[0]).count(), 1);
    fx.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_uploads_are_invalid_argument_and_store_nothing() {
    let fx = Fixture::start().await;
    let before = fx.all_meshes().await;

    let garbage: Vec<u8> = (0..5000u32).map(|i| (i * 7919 % 251) as u8).collect();
    let s = expect_code(
        upload(&fx.client, "garbage.bin", &garbage, 1024).await,
        Code::InvalidArgument,
    );
    assert!(s.message().starts_with("mesh: "), "{}", s.message());
    assert!(
        s.message().contains("neither binary STL nor PLY"),
        "{}",
        s.message()
    );
    assert_eq!(metadata(&s, "graspd-error-kind"), "invalid_mesh");

    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n";
    let s = expect_code(
        upload(&fx.client, "bad.obj", obj.as_bytes(), 8).await,
        Code::InvalidArgument,
    );
    assert!(
        s.message().contains("face index 4 out of range"),
        "{}",
        s.message()
    );

    // The header must come first, exactly once, and bytes must follow.
    let s = expect_code(
        upload_raw(&fx.client, vec![chunk(obj.as_bytes()), header("x.obj")]).await,
        Code::InvalidArgument,
    );
    assert!(
        s.message().starts_with("header: the first message"),
        "{}",
        s.message()
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "header");
    let s = expect_code(
        upload_raw(
            &fx.client,
            vec![header("x.obj"), chunk(b"v 0 0 0\n"), header("x.obj")],
        )
        .await,
        Code::InvalidArgument,
    );
    assert!(s.message().contains("second header"), "{}", s.message());
    let s = expect_code(upload_raw(&fx.client, vec![]).await, Code::InvalidArgument);
    assert!(s.message().contains("empty"), "{}", s.message());
    let s = expect_code(
        upload_raw(&fx.client, vec![header("x.obj")]).await,
        Code::InvalidArgument,
    );
    assert!(s.message().contains("empty"), "{}", s.message());

    // Bad header fields name the field.
    let mut h = header("x.obj");
    if let Some(proto::upload_mesh_request::Payload::Header(h)) = &mut h.payload {
        h.units = "furlong".into();
    }
    let s = expect_code(
        upload_raw(&fx.client, vec![h, chunk(obj.as_bytes())]).await,
        Code::InvalidArgument,
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "units");

    assert_eq!(fx.all_meshes().await, before);
    fx.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ids_and_settings_are_checked() {
    let fx = Fixture::start().await;
    let mut c = fx.client.clone();
    let unknown = "0".repeat(32);
    let s = expect_code(
        c.get_mesh(proto::GetMeshRequest {
            mesh_id: unknown.clone(),
        })
        .await,
        Code::NotFound,
    );
    assert!(s.message().contains(&unknown));
    assert_eq!(metadata(&s, "graspd-error-kind"), "not_found");
    let s = expect_code(
        c.get_mesh(proto::GetMeshRequest {
            mesh_id: "not-an-id".into(),
        })
        .await,
        Code::InvalidArgument,
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "mesh_id");
    let s = expect_code(
        c.list_meshes(proto::ListMeshesRequest {
            page_size: Some(0),
            ..Default::default()
        })
        .await,
        Code::InvalidArgument,
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "page_size");

    let boxm = fx.mesh_named("box.stl").await;
    let grasp = proto::Grasp {
        contacts: vec![-0.025, 0.0, 0.03, 0.025, 0.0, 0.03],
        ..Default::default()
    };
    let score = |settings: Option<proto::ScoreSettings>, grasps: Vec<proto::Grasp>, id: &str| {
        proto::ScoreGraspsRequest {
            mesh_id: id.into(),
            grasps,
            settings,
        }
    };
    // mu = -1: the core checks the friction cone as a whole and names it.
    let bad_mu = proto::ScoreSettings {
        mu: Some(-1.0),
        ..Default::default()
    };
    let s = expect_code(
        c.score_grasps(score(Some(bad_mu), vec![grasp.clone()], &boxm.id))
            .await,
        Code::InvalidArgument,
    );
    assert!(s.message().starts_with("settings."), "{}", s.message());
    assert!(s.message().contains("mu must be"), "{}", s.message());
    assert!(s.message().contains("-1"), "{}", s.message());
    assert!(metadata(&s, "graspd-error-field").starts_with("settings."));
    let bad_mass = proto::ScoreSettings {
        mass: Some(0.0),
        ..Default::default()
    };
    let s = expect_code(
        c.score_grasps(score(Some(bad_mass), vec![grasp.clone()], &boxm.id))
            .await,
        Code::InvalidArgument,
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "settings.mass");
    // Shapes are checked by the adapter, naming the grasp.
    let bad_pose = proto::Grasp {
        tip_pose: vec![0.0; 15],
        ..Default::default()
    };
    let s = expect_code(
        c.score_grasps(score(
            None,
            vec![grasp.clone(), grasp.clone(), bad_pose],
            &boxm.id,
        ))
        .await,
        Code::InvalidArgument,
    );
    assert!(
        s.message()
            .starts_with("grasps[2].tip_pose: needs 16 numbers, got 15"),
        "{}",
        s.message()
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "grasps[2].tip_pose");
    expect_code(
        c.score_grasps(score(None, vec![grasp.clone()], &unknown))
            .await,
        Code::NotFound,
    );
    expect_code(
        c.score_grasps(score(None, vec![], &boxm.id)).await,
        Code::InvalidArgument,
    );
    // Plan parameters, and an unknown gripper preset.
    let s = expect_code(
        c.plan_grasps(proto::PlanGraspsRequest {
            mesh_id: boxm.id.clone(),
            candidates: Some(0),
            ..Default::default()
        })
        .await,
        Code::InvalidArgument,
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "candidates");
    let s = expect_code(
        c.plan_grasps(proto::PlanGraspsRequest {
            mesh_id: boxm.id.clone(),
            gripper: Some(proto::Gripper {
                name: "no-such-gripper".into(),
                ..Default::default()
            }),
            ..Default::default()
        })
        .await,
        Code::InvalidArgument,
    );
    assert_eq!(metadata(&s, "graspd-error-field"), "gripper");
    fx.stop().await;
}

/// 16 antipodal grasps across opposite faces of the box and 4 across adjacent faces.
fn box_grasps(min: &[f64], max: &[f64]) -> Vec<proto::Grasp> {
    let c: Vec<f64> = (0..3).map(|k| (min[k] + max[k]) / 2.0).collect();
    let h: Vec<f64> = (0..3).map(|k| (max[k] - min[k]) / 2.0).collect();
    let mut out = Vec::new();
    for i in 0..16 {
        let axis = i % 3;
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let (fu, fv) = ([-0.4, 0.0, 0.4][i % 3], [-0.5, 0.2, 0.5, 0.0][i % 4]);
        let mut a = c.clone();
        a[u] += fu * h[u];
        a[v] += fv * h[v];
        let mut b = a.clone();
        a[axis] = min[axis];
        b[axis] = max[axis];
        out.push(proto::Grasp {
            contacts: [a, b].concat(),
            ..Default::default()
        });
    }
    for i in 0..4 {
        // On the x = min face, and on the y = max face next to that edge.
        let z = c[2] + [-0.3, -0.1, 0.1, 0.3][i] * h[2];
        let a = vec![min[0], c[1], z];
        let b = vec![min[0] + 0.1 * h[0], max[1], z];
        out.push(proto::Grasp {
            contacts: [a, b].concat(),
            ..Default::default()
        });
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn score_grasps_on_the_box() {
    let fx = Fixture::start().await;
    let boxm = fx.mesh_named("box.stl").await;
    let bb = boxm.report.unwrap().bounding_box.unwrap();
    let grasps = box_grasps(&bb.min, &bb.max);
    assert_eq!(grasps.len(), 20);
    let settings = proto::ScoreSettings {
        metrics: vec![
            proto::Metric::ForceClosure as i32,
            proto::Metric::GravityResistance as i32,
        ],
        ..Default::default()
    };
    let req = proto::ScoreGraspsRequest {
        mesh_id: boxm.id.clone(),
        grasps: grasps.clone(),
        settings: Some(settings),
    };
    let mut stream = fx
        .client
        .clone()
        .score_grasps(req)
        .await
        .unwrap()
        .into_inner();
    let mut scores = vec![None; 20];
    while let Some(r) = stream.message().await.unwrap() {
        let i = r.index as usize;
        assert!(scores[i].is_none(), "index {i} twice");
        match r.result {
            Some(Item::Score(s)) => scores[i] = Some(s),
            other => panic!("grasp {i}: {other:?}"),
        }
    }
    let scores: Vec<proto::GraspScore> = scores.into_iter().map(Option::unwrap).collect();

    // The same grasps scored directly by the core on the same file.
    let bytes = std::fs::read(meshes_dir().join("box.stl")).unwrap();
    let opts = graspd_core::mesh::LoadOptions {
        name: Some("box.stl".into()),
        ..Default::default()
    };
    let mesh = graspd_core::mesh::Mesh::load_bytes(&bytes, &opts).unwrap();
    let core = graspd_core::score::ScoreSettings {
        metrics: vec![
            graspd_core::score::Metric::ForceClosure,
            graspd_core::score::Metric::GravityResistance,
        ],
        ..Default::default()
    };
    for (i, (s, g)) in scores.iter().zip(&grasps).enumerate() {
        assert_eq!(s.index as usize, i);
        assert_eq!(s.force_closure, Some(i < 16), "grasp {i}");
        assert_eq!(s.contacts, g.contacts);
        assert_eq!(s.normals_from, proto::NormalsFrom::Mesh as i32);
        assert_eq!(s.tip_pose.len(), 16);
        assert!(s.ferrari_canny.is_none() && s.robust_force_closure.is_none());
        let spec = graspd_core::grasp::GraspSpec {
            contacts: Some(g.contacts.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()),
            ..Default::default()
        };
        let direct = graspd_core::score::score_spec(&mesh, &spec, i, &core).unwrap();
        let (got, want) = (
            s.gravity_resistance.unwrap(),
            direct.gravity_resistance.unwrap(),
        );
        assert!(
            got == want || (got - want).abs() <= 1e-12,
            "grasp {i}: {got} vs {want}"
        );
        let detail = s.gravity.as_ref().unwrap();
        assert_eq!(detail.value, got);
        if i < 16 {
            assert!(got.is_finite());
            assert_eq!(detail.fingers.len(), 2);
        }
        let fc = s.force_closure_detail.as_ref().unwrap();
        assert_eq!(fc.failures.is_empty(), i < 16, "grasp {i}: {fc:?}");
        if i >= 16 {
            assert!(fc.failures.iter().any(|f| f.kind == "outside_cone"));
        }
    }
    fx.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_grasp_fails_alone() {
    let fx = Fixture::start().await;
    let boxm = fx.mesh_named("box.stl").await;
    let good = proto::Grasp {
        contacts: vec![-0.025, 0.0, 0.03, 0.025, 0.0, 0.03],
        ..Default::default()
    };
    let coincident = proto::Grasp {
        contacts: vec![0.0, 0.0, 0.03, 0.0, 0.0, 0.03],
        ..Default::default()
    };
    let req = proto::ScoreGraspsRequest {
        mesh_id: boxm.id,
        grasps: vec![good.clone(), coincident, good],
        settings: Some(proto::ScoreSettings {
            metrics: vec![proto::Metric::ForceClosure as i32],
            ..Default::default()
        }),
    };
    let items: Vec<_> = fx
        .client
        .clone()
        .score_grasps(req)
        .await
        .unwrap()
        .into_inner()
        .map(|r| r.unwrap())
        .collect()
        .await;
    assert_eq!(items.len(), 3);
    for r in items {
        match (r.index, r.result.unwrap()) {
            (1, Item::Error(e)) => {
                assert_eq!(e.kind, "invalid_argument");
                assert_eq!(e.field, "grasps[1]");
                assert!(e.message.contains("coincide"), "{}", e.message);
            }
            (0 | 2, Item::Score(s)) => assert_eq!(s.force_closure, Some(true)),
            other => panic!("{other:?}"),
        }
    }
    fx.stop().await;
}

fn pawn_plan(mesh_id: &str, candidates: u32) -> proto::PlanGraspsRequest {
    proto::PlanGraspsRequest {
        mesh_id: mesh_id.into(),
        gripper: Some(proto::Gripper {
            name: "sawyer".into(),
            ..Default::default()
        }),
        candidates: Some(candidates),
        top: Some(3),
        d_theta: Some(0.01),
        score: Some(proto::ScoreSettings {
            samples: Some(100),
            ..Default::default()
        }),
        ..Default::default()
    }
}

async fn plan_events(client: &Client, req: proto::PlanGraspsRequest) -> Vec<Event> {
    let mut stream = client.clone().plan_grasps(req).await.unwrap().into_inner();
    let mut out = Vec::new();
    while let Some(e) = stream.message().await.unwrap() {
        out.push(e.event.expect("an event"));
    }
    out
}

/// The planned grasps without their wall-clock timings.
fn grasps_of(events: &[Event]) -> Vec<proto::PlannedGrasp> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Grasp(g) => {
                let mut g = g.clone();
                g.metrics.as_mut().unwrap().timing_s.clear();
                Some(g)
            }
            _ => None,
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_grasps_on_the_pawn() {
    let fx = Fixture::start().await;
    let pawn = fx.mesh_named("pawn.obj").await;
    let events = plan_events(&fx.client, pawn_plan(&pawn.id, 200)).await;
    let first_grasp = events
        .iter()
        .position(|e| matches!(e, Event::Grasp(_)))
        .expect("some grasps");
    assert!(
        events[..first_grasp]
            .iter()
            .any(|e| matches!(e, Event::Progress(_))),
        "progress before the grasps"
    );
    let grasps = grasps_of(&events);
    let ranks: Vec<u32> = grasps.iter().map(|g| g.rank).collect();
    assert_eq!(ranks, (1..=grasps.len() as u32).collect::<Vec<_>>());
    for g in &grasps {
        assert_eq!(g.tip_pose.len(), 16);
        assert_eq!(g.quaternion.len(), 4);
        assert!(g.metrics.as_ref().unwrap().robust_force_closure.is_some());
        // The closed gripper: fingers with their inner faces at the pad faces, then the palm.
        let parts: Vec<&str> = g.gripper_boxes.iter().map(|b| b.part.as_str()).collect();
        assert_eq!(parts, ["finger0", "finger1", "palm"]);
        let [f0, f1] = [&g.gripper_boxes[0], &g.gripper_boxes[1]];
        assert!((f0.centre[1] + f0.half_extents[1] - g.pad_faces[0]).abs() < 1e-12);
        assert!((f1.centre[1] - f1.half_extents[1] - g.pad_faces[1]).abs() < 1e-12);
        // Robot output in the mesh's frame, named by its id: the generic hand of the sawyer
        // preset, whose prismatic joints are half the openings.
        let robot = g.robot.as_ref().expect("robot output");
        assert_eq!(robot.frame_id, pawn.id);
        assert_eq!(robot.hand_frame, "sawyer_hand");
        let pre = robot.pre_grasp_posture.as_ref().unwrap();
        assert_eq!(
            pre.joint_names,
            ["sawyer_finger_joint1", "sawyer_finger_joint2"]
        );
        assert_eq!(pre.positions, [g.opening / 2.0; 2]);
        let closed = robot.grasp_posture.as_ref().unwrap();
        assert!((2.0 * closed.positions[0] - (g.pad_faces[1] - g.pad_faces[0])).abs() < 1e-12);
        assert_eq!(robot.hand_pose.as_ref().unwrap().orientation.len(), 4);
        assert_eq!(
            robot.approach.as_ref().unwrap().direction,
            g.approach_direction
        );
        assert_eq!(robot.retreat.as_ref().unwrap().direction, [0.0, 0.0, 1.0]);
        assert_eq!(robot.grip_force, 35.0);
    }
    let summaries: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            Event::Summary(s) => Some(s),
            _ => None,
        })
        .collect();
    assert_eq!(summaries.len(), 1);
    assert!(matches!(events.last(), Some(Event::Summary(_))));
    let summary = summaries[0];
    assert_eq!(summary.grasps as usize, grasps.len());
    assert!(!summary.cancelled);
    assert_eq!(summary.reason, proto::EmptyReason::Unspecified as i32);
    // It names the mesh and the ranking metric (the default: lift probability); the pawn's
    // size suggests no other units.
    assert_eq!(summary.mesh_id, pawn.id);
    assert_eq!(summary.frame_id, pawn.id);
    assert_eq!(summary.metric, proto::Metric::LiftProbability as i32);
    assert!(summary.warnings.is_empty(), "{:?}", summary.warnings);
    let gripper = summary.gripper.as_ref().unwrap();
    assert_eq!(gripper.name, "sawyer");
    assert_eq!(gripper.max_opening, Some(0.075));
    assert_eq!(summary.stats.as_ref().unwrap().scored, 200);
    // The table the gripper was checked against: under the pawn (z = 0), z up.
    let plane = summary.support_plane.as_ref().unwrap();
    assert_eq!(plane.kind, proto::SupportPlaneKind::Custom as i32);
    assert_eq!(plane.normal, [0.0, 0.0, 1.0]);
    assert_eq!(plane.point[2], 0.0);

    // Deterministic for a seed.
    let again = plan_events(&fx.client, pawn_plan(&pawn.id, 200)).await;
    assert_eq!(grasps_of(&again), grasps);

    // A named frame; a bad robot setting is INVALID_ARGUMENT naming its field.
    let named = proto::PlanGraspsRequest {
        robot: Some(proto::RobotSettings {
            frame_id: Some("pawn_link".into()),
            ..Default::default()
        }),
        ..pawn_plan(&pawn.id, 50)
    };
    let events = plan_events(&fx.client, named).await;
    assert!(grasps_of(&events)
        .iter()
        .all(|g| g.robot.as_ref().unwrap().frame_id == "pawn_link"));
    let bad = proto::PlanGraspsRequest {
        robot: Some(proto::RobotSettings {
            retreat_direction: vec![0.0, 0.0],
            ..Default::default()
        }),
        ..pawn_plan(&pawn.id, 50)
    };
    let s = expect_code(
        fx.client.clone().plan_grasps(bad).await.map(|_| ()),
        Code::InvalidArgument,
    );
    assert_eq!(
        metadata(&s, "graspd-error-field"),
        "robot.retreat_direction"
    );
    fx.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dropping_a_plan_stream_cancels_the_planner() {
    let fx = Fixture::start().await;
    let pawn = fx.mesh_named("pawn.obj").await;
    // 20000 candidates, each scored with 5000 Monte Carlo samples: far more than the few
    // seconds allowed below (several seconds even without the samples).
    let mut req = pawn_plan(&pawn.id, 20_000);
    req.adaptive = Some(false);
    req.score = Some(proto::ScoreSettings {
        samples: Some(5000),
        ..Default::default()
    });
    let stats = &fx.running.service.telemetry().compute;
    let mut stream = fx
        .client
        .clone()
        .plan_grasps(req)
        .await
        .unwrap()
        .into_inner();
    let first = stream.message().await.unwrap().expect("a first event");
    assert!(matches!(first.event, Some(Event::Progress(_))), "{first:?}");
    assert!(stats.jobs_in_flight.get() >= 1);
    drop(stream);
    let t0 = Instant::now();
    while stats.jobs_in_flight.get() > 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(3),
            "the planner still runs {:?} after the stream was dropped",
            t0.elapsed()
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    fx.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_and_reflection() {
    use tonic_health::pb::health_check_response::ServingStatus;
    use tonic_health::pb::{health_client::HealthClient, HealthCheckRequest};
    let fx = Fixture::start().await;
    let channel = Channel::from_shared(format!("http://{}", fx.running.grpc_addr))
        .unwrap()
        .connect()
        .await
        .unwrap();

    let mut health = HealthClient::new(channel.clone());
    for service in ["graspd.v1.GraspPlanner", ""] {
        let t0 = Instant::now();
        loop {
            let req = HealthCheckRequest {
                service: service.into(),
            };
            let status = health.check(req).await.map(|r| r.into_inner().status);
            if status.as_ref().ok() == Some(&(ServingStatus::Serving as i32)) {
                break;
            }
            // Readiness reaches the health service through a task; give it a moment.
            assert!(
                t0.elapsed() < Duration::from_secs(5),
                "{service:?}: {status:?}"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }
    fx.running.service.set_ready(false);
    let t0 = Instant::now();
    loop {
        let req = HealthCheckRequest {
            service: "graspd.v1.GraspPlanner".into(),
        };
        let status = health.check(req).await.unwrap().into_inner().status;
        if status == ServingStatus::NotServing as i32 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(5));
        tokio::time::sleep(Duration::from_millis(10)).await;
    }

    {
        use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
        use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
        use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;
        use tonic_reflection::pb::v1::ServerReflectionRequest;
        let mut client = ServerReflectionClient::new(channel.clone());
        let reqs = [
            MessageRequest::ListServices(String::new()),
            MessageRequest::FileContainingSymbol("graspd.v1.GraspPlanner".into()),
        ]
        .map(|m| ServerReflectionRequest {
            host: String::new(),
            message_request: Some(m),
        });
        let mut responses = client
            .server_reflection_info(tokio_stream::iter(reqs))
            .await
            .unwrap()
            .into_inner();
        let r = responses.message().await.unwrap().unwrap();
        let Some(MessageResponse::ListServicesResponse(list)) = r.message_response else {
            panic!("{r:?}");
        };
        let names: Vec<_> = list.service.iter().map(|s| s.name.as_str()).collect();
        assert!(names.contains(&"graspd.v1.GraspPlanner"), "{names:?}");
        assert!(names.contains(&"grpc.health.v1.Health"), "{names:?}");
        let r = responses.message().await.unwrap().unwrap();
        let Some(MessageResponse::FileDescriptorResponse(files)) = r.message_response else {
            panic!("{r:?}");
        };
        assert!(!files.file_descriptor_proto.is_empty());
    }
    {
        use tonic_reflection::pb::v1alpha::server_reflection_client::ServerReflectionClient;
        use tonic_reflection::pb::v1alpha::server_reflection_request::MessageRequest;
        use tonic_reflection::pb::v1alpha::server_reflection_response::MessageResponse;
        use tonic_reflection::pb::v1alpha::ServerReflectionRequest;
        let mut client = ServerReflectionClient::new(channel);
        let req = ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::ListServices(String::new())),
        };
        let mut responses = client
            .server_reflection_info(tokio_stream::iter([req]))
            .await
            .unwrap()
            .into_inner();
        let r = responses.message().await.unwrap().unwrap();
        let Some(MessageResponse::ListServicesResponse(list)) = r.message_response else {
            panic!("{r:?}");
        };
        assert!(list
            .service
            .iter()
            .any(|s| s.name == "graspd.v1.GraspPlanner"));
    }
    fx.stop().await;
}

/// A codec that sends and receives the bytes as they are (for malformed messages).
#[derive(Clone, Default)]
struct RawBytes;

impl tonic::codec::Codec for RawBytes {
    type Encode = Vec<u8>;
    type Decode = Vec<u8>;
    type Encoder = RawBytes;
    type Decoder = RawBytes;
    fn encoder(&mut self) -> RawBytes {
        RawBytes
    }
    fn decoder(&mut self) -> RawBytes {
        RawBytes
    }
}

impl tonic::codec::Encoder for RawBytes {
    type Item = Vec<u8>;
    type Error = Status;
    fn encode(
        &mut self,
        item: Vec<u8>,
        dst: &mut tonic::codec::EncodeBuf<'_>,
    ) -> Result<(), Status> {
        use bytes::BufMut;
        dst.put_slice(&item);
        Ok(())
    }
}

impl tonic::codec::Decoder for RawBytes {
    type Item = Vec<u8>;
    type Error = Status;
    fn decode(&mut self, src: &mut tonic::codec::DecodeBuf<'_>) -> Result<Option<Vec<u8>>, Status> {
        use bytes::Buf;
        Ok(Some(src.copy_to_bytes(src.remaining()).to_vec()))
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_and_oversized_messages_get_client_error_codes() {
    let fx = Fixture::start().await;
    let channel = Channel::from_shared(format!("http://{}", fx.running.grpc_addr))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let call = |method: &'static str, body: Vec<u8>| {
        let mut grpc = tonic::client::Grpc::new(channel.clone());
        async move {
            grpc.ready().await.unwrap();
            let path = axum::http::uri::PathAndQuery::from_static(method);
            grpc.unary(tonic::Request::new(body), path, RawBytes).await
        }
    };
    // Field 1 (a string) claiming 0x7f... bytes that are not there: not a GetMeshRequest.
    let s = expect_code(
        call("/graspd.v1.GraspPlanner/GetMesh", vec![0x0a, 0xff, 0xff]).await,
        Code::InvalidArgument,
    );
    assert!(s.message().contains("GetMeshRequest"), "{s:?}");
    // Over the raw HTTP/2 bytes too: tonic's own answer was INTERNAL.
    assert!(!s.message().contains("internal"), "{s:?}");
    // The same on a server-streaming method.
    let mut grpc = tonic::client::Grpc::new(channel.clone());
    grpc.ready().await.unwrap();
    let r = grpc
        .server_streaming(
            tonic::Request::new(vec![0x0a, 0xff, 0xff]),
            axum::http::uri::PathAndQuery::from_static("/graspd.v1.GraspPlanner/ScoreGrasps"),
            RawBytes,
        )
        .await;
    let s = expect_code(r.map(|_| ()), Code::InvalidArgument);
    assert!(s.message().contains("ScoreGraspsRequest"), "{s:?}");
    // Over the 4 MiB message limit: RESOURCE_EXHAUSTED with both sizes.
    let big = proto::GetMeshRequest {
        mesh_id: "x".repeat(5 << 20),
    };
    let s = expect_code(
        fx.client.clone().get_mesh(big).await,
        Code::ResourceExhausted,
    );
    // (5 MiB of id and the field's framing.)
    assert!(
        s.message().contains("is 5242885 bytes") && s.message().contains("limit of 4194304"),
        "{s:?}"
    );
    assert_eq!(metadata(&s, "graspd-error-kind"), "message_too_large");
    // An upload chunk over the limit: the same code, and nothing stored.
    let before = fx.all_meshes().await.len();
    let s = expect_code(
        upload_raw(
            &fx.client,
            vec![header("big.obj"), chunk(&vec![b' '; 5 << 20])],
        )
        .await,
        Code::ResourceExhausted,
    );
    assert!(s.message().contains("4194304"), "{s:?}");
    assert_eq!(metadata(&s, "graspd-error-kind"), "message_too_large");
    assert_eq!(fx.all_meshes().await.len(), before);
    // Well-formed requests still work.
    assert!(!fx.all_meshes().await.is_empty());
    fx.stop().await;
}
