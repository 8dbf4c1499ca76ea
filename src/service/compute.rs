//! The compute pool: a dedicated rayon pool for metrics, plans and mesh parsing, so no
//! compute ever runs on tokio's threads. Jobs hand their result back through a oneshot
//! channel; a panic in a job becomes an internal error instead of taking the server down.
//!
//! Admission control: every compute request (a score batch, a plan, an upload's parse)
//! first takes a [`Ticket`] with [`ComputePool::admit`]; at most `threads + max_queue`
//! tickets exist at once, and past that a request is refused at once with
//! [`ServiceError::Overloaded`] instead of queueing without bound.

use super::error::ServiceError;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// The operations whose compute time is counted apart (`busy_seconds_by_op`).
pub const OPS: [&str; 3] = ["score", "plan", "parse"];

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
    /// Requests holding an admission ticket now.
    pub admitted: AtomicU64,
    /// Jobs submitted to the pool and not started yet.
    pub queued: AtomicU64,
    /// Jobs executing now.
    pub running: AtomicU64,
    /// Requests refused because the pool was full (`Overloaded`).
    pub rejected_total: AtomicU64,
    /// Requests that ended with `DeadlineExceeded`.
    pub deadline_exceeded_total: AtomicU64,
    /// Compute time of finished jobs by operation (µs), in the order of [`OPS`].
    busy_us_by_op: [AtomicU64; 3],
}

impl ComputeStats {
    /// Compute seconds of finished jobs by operation: `score`, `plan`, `parse`.
    pub fn busy_seconds_by_op(&self) -> Vec<(&'static str, f64)> {
        OPS.iter()
            .zip(&self.busy_us_by_op)
            .map(|(op, us)| (*op, us.load(Ordering::Relaxed) as f64 * 1e-6))
            .collect()
    }
}

/// An admission ticket: the right of one request to use the pool. Released when dropped.
#[derive(Debug)]
pub struct Ticket {
    stats: Arc<ComputeStats>,
}

impl Drop for Ticket {
    fn drop(&mut self) {
        self.stats.admitted.fetch_sub(1, Ordering::Relaxed);
    }
}

/// A rayon pool with counters.
#[derive(Clone)]
pub struct ComputePool {
    pool: Arc<rayon::ThreadPool>,
    stats: Arc<ComputeStats>,
}

/// Decrements a counter when dropped (also when a job panics).
struct Dec<'a>(&'a AtomicU64);

impl Drop for Dec<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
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

    /// An admission ticket, if fewer than `threads + max_queue` requests hold one; else
    /// [`ServiceError::Overloaded`] at once (counted in `rejected_total`).
    pub fn admit(&self, max_queue: usize) -> Result<Ticket, ServiceError> {
        let threads = self.threads();
        let cap = (threads + max_queue) as u64;
        let admitted = &self.stats.admitted;
        let mut now = admitted.load(Ordering::Relaxed);
        loop {
            if now >= cap {
                self.stats.rejected_total.fetch_add(1, Ordering::Relaxed);
                return Err(ServiceError::Overloaded {
                    message: format!(
                        "the compute queue is full: {now} requests admitted, the most is {threads} compute threads + max_queue {max_queue}"
                    ),
                    retry_after: Duration::from_secs(1),
                });
            }
            match admitted.compare_exchange_weak(now, now + 1, Ordering::AcqRel, Ordering::Relaxed)
            {
                Ok(_) => {
                    return Ok(Ticket {
                        stats: self.stats.clone(),
                    })
                }
                Err(v) => now = v,
            }
        }
    }

    /// Runs `f` on the pool (nested rayon parallelism stays inside the pool) and awaits its
    /// result; its compute time counts for `op` (one of [`OPS`]). Dropping the future before
    /// the job started skips the job (a request that timed out or went away costs nothing
    /// more); a job already started runs to its end (long jobs take a cancel flag).
    pub async fn run<T, F>(&self, op: &'static str, f: F) -> Result<T, ServiceError>
    where
        T: Send + 'static,
        F: FnOnce() -> T + Send + 'static,
    {
        let (tx, rx) = tokio::sync::oneshot::channel();
        let stats = self.stats.clone();
        let op_index = OPS.iter().position(|o| *o == op);
        debug_assert!(op_index.is_some(), "unknown compute op {op:?}");
        stats.jobs_in_flight.fetch_add(1, Ordering::Relaxed);
        stats.queued.fetch_add(1, Ordering::Relaxed);
        self.pool.spawn(move || {
            let _in_flight = Dec(&stats.jobs_in_flight);
            stats.queued.fetch_sub(1, Ordering::Relaxed);
            if tx.is_closed() {
                return;
            }
            stats.running.fetch_add(1, Ordering::Relaxed);
            let running = Dec(&stats.running);
            let t0 = std::time::Instant::now();
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            let us = t0.elapsed().as_micros() as u64;
            stats.busy_us.fetch_add(us, Ordering::Relaxed);
            if let Some(i) = op_index {
                stats.busy_us_by_op[i].fetch_add(us, Ordering::Relaxed);
            }
            stats.jobs_done.fetch_add(1, Ordering::Relaxed);
            if out.is_err() {
                stats.jobs_panicked.fetch_add(1, Ordering::Relaxed);
            }
            drop(running);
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
