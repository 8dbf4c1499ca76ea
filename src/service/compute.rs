//! The compute pool: a dedicated rayon pool for metrics, plans and mesh parsing, so no
//! compute ever runs on tokio's threads. Jobs hand their result back through a oneshot
//! channel; a panic in a job becomes an internal error instead of taking the server down.
//!
//! Admission control: every compute request (a score batch, a plan, an upload's parse)
//! first takes a [`Ticket`] with [`ComputePool::admit`]; at most `threads + max_queue`
//! tickets exist at once, and past that a request is refused at once with
//! [`ServiceError::Overloaded`] instead of queueing without bound.
//!
//! The pool counts its work as it happens in its [`ComputeFamilies`] (`graspd_compute_*`:
//! jobs, panics, busy seconds by [`Op`], rejections, and the admitted, queued, running and
//! in-flight gauges).

use super::error::ServiceError;
use crate::telemetry::{ComputeFamilies, Op};
use prometheus_client::metrics::gauge::Gauge;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

/// An admission ticket: the right of one request to use the pool. Released when dropped.
#[derive(Debug)]
pub struct Ticket {
    admitted: Gauge,
}

impl Drop for Ticket {
    fn drop(&mut self) {
        self.admitted.dec();
    }
}

/// A rayon pool that counts its work in [`ComputeFamilies`].
#[derive(Clone)]
pub struct ComputePool {
    pool: Arc<rayon::ThreadPool>,
    families: ComputeFamilies,
}

/// Decrements a gauge when dropped (also when a job panics).
struct Dec<'a>(&'a Gauge);

impl Drop for Dec<'_> {
    fn drop(&mut self) {
        self.0.dec();
    }
}

impl ComputePool {
    /// A pool of `threads` threads (0: one per core) counting in `families` (it sets
    /// `graspd_compute_threads`).
    pub fn new(threads: usize, families: ComputeFamilies) -> Result<Self, ServiceError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("graspd-compute-{i}"))
            .build()
            .map_err(|e| ServiceError::internal(format!("cannot start the compute pool: {e}")))?;
        families
            .threads
            .set(i64::try_from(pool.current_num_threads()).unwrap_or(i64::MAX));
        Ok(Self {
            pool: Arc::new(pool),
            families,
        })
    }

    /// Threads in the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// An admission ticket, if fewer than `threads + max_queue` requests hold one; else
    /// [`ServiceError::Overloaded`] at once (counted in `graspd_compute_rejected_total`).
    /// The count of tickets is the `graspd_compute_admitted` gauge itself.
    pub fn admit(&self, max_queue: usize) -> Result<Ticket, ServiceError> {
        let threads = self.threads();
        let cap = i64::try_from(threads + max_queue).unwrap_or(i64::MAX);
        let admitted = self.families.admitted.inner();
        let mut now = admitted.load(Ordering::Relaxed);
        loop {
            if now >= cap {
                self.families.rejected.inc();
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
                        admitted: self.families.admitted.clone(),
                    })
                }
                Err(v) => now = v,
            }
        }
    }

    /// Runs `f` on the pool (nested rayon parallelism stays inside the pool) and awaits its
    /// result; its compute time counts for `op`. Dropping the future before the job started
    /// skips the job (a request that timed out or went away costs nothing more, and is not
    /// counted as a job); a job already started runs to its end (long jobs take a cancel
    /// flag).
    pub async fn run<T, F>(&self, op: Op, f: F) -> Result<T, ServiceError>
    where
        T: Send + 'static,
        F: FnOnce() -> T + Send + 'static,
    {
        let (tx, rx) = tokio::sync::oneshot::channel();
        let families = self.families.clone();
        families.jobs_in_flight.inc();
        families.queued.inc();
        self.pool.spawn(move || {
            let _in_flight = Dec(&families.jobs_in_flight);
            families.queued.dec();
            if tx.is_closed() {
                return;
            }
            families.running.inc();
            let running = Dec(&families.running);
            let t0 = std::time::Instant::now();
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            families.job_done(op, t0.elapsed().as_secs_f64(), out.is_err());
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
