//! The object-store backend against a real S3-compatible server: s3s-fs's (crates.io), which
//! keeps each bucket as a directory, served by the workspace's `graspd-s3-server`
//! (`crates/graspd-s3-server`) and started on loopback by these tests. `scripts/test` builds
//! it; the binary is found through `GRASPD_S3S_FS`, `target/{ci,release}/graspd-s3-server`,
//! `target/tools/bin/s3s-fs` (`cargo install s3s-fs --features binary`, the same server) or
//! the PATH. Without it the tests say so and pass, unless `GRASPD_REQUIRE_S3=1` (set by
//! `scripts/test`, hence in CI), where its absence fails them.
//!
//! Two `graspd serve` processes share one bucket; a mesh uploaded to one is read, scored and
//! planned on the other; an outage of the S3 server turns requests that need it into 503 /
//! UNAVAILABLE with the store named, while meshes already parsed are still scored from the
//! cache; when the server comes back, so does the service.

use crate::common::process::ServerProcess;
use graspd::grpc::proto;
use graspd::grpc::proto::grasp_planner_client::GraspPlannerClient;
use serde_json::{json, Value};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BUCKET: &str = "graspd";
const ACCESS_KEY: &str = "graspd-test-access";
const SECRET_KEY: &str = "graspd-test-secret-key";

fn s3s_fs() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GRASPD_S3S_FS") {
        return Some(p.into());
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for local in [
        "target/ci/graspd-s3-server",
        "target/release/graspd-s3-server",
        "target/tools/bin/s3s-fs",
    ] {
        let local = root.join(local);
        if local.is_file() {
            return Some(local);
        }
    }
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("s3s-fs"))
            .find(|p| p.is_file())
    })
}

/// The s3s-fs binary, or `None` (after saying why) when the tests may be skipped.
fn s3s_fs_or_skip() -> Option<PathBuf> {
    let found = s3s_fs();
    if found.is_none() {
        let required = std::env::var("GRASPD_REQUIRE_S3").is_ok_and(|v| v == "1");
        assert!(
            !required,
            "GRASPD_REQUIRE_S3=1 but no S3 server: build it with \
             `cargo build --release -p graspd-s3-server`"
        );
        eprintln!("skipping: no S3 server binary (scripts/test builds graspd-s3-server)");
    }
    found
}

/// An s3s-fs server on a fixed loopback port over a data directory that outlives restarts.
struct S3Server {
    bin: PathBuf,
    root: tempfile::TempDir,
    /// `--staging-dir` of the graspd processes.
    staging: tempfile::TempDir,
    port: u16,
    child: Option<Child>,
}

impl S3Server {
    fn start(bin: PathBuf) -> S3Server {
        let root = tempfile::tempdir().unwrap();
        std::fs::create_dir(root.path().join(BUCKET)).unwrap();
        let port = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let mut s = S3Server {
            bin,
            root,
            staging: tempfile::tempdir().unwrap(),
            port,
            child: None,
        };
        s.resume();
        s
    }

    /// (Re)starts the server on the same port and data.
    fn resume(&mut self) {
        assert!(self.child.is_none());
        let child = Command::new(&self.bin)
            .args(["--host", "127.0.0.1", "--port", &self.port.to_string()])
            .args(["--access-key", ACCESS_KEY, "--secret-key", SECRET_KEY])
            .arg(self.root.path())
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start s3s-fs");
        self.child = Some(child);
        let t0 = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", self.port)).is_err() {
            let exited = self
                .child
                .as_mut()
                .and_then(|c| c.try_wait().ok().flatten());
            assert!(
                exited.is_none(),
                "s3s-fs exited: {exited:?} (port {} taken?)",
                self.port
            );
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "s3s-fs did not listen"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Kills the server: the outage.
    fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    fn endpoint(&self) -> String {
        format!("http://127.0.0.1:{}", self.port)
    }

    /// `graspd serve` on this bucket.
    fn graspd(&self, prefix: &str, extra: &[&str]) -> ServerProcess {
        let endpoint = self.endpoint();
        let store = format!("s3://{BUCKET}/{prefix}");
        let staging = self.staging.path().to_str().unwrap();
        let mut args = vec![
            "--no-preload",
            "--store-retries",
            "1",
            "--staging-dir",
            staging,
        ];
        args.extend_from_slice(extra);
        ServerProcess::spawn_env(Path::new(&store), &args, &self.aws_env(&endpoint))
    }

    fn aws_env<'a>(&self, endpoint: &'a str) -> [(&'static str, &'a str); 5] {
        [
            ("AWS_ACCESS_KEY_ID", ACCESS_KEY),
            ("AWS_SECRET_ACCESS_KEY", SECRET_KEY),
            ("AWS_REGION", "us-east-1"),
            ("AWS_ENDPOINT", endpoint),
            ("AWS_ALLOW_HTTP", "true"),
        ]
    }
}

impl Drop for S3Server {
    fn drop(&mut self) {
        self.kill();
    }
}

fn box_stl(size: f64) -> Vec<u8> {
    let raw = graspd_core::shapes::box_mesh_subdivided(nalgebra::Vector3::new(size, 0.04, 0.06), 4);
    let mut out = Vec::new();
    graspd_core::mesh::write_stl_binary(&raw, &mut out).unwrap();
    out
}

async fn upload(c: &reqwest::Client, s: &ServerProcess, name: &str, bytes: Vec<u8>) -> Value {
    let r = c
        .post(s.url(&format!("/v1/meshes?name={name}")))
        .body(bytes)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200, "{}", r.text().await.unwrap());
    r.json().await.unwrap()
}

/// A gravity-resistance score of one grasp across the box: the response status and body.
async fn score(c: &reqwest::Client, s: &ServerProcess, id: &str) -> (u16, Value) {
    let body = json!({
        "grasps": [{"contacts": [[-0.02, 0.0, 0.03], [0.02, 0.0, 0.03]]}],
        "settings": {"metrics": ["force_closure", "gravity_resistance"]}
    });
    let r = c
        .post(s.url(&format!("/v1/meshes/{id}/score")))
        .json(&body)
        .send()
        .await
        .unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

async fn get(c: &reqwest::Client, s: &ServerProcess, path: &str) -> (u16, Value) {
    let r = c.get(s.url(path)).send().await.unwrap();
    let status = r.status().as_u16();
    let text = r.text().await.unwrap();
    (
        status,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

async fn grpc(s: &ServerProcess) -> GraspPlannerClient<tonic::transport::Channel> {
    GraspPlannerClient::connect(format!("http://{}", s.grpc))
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_replicas_share_one_bucket() {
    let Some(bin) = s3s_fs_or_skip() else { return };
    let s3 = S3Server::start(bin);
    let a = s3.graspd("meshes", &[]);
    let b = s3.graspd("meshes", &[]);
    let c = reqwest::Client::new();

    // Uploaded to A: stored in the bucket as bytes + record, seen, scored and planned on B.
    let info = upload(&c, &a, "box.stl", box_stl(0.05)).await;
    let id = info["id"].as_str().unwrap().to_string();
    let dir = s3.root.path().join(BUCKET).join("meshes");
    assert!(dir.join(format!("{id}.mesh")).is_file());
    assert!(dir.join(format!("{id}.json")).is_file());
    let (status, on_b) = get(&c, &b, &format!("/v1/meshes/{id}")).await;
    assert_eq!(status, 200, "{on_b}");
    assert_eq!(on_b, info);
    let (status, page) = get(&c, &b, "/v1/meshes").await;
    assert_eq!(status, 200);
    assert_eq!(page["meshes"][0]["id"], id.as_str(), "{page}");

    let (status, scored) = score(&c, &b, &id).await;
    assert_eq!(status, 200, "{scored}");
    let first = &scored["results"][0]["score"];
    assert_eq!(first["force_closure"], true, "{scored}");
    assert!(
        first["gravity_resistance"].as_f64().unwrap() > 0.0,
        "{scored}"
    );
    let plan = json!({"gripper": "sawyer", "candidates": 60, "top": 2, "d_theta": 0.05,
                      "score": {"metrics": ["force_closure", "gravity_resistance"]}});
    let r = c
        .post(b.url(&format!("/v1/meshes/{id}/plan")))
        .json(&plan)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let planned: Value = r.json().await.unwrap();
    assert!(
        !planned["grasps"].as_array().unwrap().is_empty(),
        "{planned}"
    );

    // Uploaded over gRPC to B: listed by A, with pages across both meshes in id order.
    let mut gb = grpc(&b).await;
    let bytes = box_stl(0.03);
    let header = proto::UploadMeshRequest {
        payload: Some(proto::upload_mesh_request::Payload::Header(
            proto::UploadMeshHeader {
                name: "small.stl".into(),
                ..Default::default()
            },
        )),
    };
    let chunk = proto::UploadMeshRequest {
        payload: Some(proto::upload_mesh_request::Payload::Chunk(bytes.into())),
    };
    let small = gb
        .upload_mesh(futures::stream::iter([header, chunk]))
        .await
        .unwrap()
        .into_inner();
    let mut ids = [id.clone(), small.id.clone()];
    ids.sort();
    let (_, p1) = get(&c, &a, "/v1/meshes?page_size=1").await;
    assert_eq!(p1["meshes"][0]["id"], ids[0].as_str(), "{p1}");
    let token = p1["next_page_token"].as_str().unwrap();
    let (_, p2) = get(
        &c,
        &a,
        &format!("/v1/meshes?page_size=1&page_token={token}"),
    )
    .await;
    assert_eq!(p2["meshes"][0]["id"], ids[1].as_str(), "{p2}");

    // Committed uploads leave nothing in staging.
    let left: Vec<_> = std::fs::read_dir(s3.staging.path()).unwrap().collect();
    assert!(left.is_empty(), "staging files left: {left:?}");

    // Deleted on A: gone for B too (B never parsed it, so nothing is cached there).
    let r = c
        .delete(a.url(&format!("/v1/meshes/{}", small.id)))
        .send()
        .await
        .unwrap();
    assert!(r.status().is_success());
    let (status, _) = get(&c, &b, &format!("/v1/meshes/{}", small.id)).await;
    assert_eq!(status, 404);
    assert!(!dir.join(format!("{}.mesh", small.id)).exists());

    // A prefix is a namespace: a replica on another prefix sees nothing, and one on a prefix
    // nested inside `meshes/` is not seen by the replicas on `meshes/`.
    let other = s3.graspd("elsewhere", &[]);
    let (_, page) = get(&c, &other, "/v1/meshes").await;
    assert_eq!(page["meshes"], json!([]), "{page}");
    let nested = s3.graspd("meshes/nested", &[]);
    let inner = upload(&c, &nested, "inner.stl", box_stl(0.02)).await;
    let (_, page) = get(&c, &a, "/v1/meshes").await;
    let listed: Vec<&str> = page["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["id"].as_str().unwrap())
        .collect();
    assert_eq!(listed, [id.as_str()], "{page}");
    let (status, _) = get(
        &c,
        &nested,
        &format!("/v1/meshes/{}", inner["id"].as_str().unwrap()),
    )
    .await;
    assert_eq!(status, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_outage_is_unavailable_the_cache_still_serves_and_it_recovers() {
    let Some(bin) = s3s_fs_or_skip() else { return };
    let mut s3 = S3Server::start(bin);
    let a = s3.graspd("meshes", &[]);
    let b = s3.graspd("meshes", &[]);
    let c = reqwest::Client::new();

    // `cached` was uploaded to A (so A holds it parsed); `cold` to B only.
    let cached = upload(&c, &a, "cached.stl", box_stl(0.05)).await["id"]
        .as_str()
        .unwrap()
        .to_string();
    let cold = upload(&c, &b, "cold.stl", box_stl(0.045)).await["id"]
        .as_str()
        .unwrap()
        .to_string();
    assert_eq!(score(&c, &a, &cached).await.0, 200);

    s3.kill();
    let t0 = Instant::now();
    let (status, scored) = score(&c, &a, &cached).await;
    assert_eq!(
        status, 200,
        "the parsed mesh is served from the cache: {scored}"
    );
    assert_eq!(scored["results"][0]["score"]["force_closure"], true);

    let store = format!("s3://{BUCKET}/meshes");
    for (status, problem) in [
        score(&c, &a, &cold).await,
        get(&c, &a, &format!("/v1/meshes/{cold}")).await,
        get(&c, &a, "/v1/meshes").await,
    ] {
        assert_eq!(status, 503, "{problem}");
        let detail = problem["detail"].as_str().unwrap_or_default();
        assert!(detail.contains(&store), "the store is named: {problem}");
    }
    let r = c
        .post(a.url("/v1/meshes?name=new.stl"))
        .body(box_stl(0.04))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 503);
    let e = grpc(&a)
        .await
        .get_mesh(proto::GetMeshRequest {
            mesh_id: cold.clone(),
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), tonic::Code::Unavailable, "{e:?}");
    assert!(e.message().contains(&store), "{}", e.message());
    assert!(
        t0.elapsed() < Duration::from_secs(30),
        "failures come within seconds, not after minutes of retries: {:?}",
        t0.elapsed()
    );
    let (_, metrics) = get(&c, &a, "/metrics").await;
    let metrics = metrics.as_str().unwrap().to_string();
    assert!(metrics.contains("graspd_store_up 0"), "{metrics}");
    // Still alive and ready: the cache keeps serving what it holds.
    assert_eq!(get(&c, &a, "/healthz").await.0, 200);
    assert_eq!(get(&c, &a, "/readyz").await.0, 200);

    // The store comes back: so does everything, without restarting graspd.
    s3.resume();
    let (status, scored) = score(&c, &a, &cold).await;
    assert_eq!(status, 200, "{scored}");
    let fresh = upload(&c, &a, "new.stl", box_stl(0.04)).await;
    let (status, on_b) = get(
        &c,
        &b,
        &format!("/v1/meshes/{}", fresh["id"].as_str().unwrap()),
    )
    .await;
    assert_eq!(status, 200, "{on_b}");
    let (_, metrics) = get(&c, &a, "/metrics").await;
    assert!(metrics.as_str().unwrap().contains("graspd_store_up 1"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_bucket_or_secret_fails_at_start_with_the_reason() {
    let Some(bin) = s3s_fs_or_skip() else { return };
    let s3 = S3Server::start(bin);
    let endpoint = s3.endpoint();
    let run = |store: &str, secret: &str| {
        let mut env = s3.aws_env(&endpoint);
        env[1].1 = secret;
        let out = ServerProcess::command(Path::new(store))
            .arg("--no-preload")
            .envs(env)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{out:?}");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let e = run("s3://no-such-bucket/meshes", SECRET_KEY);
    assert!(
        e.contains("s3://no-such-bucket/meshes") && e.contains("cannot list the bucket"),
        "{e}"
    );
    let e = run(&format!("s3://{BUCKET}/meshes"), "not-the-secret");
    assert!(e.contains("cannot list the bucket"), "{e}");
    let e = run("ftp://host/x", SECRET_KEY);
    assert!(e.contains("unsupported scheme"), "{e}");
}

/// A scrape while the S3 server hangs (stopped with SIGSTOP: the kernel still accepts the
/// connections, nothing answers) answers after the 3 s bound on the store's usage, with
/// `graspd_store_up 0`; once the server answers again, so does the store's usage.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scrape_while_the_store_hangs_answers_within_seconds() {
    let Some(bin) = s3s_fs_or_skip() else { return };
    let s3 = S3Server::start(bin);
    let a = s3.graspd("meshes", &[]);
    let c = reqwest::Client::new();
    let pid = s3.child.as_ref().unwrap().id().to_string();
    let signal = |sig: &str| {
        let status = Command::new("kill").args([sig, &pid]).status().unwrap();
        assert!(status.success(), "kill {sig} {pid}: {status}");
    };
    signal("-STOP");
    let t0 = Instant::now();
    let (status, metrics) = get(&c, &a, "/metrics").await;
    let dt = t0.elapsed();
    signal("-CONT");
    assert_eq!(status, 200, "{metrics}");
    let metrics = metrics.as_str().unwrap();
    assert!(
        metrics.lines().any(|l| l == "graspd_store_up 0"),
        "{metrics}"
    );
    assert!(!metrics.contains("graspd_meshes_stored"), "{metrics}");
    assert!(
        dt >= Duration::from_millis(2900) && dt < Duration::from_secs(5),
        "the scrape took {dt:?}, not the 3 s bound"
    );
    let (status, metrics) = get(&c, &a, "/metrics").await;
    assert_eq!(status, 200);
    let metrics = metrics.as_str().unwrap();
    assert!(
        metrics.lines().any(|l| l == "graspd_store_up 1"),
        "{metrics}"
    );
}
