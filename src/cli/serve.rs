//! `graspd serve`: the gRPC + REST server over the service layer.

use super::output::{outln, CliError};
use graspd::middleware::tls::TlsFiles;
use graspd::server::{start_with, OpsConfig, ServerConfig};
use graspd::service::{ObjectStoreOptions, RequestLimits, ServiceConfig, StoreSpec};
use graspd_core::mesh::MeshLimits;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Log line format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line (with the request span's fields: request_id, route, ...).
    Json,
}

/// Arguments of `graspd serve`. Every flag has a `GRASPD_*` environment fallback.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// gRPC listen address (HOST:PORT).
    #[arg(long, env = "GRASPD_GRPC_ADDR", default_value = "127.0.0.1:50051")]
    pub grpc_addr: SocketAddr,
    /// HTTP (REST) listen address (HOST:PORT).
    #[arg(long, env = "GRASPD_HTTP_ADDR", default_value = "127.0.0.1:8080")]
    pub http_addr: SocketAddr,
    /// Mesh store: a directory (created if missing) or an object-store URL shared by
    /// replicas: `s3://BUCKET/PREFIX` (with AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY,
    /// AWS_REGION, and AWS_ENDPOINT + AWS_ALLOW_HTTP=true for an S3-compatible server),
    /// `gs://BUCKET/PREFIX`, `az://CONTAINER/PREFIX`.
    #[arg(long, env = "GRASPD_STORE", default_value = "data")]
    pub store: StoreSpec,
    /// Directory for uploads in progress with an object store (default: the system temporary
    /// directory). A directory store always stages in STORE/staging, on its own file system,
    /// so that a commit is a rename.
    #[arg(long, env = "GRASPD_STAGING_DIR")]
    pub staging_dir: Option<PathBuf>,
    /// Timeout of one object-store request: `10s`, `500ms`, ...
    #[arg(long, env = "GRASPD_STORE_TIMEOUT", default_value = "10s", value_parser = parse_duration)]
    pub store_timeout: Duration,
    /// Retries of a failed object-store request (exponential back-off, within 5 s).
    #[arg(long, env = "GRASPD_STORE_RETRIES", default_value_t = 2)]
    pub store_retries: usize,
    /// Upload the mesh files of this directory at start-up (idempotent).
    #[arg(long, env = "GRASPD_PRELOAD", default_value = "meshes")]
    pub preload: PathBuf,
    /// Preload nothing.
    #[arg(long, env = "GRASPD_NO_PRELOAD")]
    pub no_preload: bool,
    /// Budget of the parsed-mesh cache, in bytes (suffixes K, M, G: powers of 1024).
    #[arg(long, env = "GRASPD_CACHE_BYTES", default_value = "1G", value_parser = parse_bytes)]
    pub cache_bytes: u64,
    /// Threads of the compute pool (0: one per core).
    #[arg(long, env = "GRASPD_COMPUTE_THREADS", default_value_t = 0)]
    pub compute_threads: usize,
    /// Largest accepted mesh upload, in bytes (suffixes K, M, G).
    #[arg(long, env = "GRASPD_MAX_MESH_BYTES", default_value = "512M", value_parser = parse_bytes)]
    pub max_mesh_bytes: u64,
    /// Largest accepted number of triangles in a mesh.
    #[arg(long, env = "GRASPD_MAX_TRIANGLES", default_value_t = 5_000_000)]
    pub max_triangles: usize,
    /// Largest number of grasps in one score request.
    #[arg(long, env = "GRASPD_MAX_GRASPS", default_value_t = 10_000)]
    pub max_grasps: usize,
    /// Largest Monte Carlo sample count per grasp of robust force closure (`samples`) and of
    /// lift probability (`lift.samples`).
    #[arg(long, env = "GRASPD_MAX_SAMPLES", default_value_t = graspd_core::score::MAX_SAMPLES)]
    pub max_samples: usize,
    /// Largest number of candidates of one plan.
    #[arg(long, env = "GRASPD_MAX_CANDIDATES", default_value_t = 100_000)]
    pub max_candidates: usize,
    /// Finest approach ring step accepted (rad).
    #[arg(long, env = "GRASPD_MIN_D_THETA", default_value_t = 1e-4)]
    pub min_d_theta: f64,
    /// Largest REST JSON request body, in bytes (suffixes K, M, G).
    #[arg(long, env = "GRASPD_MAX_JSON_BYTES", default_value = "32M", value_parser = parse_bytes)]
    pub max_json_bytes: u64,
    /// Deepest nesting of arrays and objects in a REST JSON body.
    #[arg(long, env = "GRASPD_MAX_JSON_DEPTH", default_value_t = 64)]
    pub max_json_depth: usize,
    /// Compute requests that may wait beyond one per compute thread; more are refused at once
    /// (429 / RESOURCE_EXHAUSTED).
    #[arg(long, env = "GRASPD_MAX_QUEUE", default_value_t = 64)]
    pub max_queue: usize,
    /// Deadline of a request that sets none (gRPC `grpc-timeout` or the REST `timeout_ms`
    /// can only shorten it): `60s`, `500ms`, `2m`, or seconds.
    #[arg(long, env = "GRASPD_DEFAULT_TIMEOUT", default_value = "60s", value_parser = parse_duration)]
    pub default_timeout: Duration,
    /// Tokio worker threads for I/O (0: 2).
    #[arg(long, env = "GRASPD_IO_THREADS", default_value_t = 0)]
    pub io_threads: usize,
    /// Log format (the level is set by GRASPD_LOG, default info, e.g. GRASPD_LOG=debug).
    #[arg(long, env = "GRASPD_LOG_FORMAT", value_enum, default_value = "text")]
    pub log_format: LogFormat,
    /// Accepted API key (repeat for several; GRASPD_API_KEY takes a comma-separated list).
    /// Every request must then send `Authorization: Bearer KEY`, except /healthz, /readyz,
    /// /metrics and the gRPC health service. Default: none (no auth). An empty or blank key
    /// (`--api-key ""`, `GRASPD_API_KEY=""`, `",,"` or `" "`) is refused at start-up.
    #[arg(
        long = "api-key",
        value_name = "KEY",
        env = "GRASPD_API_KEY",
        value_delimiter = ',',
        hide_env_values = true
    )]
    pub api_keys: Vec<String>,
    /// TLS certificate chain (PEM) for both listeners; needs --tls-key. Default: none (plain
    /// TCP).
    #[arg(
        long,
        value_name = "FILE",
        env = "GRASPD_TLS_CERT",
        requires = "tls_key"
    )]
    pub tls_cert: Option<PathBuf>,
    /// TLS private key (PEM) for both listeners; needs --tls-cert. Default: none.
    #[arg(
        long,
        value_name = "FILE",
        env = "GRASPD_TLS_KEY",
        requires = "tls_cert"
    )]
    pub tls_key: Option<PathBuf>,
    /// On SIGTERM/SIGINT, how long in-flight requests and streams get to finish before they
    /// are aborted (`10s`, `500ms`, `2m`, or seconds).
    #[arg(long, env = "GRASPD_SHUTDOWN_GRACE", default_value = "10s", value_parser = parse_duration)]
    pub shutdown_grace: Duration,
    /// Most connections each listener holds at once; past it an HTTP client gets 503 with
    /// Retry-After and a gRPC client's connection is closed.
    #[arg(long, env = "GRASPD_MAX_CONNECTIONS", default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub max_connections: u32,
    /// Longest wait for a new connection's first byte (an HTTP/2 client's preface) and for
    /// each HTTP/1 request's whole header, keep-alive waits included; then the connection is
    /// closed (`10s`, `500ms`, or seconds).
    #[arg(long, env = "GRASPD_HEADER_TIMEOUT", default_value = "10s", value_parser = parse_duration)]
    pub header_timeout: Duration,
}

/// `"10s"`, `"500ms"`, `"2m"`, `"1h"` or plain seconds (`"1.5"`) → a duration.
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let t = s.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let n: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a duration (e.g. 10s, 500ms, 2m, 1.5)"))?;
    let scale = match unit.trim() {
        "" | "s" | "sec" | "secs" => 1.0,
        "ms" => 1e-3,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        u => {
            return Err(format!(
                "unknown duration unit {u:?} in {s:?}: use ms, s, m or h"
            ))
        }
    };
    Duration::try_from_secs_f64(n * scale).map_err(|e| format!("{s:?}: {e}"))
}

/// `"512M"` → 536870912.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, mult) = match t.char_indices().find(|(_, c)| c.is_ascii_alphabetic()) {
        Some((i, _)) => {
            let unit = t[i..].to_ascii_uppercase();
            let m = match unit.trim_end_matches("IB").trim_end_matches('B') {
                "" => 1,
                "K" => 1 << 10,
                "M" => 1 << 20,
                "G" => 1 << 30,
                "T" => 1 << 40,
                _ => return Err(format!("unknown size unit in {s:?}: use K, M or G")),
            };
            (&t[..i], m)
        }
        None => (t, 1u64),
    };
    let n: u64 = num
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a size (e.g. 1048576, 512M, 1G)"))?;
    n.checked_mul(mult)
        .ok_or_else(|| format!("{s:?} is too large"))
}

/// Runs the server until SIGINT or SIGTERM.
pub fn run(a: Args) -> Result<(), CliError> {
    let logs = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("GRASPD_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr);
    let _ = match a.log_format {
        LogFormat::Text => logs.try_init(),
        LogFormat::Json => logs
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .with_span_list(false)
            .try_init(),
    };
    // clap reads a GRASPD_API_KEY that is set but empty as no key at all: its operator meant a
    // key, so it is refused like a blank one rather than starting an open server.
    if a.api_keys.is_empty() && std::env::var_os("GRASPD_API_KEY").is_some() {
        return Err(graspd::middleware::auth::BlankApiKey {
            position: 1,
            count: 1,
        }
        .to_string()
        .into());
    }
    if a.header_timeout.is_zero() {
        return Err(
            "--header-timeout 0 would close every connection at once: give a positive \
                    duration (default 10s)"
                .to_string()
                .into(),
        );
    }
    let preload = Some(a.preload.clone()).filter(|_| !a.no_preload);
    if let Some(p) = &preload {
        if !p.is_dir() {
            return Err(format!(
                "--preload {}: not a directory (--no-preload for none)",
                p.display()
            )
            .into());
        }
    }
    let config = ServerConfig {
        grpc_addr: a.grpc_addr,
        http_addr: a.http_addr,
        store: a.store,
        staging_dir: a.staging_dir,
        object_store: ObjectStoreOptions {
            timeout: a.store_timeout,
            max_retries: a.store_retries,
            ..ObjectStoreOptions::default()
        },
        preload,
        service: ServiceConfig {
            compute_threads: a.compute_threads,
            cache_bytes: a.cache_bytes,
            mesh_limits: MeshLimits {
                max_bytes: usize::try_from(a.max_mesh_bytes).unwrap_or(usize::MAX),
                max_triangles: a.max_triangles,
                max_vertices: a.max_triangles.saturating_mul(3),
            },
            limits: RequestLimits {
                max_samples: a.max_samples,
                max_candidates: a.max_candidates,
                min_d_theta: a.min_d_theta,
                max_grasps_per_request: a.max_grasps,
                max_json_bytes: usize::try_from(a.max_json_bytes).unwrap_or(usize::MAX),
                max_json_depth: a.max_json_depth,
            },
            max_queue: a.max_queue,
            default_timeout: a.default_timeout,
            ..ServiceConfig::default()
        },
    };
    let ops = OpsConfig {
        api_keys: a.api_keys,
        tls: match (a.tls_cert, a.tls_key) {
            (Some(cert), Some(key)) => Some(TlsFiles { cert, key }),
            _ => None,
        },
        shutdown_grace: a.shutdown_grace,
        connections: graspd::middleware::listener::ConnLimits {
            max_connections: a.max_connections as usize,
            header_timeout: a.header_timeout,
        },
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(if a.io_threads == 0 { 2 } else { a.io_threads })
        .thread_name("graspd-io")
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the runtime: {e}"))?;
    rt.block_on(async move {
        let running = start_with(config, ops).await.map_err(|e| e.to_string())?;
        let signal = wait_for_signal();
        // One line on stdout that scripts and tests can wait for. If its reader is already
        // gone (EPIPE), so is whoever waited for it: stop, like every command (exit 0).
        outln!(
            "graspd listening: grpc={} http={}",
            running.grpc_addr,
            running.http_addr
        )?;
        running
            .serve_until(async {
                signal.await;
                tracing::info!("signal received: shutting down");
            })
            .await
            .map_err(|e| CliError::Failed(e.to_string()))
    })
}

/// A future that resolves on SIGINT or SIGTERM; the handlers are installed at once (before
/// the "listening" line), so an early SIGTERM shuts down cleanly too.
fn wait_for_signal() -> impl std::future::Future<Output = ()> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let term = signal(SignalKind::terminate());
        let int = signal(SignalKind::interrupt());
        async move {
            match (term, int) {
                (Ok(mut term), Ok(mut int)) => {
                    tokio::select! {
                        _ = int.recv() => {}
                        _ = term.recv() => {}
                    }
                }
                _ => {
                    tracing::error!("cannot install the signal handlers: Ctrl-C only");
                    let _ = tokio::signal::ctrl_c().await;
                }
            }
        }
    }
    #[cfg(not(unix))]
    {
        async {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{parse_bytes, parse_duration};
    use std::time::Duration;

    #[test]
    fn durations() {
        assert_eq!(parse_duration("10s"), Ok(Duration::from_secs(10)));
        assert_eq!(parse_duration("2"), Ok(Duration::from_secs(2)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("1.5m"), Ok(Duration::from_secs(90)));
        assert!(parse_duration("-1s").is_err());
        assert!(parse_duration("3 fortnights").is_err());
    }

    #[test]
    fn sizes() {
        assert_eq!(parse_bytes("1048576"), Ok(1 << 20));
        assert_eq!(parse_bytes("512M"), Ok(512 << 20));
        assert_eq!(parse_bytes("1GiB"), Ok(1 << 30));
        assert_eq!(parse_bytes("2k"), Ok(2048));
        assert!(parse_bytes("12 parsecs").is_err());
        assert!(parse_bytes("").is_err());
    }
}
