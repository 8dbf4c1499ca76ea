//! `graspd loadgen` against a real `graspd serve` child process: the report's counts,
//! percentiles and rates, each scenario over gRPC and HTTP, the open loop's schedule, the
//! overload errors, and the setup errors (exit code 2).

use crate::common::process::ServerProcess;
use serde_json::Value;
use std::process::{Command, Output};

fn run_loadgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_graspd"))
        .arg("loadgen")
        .args(args)
        .output()
        .expect("run graspd loadgen")
}

/// Runs a 2 s measured load (no warm-up) and parses its JSON report.
fn loadgen(args: &[&str]) -> Value {
    let mut all = vec!["--json", "--quiet", "--duration", "2s", "--warmup", "0s"];
    all.extend_from_slice(args);
    let out = run_loadgen(&all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {:?}\n{stderr}", out.status);
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stdout)))
}

fn server(extra: &[&str]) -> (tempfile::TempDir, ServerProcess) {
    let dir = tempfile::tempdir().unwrap();
    let s = ServerProcess::spawn(&dir.path().join("store"), extra);
    (dir, s)
}

fn grpc(s: &ServerProcess) -> String {
    s.grpc.to_string()
}

fn http(s: &ServerProcess) -> String {
    s.http.to_string()
}

/// Percentiles in order, counts that add up, no errors, every operation answered.
fn assert_clean(r: &Value, operations: &[&str]) {
    assert_eq!(r["errors"], serde_json::json!({}), "{r:#}");
    assert!(r["requests"].as_u64().unwrap() > 0, "{r:#}");
    assert_eq!(r["ok"], r["requests"], "{r:#}");
    assert_percentiles(&r["latency_ms"]);
    let ops = r["operations"].as_object().unwrap();
    let names: Vec<&str> = ops.keys().map(String::as_str).collect();
    assert_eq!(names, operations, "{r:#}");
    let mut requests = 0;
    for (name, op) in ops {
        assert!(op["ok"].as_u64().unwrap() > 0, "{name}: {r:#}");
        assert_eq!(op["ok"], op["requests"], "{name}: {r:#}");
        assert_percentiles(&op["latency_ms"]);
        requests += op["requests"].as_u64().unwrap();
    }
    assert_eq!(r["requests"].as_u64().unwrap(), requests, "{r:#}");
    let d = r["duration_s"].as_f64().unwrap();
    assert!((d - 2.0).abs() < 1e-6, "{r:#}");
    let rps = r["throughput_rps"].as_f64().unwrap();
    assert!((rps - r["ok"].as_f64().unwrap() / d).abs() < 1e-6, "{r:#}");
}

fn assert_percentiles(l: &Value) {
    let v = |k: &str| l[k].as_f64().unwrap_or_else(|| panic!("no {k} in {l}"));
    let (p50, p90, p99, p999, max) = (v("p50"), v("p90"), v("p99"), v("p99_9"), v("max"));
    assert!(p50 > 0.0, "{l}");
    assert!(
        p50 <= p90 && p90 <= p99 && p99 <= p999 && p999 <= max,
        "{l}"
    );
}

/// Number of the server's stored meshes (every page).
fn mesh_count(s: &ServerProcess) -> usize {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let (mut n, mut token) = (0, String::new());
        loop {
            let page: Value =
                reqwest::get(s.url(&format!("/v1/meshes?page_size=1000&page_token={token}")))
                    .await
                    .unwrap()
                    .json()
                    .await
                    .unwrap();
            n += page["meshes"].as_array().unwrap().len();
            token = page["next_page_token"].as_str().unwrap().to_string();
            if token.is_empty() {
                return n;
            }
        }
    })
}

#[test]
fn grpc_score_closed_loop() {
    // Saturates the server: never beside a test that times answers under its own load.
    let _cores = crate::common::busy_cores();
    let (_d, s) = server(&[]);
    let r = loadgen(&["--grpc-addr", &grpc(&s), "--concurrency", "4"]);
    assert_eq!(r["transport"], "grpc");
    assert_eq!(r["scenario"], "score");
    assert_eq!(r["mode"]["closed_loop"]["concurrency"], 4, "{r:#}");
    assert_eq!(r["target_rate_rps"], Value::Null);
    assert_clean(&r, &["score"]);
    // Robust force closure: the Monte Carlo metric, the same counts.
    let r = loadgen(&[
        "--grpc-addr",
        &grpc(&s),
        "--metric",
        "rfc",
        "--samples",
        "200",
        "--grasps",
        "3",
    ]);
    assert_clean(&r, &["score"]);
}

#[test]
fn http_score_open_loop_keeps_the_rate() {
    let (_d, s) = server(&[]);
    let r = loadgen(&["--http-addr", &http(&s), "--rate", "50"]);
    assert_eq!(r["transport"], "http");
    assert_eq!(r["mode"]["open_loop"]["rate"], 50.0, "{r:#}");
    assert_eq!(r["target_rate_rps"], 50.0);
    assert_clean(&r, &["score"]);
    let achieved = r["achieved_rate_rps"].as_f64().unwrap();
    assert!((37.5..=62.5).contains(&achieved), "{r:#}");
    let requests = r["requests"].as_u64().unwrap();
    assert!((75..=125).contains(&requests), "50/s for 2 s: {r:#}");
}

#[test]
fn plan_over_both_transports() {
    // Saturates the server: never beside a test that times answers under its own load.
    let _cores = crate::common::busy_cores();
    let (_d, s) = server(&[]);
    for (flag, addr) in [("--grpc-addr", grpc(&s)), ("--http-addr", http(&s))] {
        let r = loadgen(&[
            flag,
            &addr,
            "--scenario",
            "plan",
            "--concurrency",
            "2",
            "--plan-candidates",
            "50",
        ]);
        assert_eq!(r["scenario"], "plan");
        assert_clean(&r, &["plan"]);
    }
}

#[test]
fn uploads_are_stored() {
    // Saturates the server: never beside a test that times answers under its own load.
    let _cores = crate::common::busy_cores();
    let (_d, s) = server(&["--no-preload"]);
    let mut expected = mesh_count(&s);
    assert_eq!(expected, 0);
    for (flag, addr) in [("--grpc-addr", grpc(&s)), ("--http-addr", http(&s))] {
        let r = loadgen(&[flag, &addr, "--scenario", "upload", "--concurrency", "2"]);
        assert_clean(&r, &["upload"]);
        // Every upload is a distinct mesh: the store grew by each one.
        expected += r["ok"].as_u64().unwrap() as usize;
        assert_eq!(mesh_count(&s), expected, "{flag}: {r:#}");
    }
}

#[test]
fn mixed_runs_every_operation() {
    // Saturates the server: never beside a test that times answers under its own load.
    let _cores = crate::common::busy_cores();
    let (_d, s) = server(&[]);
    for (flag, addr) in [("--grpc-addr", grpc(&s)), ("--http-addr", http(&s))] {
        let r = loadgen(&[
            flag,
            &addr,
            "--scenario",
            "mixed",
            "--mix",
            "score=60,plan=20,upload=20",
            "--plan-candidates",
            "50",
        ]);
        assert_eq!(r["scenario"], "mixed");
        assert_clean(&r, &["plan", "score", "upload"]);
    }
}

#[test]
fn overload_is_reported_by_code() {
    // Saturates the server: never beside a test that times answers under its own load.
    let _cores = crate::common::busy_cores();
    let (_d, s) = server(&["--compute-threads", "1", "--max-queue", "0"]);
    for (flag, addr, code) in [
        ("--grpc-addr", grpc(&s), "RESOURCE_EXHAUSTED"),
        ("--http-addr", http(&s), "429"),
    ] {
        let r = loadgen(&[flag, &addr, "--scenario", "plan", "--concurrency", "8"]);
        let refused = r["errors"][code].as_u64().unwrap_or(0);
        assert!(refused > 0, "{code}: {r:#}");
        assert_eq!(r["operations"]["plan"]["errors"][code], refused, "{r:#}");
        let errors: u64 = r["errors"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum();
        assert_eq!(
            r["ok"].as_u64().unwrap() + errors,
            r["requests"].as_u64().unwrap()
        );
        assert!(
            r["ok"].as_u64().unwrap() > 0,
            "one plan at a time still runs: {r:#}"
        );
    }
}

#[test]
fn setup_errors_exit_2() {
    // Nothing listens on port 1.
    for flag in ["--grpc-addr", "--http-addr"] {
        let out = run_loadgen(&[flag, "127.0.0.1:1", "--duration", "1s", "--quiet"]);
        assert_eq!(out.status.code(), Some(2), "{flag}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("127.0.0.1:1"), "{err}");
        assert!(out.stdout.is_empty());
    }
    // Exactly one server address.
    let out = run_loadgen(&["--duration", "1s"]);
    assert_eq!(out.status.code(), Some(2));
    let out = run_loadgen(&["--grpc-addr", "a:1", "--http-addr", "b:2"]);
    assert_eq!(out.status.code(), Some(2));
    // An unknown mesh id.
    let (_d, s) = server(&["--no-preload"]);
    let out = run_loadgen(&[
        "--http-addr",
        &http(&s),
        "--mesh-id",
        "0123456789abcdef0123456789abcdef",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not found"));
}

#[test]
fn open_loop_keeps_its_schedule_past_max_in_flight() {
    // Saturates the server: never beside a test that times answers under its own load.
    let _cores = crate::common::busy_cores();
    let (_d, s) = server(&["--compute-threads", "1"]);
    // Plans take longer than the 10 ms between sends, with at most one in flight: the
    // requests due meanwhile are not delayed but counted as client_backlog.
    let r = loadgen(&[
        "--grpc-addr",
        &grpc(&s),
        "--scenario",
        "plan",
        "--rate",
        "100",
        "--max-in-flight",
        "1",
        "--plan-candidates",
        "200",
    ]);
    assert_eq!(r["mode"]["open_loop"]["max_in_flight"], 1, "{r:#}");
    let requests = r["requests"].as_u64().unwrap();
    assert!((150..=250).contains(&requests), "100/s for 2 s: {r:#}");
    let backlog = r["errors"]["client_backlog"].as_u64().unwrap_or(0);
    assert!(backlog > 0, "{r:#}");
    let ok = r["ok"].as_u64().unwrap();
    assert!(ok > 0, "{r:#}");
    assert_eq!(ok + backlog, requests, "{r:#}");
}

#[test]
fn ctrl_c_stops_early_with_a_report() {
    let (_d, s) = server(&[]);
    let child = Command::new(env!("CARGO_BIN_EXE_graspd"))
        .args(["loadgen", "--http-addr", &http(&s), "--json", "--quiet"])
        .args(["--duration", "60s", "--warmup", "0s", "--rate", "50"])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{:?}", out.status);
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["interrupted"], true, "{r:#}");
    let d = r["duration_s"].as_f64().unwrap();
    assert!(d > 0.3 && d < 5.0, "{r:#}");
    assert!(r["ok"].as_u64().unwrap() > 0, "{r:#}");
    assert_eq!(r["errors"], serde_json::json!({}), "{r:#}");
}
