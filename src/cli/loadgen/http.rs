//! The REST side: JSON requests with `reqwest` over a pool of keep-alive connections.

use super::workload::{MeshFile, Operation, ScoreMetric, TargetMesh, Workload};
use super::CallError;
use reqwest::header::{HeaderMap, HeaderValue, AUTHORIZATION, CONTENT_TYPE};
use serde_json::{json, Value};
use std::time::Duration;

/// A REST client for one server, with the run's request bodies serialised once.
#[derive(Clone)]
pub struct HttpTarget {
    client: reqwest::Client,
    base: String,
    timeout: Duration,
}

/// A failed send as an error: `timeout`, `connect` or `transport`.
fn send_error(e: reqwest::Error) -> CallError {
    let code = if e.is_timeout() {
        "timeout"
    } else if e.is_connect() {
        "connect"
    } else {
        "transport"
    };
    CallError::new(code, e.to_string())
}

/// A non-2xx answer as an error: its status code, with the problem's detail.
async fn status_error(r: reqwest::Response) -> CallError {
    let status = r.status();
    let body = r.text().await.unwrap_or_default();
    // A problem document's detail, else the body as is.
    let detail = serde_json::from_str::<Value>(&body)
        .ok()
        .and_then(|p| p["detail"].as_str().map(str::to_string))
        .unwrap_or(body);
    CallError::new(
        status.as_u16().to_string(),
        format!("HTTP {status}: {detail}"),
    )
}

/// The JSON body of a successful answer.
async fn json_body(r: reqwest::Response) -> Result<Value, CallError> {
    if !r.status().is_success() {
        return Err(status_error(r).await);
    }
    r.json()
        .await
        .map_err(|e| CallError::new("bad_response", format!("not the expected JSON: {e}")))
}

fn mesh_of(m: &Value) -> Result<TargetMesh, CallError> {
    let corner = |k: &str| -> Option<[f64; 3]> {
        let v = m["report"]["bounding_box"][k].as_array()?;
        Some([0, 1, 2].map(|i| v.get(i).and_then(Value::as_f64).unwrap_or(0.0)))
    };
    match (m["id"].as_str(), corner("min"), corner("max")) {
        (Some(id), Some(min), Some(max)) => Ok(TargetMesh {
            id: id.to_string(),
            min,
            max,
        }),
        _ => Err(CallError::new(
            "bad_response",
            format!("not a mesh document: {m}"),
        )),
    }
}

/// The body of a score request on `w`'s score mesh.
pub fn score_body(w: &Workload) -> Value {
    let grasps: Vec<Value> = w
        .score_mesh
        .grasps(w.score.grasps)
        .into_iter()
        .map(|c| json!({ "contacts": c }))
        .collect();
    let settings = match w.score.metric {
        ScoreMetric::Gravity => json!({"metrics": ["gravity_resistance"], "seed": w.score.seed}),
        ScoreMetric::Rfc => json!({
            "metrics": ["robust_force_closure"],
            "samples": w.score.samples,
            "seed": w.score.seed
        }),
    };
    json!({ "grasps": grasps, "settings": settings })
}

/// The body of a plan request.
pub fn plan_body(w: &Workload) -> Value {
    json!({
        "candidates": w.plan.candidates,
        "top": w.plan.top,
        "seed": w.plan.seed,
        // The planner's default metrics (graspd_core::planner::PLAN_METRICS) with the samples.
        "score": {"samples": w.plan.samples}
    })
}

impl HttpTarget {
    /// A client of `addr` (`HOST:PORT`, or a base URL `http(s)://HOST:PORT`); checks that
    /// the server answers `GET /healthz`.
    pub async fn connect(
        addr: &str,
        api_key: Option<&str>,
        timeout: Duration,
    ) -> Result<HttpTarget, String> {
        let base = if addr.starts_with("http://") || addr.starts_with("https://") {
            addr.trim_end_matches('/').to_string()
        } else {
            format!("http://{addr}")
        };
        let mut headers = HeaderMap::new();
        if let Some(k) = api_key {
            let v = HeaderValue::from_str(&format!("Bearer {k}"))
                .map_err(|_| "--api-key: not a valid header value".to_string())?;
            headers.insert(AUTHORIZATION, v);
        }
        let client = reqwest::Client::builder()
            .default_headers(headers)
            .tcp_nodelay(true)
            .pool_max_idle_per_host(usize::MAX)
            .connect_timeout(Duration::from_secs(5))
            .timeout(timeout)
            .build()
            .map_err(|e| format!("cannot build the HTTP client: {e}"))?;
        let health = format!("{base}/healthz");
        client
            .get(&health)
            .send()
            .await
            .map_err(|e| format!("cannot reach the HTTP server at {base}: {e}"))?;
        Ok(HttpTarget {
            client,
            base,
            timeout,
        })
    }

    fn timeout_ms(&self) -> u128 {
        self.timeout.as_millis().max(1)
    }

    /// Uploads `file` (`POST /v1/meshes?format=obj`).
    pub async fn upload(&self, file: &MeshFile) -> Result<TargetMesh, CallError> {
        let r = self
            .client
            .post(format!("{}/v1/meshes", self.base))
            .query(&[
                ("format", "obj"),
                ("units", "m"),
                ("name", file.name.as_str()),
                ("timeout_ms", &self.timeout_ms().to_string()),
            ])
            .header(CONTENT_TYPE, "application/octet-stream")
            .body(file.bytes.clone())
            .send()
            .await
            .map_err(send_error)?;
        mesh_of(&json_body(r).await?)
    }

    /// The stored mesh `id` (`GET /v1/meshes/{id}`).
    pub async fn get_mesh(&self, id: &str) -> Result<TargetMesh, CallError> {
        let r = self
            .client
            .get(format!("{}/v1/meshes/{id}", self.base))
            .header("x-mesh-id", id)
            .send()
            .await
            .map_err(send_error)?;
        mesh_of(&json_body(r).await?)
    }

    /// `POST /v1/meshes/{id}/{verb}` with the JSON `body`.
    async fn post(&self, id: &str, verb: &str, body: &bytes::Bytes) -> Result<Value, CallError> {
        let r = self
            .client
            .post(format!(
                "{}/v1/meshes/{id}/{verb}?timeout_ms={}",
                self.base,
                self.timeout_ms()
            ))
            .header(CONTENT_TYPE, "application/json")
            .header("x-mesh-id", id)
            .body(body.clone())
            .send()
            .await
            .map_err(send_error)?;
        json_body(r).await
    }

    /// Sends one request of `op`; `bodies` are the score and plan bodies, serialised.
    pub async fn call(
        &self,
        op: Operation,
        w: &Workload,
        bodies: &Bodies,
    ) -> Result<(), CallError> {
        match op {
            Operation::Score => {
                let doc = self.post(&w.score_mesh.id, "score", &bodies.score).await?;
                let results = doc["results"].as_array().ok_or_else(|| {
                    CallError::new("bad_response", format!("no results in {doc}"))
                })?;
                match results.iter().find(|r| r.get("error").is_some()) {
                    Some(r) => Err(CallError::new(
                        "item_error",
                        format!("a grasp was not scored: {}", r["error"]),
                    )),
                    None => Ok(()),
                }
            }
            Operation::Plan => {
                let doc = self.post(&w.plan_mesh.id, "plan", &bodies.plan).await?;
                if doc.get("summary").is_none() {
                    return Err(CallError::new("no_summary", "the plan has no summary"));
                }
                Ok(())
            }
            Operation::Upload => self.upload(&w.uploads.next_file()).await.map(drop),
        }
    }
}

/// The request bodies of the run, serialised once.
#[derive(Debug, Clone)]
pub struct Bodies {
    score: bytes::Bytes,
    plan: bytes::Bytes,
}

impl Bodies {
    /// No bodies yet (for the setup requests).
    pub fn empty() -> Bodies {
        Bodies {
            score: bytes::Bytes::new(),
            plan: bytes::Bytes::new(),
        }
    }

    /// The bodies of `w`.
    pub fn new(w: &Workload) -> Bodies {
        Bodies {
            score: serde_json::to_vec(&score_body(w)).unwrap().into(),
            plan: serde_json::to_vec(&plan_body(w)).unwrap().into(),
        }
    }
}
