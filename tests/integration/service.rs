//! The service layer without a transport: store durability and scanning, content addresses,
//! single-flight parsing, streamed scores and plans, cancellation.

use futures::StreamExt;
use graspd::service::{
    LocalStore, MeshId, PlanCall, PlanStreamEvent, RequestContext, ScoreRequest, Service,
    ServiceConfig, ServiceError, UploadMeta,
};
use graspd_core::grasp::GraspSpec;
use graspd_core::mesh::{write_obj, MeshFormat, Units};
use graspd_core::planner::PlanRequest;
use graspd_core::score::{Metric, ScoreSettings};
use graspd_core::shapes;
use nalgebra::Vector3;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// No deadline of its own (the service's default applies).
fn ctx() -> &'static RequestContext {
    static CTX: std::sync::OnceLock<RequestContext> = std::sync::OnceLock::new();
    CTX.get_or_init(RequestContext::default)
}

fn service(dir: &std::path::Path) -> Service {
    let store = Arc::new(LocalStore::open(dir).unwrap());
    Service::new(
        ServiceConfig {
            compute_threads: 2,
            ..ServiceConfig::default()
        },
        store,
    )
    .unwrap()
}

fn box_obj() -> Vec<u8> {
    let mut out = Vec::new();
    write_obj(
        &shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 4),
        &mut out,
    )
    .unwrap();
    out
}

fn pawn_obj() -> Vec<u8> {
    let mut out = Vec::new();
    write_obj(&shapes::pawn(), &mut out).unwrap();
    out
}

fn meta(name: &str) -> UploadMeta {
    UploadMeta {
        name: Some(name.into()),
        ..UploadMeta::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ids_are_content_addresses_of_bytes_and_options() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let a = s
        .upload_bytes(meta("a.obj"), box_obj(), ctx())
        .await
        .unwrap();
    let b = s
        .upload_bytes(meta("other-name.obj"), box_obj(), ctx())
        .await
        .unwrap();
    assert_eq!(a.id, b.id, "same bytes and options, same id");
    assert_eq!(b.name, "a.obj", "the first upload's record is kept");
    let explicit = s
        .upload_bytes(
            UploadMeta {
                format: Some(MeshFormat::Obj),
                ..meta("a.obj")
            },
            box_obj(),
            ctx(),
        )
        .await
        .unwrap();
    assert_eq!(explicit.id, a.id, "auto-detected and explicit format agree");
    let mm = s
        .upload_bytes(
            UploadMeta {
                units: Units::Mm,
                ..meta("a.obj")
            },
            box_obj(),
            ctx(),
        )
        .await
        .unwrap();
    assert_ne!(mm.id, a.id, "units are part of the address");
    let ext = |i: &graspd::service::MeshInfo| i.report.bounding_box.extents()[0];
    assert!((ext(&a) / ext(&mm) - 1000.0).abs() < 1e-6);
    assert_eq!(s.store().usage().await.unwrap().0, 2);
    // A second service on another directory gives the same id for the same upload.
    let dir2 = tempfile::tempdir().unwrap();
    let other = service(dir2.path());
    assert_eq!(
        other
            .upload_bytes(meta("x"), box_obj(), ctx())
            .await
            .unwrap()
            .id,
        a.id
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_uploads_are_refused_and_store_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let good = s
        .upload_bytes(meta("box.obj"), box_obj(), ctx())
        .await
        .unwrap();
    for (name, bytes, kind) in [
        ("empty.obj", Vec::new(), "invalid_mesh"),
        (
            "garbage.stl",
            b"\x00\x01 definitely not a mesh".to_vec(),
            "invalid_mesh",
        ),
        (
            "bad-index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(),
            "invalid_mesh",
        ),
    ] {
        let e = s.upload_bytes(meta(name), bytes, ctx()).await.unwrap_err();
        assert_eq!(e.kind().name(), kind, "{name}: {e}");
    }
    let e = UploadMeta::parse(Some("x".into()), Some("step"), None).unwrap_err();
    assert_eq!(e.field(), Some("format"), "{e}");
    assert_eq!(s.store().usage().await.unwrap().0, 1);
    assert_eq!(s.get_mesh(&good.id).await.unwrap(), good);
    let staging: Vec<_> = std::fs::read_dir(dir.path().join("staging"))
        .unwrap()
        .collect();
    assert!(staging.is_empty(), "failed uploads leave no staging files");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn size_cap_is_enforced_while_streaming() {
    let dir = tempfile::tempdir().unwrap();
    let store = Arc::new(LocalStore::open(dir.path()).unwrap());
    let mut config = ServiceConfig::default();
    config.mesh_limits.max_bytes = 10_000;
    let s = Service::new(config, store).unwrap();
    // An endless body: refused after the cap, never read to its end.
    let chunks = futures::stream::repeat_with(|| Ok(bytes::Bytes::from(vec![b'#'; 1000])));
    let e = s
        .upload_mesh(meta("big.obj"), chunks, ctx())
        .await
        .unwrap_err();
    match e {
        ServiceError::TooLarge { limit, max, .. } => {
            assert_eq!(limit, "max_mesh_bytes");
            assert_eq!(max, 10_000);
        }
        other => panic!("expected TooLarge, got {other}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn restart_scans_without_parsing_and_keeps_every_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = {
        let s = service(dir.path());
        let a = s
            .upload_bytes(meta("box.obj"), box_obj(), ctx())
            .await
            .unwrap();
        let b = s
            .upload_bytes(meta("pawn.obj"), pawn_obj(), ctx())
            .await
            .unwrap();
        (a, b)
    };
    // Debris of a killed upload: a staging file and mesh bytes without a record.
    std::fs::write(dir.path().join("staging/upload-1-2-3.tmp"), b"partial").unwrap();
    std::fs::write(
        dir.path()
            .join("meshes/0123456789abcdef0123456789abcdef.mesh"),
        b"uncommitted",
    )
    .unwrap();
    let s = service(dir.path());
    assert_eq!(s.parses(), 0);
    let page = s.list_meshes(&Default::default()).await.unwrap();
    let mut ids: Vec<_> = page.meshes.iter().map(|m| m.id.clone()).collect();
    let mut want = vec![a.id.clone(), b.id.clone()];
    ids.sort();
    want.sort();
    assert_eq!(ids, want);
    assert_eq!(s.parses(), 0, "listing reads records, not meshes");
    assert!(!dir
        .path()
        .join("meshes/0123456789abcdef0123456789abcdef.mesh")
        .exists());
    assert_eq!(
        std::fs::read_dir(dir.path().join("staging"))
            .unwrap()
            .count(),
        0
    );
    // Parsed on first use, once, however many requests arrive together.
    let calls = (0..8).map(|_| {
        let s = s.clone();
        let id = b.id.clone();
        tokio::spawn(async move { s.mesh(&id, ctx()).await.map(|m| m.triangles().len()) })
    });
    let counts: Vec<_> = futures::future::join_all(calls).await;
    for c in counts {
        assert_eq!(c.unwrap().unwrap(), b.report.triangles);
    }
    assert_eq!(
        s.parses(),
        1,
        "eight concurrent requests parse the mesh once"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn paging_walks_every_mesh_once_in_id_order() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let mut want = Vec::new();
    for n in 1..=5 {
        let raw = shapes::box_mesh_subdivided(Vector3::new(0.01 * n as f64, 0.04, 0.06), 1);
        let mut bytes = Vec::new();
        write_obj(&raw, &mut bytes).unwrap();
        want.push(
            s.upload_bytes(meta("b.obj"), bytes, ctx())
                .await
                .unwrap()
                .id,
        );
    }
    want.sort();
    let mut seen = Vec::new();
    let mut token = None;
    loop {
        let page = s
            .list_meshes(&graspd::service::ListMeshesRequest {
                page_size: Some(2),
                page_token: token.clone(),
                name: None,
            })
            .await
            .unwrap();
        seen.extend(page.meshes.into_iter().map(|m| m.id));
        if page.next_page_token.is_empty() {
            break;
        }
        token = Some(page.next_page_token);
    }
    assert_eq!(seen, want);
    let e = s
        .list_meshes(&graspd::service::ListMeshesRequest {
            page_size: Some(0),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(e.field(), Some("page_size"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn score_stream_yields_each_index_once_with_the_core_values() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let info = s
        .upload_bytes(meta("box.obj"), box_obj(), ctx())
        .await
        .unwrap();
    let bb = info.report.bounding_box;
    let mut grasps = Vec::new();
    for i in 0..20 {
        let z = bb.min[2] + (bb.max[2] - bb.min[2]) * (0.2 + 0.03 * i as f64);
        grasps.push(GraspSpec {
            contacts: Some(vec![[bb.min[0], 0.0, z], [bb.max[0], 0.0, z]]),
            ..GraspSpec::default()
        });
    }
    grasps.push(GraspSpec::default()); // neither contacts nor pose: an item error
    let settings = ScoreSettings {
        metrics: vec![Metric::ForceClosure, Metric::GravityResistance],
        ..ScoreSettings::default()
    };
    let items: Vec<_> = s
        .score(
            ScoreRequest {
                mesh_id: Some(info.id.clone()),
                grasps: grasps.clone(),
                settings: settings.clone(),
            },
            ctx(),
        )
        .await
        .unwrap()
        .map(Result::unwrap)
        .collect()
        .await;
    assert_eq!(items.len(), 21);
    let mut seen: Vec<_> = items.iter().map(|i| i.index).collect();
    seen.sort();
    assert_eq!(seen, (0..21).collect::<Vec<_>>());
    let mesh = s.mesh(&info.id, ctx()).await.unwrap();
    for it in &items {
        if it.index == 20 {
            let e = it.error.as_ref().expect("item error");
            assert_eq!(e.field, "grasps[20]");
            continue;
        }
        let got = it.score.as_ref().unwrap();
        let want =
            graspd_core::score::score_spec(&mesh, &grasps[it.index], it.index, &settings).unwrap();
        assert_eq!(got.force_closure, Some(true));
        assert_eq!(got.gravity_resistance, want.gravity_resistance);
    }
    let e = s
        .score(
            ScoreRequest {
                mesh_id: Some(info.id),
                grasps,
                settings: ScoreSettings {
                    mu: -1.0,
                    ..settings
                },
            },
            ctx(),
        )
        .await
        .err()
        .unwrap();
    assert_eq!(e.kind().name(), "invalid_argument", "{e}");
    assert!(e.field().unwrap().starts_with("settings."), "{e}");
}

fn pawn_plan(candidates: usize) -> PlanRequest {
    let mut r = PlanRequest {
        candidates,
        ..PlanRequest::default()
    };
    r.score.samples = 100;
    r
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_stream_is_progress_then_ranked_grasps_then_one_summary() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let info = s
        .upload_bytes(meta("pawn.obj"), pawn_obj(), ctx())
        .await
        .unwrap();
    let run = || async {
        s.plan(
            PlanCall {
                mesh_id: info.id.clone(),
                request: pawn_plan(200),
            },
            ctx(),
        )
        .await
        .unwrap()
        .map(Result::unwrap)
        .collect::<Vec<_>>()
        .await
    };
    let events = run().await;
    let last = events.last().unwrap();
    let PlanStreamEvent::Summary(summary) = last else {
        panic!("last event is not the summary: {last:?}")
    };
    let grasps: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            PlanStreamEvent::Grasp(g) => Some(g.as_ref().clone()),
            _ => None,
        })
        .collect();
    assert!(!grasps.is_empty());
    assert_eq!(summary.grasps, grasps.len());
    assert_eq!(
        grasps.iter().map(|g| g.rank).collect::<Vec<_>>(),
        (1..=grasps.len()).collect::<Vec<_>>()
    );
    assert!(matches!(events[0], PlanStreamEvent::Progress { .. }));
    assert_eq!(
        events
            .iter()
            .filter(|e| matches!(e, PlanStreamEvent::Summary(_)))
            .count(),
        1
    );
    let again = run().await;
    let grasps2: Vec<_> = again
        .iter()
        .filter_map(|e| match e {
            PlanStreamEvent::Grasp(g) => Some(g.as_ref().clone()),
            _ => None,
        })
        .map(|g| (g.contacts, g.tip_pose, g.score))
        .collect();
    assert_eq!(
        grasps
            .iter()
            .map(|g| (g.contacts, g.tip_pose, g.score))
            .collect::<Vec<_>>(),
        grasps2,
        "same seed, same plan"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dropping_a_plan_stream_frees_the_pool() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let info = s
        .upload_bytes(meta("pawn.obj"), pawn_obj(), ctx())
        .await
        .unwrap();
    let mut req = pawn_plan(50_000);
    req.score.samples = 1000;
    req.adaptive = false;
    let mut stream = s
        .plan(
            PlanCall {
                mesh_id: info.id,
                request: req,
            },
            ctx(),
        )
        .await
        .unwrap();
    let first = stream.next().await;
    assert!(matches!(first, Some(Ok(PlanStreamEvent::Progress { .. }))));
    assert_eq!(s.telemetry().compute.jobs_in_flight.get(), 1);
    drop(stream);
    let t0 = Instant::now();
    while s.telemetry().compute.jobs_in_flight.get() != 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the cancelled plan still holds the pool"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_score_past_its_deadline_stops_the_grasps_it_is_scoring() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let info = s
        .upload_bytes(meta("box.obj"), box_obj(), ctx())
        .await
        .unwrap();
    let bb = info.report.bounding_box;
    let z = (bb.min[2] + bb.max[2]) / 2.0;
    // Two grasps whose lift probability at a million samples each takes seconds of both
    // threads; the request gives up after 300 ms.
    let grasps = vec![
        GraspSpec {
            contacts: Some(vec![[bb.min[0], 0.0, z], [bb.max[0], 0.0, z]]),
            ..GraspSpec::default()
        };
        2
    ];
    let mut settings = ScoreSettings {
        metrics: vec![Metric::LiftProbability],
        ..ScoreSettings::default()
    };
    settings.lift.samples = graspd_core::score::MAX_SAMPLES;
    let deadline = RequestContext::with_timeout(Duration::from_millis(300));
    let t0 = Instant::now();
    let items: Vec<_> = s
        .score(
            ScoreRequest {
                mesh_id: Some(info.id),
                grasps,
                settings,
            },
            &deadline,
        )
        .await
        .unwrap()
        .collect()
        .await;
    let e = items.last().unwrap().as_ref().unwrap_err();
    assert_eq!(e.kind().name(), "deadline_exceeded", "{e}");
    // The grasps being scored stop too: the pool is free soon after the answer.
    while s.telemetry().compute.jobs_in_flight.get() != 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(3),
            "the grasps of the expired score still hold the pool"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Unmounts a test's tmpfs when dropped.
struct Unmount(std::path::PathBuf);

impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_refuses_uploads_with_insufficient_storage_and_leaves_nothing_behind() {
    // The store on a 256 KiB tmpfs (issue: hardening, item 5).
    if rustix::process::geteuid().as_raw() != 0 {
        eprintln!("skipped: mounting a small tmpfs needs root");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs"])
        .arg(dir.path())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tmpfs here");
        return;
    }
    let _unmount = Unmount(dir.path().to_path_buf());
    let s = service(dir.path());
    let leftovers = || {
        let names = |d: &str| -> Vec<String> {
            std::fs::read_dir(dir.path().join(d))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        };
        let meshes = names("meshes");
        let staging = names("staging");
        let bytes = meshes.iter().filter(|n| n.ends_with(".mesh")).count();
        let records = meshes.iter().filter(|n| n.ends_with(".json")).count();
        let other = meshes.len() - bytes - records;
        (bytes, records, other, staging.len())
    };
    // Distinct meshes, large ones until the disk is full, then smaller ones (which may fit
    // the staging write and not the record, or nothing at all).
    let (mut stored, mut full) = (Vec::new(), 0);
    for (k, n) in (0..60).map(|k| (k, if k < 30 { 12 } else { 1 + (k % 3) })) {
        let mut raw = shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), n);
        for p in &mut raw.vertices {
            p.x += 0.001 * k as f64;
        }
        let mut bytes = Vec::new();
        write_obj(&raw, &mut bytes).unwrap();
        match s.upload_bytes(meta("full.obj"), bytes, ctx()).await {
            Ok(info) => stored.push(info.id),
            Err(e) => {
                assert_eq!(e.kind().name(), "insufficient_storage", "{e}");
                assert!(e.to_string().contains("bytes free"), "{e}");
                full += 1;
            }
        }
        // Every stored mesh is whole (bytes and record), nothing else is left.
        let (bytes, records, other, staging) = leftovers();
        assert_eq!(
            (bytes, records, other, staging),
            (stored.len(), stored.len(), 0, 0)
        );
    }
    assert!(
        full > 0 && !stored.is_empty(),
        "{full} refused, {} stored",
        stored.len()
    );
    for id in &stored {
        assert!(s.mesh(id, ctx()).await.is_ok(), "{id}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_and_malformed_ids() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let unknown: MeshId = "0123456789abcdef0123456789abcdef".parse().unwrap();
    let e = s.get_mesh(&unknown).await.unwrap_err();
    assert_eq!(e.kind().name(), "not_found");
    let e = ServiceError::from("../etc/passwd".parse::<MeshId>().unwrap_err());
    assert_eq!(e.field(), Some("mesh_id"));
    let e = s.delete_mesh(&unknown).await.unwrap_err();
    assert_eq!(e.kind().name(), "not_found");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn delete_removes_record_bytes_and_cache_entry() {
    let dir = tempfile::tempdir().unwrap();
    let s = service(dir.path());
    let info = s
        .upload_bytes(meta("box.obj"), box_obj(), ctx())
        .await
        .unwrap();
    s.delete_mesh(&info.id).await.unwrap();
    assert_eq!(
        s.get_mesh(&info.id).await.unwrap_err().kind().name(),
        "not_found"
    );
    assert_eq!(
        s.mesh(&info.id, ctx()).await.unwrap_err().kind().name(),
        "not_found"
    );
    assert_eq!(
        std::fs::read_dir(dir.path().join("meshes"))
            .unwrap()
            .count(),
        0
    );
    // Re-uploading brings it back under the same id.
    assert_eq!(
        s.upload_bytes(meta("box.obj"), box_obj(), ctx())
            .await
            .unwrap()
            .id,
        info.id
    );
}
