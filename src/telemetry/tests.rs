//! The exposition against known values, and against a real service driven through the
//! REST router and the tower layer: every family of the README's "Metrics" table, with its
//! type and labels, and counters that move with the events, not with the scrapes.

use super::scrape::Scraped;
use super::*;
use crate::middleware::{auth::ApiKeys, ErrorRenderers, Ops, OpsLayer, Transport};
use crate::service::{LocalStore, RequestContext, ServiceConfig, ServiceError, UploadMeta};
use axum::body::Body;
use axum::http::{Request, StatusCode};
use std::collections::BTreeSet;
use tower::ServiceExt;

/// A telemetry whose families hold the values of the old hand-written snapshot.
fn known() -> Telemetry {
    let t = Telemetry::new();
    t.cache.hits.inc_by(5);
    t.cache.misses.inc_by(2);
    t.service.parses.inc();
    t.service.deadline_exceeded.inc_by(3);
    t.service.ready.set(1);
    t.compute.job_done(Op::Score, 0.125, false);
    t.compute.job_done(Op::Parse, 0.125, false);
    t.compute.jobs.inc_by(15);
    t.compute.admitted.set(1);
    t.compute.running.set(1);
    t.compute.rejected.inc_by(4);
    t.compute.threads.set(2);
    t
}

fn encoded(t: &Telemetry, store: Option<(u64, u64)>, format: Format) -> String {
    *t.exposition.scraped.lock().unwrap() = Some(Scraped {
        store,
        cache_entries: 2,
        cache_bytes: 999,
    });
    t.encode(format).unwrap()
}

#[test]
fn prometheus_text() {
    let text = encoded(&known(), Some((3, 1234)), Format::Prometheus);
    for line in [
        "graspd_meshes_stored 3",
        "graspd_mesh_bytes_stored 1234",
        "graspd_cache_hits_total 5",
        "graspd_cache_misses_total 2",
        "graspd_cache_entries 2",
        "graspd_cache_bytes 999",
        "graspd_mesh_parses_total 1",
        "graspd_compute_jobs_in_flight 0",
        "graspd_compute_jobs_total 17",
        "graspd_compute_busy_seconds_total 0.25",
        "graspd_compute_threads 2",
        "graspd_compute_admitted 1",
        "graspd_compute_running 1",
        "graspd_compute_rejected_total 4",
        "graspd_deadline_exceeded_total 3",
        "graspd_compute_op_seconds_total{op=\"score\"} 0.125",
        "graspd_compute_op_seconds_total{op=\"plan\"} 0.0",
        "graspd_compute_op_seconds_total{op=\"parse\"} 0.125",
        "graspd_ready 1",
        "# TYPE graspd_cache_hits_total counter",
        "# TYPE graspd_ready gauge",
        "# HELP graspd_compute_jobs_total Compute jobs finished.",
        "# HELP graspd_store_up Whether the mesh store answered (1) or not (0).",
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "{line:?} missing in\n{text}"
        );
    }
    assert!(!text.contains("# EOF"));
}

#[test]
fn openmetrics_text_and_a_failed_store() {
    let text = encoded(&known(), None, Format::OpenMetrics);
    assert!(text.contains("graspd_store_up 0"));
    assert!(!text.contains("graspd_meshes_stored"));
    assert!(text.contains("# TYPE graspd_cache_hits counter"));
    assert!(text.trim_end().ends_with("# EOF"));
    assert_eq!(
        Format::from_accept(Some("application/openmetrics-text;version=1.0.0")),
        Format::OpenMetrics
    );
    assert_eq!(Format::from_accept(Some("text/plain")), Format::Prometheus);
    assert_eq!(Format::from_accept(None), Format::Prometheus);
}

/// One sample line: series name, labels, value.
#[derive(Debug, Clone, PartialEq)]
struct Sample {
    name: String,
    labels: Vec<(String, String)>,
    value: f64,
}

/// The samples of a text exposition (comments skipped); panics on a line that is neither.
fn samples(text: &str) -> Vec<Sample> {
    let mut out = Vec::new();
    for line in text.lines() {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let name_end = line.find(['{', ' ']).unwrap_or_else(|| panic!("{line:?}"));
        let name = line[..name_end].to_string();
        let mut rest = &line[name_end..];
        let mut labels = Vec::new();
        if let Some(r) = rest.strip_prefix('{') {
            rest = r;
            loop {
                if let Some(r) = rest.strip_prefix('}') {
                    rest = r;
                    break;
                }
                let (key, r) = rest.split_once("=\"").unwrap_or_else(|| panic!("{line:?}"));
                let mut value = String::new();
                let mut chars = r.char_indices();
                let end = loop {
                    match chars.next() {
                        Some((_, '\\')) => value.push(chars.next().unwrap().1),
                        Some((i, '"')) => break i,
                        Some((_, c)) => value.push(c),
                        None => panic!("unterminated label in {line:?}"),
                    }
                };
                labels.push((key.to_string(), value));
                rest = &r[end + 1..];
                rest = rest.strip_prefix(',').unwrap_or(rest);
            }
        }
        let value = rest.trim();
        let value = match value {
            "+Inf" => f64::INFINITY,
            v => v
                .parse()
                .unwrap_or_else(|_| panic!("bad value in {line:?}")),
        };
        out.push(Sample {
            name,
            labels,
            value,
        });
    }
    out
}

/// The value of the series `name{labels}` (labels in any order), if present.
fn value(samples: &[Sample], name: &str, labels: &[(&str, &str)]) -> Option<f64> {
    let want: BTreeSet<(&str, &str)> = labels.iter().copied().collect();
    samples
        .iter()
        .find(|s| {
            s.name == name
                && s.labels
                    .iter()
                    .map(|(k, v)| (k.as_str(), v.as_str()))
                    .collect::<BTreeSet<_>>()
                    == want
        })
        .map(|s| s.value)
}

/// One row of the README's "Metrics" table.
#[derive(Debug)]
struct Row {
    names: Vec<String>,
    kind: String,
    labels: BTreeSet<String>,
}

/// The backticked words of `cell`, outside parentheses.
fn backticked(cell: &str) -> Vec<String> {
    let mut depth = 0;
    let mut outside = String::new();
    for c in cell.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            c if depth == 0 => outside.push(c),
            _ => {}
        }
    }
    outside
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The rows of the table after `**Metrics.**` in README.md.
fn readme_table() -> Vec<Row> {
    let readme = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"));
    let section = &readme[readme.find("**Metrics.**").expect("the Metrics paragraph")..];
    let rows: Vec<Row> = section
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            Row {
                names: backticked(cells[1]),
                kind: cells[2].to_string(),
                labels: backticked(cells[3]).into_iter().collect(),
            }
        })
        .collect();
    assert!(rows.len() >= 15, "{rows:?}");
    rows
}

/// Every family of the README's table is in `text` with its type and exactly its labels.
fn check_readme_families(text: &str, format: Format) {
    let samples = samples(text);
    for row in readme_table() {
        for name in &row.names {
            let family = match (format, row.kind.as_str()) {
                (Format::OpenMetrics, "counter") => name.strip_suffix("_total").unwrap(),
                _ => name,
            };
            let type_line = format!("# TYPE {family} {}", row.kind);
            assert!(
                text.lines().any(|l| l == type_line),
                "{type_line:?} missing in\n{text}"
            );
            let series = match row.kind.as_str() {
                "histogram" => format!("{name}_count"),
                _ => name.clone(),
            };
            let of_family: Vec<&Sample> = samples.iter().filter(|s| s.name == series).collect();
            assert!(!of_family.is_empty(), "no {series} samples in\n{text}");
            for s in of_family {
                let labels: BTreeSet<String> = s.labels.iter().map(|(k, _)| k.clone()).collect();
                assert_eq!(labels, row.labels, "labels of {s:?}");
            }
        }
    }
}

/// The response's body, read to its end (the tower layer records the request then).
async fn body(res: axum::response::Response) -> (StatusCode, String) {
    let status = res.status();
    let bytes = axum::body::to_bytes(res.into_body(), usize::MAX)
        .await
        .unwrap();
    (status, String::from_utf8(bytes.to_vec()).unwrap())
}

/// Waits (bounded) until no compute job is queued or running.
async fn idle(t: &Telemetry) {
    for _ in 0..500 {
        if t.compute.jobs_in_flight.get() == 0 {
            return;
        }
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    panic!("the compute pool does not drain");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn counters_move_with_events_and_every_family_is_exposed() {
    let dir = tempfile::tempdir().unwrap();
    let store = Arc::new(LocalStore::open(dir.path()).unwrap());
    let service = Service::new(
        ServiceConfig {
            compute_threads: 1,
            max_queue: 0,
            ..ServiceConfig::default()
        },
        store,
    )
    .unwrap();
    service.set_ready(true);
    let t = service.telemetry().clone();
    let ops = Ops {
        requests: t.requests.clone(),
        keys: ApiKeys::default(),
        drain: Default::default(),
        errors: ErrorRenderers {
            http: crate::rest::problem::render,
            grpc: crate::grpc::status::render,
        },
    };
    let app = crate::rest::router(service.clone()).layer(OpsLayer::new(ops, Transport::Http));
    let scrape = || async { t.render(&service, Format::Prometheus).await.unwrap() };

    // Nothing happened: scraping moves nothing.
    let first = scrape().await;
    assert_eq!(scrape().await, first);
    let s = samples(&first);
    for (name, v) in [
        ("graspd_compute_jobs_total", 0.0),
        ("graspd_cache_hits_total", 0.0),
        ("graspd_cache_misses_total", 0.0),
        ("graspd_compute_threads", 1.0),
        ("graspd_ready", 1.0),
        ("graspd_store_up", 1.0),
        ("graspd_meshes_stored", 0.0),
    ] {
        assert_eq!(value(&s, name, &[]), Some(v), "{name} in\n{first}");
    }
    assert!(!first.contains("graspd_requests_total"), "{first}");

    // An upload (a format-detection job and a parse job: the upload names no format), then a
    // score of one grasp (a cache hit and a score job).
    let box_obj = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/meshes/box.obj")).unwrap();
    let size = box_obj.len() as f64;
    let (status, info) = body(
        app.clone()
            .oneshot(
                Request::post("/v1/meshes?name=box.obj")
                    .body(Body::from(box_obj))
                    .unwrap(),
            )
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{info}");
    let info: serde_json::Value = serde_json::from_str(&info).unwrap();
    let id = info["id"].as_str().unwrap().to_string();
    let score = || {
        Request::post(format!("/v1/meshes/{id}/score"))
            .header("content-type", "application/json")
            .body(Body::from(
                r#"{"grasps":[{"contacts":[[-0.025,0,0.03],[0.025,0,0.03]]}],"settings":{"metrics":["force_closure"]}}"#,
            ))
            .unwrap()
    };
    let (status, scored) = body(app.clone().oneshot(score()).await.unwrap()).await;
    assert_eq!(status, StatusCode::OK, "{scored}");

    // A cache miss: the mesh is parsed again from the store (a fourth job).
    let mesh_id = id.parse().unwrap();
    service.cache().remove(&mesh_id).await;
    service
        .mesh(&mesh_id, &RequestContext::default())
        .await
        .unwrap();

    // A rejection: the one admission ticket (1 thread + max_queue 0) is held.
    let ticket = service.admit().unwrap();
    assert_eq!(t.compute.admitted.get(), 1);
    let (status, refused) = body(app.clone().oneshot(score()).await.unwrap()).await;
    assert_eq!(status, StatusCode::TOO_MANY_REQUESTS, "{refused}");
    drop(ticket);
    assert_eq!(t.compute.admitted.get(), 0);
    idle(&t).await;

    let text = scrape().await;
    assert_eq!(scrape().await, text, "a scrape moves no counter");
    let s = samples(&text);
    let http = |route: &'static str, status: &'static str| {
        vec![("transport", "http"), ("route", route), ("status", status)]
    };
    let score_route = "/v1/meshes/{id}/score";
    for (name, labels, v) in [
        ("graspd_compute_jobs_total", vec![], 4.0),
        ("graspd_compute_jobs_panicked_total", vec![], 0.0),
        ("graspd_compute_jobs_in_flight", vec![], 0.0),
        ("graspd_compute_queued", vec![], 0.0),
        ("graspd_compute_running", vec![], 0.0),
        ("graspd_compute_admitted", vec![], 0.0),
        ("graspd_compute_rejected_total", vec![], 1.0),
        ("graspd_cache_hits_total", vec![], 1.0),
        ("graspd_cache_misses_total", vec![], 1.0),
        ("graspd_mesh_parses_total", vec![], 1.0),
        ("graspd_deadline_exceeded_total", vec![], 0.0),
        ("graspd_cache_entries", vec![], 1.0),
        ("graspd_meshes_stored", vec![], 1.0),
        ("graspd_mesh_bytes_stored", vec![], size),
        ("graspd_compute_op_seconds_total", vec![("op", "plan")], 0.0),
        ("graspd_requests_total", http("/v1/meshes", "200"), 1.0),
        ("graspd_requests_total", http(score_route, "200"), 1.0),
        ("graspd_requests_total", http(score_route, "429"), 1.0),
        (
            "graspd_request_duration_seconds_count",
            vec![("transport", "http"), ("route", score_route)],
            2.0,
        ),
    ] {
        assert_eq!(
            value(&s, name, &labels),
            Some(v),
            "{name}{labels:?} in\n{text}"
        );
    }
    let op = |o: &str| value(&s, "graspd_compute_op_seconds_total", &[("op", o)]).unwrap();
    let busy = value(&s, "graspd_compute_busy_seconds_total", &[]).unwrap();
    assert!(op("score") > 0.0 && op("parse") > 0.0, "{text}");
    assert!((busy - (op("score") + op("parse"))).abs() < 1e-9, "{text}");
    assert!(value(&s, "graspd_cache_bytes", &[]).unwrap() > 0.0);
    check_readme_families(&text, Format::Prometheus);

    // A deadline: an upload whose format detection waits behind a job that holds the only
    // thread; the detection, dropped before it started, is skipped (not counted as a job):
    // one more job, the blocker.
    let (release, blocked) = std::sync::mpsc::channel::<()>();
    let blocker = tokio::spawn({
        let pool = service.pool().clone();
        async move { pool.run(Op::Plan, move || blocked.recv()).await }
    });
    while t.compute.running.get() == 0 {
        tokio::task::yield_now().await;
    }
    let sphere = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/meshes/sphere.off")).unwrap();
    let meta = UploadMeta {
        name: Some("sphere.off".into()),
        ..UploadMeta::default()
    };
    let ctx = RequestContext::with_timeout(std::time::Duration::from_millis(50));
    let e = service.upload_bytes(meta, sphere, &ctx).await.unwrap_err();
    assert!(matches!(e, ServiceError::DeadlineExceeded { .. }), "{e}");
    release.send(()).unwrap();
    blocker.await.unwrap().unwrap().unwrap();
    idle(&t).await;
    let s = samples(&scrape().await);
    for (name, labels, v) in [
        ("graspd_deadline_exceeded_total", vec![], 1.0),
        ("graspd_compute_jobs_total", vec![], 5.0),
        ("graspd_meshes_stored", vec![], 1.0),
    ] {
        assert_eq!(value(&s, name, &labels), Some(v), "{name}{labels:?}");
    }
    assert!(value(&s, "graspd_compute_op_seconds_total", &[("op", "plan")]).unwrap() >= 0.05);

    // The same through the route, in both formats (the route's own request is counted
    // when its body has ended).
    let metrics = |accept: &'static str| {
        Request::get("/metrics")
            .header("accept", accept)
            .body(Body::empty())
            .unwrap()
    };
    let (status, om) = body(
        app.clone()
            .oneshot(metrics("application/openmetrics-text; version=1.0.0"))
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    assert!(om.trim_end().ends_with("# EOF"));
    check_readme_families(&om, Format::OpenMetrics);
    let (status, text) = body(app.clone().oneshot(metrics("text/plain")).await.unwrap()).await;
    assert_eq!(status, StatusCode::OK);
    check_readme_families(&text, Format::Prometheus);
    assert_eq!(
        value(
            &samples(&text),
            "graspd_requests_total",
            &http("/metrics", "200")
        ),
        Some(1.0),
        "{text}"
    );
}
