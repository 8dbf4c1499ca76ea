//! Telemetry of `graspd serve`: every Prometheus family of `GET /metrics`, in one registry.
//!
//! Each [`Telemetry`] builds its families and registers them once, in its own registry (a
//! server has one, built with its [`Service`]; tests that run several services in one
//! process get one each, and a service that is never scraped shows nothing). The families
//! are handed to the components that own the events, which count **where things happen**:
//!
//! | family | type | labels | counted by |
//! | --- | --- | --- | --- |
//! | `graspd_requests_total` | counter | `transport`, `route`, `status` | the tower layer ([`crate::middleware`]), when a response body ends |
//! | `graspd_request_duration_seconds` | histogram | `transport`, `route` | the tower layer: arrival to the end of the response body (s) |
//! | `graspd_cache_hits_total`, `graspd_cache_misses_total` | counter | | the parsed-mesh cache, per lookup |
//! | `graspd_mesh_parses_total` | counter | | the service, per mesh parsed from the store |
//! | `graspd_compute_jobs_in_flight` | gauge | | the compute pool: jobs queued or running |
//! | `graspd_compute_jobs_total`, `graspd_compute_jobs_panicked_total` | counter | | the compute pool, per finished job |
//! | `graspd_compute_busy_seconds_total` | counter | | the compute pool: wall time of finished jobs on their thread, nested jobs not counted twice (s; at most threads × wall time) |
//! | `graspd_compute_admitted` | gauge | | the compute pool's admission tickets held (at most threads + `max_queue`) |
//! | `graspd_compute_queued`, `graspd_compute_running` | gauge | | the compute pool: jobs waiting for a thread, and executing (at most one per thread) |
//! | `graspd_compute_rejected_total` | counter | | the compute pool, per admission refused (429 / RESOURCE_EXHAUSTED) |
//! | `graspd_deadline_exceeded_total` | counter | | the service, per request ended at its deadline |
//! | `graspd_compute_op_seconds_total` | counter | `op` ([`Op`]) | the compute pool: busy seconds by operation (s) |
//! | `graspd_compute_threads` | gauge | | set once when the pool starts |
//! | `graspd_ready` | gauge | | set with the service's readiness |
//!
//! Only what is a reading of state, not an event, is collected at scrape time
//! ([`scrape`]): the store's usage (`graspd_store_up`, `graspd_meshes_stored`,
//! `graspd_mesh_bytes_stored`, bounded by a 3 s timeout so that a hanging store cannot hang
//! the scrape) and the cache's entries and bytes (`graspd_cache_entries`,
//! `graspd_cache_bytes`).
//!
//! [`Telemetry::render`] writes Prometheus text 0.0.4, or OpenMetrics 1.0 ([`Format`]).

mod compute;
pub mod scrape;

pub use compute::{ComputeFamilies, Op};
pub use scrape::{Format, OPENMETRICS_TEXT, PROMETHEUS_TEXT};

use crate::service::Service;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{exponential_buckets, Histogram};
use prometheus_client::registry::Registry;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

/// Every family of the process and the registry they are registered in (cheap to clone:
/// the families and the registry are shared).
#[derive(Clone, Debug)]
pub struct Telemetry {
    /// The compute pool's families.
    pub compute: ComputeFamilies,
    /// The parsed-mesh cache's families.
    pub cache: CacheFamilies,
    /// The service layer's own families.
    pub service: ServiceFamilies,
    /// The request families of both transports.
    pub requests: RequestFamilies,
    exposition: Arc<Exposition>,
}

#[derive(Debug)]
struct Exposition {
    registry: Registry,
    /// What the scrape-time collector encodes, set by [`Telemetry::render`].
    scraped: Arc<Mutex<Option<scrape::Scraped>>>,
    /// Serialises "set the scraped values, encode", so that each answer encodes its own.
    encoding: Mutex<()>,
}

impl Default for Telemetry {
    fn default() -> Self {
        Self::new()
    }
}

impl Telemetry {
    /// Every family, registered once in a new registry (no series until something happens,
    /// except the gauges and unlabelled counters, which start at 0).
    pub fn new() -> Self {
        let mut registry = Registry::default();
        let requests = RequestFamilies::register(&mut registry);
        let cache = CacheFamilies::register(&mut registry);
        let service = ServiceFamilies::register(&mut registry);
        let compute = ComputeFamilies::register(&mut registry);
        let scraped = Arc::new(Mutex::new(None));
        registry.register_collector(Box::new(scrape::Collector::new(scraped.clone())));
        Self {
            compute,
            cache,
            service,
            requests,
            exposition: Arc::new(Exposition {
                registry,
                scraped,
                encoding: Mutex::new(()),
            }),
        }
    }

    /// The exposition text in `format`: the families as they are, and the store's and the
    /// cache's usage read now from `service` (the store's bounded by
    /// [`scrape::STORE_USAGE_TIMEOUT`]).
    pub async fn render(
        &self,
        service: &Service,
        format: Format,
    ) -> Result<String, std::fmt::Error> {
        let scraped = scrape::Scraped::read(service).await;
        let x = &*self.exposition;
        let _one_at_a_time = x.encoding.lock().unwrap_or_else(PoisonError::into_inner);
        *x.scraped.lock().unwrap_or_else(PoisonError::into_inner) = Some(scraped);
        self.encode(format)
    }

    /// The exposition text in `format` with the scrape-time values of the last
    /// [`Telemetry::render`] (none before the first).
    fn encode(&self, format: Format) -> Result<String, std::fmt::Error> {
        let mut out = String::new();
        match format {
            Format::Prometheus => {
                prometheus_client::encoding::prometheus_text::encode(
                    &mut out,
                    &self.exposition.registry,
                )?;
            }
            Format::OpenMetrics => {
                prometheus_client::encoding::text::encode(&mut out, &self.exposition.registry)?;
            }
        }
        Ok(out)
    }
}

/// Counters of the parsed-mesh cache.
#[derive(Clone, Debug, Default)]
pub struct CacheFamilies {
    /// `graspd_cache_hits_total`: lookups answered from the cache.
    pub hits: Counter,
    /// `graspd_cache_misses_total`: lookups that had to load the mesh.
    pub misses: Counter,
}

impl CacheFamilies {
    fn register(registry: &mut Registry) -> Self {
        let f = Self::default();
        registry.register(
            "graspd_cache_hits",
            "Parsed-mesh cache lookups answered from the cache",
            f.hits.clone(),
        );
        registry.register(
            "graspd_cache_misses",
            "Parsed-mesh cache lookups that loaded the mesh",
            f.misses.clone(),
        );
        f
    }
}

/// Families of the service layer itself.
#[derive(Clone, Debug, Default)]
pub struct ServiceFamilies {
    /// `graspd_mesh_parses_total`: meshes parsed from the store (cache misses that parsed).
    pub parses: Counter,
    /// `graspd_deadline_exceeded_total`: requests that ended with a deadline exceeded.
    pub deadline_exceeded: Counter,
    /// `graspd_ready`: readiness, 1 or 0.
    pub ready: Gauge,
}

impl ServiceFamilies {
    fn register(registry: &mut Registry) -> Self {
        let f = Self::default();
        registry.register(
            "graspd_mesh_parses",
            "Meshes parsed from the store",
            f.parses.clone(),
        );
        registry.register(
            "graspd_deadline_exceeded",
            "Requests that ended with a deadline exceeded (504 / DEADLINE_EXCEEDED)",
            f.deadline_exceeded.clone(),
        );
        registry.register(
            "graspd_ready",
            "Whether the service takes traffic (1) or not (0)",
            f.ready.clone(),
        );
        f
    }
}

/// Labels of `graspd_requests_total`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RequestLabels {
    /// `http` or `grpc`.
    transport: &'static str,
    /// The route template, the gRPC method, or `unmatched`.
    route: String,
    /// The HTTP status code or the gRPC code name.
    status: String,
}

/// Labels of `graspd_request_duration_seconds`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RouteLabels {
    /// `http` or `grpc`.
    transport: &'static str,
    /// The route template, the gRPC method, or `unmatched`.
    route: String,
}

type Durations = Family<RouteLabels, Histogram, fn() -> Histogram>;

/// Buckets of the request latency histogram: 1 ms × 2.5^k, k = 0..13 (1 ms to ~150 s).
fn latency_histogram() -> Histogram {
    Histogram::new(exponential_buckets(0.001, 2.5, 14))
}

/// The request families of both transports.
#[derive(Clone, Debug)]
pub struct RequestFamilies {
    requests: Family<RequestLabels, Counter>,
    durations: Durations,
}

impl RequestFamilies {
    fn register(registry: &mut Registry) -> Self {
        let f = Self {
            requests: Family::default(),
            durations: Family::new_with_constructor(latency_histogram as fn() -> Histogram),
        };
        registry.register(
            "graspd_requests",
            "Requests answered, by transport, route template and status (HTTP status code or gRPC code name)",
            f.requests.clone(),
        );
        registry.register(
            "graspd_request_duration_seconds",
            "Request latency, from the request's arrival until its response body ended (streams included)",
            f.durations.clone(),
        );
        f
    }

    /// One request answered: counts it under (`transport`, `route`, `status`) and observes
    /// its `latency` (arrival to the end of its response body) under (`transport`, `route`).
    pub fn observe(
        &self,
        transport: &'static str,
        route: String,
        status: String,
        latency: Duration,
    ) {
        self.requests
            .get_or_create(&RequestLabels {
                transport,
                route: route.clone(),
                status,
            })
            .inc();
        self.durations
            .get_or_create(&RouteLabels { transport, route })
            .observe(latency.as_secs_f64());
    }
}

#[cfg(test)]
mod tests;
