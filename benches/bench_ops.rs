//! Operations benchmarks (REST, loopback, server and client in this process on the same cores):
//!
//! 1. Middleware overhead: one gravity-resistance score request on a cached mesh, sequential,
//!    against the bare REST router (`graspd::rest::router`, no operations layer) and against
//!    the full server with the operations layer on (request ids, tracing spans into a sink
//!    subscriber at INFO, request metrics, bearer-key auth). Blocks of the two alternate.
//! 2. 2x saturation: robust force closure (N = 1000) score requests. First closed-loop with
//!    16 clients for 5 s gives the saturation rate R; then an open loop at 2R for 10 s (each
//!    request's latency counts from its scheduled send time, so there is no coordinated
//!    omission) gives the goodput, the share of 429s and the p99 of the accepted requests.
//!
//! `cargo run --release --example bench_ops [-- --json]`
//!
//! Built as the example `bench_ops` of graspd (declared in the root Cargo.toml; the source lives in
//! `benches/`): `target/release/examples/bench_ops`.

use graspd::server::{preload, start_with, OpsConfig, ServerConfig};
use graspd::service::{LocalStore, Service, ServiceConfig};
use serde_json::json;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

const BOX_ID: &str = "526471380e52a220bb69fdbc4ad16664";
const KEY: &str = "bench-key";

fn pct(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * p).round() as usize]
}

fn body(metric: &str) -> serde_json::Value {
    json!({"grasps": [{"contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]}],
           "settings": {"metrics": [metric], "samples": 1000}})
}

async fn one(client: &reqwest::Client, url: &str, body: &serde_json::Value, key: bool) -> u16 {
    let mut r = client.post(url).json(body);
    if key {
        r = r.bearer_auth(KEY);
    }
    match r.send().await {
        Ok(resp) => {
            let s = resp.status().as_u16();
            let _ = resp.bytes().await;
            s
        }
        Err(_) => 0,
    }
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let as_json = std::env::args().any(|a| a == "--json");
    // Spans and events are built and formatted (into a sink), as a server logging at INFO does.
    tracing_subscriber::fmt()
        .with_writer(std::io::sink)
        .with_max_level(tracing::Level::INFO)
        .init();
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes");
    let tmp = std::env::temp_dir().join(format!("graspd-bench-ops-{}", std::process::id()));

    // "off": the bare REST router over a service, no operations layer.
    let service = Service::new(
        ServiceConfig::default(),
        Arc::new(LocalStore::open(tmp.join("off")).unwrap()),
    )
    .unwrap();
    preload(&service, &meshes).await.unwrap();
    service.set_ready(true);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let off_addr = listener.local_addr().unwrap();
    tokio::spawn(async move {
        axum::serve(listener, graspd::rest::router(service))
            .await
            .unwrap();
    });

    // "on": the whole server, auth on.
    let on = start_with(
        ServerConfig {
            grpc_addr: "127.0.0.1:0".parse().unwrap(),
            http_addr: "127.0.0.1:0".parse().unwrap(),
            store: tmp.join("on").into(),
            preload: Some(meshes.clone()),
            service: ServiceConfig {
                compute_threads: 2,
                max_queue: 4,
                ..ServiceConfig::default()
            },
            ..ServerConfig::default()
        },
        OpsConfig {
            api_keys: vec![KEY.into()],
            ..OpsConfig::default()
        },
    )
    .await
    .unwrap();
    let client = reqwest::Client::new();
    let gr = body("gravity_resistance");
    let url_off = format!("http://{off_addr}/v1/meshes/{BOX_ID}/score");
    let url_on = format!("http://{}/v1/meshes/{BOX_ID}/score", on.http_addr);
    assert_eq!(one(&client, &url_on, &gr, false).await, 401, "auth is on");
    let (mut t_off, mut t_on) = (Vec::new(), Vec::new());
    for block in 0..20 {
        for (url, key, out) in [(&url_off, false, &mut t_off), (&url_on, true, &mut t_on)] {
            for i in 0..110 {
                let t = Instant::now();
                assert_eq!(one(&client, url, &gr, key).await, 200);
                if i >= 10 || block > 0 {
                    out.push(t.elapsed().as_secs_f64());
                }
            }
        }
    }
    let overhead = json!({
        "off": {"n": t_off.len(), "p50_ms": pct(&t_off, 0.5) * 1e3, "p99_ms": pct(&t_off, 0.99) * 1e3},
        "on": {"n": t_on.len(), "p50_ms": pct(&t_on, 0.5) * 1e3, "p99_ms": pct(&t_on, 0.99) * 1e3},
    });

    // Saturation rate, closed loop.
    let rfc = Arc::new(body("robust_force_closure"));
    let url = Arc::new(url_on.clone());
    let stop = Instant::now() + Duration::from_secs(5);
    let mut clients = Vec::new();
    for _ in 0..16 {
        let (client, url, rfc) = (client.clone(), url.clone(), rfc.clone());
        clients.push(tokio::spawn(async move {
            let (mut ok, mut rejected) = (0u64, 0u64);
            while Instant::now() < stop {
                match one(&client, &url, &rfc, true).await {
                    200 => ok += 1,
                    429 => {
                        rejected += 1;
                        tokio::time::sleep(Duration::from_millis(1)).await;
                    }
                    s => panic!("status {s}"),
                }
            }
            (ok, rejected)
        }));
    }
    let mut closed_ok = 0;
    for c in clients {
        closed_ok += c.await.unwrap().0;
    }
    let rate = closed_ok as f64 / 5.0;

    // Open loop at twice that rate.
    let target = 2.0 * rate;
    let period = Duration::from_secs_f64(1.0 / target);
    let t0 = Instant::now();
    let duration = Duration::from_secs(10);
    let mut tasks = Vec::new();
    let mut k = 0u64;
    while t0.elapsed() < duration {
        let scheduled = t0 + period.mul_f64(k as f64);
        k += 1;
        if let Some(wait) = scheduled.checked_duration_since(Instant::now()) {
            tokio::time::sleep(wait).await;
        }
        let (client, url, rfc) = (client.clone(), url.clone(), rfc.clone());
        tasks.push(tokio::spawn(async move {
            let s = one(&client, &url, &rfc, true).await;
            (s, scheduled.elapsed().as_secs_f64())
        }));
    }
    let sent = tasks.len();
    let (mut accepted, mut rejected, mut other) = (Vec::new(), 0usize, 0usize);
    for t in tasks {
        match t.await.unwrap() {
            (200, l) => accepted.push(l),
            (429, _) => rejected += 1,
            _ => other += 1,
        }
    }
    let saturation = json!({
        "closed_loop_clients": 16,
        "saturation_rps": rate,
        "open_loop_target_rps": target,
        "sent": sent,
        "achieved_send_rps": sent as f64 / duration.as_secs_f64(),
        "goodput_rps": accepted.len() as f64 / duration.as_secs_f64(),
        "share_429": rejected as f64 / sent as f64,
        "other_errors": other,
        "accepted_p50_ms": pct(&accepted, 0.5) * 1e3,
        "accepted_p99_ms": pct(&accepted, 0.99) * 1e3,
        "compute_threads": 2, "max_queue": 4,
    });
    let out = json!({"middleware_overhead_gr_score": overhead, "rfc_2x_saturation": saturation});
    if as_json {
        println!("{}", serde_json::to_string_pretty(&out).unwrap());
    } else {
        println!("{out:#}");
    }
    on.shutdown().await.unwrap();
    let _ = std::fs::remove_dir_all(tmp);
}
