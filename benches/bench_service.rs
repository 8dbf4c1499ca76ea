//! Service latency: one score request (gravity resistance, and robust force closure with
//! N = 1000) over REST and over gRPC on a cached mesh, sequential requests on one keep-alive
//! connection (low load), p50/p99; and the time to the first streamed event and the first
//! streamed grasp of a plan on the pawn, over both transports.
//!
//! The server runs in this process (same 2 cores as the client), on ephemeral loopback ports,
//! with the sample meshes preloaded.
//!
//! `cargo run --release --example bench_service [-- --json] [--reps N]`
//!
//! Built as the example `bench_service` of graspd (declared in the root Cargo.toml; the source
//! lives in `benches/`): `target/release/examples/bench_service`.

use futures::StreamExt;
use graspd::grpc::proto;
use graspd::server::{start, ServerConfig};
use graspd::service::ServiceConfig;
use serde_json::json;
use std::path::Path;
use std::time::Instant;

const BOX_ID: &str = "526471380e52a220bb69fdbc4ad16664";
const PAWN_ID: &str = "32408f580a44e83d34fdd0e4783b1c1c";

fn percentile(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * p).round() as usize]
}

fn row(name: &str, ts: &[f64]) -> serde_json::Value {
    json!({"case": name, "n": ts.len(), "p50_ms": percentile(ts, 0.5) * 1e3,
           "p99_ms": percentile(ts, 0.99) * 1e3, "min_ms": percentile(ts, 0.0) * 1e3})
}

fn contacts() -> [[f64; 3]; 2] {
    [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let as_json = args.iter().any(|a| a == "--json");
    let reps: usize = args
        .iter()
        .position(|a| a == "--reps")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    let store = std::env::temp_dir().join(format!("graspd-bench-{}", std::process::id()));
    let running = start(ServerConfig {
        grpc_addr: "127.0.0.1:0".parse().unwrap(),
        http_addr: "127.0.0.1:0".parse().unwrap(),
        store: store.clone().into(),
        preload: Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes")),
        service: ServiceConfig::default(),
        ..ServerConfig::default()
    })
    .await
    .expect("start the server");
    let http = format!("http://{}", running.http_addr);
    let client = reqwest::Client::new();
    let mut grpc = proto::grasp_planner_client::GraspPlannerClient::connect(format!(
        "http://{}",
        running.grpc_addr
    ))
    .await
    .unwrap();
    let mut rows = Vec::new();

    for (metric, samples, n) in [
        ("gravity_resistance", 1000usize, reps),
        ("robust_force_closure", 1000, reps / 5),
    ] {
        let body = json!({"grasps": [{"contacts": contacts()}],
                          "settings": {"metrics": [metric], "samples": samples}});
        let url = format!("{http}/v1/meshes/{BOX_ID}/score");
        let mut ts = Vec::new();
        for i in 0..n + 20 {
            let t = Instant::now();
            let r = client.post(&url).json(&body).send().await.unwrap();
            assert!(r.status().is_success());
            let _ = r.bytes().await.unwrap();
            if i >= 20 {
                ts.push(t.elapsed().as_secs_f64());
            }
        }
        rows.push(row(&format!("REST score, {metric}"), &ts));

        let m = match metric {
            "gravity_resistance" => proto::Metric::GravityResistance,
            _ => proto::Metric::RobustForceClosure,
        };
        let req = proto::ScoreGraspsRequest {
            mesh_id: BOX_ID.into(),
            grasps: vec![proto::Grasp {
                contacts: contacts().iter().flatten().copied().collect(),
                ..Default::default()
            }],
            settings: Some(proto::ScoreSettings {
                metrics: vec![m as i32],
                samples: Some(samples as u32),
                ..Default::default()
            }),
        };
        let mut ts = Vec::new();
        for i in 0..n + 20 {
            let t = Instant::now();
            let mut s = grpc.score_grasps(req.clone()).await.unwrap().into_inner();
            let mut k = 0;
            while let Some(item) = s.next().await {
                item.unwrap();
                k += 1;
            }
            assert_eq!(k, 1);
            if i >= 20 {
                ts.push(t.elapsed().as_secs_f64());
            }
        }
        rows.push(row(&format!("gRPC score, {metric}"), &ts));
    }

    // Time to the first event and the first grasp of a plan on the pawn (the default plan:
    // 1000 antipodal candidates, robust force closure N = 1000, sawyer).
    let plan_reps = 10;
    let (mut rest_first, mut rest_grasp, mut rest_total) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..plan_reps {
        let t = Instant::now();
        let r = client
            .post(format!("{http}/v1/meshes/{PAWN_ID}/plan"))
            .header("accept", "application/x-ndjson")
            .json(&json!({"gripper": "sawyer"}))
            .send()
            .await
            .unwrap();
        let mut body = r.bytes_stream();
        let (mut first, mut grasp) = (None, None);
        let mut buf = Vec::new();
        while let Some(chunk) = body.next().await {
            let chunk = chunk.unwrap();
            first.get_or_insert(t.elapsed().as_secs_f64());
            buf.extend_from_slice(&chunk);
            if grasp.is_none() && String::from_utf8_lossy(&buf).contains("\"event\":\"grasp\"") {
                grasp = Some(t.elapsed().as_secs_f64());
            }
        }
        rest_total.push(t.elapsed().as_secs_f64());
        rest_first.push(first.unwrap());
        rest_grasp.push(grasp.unwrap());
    }
    rows.push(row("REST plan (pawn), first event", &rest_first));
    rows.push(row("REST plan (pawn), first grasp", &rest_grasp));
    rows.push(row("REST plan (pawn), whole stream", &rest_total));
    let (mut g_first, mut g_grasp, mut g_total) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..plan_reps {
        let t = Instant::now();
        let mut s = grpc
            .plan_grasps(proto::PlanGraspsRequest {
                mesh_id: PAWN_ID.into(),
                gripper: Some(proto::Gripper {
                    name: "sawyer".into(),
                    ..Default::default()
                }),
                ..Default::default()
            })
            .await
            .unwrap()
            .into_inner();
        let (mut first, mut grasp) = (None, None);
        while let Some(ev) = s.next().await {
            let ev = ev.unwrap();
            first.get_or_insert(t.elapsed().as_secs_f64());
            if grasp.is_none()
                && matches!(ev.event, Some(proto::plan_grasps_event::Event::Grasp(_)))
            {
                grasp = Some(t.elapsed().as_secs_f64());
            }
        }
        g_total.push(t.elapsed().as_secs_f64());
        g_first.push(first.unwrap());
        g_grasp.push(grasp.unwrap());
    }
    rows.push(row("gRPC plan (pawn), first event", &g_first));
    rows.push(row("gRPC plan (pawn), first grasp", &g_grasp));
    rows.push(row("gRPC plan (pawn), whole stream", &g_total));

    if as_json {
        println!("{}", serde_json::to_string_pretty(&rows).unwrap());
    } else {
        println!("| case | n | p50 (ms) | p99 (ms) | min (ms) |");
        println!("|---|---|---|---|---|");
        for r in &rows {
            println!(
                "| {} | {} | {:.3} | {:.3} | {:.3} |",
                r["case"].as_str().unwrap(),
                r["n"],
                r["p50_ms"].as_f64().unwrap(),
                r["p99_ms"].as_f64().unwrap(),
                r["min_ms"].as_f64().unwrap()
            );
        }
    }
    running.shutdown().await.unwrap();
    let _ = std::fs::remove_dir_all(store);
}
