//! The compute pool's families and the operations its time is counted by.

use prometheus_client::encoding::{EncodeLabelSet, EncodeLabelValue, LabelValueEncoder};
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::registry::Registry;
use std::sync::atomic::AtomicU64;

/// An operation of the compute pool: the `op` label of `graspd_compute_op_seconds_total`
/// and the first argument of [`crate::service::ComputePool::run`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Op {
    /// Scoring one grasp (`ScoreGrasps`).
    Score,
    /// A whole plan (`PlanGrasps`).
    Plan,
    /// Parsing a mesh (an upload, or a cache miss).
    Parse,
    /// Writing a GLB scene (a mesh's geometry, or a plan's scene).
    Export,
}

impl Op {
    /// Every operation, in the order of the exposition.
    pub const ALL: [Op; 4] = [Op::Score, Op::Plan, Op::Parse, Op::Export];

    /// Its label value: `score`, `plan`, `parse` or `export`.
    pub fn as_str(self) -> &'static str {
        match self {
            Op::Score => "score",
            Op::Plan => "plan",
            Op::Parse => "parse",
            Op::Export => "export",
        }
    }
}

impl std::fmt::Display for Op {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl EncodeLabelValue for Op {
    fn encode(&self, encoder: &mut LabelValueEncoder) -> Result<(), std::fmt::Error> {
        EncodeLabelValue::encode(&self.as_str(), encoder)
    }
}

/// Labels of `graspd_compute_op_seconds_total`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct OpLabels {
    op: Op,
}

/// A counter of seconds.
pub type Seconds = Counter<f64, AtomicU64>;

/// The compute pool's families (cheap to clone: the families are shared).
#[derive(Clone, Debug)]
pub struct ComputeFamilies {
    /// `graspd_compute_jobs_in_flight`: jobs submitted and not finished (queued or running).
    pub jobs_in_flight: Gauge,
    /// `graspd_compute_jobs_total`: jobs finished (panicked ones included).
    pub jobs: Counter,
    /// `graspd_compute_jobs_panicked_total`: jobs that panicked.
    pub jobs_panicked: Counter,
    /// `graspd_compute_busy_seconds_total`: wall time of finished jobs on their thread, less
    /// that of pool jobs nested in them (a job whose nested parallelism waits lets rayon run
    /// another job inside it): at most threads × wall time (s).
    pub busy_seconds: Seconds,
    /// `graspd_compute_admitted`: admission tickets held now (at most threads +
    /// `max_queue`); the pool's admission control compares and swaps this gauge's value.
    pub admitted: Gauge,
    /// `graspd_compute_queued`: jobs submitted and not started.
    pub queued: Gauge,
    /// `graspd_compute_running`: jobs executing now, one per thread at most (a job
    /// suspended while its thread runs a job nested in it is not running).
    pub running: Gauge,
    /// `graspd_compute_rejected_total`: admissions refused because the pool was full.
    pub rejected: Counter,
    /// `graspd_compute_threads`: threads of the pool (set when it starts).
    pub threads: Gauge,
    /// `graspd_compute_op_seconds_total{op}`: `busy_seconds` by [`Op`] (s).
    op_seconds: Family<OpLabels, Seconds>,
}

impl ComputeFamilies {
    pub(super) fn register(registry: &mut Registry) -> Self {
        let f = Self {
            jobs_in_flight: Gauge::default(),
            jobs: Counter::default(),
            jobs_panicked: Counter::default(),
            busy_seconds: Seconds::default(),
            admitted: Gauge::default(),
            queued: Gauge::default(),
            running: Gauge::default(),
            rejected: Counter::default(),
            threads: Gauge::default(),
            op_seconds: Family::default(),
        };
        // Every operation is a series from the start (at 0), not only once it ran.
        for op in Op::ALL {
            let _series = f.op_seconds.get_or_create(&OpLabels { op });
        }
        registry.register(
            "graspd_compute_jobs_in_flight",
            "Compute jobs queued or running",
            f.jobs_in_flight.clone(),
        );
        registry.register(
            "graspd_compute_jobs",
            "Compute jobs finished",
            f.jobs.clone(),
        );
        registry.register(
            "graspd_compute_jobs_panicked",
            "Compute jobs that panicked",
            f.jobs_panicked.clone(),
        );
        registry.register(
            "graspd_compute_busy_seconds",
            "Compute time of finished jobs (s)",
            f.busy_seconds.clone(),
        );
        registry.register(
            "graspd_compute_admitted",
            "Requests holding a compute admission ticket (at most threads + max_queue)",
            f.admitted.clone(),
        );
        registry.register(
            "graspd_compute_queued",
            "Compute jobs submitted and not started yet",
            f.queued.clone(),
        );
        registry.register(
            "graspd_compute_running",
            "Compute jobs executing now",
            f.running.clone(),
        );
        registry.register(
            "graspd_compute_rejected",
            "Requests refused because the compute queue was full (429 / RESOURCE_EXHAUSTED)",
            f.rejected.clone(),
        );
        registry.register(
            "graspd_compute_op_seconds",
            "Compute time of finished jobs by operation (s)",
            f.op_seconds.clone(),
        );
        registry.register(
            "graspd_compute_threads",
            "Threads of the compute pool",
            f.threads.clone(),
        );
        f
    }

    /// One finished job of `op` that ran for `seconds` (and panicked or not).
    pub fn job_done(&self, op: Op, seconds: f64, panicked: bool) {
        self.busy_seconds.inc_by(seconds);
        self.op_seconds
            .get_or_create(&OpLabels { op })
            .inc_by(seconds);
        self.jobs.inc();
        if panicked {
            self.jobs_panicked.inc();
        }
    }

    /// Busy seconds of finished jobs by operation, in the order of [`Op::ALL`].
    pub fn busy_seconds_by_op(&self) -> Vec<(Op, f64)> {
        Op::ALL
            .iter()
            .map(|&op| (op, self.op_seconds.get_or_create(&OpLabels { op }).get()))
            .collect()
    }
}
