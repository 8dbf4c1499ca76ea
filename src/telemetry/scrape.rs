//! What is read at scrape time, not counted as it happens: the store's usage and the
//! parsed-mesh cache's size, written by a [`Collector`] registered once with the families;
//! and the two text formats.

use crate::service::{Service, StoreError};
use prometheus_client::encoding::{DescriptorEncoder, EncodeMetric};
use prometheus_client::metrics::gauge::ConstGauge;
use std::future::Future;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

/// `Content-Type` of the Prometheus text format 0.0.4.
pub const PROMETHEUS_TEXT: &str = prometheus_client::encoding::prometheus_text::CONTENT_TYPE;
/// `Content-Type` of the OpenMetrics text format 1.0.
pub const OPENMETRICS_TEXT: &str = "application/openmetrics-text; version=1.0.0; charset=utf-8";

/// Which text format to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Prometheus text 0.0.4 (the default).
    Prometheus,
    /// OpenMetrics text 1.0 (when `Accept` asks for `application/openmetrics-text`).
    OpenMetrics,
}

impl Format {
    /// The format an `Accept` header asks for.
    pub fn from_accept(accept: Option<&str>) -> Self {
        match accept {
            Some(a)
                if a.to_ascii_lowercase()
                    .contains("application/openmetrics-text") =>
            {
                Self::OpenMetrics
            }
            _ => Self::Prometheus,
        }
    }

    /// Its `Content-Type`.
    pub fn content_type(self) -> &'static str {
        match self {
            Self::Prometheus => PROMETHEUS_TEXT,
            Self::OpenMetrics => OPENMETRICS_TEXT,
        }
    }
}

/// How long a scrape waits for the store's usage before reporting `graspd_store_up 0`.
pub const STORE_USAGE_TIMEOUT: Duration = Duration::from_secs(3);

/// The values read at one scrape.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Scraped {
    /// Meshes stored and their bytes; `None` when the store could not say in time.
    pub(crate) store: Option<(u64, u64)>,
    /// Parsed meshes cached.
    pub(crate) cache_entries: u64,
    /// Their estimated bytes.
    pub(crate) cache_bytes: u64,
}

impl Scraped {
    /// Reads them from `service`.
    pub(crate) async fn read(service: &Service) -> Self {
        let store = store_usage(service.store().usage(), STORE_USAGE_TIMEOUT).await;
        let (cache_entries, cache_bytes) = service.cache().usage().await;
        Self {
            store,
            cache_entries,
            cache_bytes,
        }
    }
}

/// The store's answer to `usage` (meshes, bytes), or `None` (logged) when it failed or took
/// longer than `timeout`: bounded, so that a store that does not answer cannot make the
/// scrape time out.
pub(crate) async fn store_usage(
    usage: impl Future<Output = Result<(u64, u64), StoreError>>,
    timeout: Duration,
) -> Option<(u64, u64)> {
    match tokio::time::timeout(timeout, usage).await {
        Ok(Ok(u)) => Some(u),
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "metrics: the store's usage is unavailable");
            None
        }
        Err(_) => {
            tracing::warn!("metrics: the store's usage took longer than {timeout:?}");
            None
        }
    }
}

/// Writes the [`Scraped`] values of the current scrape (nothing before the first).
#[derive(Debug)]
pub(crate) struct Collector {
    scraped: Arc<Mutex<Option<Scraped>>>,
}

impl Collector {
    /// A collector of what [`super::Telemetry::render`] puts in `scraped`.
    pub(crate) fn new(scraped: Arc<Mutex<Option<Scraped>>>) -> Self {
        Self { scraped }
    }
}

fn gauge(e: &mut DescriptorEncoder, name: &str, help: &str, v: i64) -> std::fmt::Result {
    let g = ConstGauge::new(v);
    g.encode(e.encode_descriptor(name, help, None, g.metric_type())?)
}

fn int(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

impl prometheus_client::collector::Collector for Collector {
    fn encode(&self, mut e: DescriptorEncoder) -> std::fmt::Result {
        let scraped = self
            .scraped
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone();
        let Some(s) = scraped else {
            return Ok(());
        };
        let e = &mut e;
        // Help texts end with a period, as the registry writes those of the families.
        gauge(
            e,
            "graspd_store_up",
            "Whether the mesh store answered (1) or not (0).",
            i64::from(s.store.is_some()),
        )?;
        if let Some((meshes, bytes)) = s.store {
            gauge(
                e,
                "graspd_meshes_stored",
                "Meshes in the store.",
                int(meshes),
            )?;
            gauge(
                e,
                "graspd_mesh_bytes_stored",
                "Bytes of the meshes in the store.",
                int(bytes),
            )?;
        }
        gauge(
            e,
            "graspd_cache_entries",
            "Parsed meshes in the cache.",
            int(s.cache_entries),
        )?;
        gauge(
            e,
            "graspd_cache_bytes",
            "Estimated bytes of the parsed meshes in the cache.",
            int(s.cache_bytes),
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn formats_from_accept() {
        assert_eq!(
            Format::from_accept(Some("application/openmetrics-text;version=1.0.0")),
            Format::OpenMetrics
        );
        assert_eq!(Format::from_accept(Some("text/plain")), Format::Prometheus);
        assert_eq!(Format::from_accept(None), Format::Prometheus);
        assert!(Format::Prometheus
            .content_type()
            .starts_with("text/plain; version=0.0.4"));
    }

    #[tokio::test]
    async fn the_store_usage_is_bounded() {
        let fail = || StoreError {
            full: false,
            backend: "test".into(),
            message: "down".into(),
        };
        let t = Duration::from_millis(200);
        assert_eq!(
            store_usage(async { Ok((3, 1234)) }, t).await,
            Some((3, 1234))
        );
        assert_eq!(store_usage(async { Err(fail()) }, t).await, None);
        // A usage call that never answers: the scrape goes on after the timeout.
        let t0 = Instant::now();
        assert_eq!(store_usage(std::future::pending(), t).await, None);
        let dt = t0.elapsed();
        assert!(dt >= t && dt < t * 10, "{dt:?}");
    }

    fn encoded(s: Option<Scraped>) -> String {
        let mut r = prometheus_client::registry::Registry::default();
        r.register_collector(Box::new(Collector::new(Arc::new(Mutex::new(s)))));
        let mut out = String::new();
        prometheus_client::encoding::prometheus_text::encode(&mut out, &r).unwrap();
        out
    }

    #[test]
    fn a_failed_store_is_down_and_has_no_usage() {
        let up = Scraped {
            store: Some((3, 1234)),
            cache_entries: 2,
            cache_bytes: 999,
        };
        let text = encoded(Some(up.clone()));
        for line in [
            "graspd_store_up 1",
            "graspd_meshes_stored 3",
            "graspd_mesh_bytes_stored 1234",
            "graspd_cache_entries 2",
            "graspd_cache_bytes 999",
            "# TYPE graspd_store_up gauge",
        ] {
            assert!(
                text.lines().any(|l| l == line),
                "{line:?} missing in\n{text}"
            );
        }
        let text = encoded(Some(Scraped { store: None, ..up }));
        assert!(text.lines().any(|l| l == "graspd_store_up 0"), "{text}");
        assert!(!text.contains("graspd_meshes_stored"), "{text}");
        assert!(!text.contains("graspd_mesh_bytes_stored"), "{text}");
        assert_eq!(encoded(None), "");
    }
}
