//! Operations of `graspd serve` on both transports: request ids, Prometheus request metrics,
//! API keys, TLS, and a graceful shutdown on SIGTERM.

use crate::common::in_process::{self, meshes_dir};
use crate::common::process::ServerProcess;
use graspd::grpc::proto::grasp_planner_client::GraspPlannerClient;
use graspd::grpc::proto::ListMeshesRequest;
use graspd::middleware::tls::TlsFiles;
use graspd::server::{OpsConfig, Running};
use reqwest::header::{AUTHORIZATION, CONTENT_TYPE, WWW_AUTHENTICATE};
use reqwest::StatusCode;
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use tonic::transport::Channel;
use tonic::Code;

struct Server {
    running: Running,
    _store: tempfile::TempDir,
}

impl Server {
    async fn start(ops: OpsConfig) -> Self {
        let (running, store) = in_process::start(in_process::two_threads(), true, ops).await;
        Self {
            running,
            _store: store,
        }
    }

    fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.running.http_addr)
    }

    async fn grpc(&self) -> GraspPlannerClient<Channel> {
        GraspPlannerClient::connect(format!("http://{}", self.running.grpc_addr))
            .await
            .unwrap()
    }

    async fn stop(self) {
        self.running.shutdown().await.unwrap();
    }
}

fn with_md<T>(msg: T, pairs: &[(&'static str, &str)]) -> tonic::Request<T> {
    let mut r = tonic::Request::new(msg);
    for (k, v) in pairs {
        r.metadata_mut().insert(*k, v.parse().unwrap());
    }
    r
}

fn is_hex_id(s: &str) -> bool {
    s.len() == 32 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn request_ids_are_echoed_or_generated_on_both_transports() {
    let s = Server::start(OpsConfig::default()).await;
    let http = reqwest::Client::new();
    let r = http
        .get(s.url("/v1/meshes"))
        .header("x-request-id", "client-id-42")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["x-request-id"], "client-id-42");
    let r = http.get(s.url("/nope")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::NOT_FOUND);
    let a = r.headers()["x-request-id"].to_str().unwrap().to_string();
    assert!(is_hex_id(&a), "{a}");
    let r = http.get(s.url("/healthz")).send().await.unwrap();
    assert_ne!(r.headers()["x-request-id"].to_str().unwrap(), a);

    let mut c = s.grpc().await;
    let r = c
        .list_meshes(with_md(
            ListMeshesRequest::default(),
            &[("x-request-id", "grpc-id-7")],
        ))
        .await
        .unwrap();
    assert_eq!(r.metadata().get("x-request-id").unwrap(), "grpc-id-7");
    let r = c.list_meshes(ListMeshesRequest::default()).await.unwrap();
    let id = r.metadata().get("x-request-id").unwrap().to_str().unwrap();
    assert!(is_hex_id(id), "{id}");
    s.stop().await;
}

/// `(series, value)` of every sample; panics on a line that is neither a comment nor
/// `name{labels} value`.
fn parse_prometheus(text: &str) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for line in text.lines() {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (series, value) = line.rsplit_once(' ').unwrap_or_else(|| panic!("{line:?}"));
        let name_end = series.find('{').unwrap_or(series.len());
        let name = &series[..name_end];
        assert!(
            !name.is_empty()
                && name
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b':'),
            "bad metric name in {line:?}"
        );
        if name_end < series.len() {
            assert!(series.ends_with('}'), "bad labels in {line:?}");
        }
        let v: f64 = match value {
            "+Inf" => f64::INFINITY,
            "-Inf" => f64::NEG_INFINITY,
            v => v
                .parse()
                .unwrap_or_else(|_| panic!("bad value in {line:?}")),
        };
        out.push((series.to_string(), v));
    }
    out
}

async fn scrape(http: &reqwest::Client, s: &Server) -> Vec<(String, f64)> {
    let r = http.get(s.url("/metrics")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    parse_prometheus(&r.text().await.unwrap())
}

fn sample(samples: &[(String, f64)], series: &str) -> f64 {
    samples
        .iter()
        .find(|(s, _)| s == series)
        .map_or(0.0, |(_, v)| *v)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_count_requests_by_route_template() {
    let s = Server::start(OpsConfig::default()).await;
    let http = reqwest::Client::new();
    let page: Value = http
        .get(s.url("/v1/meshes?name=box.obj"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = page["meshes"][0]["id"].as_str().unwrap().to_string();
    let score_ok =
        r#"graspd_requests_total{transport="http",route="/v1/meshes/{id}/score",status="200"}"#;
    let before = scrape(&http, &s).await;
    let body = json!({"grasps": [{"contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]}],
        "settings": {"metrics": ["force_closure"]}});
    for _ in 0..2 {
        let r = http
            .post(s.url(&format!("/v1/meshes/{id}/score")))
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        r.bytes().await.unwrap();
    }
    let mut c = s.grpc().await;
    c.list_meshes(ListMeshesRequest::default()).await.unwrap();
    let after = scrape(&http, &s).await;
    assert_eq!(sample(&after, score_ok) - sample(&before, score_ok), 2.0);
    assert!(
        sample(
            &after,
            r#"graspd_request_duration_seconds_count{transport="http",route="/v1/meshes/{id}/score"}"#
        ) >= 2.0
    );
    assert!(
        sample(
            &after,
            r#"graspd_requests_total{transport="grpc",route="/graspd.v1.GraspPlanner/ListMeshes",status="OK"}"#
        ) >= 1.0
    );
    // No raw ids in the labels; the gathered metrics are there too.
    assert!(after.iter().all(|(series, _)| !series.contains(&id)));
    for name in [
        "graspd_meshes_stored",
        "graspd_cache_hits_total",
        "graspd_compute_jobs_in_flight",
        "graspd_compute_queued",
        "graspd_compute_running",
        "graspd_compute_rejected_total",
        "graspd_deadline_exceeded_total",
        r#"graspd_compute_op_seconds_total{op="score"}"#,
        "graspd_ready",
    ] {
        assert!(after.iter().any(|(s, _)| s == name), "{name} missing");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn api_keys_on_both_transports() {
    // Auth off: no key needed.
    let open = Server::start(OpsConfig::default()).await;
    let http = reqwest::Client::new();
    let r = http.get(open.url("/v1/meshes")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    open.stop().await;

    let s = Server::start(OpsConfig {
        api_keys: vec!["key-one".into(), "key-two".into()],
        ..OpsConfig::default()
    })
    .await;
    for auth in [None, Some("Bearer wrong"), Some("key-one")] {
        let mut req = http.get(s.url("/v1/meshes"));
        if let Some(a) = auth {
            req = req.header(AUTHORIZATION, a);
        }
        let r = req.send().await.unwrap();
        assert_eq!(r.status(), StatusCode::UNAUTHORIZED, "{auth:?}");
        assert_eq!(r.headers()[WWW_AUTHENTICATE], "Bearer");
        assert_eq!(r.headers()[CONTENT_TYPE], "application/problem+json");
        let p: Value = r.json().await.unwrap();
        assert_eq!(p["type"], "https://graspd.dev/problems/unauthenticated");
        assert_eq!(p["status"], 401);
        assert_eq!(p["instance"], "/v1/meshes");
    }
    for key in ["key-one", "key-two"] {
        let r = http
            .get(s.url("/v1/meshes"))
            .header(AUTHORIZATION, format!("Bearer {key}"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{key}");
    }
    for path in ["/healthz", "/readyz", "/metrics"] {
        let r = http.get(s.url(path)).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{path}");
    }

    let mut c = s.grpc().await;
    let e = c
        .list_meshes(ListMeshesRequest::default())
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated, "{e:?}");
    let e = c
        .list_meshes(with_md(
            ListMeshesRequest::default(),
            &[("authorization", "Bearer nope")],
        ))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated);
    let r = c
        .list_meshes(with_md(
            ListMeshesRequest::default(),
            &[("authorization", "Bearer key-two")],
        ))
        .await
        .unwrap();
    assert!(!r.into_inner().meshes.is_empty());
    let channel = Channel::from_shared(format!("http://{}", s.running.grpc_addr))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    let h = health
        .check(tonic_health::pb::HealthCheckRequest::default())
        .await
        .unwrap();
    assert_eq!(
        h.into_inner().status(),
        tonic_health::pb::health_check_response::ServingStatus::Serving
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_on_both_transports() {
    let dir = tempfile::tempdir().unwrap();
    let ck = rcgen::generate_simple_self_signed(vec!["localhost".to_string()]).unwrap();
    let cert_pem = ck.cert.pem();
    let (cert, key) = (dir.path().join("cert.pem"), dir.path().join("key.pem"));
    std::fs::write(&cert, &cert_pem).unwrap();
    std::fs::write(&key, ck.signing_key.serialize_pem()).unwrap();
    let s = Server::start(OpsConfig {
        tls: Some(TlsFiles { cert, key }),
        ..OpsConfig::default()
    })
    .await;

    let http = reqwest::Client::builder()
        .add_root_certificate(reqwest::Certificate::from_pem(cert_pem.as_bytes()).unwrap())
        .resolve("localhost", s.running.http_addr)
        .build()
        .unwrap();
    let port = s.running.http_addr.port();
    let r = http
        .get(format!("https://localhost:{port}/v1/meshes"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers().contains_key("x-request-id"));
    let page: Value = r.json().await.unwrap();
    assert!(!page["meshes"].as_array().unwrap().is_empty());
    // Plain HTTP on the TLS port fails.
    assert!(reqwest::get(s.url("/healthz")).await.is_err());

    let tls = tonic::transport::ClientTlsConfig::new()
        .ca_certificate(tonic::transport::Certificate::from_pem(&cert_pem))
        .domain_name("localhost");
    let channel = Channel::from_shared(format!("https://{}", s.running.grpc_addr))
        .unwrap()
        .tls_config(tls)
        .unwrap()
        .connect()
        .await
        .unwrap();
    let r = GraspPlannerClient::new(channel)
        .list_meshes(ListMeshesRequest::default())
        .await
        .unwrap();
    assert!(!r.into_inner().meshes.is_empty());
    s.stop().await;
}

#[test]
fn sigterm_during_a_streamed_plan_exits_zero_within_the_grace() {
    let store = tempfile::tempdir().unwrap();
    let meshes = meshes_dir();
    let server = ServerProcess::spawn(
        store.path(),
        &[
            "--preload",
            meshes.to_str().unwrap(),
            "--shutdown-grace",
            "2s",
            "--compute-threads",
            "2",
        ],
    );
    let base = server.url("");
    let rt = tokio::runtime::Runtime::new().unwrap();
    let (first, stream) = rt.block_on(async {
        let http = reqwest::Client::new();
        let page: Value = http
            .get(format!("{base}/v1/meshes?name=pawn.obj"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let id = page["meshes"][0]["id"].as_str().unwrap().to_string();
        let mut r = http
            .post(format!("{base}/v1/meshes/{id}/plan"))
            .header("accept", "application/x-ndjson")
            .json(&json!({"gripper": "sawyer", "candidates": 20000, "top": 5,
                "score": {"metrics": ["force_closure", "robust_force_closure"], "samples": 500}}))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        let first = r.chunk().await.unwrap().unwrap_or_default();
        // Read the rest in the background, until it completes or breaks.
        let stream = tokio::spawn(async move {
            let mut text = String::new();
            loop {
                match r.chunk().await {
                    Ok(Some(c)) => text.push_str(&String::from_utf8_lossy(&c)),
                    Ok(None) => return Ok(text),
                    Err(e) => return Err(e.to_string()),
                }
            }
        });
        (first, stream)
    });
    assert!(!first.is_empty());
    let t0 = Instant::now();
    let status = server.terminate();
    let took = t0.elapsed();
    assert!(status.success(), "{status:?}");
    // 2 s of grace, then at most ~2 s of aborting.
    assert!(took < Duration::from_secs(10), "{took:?}");
    let rest = rt
        .block_on(async { tokio::time::timeout(Duration::from_secs(5), stream).await })
        .expect("the stream ended")
        .unwrap();
    if let Ok(text) = rest {
        // Completed: every line is an event, the last one the summary.
        let all = String::from_utf8_lossy(&first).into_owned() + &text;
        let events: Vec<Value> = all
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(events.last().unwrap()["event"], "summary", "{all}");
    }
}

/// Runs `graspd serve` with `args` and `GRASPD_API_KEY` set to `env` (unset for `None`) and
/// returns its exit code and standard error, killing it (and failing) if it is still running
/// after 30 s: a server that starts despite a blank key would otherwise never return.
fn serve_exit(args: &[&str], env: Option<&str>) -> (Option<i32>, String) {
    use std::io::Read;
    let store = tempfile::tempdir().unwrap();
    let mut c = ServerProcess::command(store.path());
    c.arg("--no-preload")
        .args(args)
        .env_remove("GRASPD_API_KEY")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    if let Some(v) = env {
        c.env("GRASPD_API_KEY", v);
    }
    let mut child = c.spawn().unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("graspd serve {args:?} with GRASPD_API_KEY={env:?} started instead of refusing");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (status.code(), err)
}

#[test]
fn a_blank_api_key_is_refused_at_start_up() {
    let cases: [(&[&str], Option<&str>); 6] = [
        (&["--api-key", ""], None),
        (&["--api-key", "  "], None),
        (&["--api-key", "good", "--api-key", ""], None),
        (&[], Some("")),
        (&[], Some(",,")),
        (&[], Some(" ")),
    ];
    for (args, env) in cases {
        let (code, err) = serve_exit(args, env);
        assert_eq!(code, Some(2), "{args:?} {env:?}: {err}");
        assert!(
            err.contains("empty or blank") && err.contains("GRASPD_API_KEY"),
            "{args:?} {env:?}: {err}"
        );
    }
}

#[test]
fn start_up_logs_whether_authentication_is_on_and_never_the_key() {
    use std::io::{BufRead, BufReader, Read};
    for (args, on) in [(&["--api-key", "s3cr3t-k3y"][..], true), (&[][..], false)] {
        let store = tempfile::tempdir().unwrap();
        let mut child = ServerProcess::command(store.path())
            .arg("--no-preload")
            .args(args)
            .env_remove("GRASPD_API_KEY")
            .env("GRASPD_LOG", "info")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The listening line comes after the start-up logs.
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        assert!(line.contains("listening"), "{line}");
        let _ = child.kill();
        let _ = child.wait();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        let want = if on {
            "authentication on"
        } else {
            "authentication off"
        };
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("s3cr3t-k3y"), "the key is logged: {err}");
    }
}
