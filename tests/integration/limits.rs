//! Operations limits end to end, over both transports of the real server in-process:
//! admission control (429 / RESOURCE_EXHAUSTED at once while health, listing and the gRPC
//! health check still answer within 100 ms), every request limit's error naming the limit
//! and the value, and deadlines (504 / DEADLINE_EXCEEDED, then an idle pool).

use crate::common::in_process::{self, meshes_dir};
use futures::StreamExt;
use graspd::grpc::proto;
use graspd::grpc::proto::grasp_planner_client::GraspPlannerClient;
use graspd::server::{OpsConfig, Running};
use graspd::service::{RequestLimits, ServiceConfig};
use graspd_core::mesh::MeshLimits;
use reqwest::header::{ACCEPT, CONTENT_TYPE, RETRY_AFTER};
use reqwest::StatusCode;
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use tonic::transport::Channel;
use tonic::Code;

type Client = GraspPlannerClient<Channel>;

fn mesh_bytes(name: &str) -> Vec<u8> {
    std::fs::read(meshes_dir().join(name)).unwrap()
}

struct Server {
    running: Running,
    base: String,
    http: reqwest::Client,
    grpc: Client,
    channel: Channel,
    _dir: tempfile::TempDir,
}

impl Server {
    async fn start(service: ServiceConfig, preload: bool) -> Server {
        let (running, dir) = in_process::start(service, preload, OpsConfig::default()).await;
        let base = format!("http://{}", running.http_addr);
        let channel = Channel::from_shared(format!("http://{}", running.grpc_addr))
            .unwrap()
            .connect()
            .await
            .unwrap();
        Server {
            running,
            base,
            http: reqwest::Client::new(),
            grpc: Client::new(channel.clone()),
            channel,
            _dir: dir,
        }
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    async fn id_of(&self, name: &str) -> String {
        let r = self
            .http
            .get(self.url(&format!("/v1/meshes?name={name}")))
            .send()
            .await
            .unwrap();
        let page: Value = r.json().await.unwrap();
        page["meshes"][0]["id"].as_str().unwrap().to_string()
    }

    fn stats(&self) -> &graspd::telemetry::ComputeFamilies {
        &self.running.service.telemetry().compute
    }

    /// Waits until no compute job runs or waits and no request holds a ticket.
    async fn wait_idle(&self, within: Duration) {
        let t0 = Instant::now();
        loop {
            let s = self.stats();
            let (running, queued, admitted) = (s.running.get(), s.queued.get(), s.admitted.get());
            if running == 0 && queued == 0 && admitted == 0 {
                return;
            }
            assert!(
                t0.elapsed() < within,
                "the pool is still busy after {within:?}: running {running}, queued {queued}, admitted {admitted}"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    async fn stop(self) {
        drop(self.grpc);
        drop(self.channel);
        self.running.shutdown().await.unwrap();
    }
}

/// A plan that keeps one compute thread busy for minutes.
fn heavy_plan() -> Value {
    json!({"candidates": 20000, "adaptive": false, "score": {"samples": 5000}})
}

fn heavy_plan_grpc(mesh_id: &str) -> proto::PlanGraspsRequest {
    proto::PlanGraspsRequest {
        mesh_id: mesh_id.into(),
        candidates: Some(20000),
        adaptive: Some(false),
        score: Some(proto::ScoreSettings {
            samples: Some(5000),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// Asserts `r` is a problem document with `status`; returns it.
async fn problem(r: reqwest::Response, status: u16) -> Value {
    let url = r.url().clone();
    let got = r.status().as_u16();
    assert_eq!(r.headers()[CONTENT_TYPE], "application/problem+json");
    let p: Value = r.json().await.unwrap();
    assert_eq!(got, status, "{url}: {p}");
    assert_eq!(p["status"], status, "{p}");
    p
}

/// Times `/healthz`, `GET /v1/meshes` and the gRPC health check; each must answer within
/// 100 ms (the operations issue's requirement while the pool is saturated).
async fn assert_ops_answer_fast(s: &Server) {
    use tonic_health::pb::{health_client::HealthClient, HealthCheckRequest};
    let mut health = HealthClient::new(s.channel.clone());
    for _ in 0..3 {
        let t0 = Instant::now();
        let r = s.http.get(s.url("/healthz")).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        let _ = r.bytes().await.unwrap();
        let dt = t0.elapsed();
        assert!(dt < Duration::from_millis(100), "/healthz took {dt:?}");

        let t0 = Instant::now();
        let r = s.http.get(s.url("/v1/meshes")).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        let page: Value = r.json().await.unwrap();
        let dt = t0.elapsed();
        assert!(!page["meshes"].as_array().unwrap().is_empty());
        assert!(
            dt < Duration::from_millis(100),
            "GET /v1/meshes took {dt:?}"
        );

        let t0 = Instant::now();
        let r = health
            .check(HealthCheckRequest {
                service: String::new(),
            })
            .await
            .unwrap();
        let dt = t0.elapsed();
        assert_eq!(
            r.into_inner().status,
            tonic_health::pb::health_check_response::ServingStatus::Serving as i32
        );
        assert!(
            dt < Duration::from_millis(100),
            "gRPC health check took {dt:?}"
        );
    }
}

/// Waits until one job runs and one waits (the two admitted plans on one thread).
async fn wait_running_and_queued(s: &Server) {
    let t0 = Instant::now();
    loop {
        let st = s.stats();
        let (running, queued) = (st.running.get(), st.queued.get());
        if running == 1 && queued == 1 {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "running {running}, queued {queued}"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overload_is_refused_at_once_and_ops_stay_responsive() {
    // The timing checks must not compete with another test's compute (2 cores).
    let _cores = crate::common::exclusive_cores().await;
    let s = Server::start(
        ServiceConfig {
            compute_threads: 1,
            max_queue: 1,
            ..ServiceConfig::default()
        },
        true,
    )
    .await;
    let id = s.id_of("pawn.obj").await;
    // Warm the connections the latency checks use.
    assert_ops_answer_fast(&s).await;

    // REST: 8 heavy plans at once; 1 thread + max_queue 1 admit 2, the others get 429.
    let path = s.url(&format!("/v1/meshes/{id}/plan?timeout_ms=20000"));
    let sends = (0..8).map(|_| {
        let req = s
            .http
            .post(&path)
            .header(ACCEPT, "application/x-ndjson")
            .json(&heavy_plan());
        async move {
            let t0 = Instant::now();
            let r = req.send().await.unwrap();
            (t0.elapsed(), r)
        }
    });
    let answers = futures::future::join_all(sends).await;
    let mut streams = Vec::new();
    let mut refused = 0;
    for (dt, r) in answers {
        if r.status() == StatusCode::OK {
            streams.push(r);
            continue;
        }
        assert!(dt < Duration::from_secs(2), "a refusal took {dt:?}");
        let retry: u64 = r.headers()[RETRY_AFTER].to_str().unwrap().parse().unwrap();
        assert!(retry >= 1);
        let p = problem(r, 429).await;
        assert_eq!(p["type"], "https://graspd.dev/problems/overloaded", "{p}");
        let detail = p["detail"].as_str().unwrap();
        assert!(detail.contains("max_queue 1"), "{detail}");
        assert!(detail.contains("2 requests admitted"), "{detail}");
        refused += 1;
    }
    assert_eq!(streams.len(), 2);
    assert_eq!(refused, 6);
    assert_eq!(s.stats().admitted.get(), 2);
    assert_eq!(s.stats().rejected.get(), 6);
    assert_ops_answer_fast(&s).await;
    // One admitted plan computes, the other waits for the thread; closing their streams
    // cancels them.
    wait_running_and_queued(&s).await;
    drop(streams);
    s.wait_idle(Duration::from_secs(10)).await;

    // gRPC: the same with RESOURCE_EXHAUSTED and `retry-after`.
    let calls = (0..8).map(|_| {
        let mut c = s.grpc.clone();
        let mut req = tonic::Request::new(heavy_plan_grpc(&id));
        req.set_timeout(Duration::from_secs(20));
        async move {
            let t0 = Instant::now();
            let r = c.plan_grasps(req).await;
            (t0.elapsed(), r)
        }
    });
    let answers = futures::future::join_all(calls).await;
    let mut streams = Vec::new();
    let mut refused = 0;
    for (dt, r) in answers {
        match r {
            Ok(stream) => streams.push(stream.into_inner()),
            Err(status) => {
                assert_eq!(status.code(), Code::ResourceExhausted, "{status:?}");
                assert!(dt < Duration::from_secs(2), "a refusal took {dt:?}");
                assert!(status.message().contains("max_queue 1"), "{status:?}");
                assert_eq!(status.metadata().get("retry-after").unwrap(), "1");
                refused += 1;
            }
        }
    }
    assert_eq!(streams.len(), 2);
    assert_eq!(refused, 6);
    assert_ops_answer_fast(&s).await;
    wait_running_and_queued(&s).await;
    drop(streams);
    s.wait_idle(Duration::from_secs(10)).await;
    assert_eq!(s.stats().rejected.get(), 12);
    s.stop().await;
}

const SOME_ID: &str = "0123456789abcdef0123456789abcdef";

fn two_contacts() -> Value {
    json!({"contacts": [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0]]})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_limit_names_itself_and_the_value() {
    let s = Server::start(
        ServiceConfig {
            compute_threads: 1,
            mesh_limits: MeshLimits {
                max_bytes: 100_000,
                max_triangles: 1000,
                max_vertices: 3000,
            },
            limits: RequestLimits {
                max_samples: 1000,
                max_candidates: 500,
                min_d_theta: 0.0005,
                max_grasps_per_request: 3,
                max_json_bytes: 4096,
                max_json_depth: 8,
            },
            ..ServiceConfig::default()
        },
        false,
    )
    .await;
    let score = s.url(&format!("/v1/meshes/{SOME_ID}/score"));
    let plan = s.url(&format!("/v1/meshes/{SOME_ID}/plan"));
    let post = |url: &str, body: Value| s.http.post(url).json(&body).send();
    let detail = |p: &Value| p["detail"].as_str().unwrap().to_string();

    // Samples (score and plan).
    let r = post(
        &score,
        json!({"grasps": [two_contacts()], "settings": {"samples": 5000}}),
    )
    .await
    .unwrap();
    let d = detail(&problem(r, 413).await);
    assert!(d.contains("max_samples") && d.contains("5000"), "{d}");
    let r = post(
        &plan,
        json!({"candidates": 100, "score": {"samples": 5000}}),
    )
    .await
    .unwrap();
    let d = detail(&problem(r, 413).await);
    assert!(d.contains("max_samples") && d.contains("5000"), "{d}");
    // Candidates.
    let r = post(&plan, json!({"candidates": 600})).await.unwrap();
    let d = detail(&problem(r, 413).await);
    assert!(d.contains("max_candidates") && d.contains("600"), "{d}");
    // d_theta (a bad argument: 400, naming the field).
    let r = post(&plan, json!({"d_theta": 0.0002, "candidates": 100}))
        .await
        .unwrap();
    let p = problem(r, 400).await;
    assert_eq!(p["field"], "d_theta", "{p}");
    let d = detail(&p);
    assert!(d.contains("min_d_theta") && d.contains("0.0002"), "{d}");
    // Grasps per batch.
    let grasps: Vec<Value> = (0..4).map(|_| two_contacts()).collect();
    let r = post(&score, json!({"grasps": grasps})).await.unwrap();
    let d = detail(&problem(r, 413).await);
    assert!(
        d.contains("max_grasps_per_request") && d.contains(": 4 "),
        "{d}"
    );
    // JSON body size.
    let r = post(&plan, json!({"gripper": "x".repeat(5000)}))
        .await
        .unwrap();
    let d = detail(&problem(r, 413).await);
    assert!(d.contains("max_json_bytes") && d.contains("4096"), "{d}");
    // JSON depth.
    let deep = format!("{{\"grasps\": {}{}}}", "[".repeat(12), "]".repeat(12));
    let r = s
        .http
        .post(&score)
        .header(CONTENT_TYPE, "application/json")
        .body(deep)
        .send()
        .await
        .unwrap();
    let d = detail(&problem(r, 413).await);
    assert!(d.contains("max_json_depth: 13"), "{d}");
    // Upload bytes and triangles.
    let r = s
        .http
        .post(s.url("/v1/meshes?name=pawn.obj"))
        .body(mesh_bytes("pawn.obj"))
        .send()
        .await
        .unwrap();
    let d = detail(&problem(r, 413).await);
    assert!(d.contains("max_mesh_bytes") && d.contains("100000"), "{d}");
    let r = s
        .http
        .post(s.url("/v1/meshes?name=box.obj"))
        .body(mesh_bytes("box.obj"))
        .send()
        .await
        .unwrap();
    let d = detail(&problem(r, 413).await);
    // The parser stops one triangle past the cap: the value is a lower bound.
    assert!(
        d.contains("max_triangles: 1") && d.contains("limit of 1000"),
        "{d}"
    );

    // The same limits over gRPC (INVALID_ARGUMENT, the message names limit and value).
    let mut c = s.grpc.clone();
    let grasp = || proto::Grasp {
        contacts: vec![0.0, 0.0, 0.0, 0.01, 0.0, 0.0],
        ..Default::default()
    };
    let e = c
        .score_grasps(proto::ScoreGraspsRequest {
            mesh_id: SOME_ID.into(),
            grasps: vec![grasp()],
            settings: Some(proto::ScoreSettings {
                samples: Some(5000),
                ..Default::default()
            }),
        })
        .await
        .err()
        .unwrap();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(e.message().contains("max_samples: 5000"), "{e:?}");
    let e = c
        .score_grasps(proto::ScoreGraspsRequest {
            mesh_id: SOME_ID.into(),
            grasps: (0..4).map(|_| grasp()).collect(),
            settings: None,
        })
        .await
        .err()
        .unwrap();
    assert!(e.message().contains("max_grasps_per_request: 4"), "{e:?}");
    let e = c
        .plan_grasps(proto::PlanGraspsRequest {
            mesh_id: SOME_ID.into(),
            candidates: Some(600),
            ..Default::default()
        })
        .await
        .err()
        .unwrap();
    assert!(e.message().contains("max_candidates: 600"), "{e:?}");
    let e = c
        .plan_grasps(proto::PlanGraspsRequest {
            mesh_id: SOME_ID.into(),
            d_theta: Some(0.0002),
            candidates: Some(100),
            ..Default::default()
        })
        .await
        .err()
        .unwrap();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message().contains("min_d_theta") && e.message().contains("0.0002"),
        "{e:?}"
    );
    let header = proto::UploadMeshRequest {
        payload: Some(proto::upload_mesh_request::Payload::Header(
            proto::UploadMeshHeader {
                name: "box.obj".into(),
                ..Default::default()
            },
        )),
    };
    let chunks: Vec<_> = mesh_bytes("box.obj")
        .chunks(16 << 10)
        .map(|b| proto::UploadMeshRequest {
            payload: Some(proto::upload_mesh_request::Payload::Chunk(
                bytes::Bytes::copy_from_slice(b),
            )),
        })
        .collect();
    let msgs = std::iter::once(header).chain(chunks).collect::<Vec<_>>();
    let e = c.upload_mesh(tokio_stream::iter(msgs)).await.err().unwrap();
    assert!(e.message().contains("max_triangles: 1"), "{e:?}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deadlines_end_plans_on_both_transports_and_free_the_pool() {
    // The timing checks must not compete with another test's compute (2 cores).
    let _cores = crate::common::exclusive_cores().await;
    let s = Server::start(
        ServiceConfig {
            compute_threads: 1,
            ..ServiceConfig::default()
        },
        true,
    )
    .await;
    let id = s.id_of("pawn.obj").await;
    let plan = s.url(&format!("/v1/meshes/{id}/plan"));

    // A malformed timeout is a 400 naming the parameter.
    for bad in ["0", "-5", "abc", "1.5"] {
        let r = s
            .http
            .post(format!("{plan}?timeout_ms={bad}"))
            .json(&json!({}))
            .send()
            .await
            .unwrap();
        let p = problem(r, 400).await;
        assert_eq!(p["field"], "timeout_ms", "{p}");
    }

    // REST, one document: 504.
    let t0 = Instant::now();
    let r = s
        .http
        .post(format!("{plan}?timeout_ms=200"))
        .json(&heavy_plan())
        .send()
        .await
        .unwrap();
    let p = problem(r, 504).await;
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    assert_eq!(p["type"], "https://graspd.dev/problems/deadline_exceeded");
    s.wait_idle(Duration::from_secs(5)).await;

    // REST, NDJSON: the stream's last line is `{"error": problem}`.
    let r = s
        .http
        .post(format!("{plan}?timeout_ms=200"))
        .header(ACCEPT, "application/x-ndjson")
        .json(&heavy_plan())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let text = r.text().await.unwrap();
    let last: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(last["error"]["status"], 504, "{last}");
    assert_eq!(
        last["error"]["type"], "https://graspd.dev/problems/deadline_exceeded",
        "{last}"
    );
    s.wait_idle(Duration::from_secs(5)).await;

    // gRPC: DEADLINE_EXCEEDED from the `grpc-timeout` the client sends.
    let mut c = s.grpc.clone();
    let mut req = tonic::Request::new(heavy_plan_grpc(&id));
    req.set_timeout(Duration::from_millis(200));
    let t0 = Instant::now();
    let code = match c.plan_grasps(req).await {
        Err(status) => status.code(),
        Ok(r) => {
            let mut stream = r.into_inner();
            loop {
                match stream.next().await {
                    Some(Ok(_)) => continue,
                    Some(Err(status)) => break status.code(),
                    None => panic!("the plan stream ended without an error"),
                }
            }
        }
    };
    assert_eq!(code, Code::DeadlineExceeded);
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    s.wait_idle(Duration::from_secs(5)).await;
    assert!(
        s.running
            .service
            .telemetry()
            .service
            .deadline_exceeded
            .get()
            >= 3
    );
    let by_op = s.stats().busy_seconds_by_op();
    let names: Vec<_> = by_op.iter().map(|(op, _)| op.as_str()).collect();
    assert_eq!(names, ["score", "plan", "parse", "export"]);
    assert!(by_op[1].1 > 0.0 && by_op[2].1 > 0.0, "{by_op:?}");

    // A score batch past its deadline ends with an error too (NDJSON: a last error line).
    let box_id = s.id_of("box.obj").await;
    let info: Value = s
        .http
        .get(s.url(&format!("/v1/meshes/{box_id}")))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let bb = &info["report"]["bounding_box"];
    let (x0, x1) = (
        bb["min"][0].as_f64().unwrap(),
        bb["max"][0].as_f64().unwrap(),
    );
    let (z0, z1) = (
        bb["min"][2].as_f64().unwrap(),
        bb["max"][2].as_f64().unwrap(),
    );
    let grasps: Vec<Value> = (0..200)
        .map(|i| {
            let z = z0 + (z1 - z0) * (0.2 + 0.003 * i as f64);
            json!({"contacts": [[x0, 0.0, z], [x1, 0.0, z]]})
        })
        .collect();
    let r = s
        .http
        .post(s.url(&format!("/v1/meshes/{box_id}/score?timeout_ms=200")))
        .header(ACCEPT, "application/x-ndjson")
        .json(&json!({"grasps": grasps, "settings": {"samples": 20000, "metrics": ["robust_force_closure"]}}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let text = r.text().await.unwrap();
    let last: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(last["error"]["status"], 504, "{last}");
    s.wait_idle(Duration::from_secs(10)).await;
    s.stop().await;
}

/// Four 31 MB score bodies of a million tiny grasps each (under the 32 MB byte cap) at once:
/// each is refused with 413 naming `max_grasps_per_request`, and `/healthz` answers at once
/// meanwhile (the bodies are scanned, and never parsed whole, off the I/O threads).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_of_a_million_grasps_are_refused_without_stalling_the_server() {
    let s = Server::start(in_process::two_threads(), true).await;
    let id = s.id_of("box.obj").await;
    let mut body = String::from(r#"{"grasps":["#);
    for i in 0..1_000_000 {
        if i > 0 {
            body.push(',');
        }
        body.push_str(r#"{"contacts":[[0,0,0],[1,0,0]]}"#);
    }
    body.push_str("]}");
    assert!(body.len() > 29 << 20 && body.len() < RequestLimits::default().max_json_bytes);
    let body = bytes::Bytes::from(body);
    let url = s.url(&format!("/v1/meshes/{id}/score"));
    let posts: Vec<_> = (0..4)
        .map(|_| {
            let req = s
                .http
                .post(&url)
                .header(CONTENT_TYPE, "application/json")
                .body(body.clone());
            tokio::spawn(async move {
                let t0 = Instant::now();
                let r = req.send().await.unwrap();
                (r.status(), r.json::<Value>().await.unwrap(), t0.elapsed())
            })
        })
        .collect();
    // The probe keeps answering while the bodies arrive and are refused.
    let mut slowest = Duration::ZERO;
    while !posts.iter().all(|p| p.is_finished()) {
        let t0 = Instant::now();
        let r = s.http.get(s.url("/healthz")).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        slowest = slowest.max(t0.elapsed());
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    for p in posts {
        let (status, problem, took) = p.await.unwrap();
        assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE, "{problem}");
        assert!(
            problem["detail"]
                .as_str()
                .unwrap()
                .contains("max_grasps_per_request"),
            "{problem}"
        );
        assert!(took < Duration::from_secs(20), "refused after {took:?}");
    }
    assert!(
        slowest < Duration::from_secs(1),
        "/healthz took {slowest:?}"
    );
    s.stop().await;
}

/// Reads from `s` until the server closes it (or `within` passes): whether it closed, and
/// what it sent.
async fn closed_by_server(s: &mut tokio::net::TcpStream, within: Duration) -> (bool, String) {
    use tokio::io::AsyncReadExt;
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    let t0 = Instant::now();
    while t0.elapsed() < within {
        match tokio::time::timeout(within - t0.elapsed(), s.read(&mut buf)).await {
            Ok(Ok(0)) | Ok(Err(_)) => return (true, String::from_utf8_lossy(&got).into()),
            Ok(Ok(n)) => got.extend_from_slice(&buf[..n]),
            Err(_) => break,
        }
    }
    (false, String::from_utf8_lossy(&got).into())
}

/// Slow and idle clients cannot hold the server: a connection that sends nothing, one that
/// sends half a request header, and a kept-alive one that asks nothing more are each closed
/// after `--header-timeout`; past `--max-connections` an HTTP client is answered 503 with a
/// problem document and a gRPC connection is closed; meanwhile (under the cap) a normal
/// client keeps getting answers on both transports.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_and_idle_connections_are_closed_and_capped() {
    use graspd::middleware::listener::ConnLimits;
    use tokio::io::AsyncWriteExt;
    use tokio::net::TcpStream;
    let timeout = Duration::from_millis(1500);
    let (running, _dir) = in_process::start(
        in_process::two_threads(),
        false,
        OpsConfig {
            connections: ConnLimits {
                max_connections: 8,
                header_timeout: timeout,
            },
            ..OpsConfig::default()
        },
    )
    .await;
    let http = running.http_addr;
    let healthz = || async move {
        reqwest::Client::new()
            .get(format!("http://{http}/healthz"))
            .send()
            .await
            .map(|r| r.status())
    };

    // Six slow clients held open: nothing, half a header, one request then silence.
    let mut silent = TcpStream::connect(http).await.unwrap();
    let mut partial = Vec::new();
    for _ in 0..4 {
        let mut s = TcpStream::connect(http).await.unwrap();
        s.write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\nx-slow: ")
            .await
            .unwrap();
        partial.push(s);
    }
    let mut kept = TcpStream::connect(http).await.unwrap();
    kept.write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\n\r\n")
        .await
        .unwrap();
    let t0 = Instant::now();
    // Under the cap, a normal client is answered while they are held.
    assert_eq!(healthz().await.unwrap(), StatusCode::OK);
    let mut grpc = GraspPlannerClient::new(
        Channel::from_shared(format!("http://{}", running.grpc_addr))
            .unwrap()
            .connect()
            .await
            .unwrap(),
    );
    grpc.list_meshes(proto::ListMeshesRequest::default())
        .await
        .unwrap();

    // Each slow one is closed after the timeout (the kept-alive one after its answer).
    let within = timeout * 3;
    let (closed, sent) = closed_by_server(&mut silent, within).await;
    assert!(closed && sent.is_empty(), "silent: {closed} {sent:?}");
    for s in &mut partial {
        let (closed, _) = closed_by_server(s, within).await;
        assert!(
            closed,
            "a half-sent header is still open after {:?}",
            t0.elapsed()
        );
    }
    let (closed, sent) = closed_by_server(&mut kept, within).await;
    assert!(
        closed && sent.starts_with("HTTP/1.1 200"),
        "kept-alive: {closed} {sent:?}"
    );
    assert!(
        t0.elapsed() >= timeout,
        "closed before the timeout: {:?}",
        t0.elapsed()
    );

    // Past the cap: 8 held, the 9th HTTP client is refused clearly, a gRPC one closed.
    let mut held = Vec::new();
    for _ in 0..8 {
        held.push(TcpStream::connect(http).await.unwrap());
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    let mut ninth = TcpStream::connect(http).await.unwrap();
    let (closed, sent) = closed_by_server(&mut ninth, Duration::from_secs(2)).await;
    assert!(closed, "{sent}");
    assert!(sent.starts_with("HTTP/1.1 503"), "{sent}");
    assert!(
        sent.contains("retry-after: 1") && sent.contains("--max-connections"),
        "{sent}"
    );
    drop(grpc);
    let mut grpc_held = Vec::new();
    for _ in 0..8 {
        grpc_held.push(TcpStream::connect(running.grpc_addr).await.unwrap());
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    let mut over = TcpStream::connect(running.grpc_addr).await.unwrap();
    let t2 = Instant::now();
    let (closed, _) = closed_by_server(&mut over, Duration::from_secs(2)).await;
    // Refused: closed at once (an accepted one would be open until its header timeout).
    assert!(
        closed && t2.elapsed() < timeout,
        "gRPC over the cap: closed {closed} after {:?}",
        t2.elapsed()
    );
    // Once the held ones time out, there is room again.
    let t1 = Instant::now();
    loop {
        if let Ok(StatusCode::OK) = healthz().await {
            break;
        }
        assert!(
            t1.elapsed() < timeout * 4,
            "no room after the held connections timed out"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    drop((held, grpc_held));
    running.shutdown().await.unwrap();
}
