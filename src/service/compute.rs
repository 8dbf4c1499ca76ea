//! The compute pool: a dedicated rayon pool for metrics, plans and mesh parsing, so no
//! compute ever runs on tokio's threads. Jobs hand their result back through a oneshot
//! channel; a panic in a job becomes an internal error instead of taking the server down.

use super::error::ServiceError;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Counters of the pool (read by `/metrics`).
#[derive(Debug, Default)]
pub struct ComputeStats {
    /// Jobs submitted and not yet finished (queued or running).
    pub jobs_in_flight: AtomicU64,
    /// Jobs finished.
    pub jobs_done: AtomicU64,
    /// Jobs that panicked.
    pub jobs_panicked: AtomicU64,
    /// Compute time of finished jobs (µs).
    pub busy_us: AtomicU64,
}

/// A rayon pool with counters.
#[derive(Clone)]
pub struct ComputePool {
    pool: Arc<rayon::ThreadPool>,
    stats: Arc<ComputeStats>,
}

impl ComputePool {
    /// A pool of `threads` threads (0: one per core).
    pub fn new(threads: usize) -> Result<Self, ServiceError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("graspd-compute-{i}"))
            .build()
            .map_err(|e| ServiceError::internal(format!("cannot start the compute pool: {e}")))?;
        Ok(Self {
            pool: Arc::new(pool),
            stats: Arc::default(),
        })
    }

    /// Threads in the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The counters.
    pub fn stats(&self) -> &ComputeStats {
        &self.stats
    }

    /// Runs `f` on the pool (nested rayon parallelism stays inside the pool) and awaits its
    /// result. Dropping the future does not stop a job already started; long jobs take a
    /// cancel flag instead.
    pub async fn run<T, F>(&self, f: F) -> Result<T, ServiceError>
    where
        T: Send + 'static,
        F: FnOnce() -> T + Send + 'static,
    {
        let (tx, rx) = tokio::sync::oneshot::channel();
        let stats = self.stats.clone();
        stats.jobs_in_flight.fetch_add(1, Ordering::Relaxed);
        self.pool.spawn(move || {
            let t0 = std::time::Instant::now();
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            stats
                .busy_us
                .fetch_add(t0.elapsed().as_micros() as u64, Ordering::Relaxed);
            stats.jobs_done.fetch_add(1, Ordering::Relaxed);
            stats.jobs_in_flight.fetch_sub(1, Ordering::Relaxed);
            if out.is_err() {
                stats.jobs_panicked.fetch_add(1, Ordering::Relaxed);
            }
            let _ = tx.send(out);
        });
        match rx.await {
            Ok(Ok(v)) => Ok(v),
            Ok(Err(panic)) => {
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                tracing::error!(panic = %msg, "a compute job panicked");
                Err(ServiceError::internal(format!(
                    "a compute job failed: {msg}"
                )))
            }
            Err(_) => Err(ServiceError::internal("a compute job vanished")),
        }
    }
}
