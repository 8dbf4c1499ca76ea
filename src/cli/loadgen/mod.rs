//! `graspd loadgen`: drives a running server over gRPC or HTTP with score, plan, upload or
//! mixed requests, in a closed loop (`--concurrency`) or an open loop (`--rate`, no
//! coordinated omission), and reports throughput, latency percentiles (HDR histogram) and
//! errors by code, as a table or JSON.
//!
//! JSON report (`--json`, on stdout; keys are stable):
//!
//! ```text
//! {"transport": "grpc" | "http", "target": "127.0.0.1:50051",
//!  "scenario": "score" | "plan" | "upload" | "mixed",
//!  "mode": {"closed_loop": {"concurrency": 8}} | {"open_loop": {"rate": 100.0, "max_in_flight": 1000}},
//!  "target_rate_rps": 100.0 | null, "achieved_rate_rps": 99.9,
//!  "duration_s": 30.0, "warmup_s": 2.0, "warmup_requests": 200,
//!  "requests": 3000, "ok": 2997, "errors": {"RESOURCE_EXHAUSTED": 3},
//!  "throughput_rps": 99.9,
//!  "latency_ms": {"p50": .., "p90": .., "p99": .., "p99_9": .., "max": .., "mean": ..} | null,
//!  "operations": {"score": {"requests", "ok", "errors", "throughput_rps", "latency_ms"}, ...}}
//! ```
//!
//! `requests` are the requests scheduled in the measured window (after the warm-up), each
//! counted once as `ok` or under one error code: a gRPC code name (`RESOURCE_EXHAUSTED`), an
//! HTTP status (`429`), `timeout` (`--timeout` passed), `transport` / `connect` (no answer),
//! `client_backlog` (open loop: `--max-in-flight` requests were in flight when it was due,
//! so it was not sent), `item_error` (a grasp of a score answer was not scored),
//! `no_summary`, `bad_response`. Latencies are those of the successful requests, from their
//! scheduled send time to the end of the answer (a plan: its summary).

mod grpc;
mod http;
mod report;
mod schedule;
mod workload;

use super::output::{out, outln, CliError};
use super::serve::parse_duration;
use report::{Mode, Outcome, Progress, Recorder, Report, RunInfo};
use schedule::{Driver, Window};
use std::sync::Arc;
use std::time::{Duration, Instant};
use workload::{
    parse_mix, sample_file, Mix, Operation, PlanSpec, ScoreMetric, ScoreSpec, TargetMesh,
    UploadSource, Workload,
};

/// What the run sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scenario {
    /// Score grasps on a mesh.
    Score,
    /// Plan grasps on a mesh (the whole stream, to the summary).
    Plan,
    /// Upload distinct generated meshes.
    Upload,
    /// Score, plan and upload, drawn by the `--mix` weights.
    Mixed,
}

impl Scenario {
    fn name(self) -> &'static str {
        match self {
            Scenario::Score => "score",
            Scenario::Plan => "plan",
            Scenario::Upload => "upload",
            Scenario::Mixed => "mixed",
        }
    }
}

/// Arguments of `graspd loadgen`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("server").required(true).args(["grpc_addr", "http_addr"])))]
pub struct Args {
    /// Drive the gRPC API at HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub grpc_addr: Option<String>,
    /// Drive the REST API at HOST:PORT (or a base URL, http:// or https://).
    #[arg(long, value_name = "HOST:PORT")]
    pub http_addr: Option<String>,
    /// What to send.
    #[arg(long, value_enum, default_value = "score")]
    pub scenario: Scenario,
    /// Weights of the operations of `--scenario mixed` [default: score=80,plan=10,upload=10].
    #[arg(long, value_parser = parse_mix)]
    pub mix: Option<Mix>,
    /// Metric of the score requests: gravity (gravity resistance) or rfc (robust force
    /// closure).
    #[arg(long, value_enum, default_value = "gravity")]
    pub metric: ScoreMetric,
    /// Monte Carlo samples of `--metric rfc`.
    #[arg(long, default_value_t = 1000)]
    pub samples: u32,
    /// Grasps per score request.
    #[arg(long, default_value_t = 1)]
    pub grasps: usize,
    /// Score and plan on this stored mesh. Default: upload a generated box (score) and pawn
    /// (plan) at start and use them.
    #[arg(long, value_name = "ID")]
    pub mesh_id: Option<String>,
    /// Candidates of each plan.
    #[arg(long, default_value_t = 100)]
    pub plan_candidates: u32,
    /// Monte Carlo samples of the plans' ranking metric (robust force closure).
    #[arg(long, default_value_t = 100)]
    pub plan_samples: u32,
    /// Grasps returned by each plan.
    #[arg(long, default_value_t = 3)]
    pub plan_top: u32,
    /// Face subdivisions of the uploaded boxes (12 n² triangles).
    #[arg(long, default_value_t = 8)]
    pub upload_subdivisions: usize,
    /// Closed loop: this many requests in flight, each sent when another ends [default: 8].
    #[arg(long, conflicts_with = "rate")]
    pub concurrency: Option<usize>,
    /// Open loop: send this many requests per second on a fixed schedule.
    #[arg(long, value_name = "REQ/S")]
    pub rate: Option<f64>,
    /// Open loop: requests due while this many are in flight are not sent and count as the
    /// error `client_backlog`.
    #[arg(long, default_value_t = 1000, requires = "rate")]
    pub max_in_flight: usize,
    /// Measured duration (`30s`, `500ms`, `2m`).
    #[arg(long, default_value = "30s", value_parser = parse_duration)]
    pub duration: Duration,
    /// Warm-up before it, not in the report.
    #[arg(long, default_value = "2s", value_parser = parse_duration)]
    pub warmup: Duration,
    /// Deadline of each request (sent to the server too); past it the request fails as
    /// `timeout`.
    #[arg(long, default_value = "10s", value_parser = parse_duration)]
    pub timeout: Duration,
    /// API key, sent as `Authorization: Bearer KEY`.
    #[arg(
        long,
        value_name = "KEY",
        env = "GRASPD_LOADGEN_API_KEY",
        hide_env_values = true
    )]
    pub api_key: Option<String>,
    /// Seed of the operation draws, the score and plan requests.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// No progress line on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// A request failure: the code it is counted under and, for setup errors, a message.
#[derive(Debug, Clone)]
pub struct CallError {
    /// The report's error code.
    pub code: String,
    /// What happened.
    pub message: String,
}

impl CallError {
    /// An error counted under `code`.
    pub fn new(code: impl Into<String>, message: impl Into<String>) -> CallError {
        CallError {
            code: code.into(),
            message: message.into(),
        }
    }
}

/// A connected client of either API.
pub enum Target {
    /// gRPC.
    Grpc(grpc::GrpcTarget),
    /// REST, with the serialised request bodies.
    Http(http::HttpTarget, http::Bodies),
}

impl Target {
    /// Sends one request of `op`, within `timeout`.
    pub async fn call(&self, op: Operation, w: &Workload) -> Outcome {
        let call = async {
            match self {
                Target::Grpc(c) => c.call(op, w).await,
                Target::Http(c, bodies) => c.call(op, w, bodies).await,
            }
        };
        match tokio::time::timeout(w.timeout, call).await {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(e.code),
            Err(_) => Err("timeout".into()),
        }
    }
}

/// Uploads `file` or names the failure.
async fn upload(
    target: &Target,
    what: &str,
    file: &workload::MeshFile,
) -> Result<TargetMesh, String> {
    let r = match target {
        Target::Grpc(c) => c.upload(file).await,
        Target::Http(c, _) => c.upload(file).await,
    };
    r.map_err(|e| format!("cannot upload the {what} mesh: {}", e.message))
}

/// The meshes of the score and plan requests: `--mesh-id`, or generated and uploaded.
async fn meshes(target: &Target, a: &Args, mix: &Mix) -> Result<(TargetMesh, TargetMesh), String> {
    if let Some(id) = &a.mesh_id {
        let r = match target {
            Target::Grpc(c) => c.get_mesh(id).await,
            Target::Http(c, _) => c.get_mesh(id).await,
        };
        let m = r.map_err(|e| format!("--mesh-id {id}: {}", e.message))?;
        return Ok((m.clone(), m));
    }
    let none = TargetMesh {
        id: String::new(),
        min: [0.0; 3],
        max: [0.0; 3],
    };
    let uses = |op| mix.operations().any(|o| o == op);
    let score = match uses(Operation::Score) {
        true => upload(target, "box", &sample_file("box")).await?,
        false => none.clone(),
    };
    let plan = match uses(Operation::Plan) {
        true => upload(target, "pawn", &sample_file("pawn")).await?,
        false => none,
    };
    Ok((score, plan))
}

/// The operation weights of `--scenario mixed` without `--mix`.
const DEFAULT_MIX: &str = "score=80,plan=10,upload=10";

fn check(a: &Args) -> Result<(), String> {
    if a.mix.is_some() && a.scenario != Scenario::Mixed {
        return Err("--mix needs --scenario mixed".into());
    }
    const DAY: Duration = Duration::from_secs(86_400);
    if a.duration.is_zero() || a.duration > DAY || a.warmup > DAY {
        return Err("--duration must be positive, and it and --warmup at most 24h".into());
    }
    if a.timeout.is_zero() || a.timeout > DAY {
        return Err("--timeout must be positive and at most 24h".into());
    }
    if let Some(r) = a.rate {
        if !(r.is_finite() && (1e-3..=1e6).contains(&r)) {
            return Err(format!(
                "--rate {r}: must be between 0.001 and 1000000 requests per second"
            ));
        }
    }
    let within = |v: usize, max: usize| (1..=max).contains(&v);
    if !a.concurrency.is_none_or(|c| within(c, 100_000)) || !within(a.max_in_flight, 1_000_000) {
        return Err("--concurrency must be 1 to 100000, --max-in-flight 1 to 1000000".into());
    }
    if !within(a.grasps, 100_000)
        || !within(a.plan_candidates as usize, 100_000)
        || !within(a.plan_top as usize, 10_000)
    {
        return Err(
            "--grasps and --plan-candidates must be 1 to 100000, --plan-top 1 to 10000".into(),
        );
    }
    if !within(a.upload_subdivisions, 256) {
        return Err("--upload-subdivisions must be 1 to 256 (12 n² triangles)".into());
    }
    Ok(())
}

/// Runs the load test and prints the report. Errors (bad arguments, the server not
/// reachable or refusing the setup uploads) end the command with exit code 2 before any
/// load is sent; request errors during the run are in the report.
pub fn run(a: Args) -> Result<(), CliError> {
    check(&a)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .thread_name("graspd-loadgen")
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the runtime: {e}"))?;
    let report = rt.block_on(drive(&a))?;
    if a.json {
        let doc = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        outln!("{doc}")?;
    } else {
        out!("{}", report.text())?;
    }
    Ok(())
}

async fn drive(a: &Args) -> Result<Report, String> {
    // Ctrl-C stops sending and reports what was measured; a second one exits at once. The
    // handler is installed first, so a Ctrl-C during the set-up is a clean stop too.
    let stop = tokio_util::sync::CancellationToken::new();
    let stopped_at = Arc::new(std::sync::Mutex::new(None::<Instant>));
    let signal = {
        let (stop, stopped_at, quiet) = (stop.clone(), stopped_at.clone(), a.quiet);
        tokio::spawn(async move {
            if tokio::signal::ctrl_c().await.is_ok() {
                *stopped_at.lock().unwrap_or_else(|e| e.into_inner()) = Some(Instant::now());
                stop.cancel();
                if !quiet {
                    eprintln!(
                        "\ninterrupted: waiting for the requests in flight (Ctrl-C again to quit)"
                    );
                }
                if tokio::signal::ctrl_c().await.is_ok() {
                    std::process::exit(130);
                }
            }
        })
    };
    let api_key = a.api_key.as_deref();
    let (transport, addr, client) = match (&a.grpc_addr, &a.http_addr) {
        (Some(addr), _) => {
            let c = grpc::GrpcTarget::connect(addr, api_key, a.timeout).await?;
            ("grpc", addr, Target::Grpc(c))
        }
        (None, Some(addr)) => {
            let c = http::HttpTarget::connect(addr, api_key, a.timeout).await?;
            let empty = http::Bodies::empty();
            ("http", addr, Target::Http(c, empty))
        }
        (None, None) => return Err("give --grpc-addr or --http-addr".into()),
    };
    let mix = match a.scenario {
        Scenario::Score => Mix::only(Operation::Score),
        Scenario::Plan => Mix::only(Operation::Plan),
        Scenario::Upload => Mix::only(Operation::Upload),
        Scenario::Mixed => match &a.mix {
            Some(mix) => mix.clone(),
            None => parse_mix(DEFAULT_MIX)?,
        },
    };
    let (score_mesh, plan_mesh) = meshes(&client, a, &mix).await?;
    let nonce = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
        ^ a.seed;
    let workload = Arc::new(Workload {
        mix,
        score_mesh,
        plan_mesh,
        score: ScoreSpec {
            metric: a.metric,
            samples: a.samples,
            grasps: a.grasps,
            seed: a.seed,
        },
        plan: PlanSpec {
            candidates: a.plan_candidates,
            samples: a.plan_samples,
            top: a.plan_top,
            seed: a.seed,
        },
        uploads: UploadSource::new(nonce, a.upload_subdivisions),
        timeout: a.timeout,
    });
    let target = Arc::new(match client {
        Target::Http(c, _) => Target::Http(c, http::Bodies::new(&workload)),
        grpc => grpc,
    });
    let mode = match a.rate {
        Some(rate) => Mode::OpenLoop {
            rate,
            max_in_flight: a.max_in_flight,
        },
        None => Mode::ClosedLoop {
            concurrency: a.concurrency.unwrap_or(8),
        },
    };
    let window = Window::starting_now(a.warmup, a.duration);
    let recorder = Arc::new(Recorder::new(
        window.measure_from,
        workload.mix.operations(),
    ));
    let progress = (!a.quiet).then(|| {
        let recorder = recorder.clone();
        let (warmup, duration) = (a.warmup, a.duration);
        tokio::spawn(async move {
            let mut p = Progress::new();
            let mut tick = tokio::time::interval(p.interval());
            tick.tick().await;
            loop {
                tick.tick().await;
                p.print(&recorder, window.start.elapsed(), warmup, duration);
            }
        })
    });
    let driver = Driver {
        target,
        workload,
        recorder: recorder.clone(),
        window,
        seed: a.seed,
        stop,
    };
    match mode {
        Mode::ClosedLoop { concurrency } => schedule::closed_loop(driver, concurrency).await,
        Mode::OpenLoop {
            rate,
            max_in_flight,
        } => schedule::open_loop(driver, rate, max_in_flight).await,
    }
    if let Some(p) = progress {
        p.abort();
        Progress::new().finish();
    }
    signal.abort();
    let stopped_at = *stopped_at.lock().unwrap_or_else(|e| e.into_inner());
    let duration = match stopped_at {
        Some(t) if t < window.end => t.saturating_duration_since(window.measure_from),
        _ => a.duration,
    };
    let info = RunInfo {
        transport,
        target: addr.clone(),
        scenario: a.scenario.name(),
        mode,
        duration,
        warmup: a.warmup,
        interrupted: stopped_at.is_some_and(|t| t < window.end),
    };
    Ok(Report::new(info, &recorder))
}
