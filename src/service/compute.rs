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

thread_local! {
    /// The jobs on this thread, outermost first, each with the time (s) spent running jobs
    /// nested in it. A job whose nested parallelism waits (a rayon join) lets its thread run
    /// other jobs of the pool meanwhile, inside its own call; while it does, that job is
    /// suspended, not running, and the nested job's time is not its own.
    static NESTED: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// One job on its thread: counted in `graspd_compute_running` only while no job nested in it
/// runs (so the gauge never exceeds the threads), and timed without its nested jobs (so the
/// busy seconds never exceed threads × wall time).
struct OnThread<'a> {
    running: &'a Gauge,
    started: std::time::Instant,
}

impl<'a> OnThread<'a> {
    fn start(running: &'a Gauge) -> Self {
        NESTED.with(|n| {
            let mut n = n.borrow_mut();
            // The thread was running the outer job: it now runs this one instead.
            if n.is_empty() {
                running.inc();
            }
            n.push(0.0);
        });
        Self {
            running,
            started: std::time::Instant::now(),
        }
    }

    /// The job's own seconds: its wall time less that of the jobs nested in it.
    fn finish(self) -> f64 {
        let elapsed = self.started.elapsed().as_secs_f64();
        let nested = NESTED.with(|n| {
            let mut n = n.borrow_mut();
            let nested = n.pop().unwrap_or(0.0);
            match n.last_mut() {
                Some(outer) => *outer += elapsed,
                None => {
                    self.running.dec();
                }
            }
            nested
        });
        std::mem::forget(self);
        (elapsed - nested).max(0.0)
    }
}

impl Drop for OnThread<'_> {
    /// Only on a panic that escaped `finish`: keep the stack and the gauge balanced.
    fn drop(&mut self) {
        NESTED.with(|n| {
            let mut n = n.borrow_mut();
            n.pop();
            if n.is_empty() {
                self.running.dec();
            }
        });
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
            let in_flight = Dec(&families.jobs_in_flight);
            families.queued.dec();
            if tx.is_closed() {
                return;
            }
            let on_thread = OnThread::start(&families.running);
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            families.job_done(op, on_thread.finish(), out.is_err());
            // The job is over before its result is out: whoever awaits it sees the gauges
            // settled (they read one job too many in between otherwise).
            drop(in_flight);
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

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    /// Jobs whose nested parallelism waits (each splits into sleeping pieces) let rayon run
    /// other jobs inside them; the running gauge still never exceeds the threads, and the
    /// busy seconds never exceed threads × wall time.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn running_and_busy_never_exceed_the_threads() {
        let telemetry = crate::telemetry::Telemetry::new();
        let families = telemetry.compute.clone();
        let pool = ComputePool::new(2, families.clone()).unwrap();
        let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let peak = Arc::new(std::sync::atomic::AtomicI64::new(0));
        let watcher = {
            let (running, stop, peak) = (families.running.clone(), stop.clone(), peak.clone());
            std::thread::spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    peak.fetch_max(running.get(), Ordering::Relaxed);
                    std::thread::sleep(Duration::from_micros(200));
                }
            })
        };
        let t0 = std::time::Instant::now();
        let jobs: Vec<_> = (0..12)
            .map(|_| {
                let pool = pool.clone();
                tokio::spawn(async move {
                    pool.run(Op::Score, || {
                        (0..8)
                            .into_par_iter()
                            .for_each(|_| std::thread::sleep(Duration::from_millis(5)));
                    })
                    .await
                })
            })
            .collect();
        for j in jobs {
            j.await.unwrap().unwrap();
        }
        let wall = t0.elapsed().as_secs_f64();
        stop.store(true, Ordering::Relaxed);
        watcher.join().unwrap();
        let busy = families.busy_seconds.get();
        assert!(
            peak.load(Ordering::Relaxed) <= 2,
            "running peaked at {peak:?}"
        );
        assert!(peak.load(Ordering::Relaxed) >= 1);
        assert!(
            busy <= 2.0 * wall * 1.01,
            "busy {busy} s in {wall} s on 2 threads"
        );
        // A job occupies its thread from start to end (pieces that an idle thread takes
        // from it are that thread's, outside any job): at least one thread is always in a
        // job while jobs are queued.
        assert!(busy >= 0.5 * wall, "busy {busy} s in {wall} s");
        assert_eq!(families.running.get(), 0);
    }
}
