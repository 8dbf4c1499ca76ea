//! `graspd serve`: the gRPC + REST server over the service layer.

use graspd::mesh::MeshLimits;
use graspd::server::{start, ServerConfig};
use graspd::service::ServiceConfig;
use std::net::SocketAddr;
use std::path::PathBuf;

/// Arguments of `graspd serve`. Every flag has a `GRASPD_*` environment fallback.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// gRPC listen address (HOST:PORT).
    #[arg(long, env = "GRASPD_GRPC_ADDR", default_value = "127.0.0.1:50051")]
    pub grpc_addr: SocketAddr,
    /// HTTP (REST) listen address (HOST:PORT).
    #[arg(long, env = "GRASPD_HTTP_ADDR", default_value = "127.0.0.1:8080")]
    pub http_addr: SocketAddr,
    /// Mesh store directory (created if missing).
    #[arg(long, env = "GRASPD_STORE", default_value = "data")]
    pub store: PathBuf,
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
    /// Tokio worker threads for I/O (0: 2).
    #[arg(long, env = "GRASPD_IO_THREADS", default_value_t = 0)]
    pub io_threads: usize,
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
pub fn run(a: Args) -> Result<(), String> {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("GRASPD_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .try_init();
    let preload = Some(a.preload.clone()).filter(|_| !a.no_preload);
    if let Some(p) = &preload {
        if !p.is_dir() {
            return Err(format!(
                "--preload {}: not a directory (--no-preload for none)",
                p.display()
            ));
        }
    }
    let config = ServerConfig {
        grpc_addr: a.grpc_addr,
        http_addr: a.http_addr,
        store: a.store,
        preload,
        service: ServiceConfig {
            compute_threads: a.compute_threads,
            cache_bytes: a.cache_bytes,
            mesh_limits: MeshLimits {
                max_bytes: usize::try_from(a.max_mesh_bytes).unwrap_or(usize::MAX),
                max_triangles: a.max_triangles,
                max_vertices: a.max_triangles.saturating_mul(3),
            },
            max_grasps_per_request: a.max_grasps,
            ..ServiceConfig::default()
        },
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(if a.io_threads == 0 { 2 } else { a.io_threads })
        .thread_name("graspd-io")
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the runtime: {e}"))?;
    rt.block_on(async move {
        let running = start(config).await.map_err(|e| e.to_string())?;
        // One line on stdout that scripts and tests can wait for.
        println!(
            "graspd listening: grpc={} http={}",
            running.grpc_addr, running.http_addr
        );
        let stop = running.shutdown_trigger();
        tokio::spawn(async move {
            wait_for_signal().await;
            tracing::info!("signal received: shutting down");
            let _ = stop.send(true);
        });
        let service = running.service.clone();
        let mut trigger = running.shutdown_trigger().subscribe();
        let _ = trigger.wait_for(|v| *v).await;
        service.set_ready(false);
        running.wait().await.map_err(|e| e.to_string())
    })
}

async fn wait_for_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut term = signal(SignalKind::terminate()).expect("SIGTERM handler");
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

#[cfg(test)]
mod tests {
    use super::parse_bytes;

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
