//! The REST API of `graspd serve`, end to end: the real server in-process (both listeners,
//! the sample meshes preloaded), driven over HTTP with reqwest.

use crate::common::in_process::{self, meshes_dir};
use futures::StreamExt;
use graspd::server::{OpsConfig, Running};
use graspd::service::{ScoreRequest, ServiceConfig};
use graspd_core::grasp::GraspSpec;
use graspd_core::mesh::{LoadOptions, Mesh, MeshFormat, MeshLimits, Units};
use graspd_core::planner::PlanRequest;
use graspd_core::score::{score_spec, Metric, ScoreSettings};
use reqwest::header::{ACCEPT, CONTENT_TYPE, LOCATION};
use reqwest::StatusCode;
use serde_json::{json, Value};
use std::collections::BTreeSet;
use std::time::Duration;

fn mesh_bytes(name: &str) -> Vec<u8> {
    std::fs::read(meshes_dir().join(name)).unwrap()
}

/// Number of sample meshes preloaded.
fn preloaded() -> usize {
    std::fs::read_dir(meshes_dir())
        .unwrap()
        .filter(|e| {
            let p = e.as_ref().unwrap().path();
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("obj" | "stl" | "ply" | "off")
            )
        })
        .count()
}

struct Server {
    running: Running,
    base: String,
    http: reqwest::Client,
    _dir: tempfile::TempDir,
}

impl Server {
    async fn start(service: ServiceConfig, preload: bool) -> Server {
        let (running, dir) = in_process::start(service, preload, OpsConfig::default()).await;
        let base = format!("http://{}", running.http_addr);
        Server {
            running,
            base,
            http: reqwest::Client::new(),
            _dir: dir,
        }
    }

    async fn new() -> Server {
        Self::start(
            ServiceConfig {
                compute_threads: 2,
                ..Default::default()
            },
            true,
        )
        .await
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    async fn get(&self, path: &str) -> reqwest::Response {
        self.http.get(self.url(path)).send().await.unwrap()
    }

    async fn upload(&self, query: &str, bytes: Vec<u8>) -> reqwest::Response {
        self.http
            .post(self.url(&format!("/v1/meshes{query}")))
            .body(bytes)
            .send()
            .await
            .unwrap()
    }

    async fn post_json(&self, path: &str, body: &Value, accept: Option<&str>) -> reqwest::Response {
        let mut req = self.http.post(self.url(path)).json(body);
        if let Some(a) = accept {
            req = req.header(ACCEPT, a);
        }
        req.send().await.unwrap()
    }

    /// All stored meshes, walking the pages.
    async fn list_all(&self, page_size: usize) -> Vec<Value> {
        let mut out = Vec::new();
        let mut token = String::new();
        for _ in 0..1000 {
            let r = self
                .get(&format!(
                    "/v1/meshes?page_size={page_size}&page_token={token}"
                ))
                .await;
            assert_eq!(r.status(), StatusCode::OK);
            let page: Value = r.json().await.unwrap();
            let meshes = page["meshes"].as_array().unwrap();
            assert!(meshes.len() <= page_size);
            out.extend(meshes.iter().cloned());
            token = page["next_page_token"].as_str().unwrap().to_string();
            if token.is_empty() {
                return out;
            }
        }
        panic!("paging does not end");
    }

    /// The id of the preloaded mesh called `name`.
    async fn id_of(&self, name: &str) -> String {
        let r = self.get(&format!("/v1/meshes?name={name}")).await;
        let page: Value = r.json().await.unwrap();
        let meshes = page["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), 1, "{name}: {page}");
        meshes[0]["id"].as_str().unwrap().to_string()
    }

    async fn metrics(&self) -> Vec<(String, f64)> {
        let r = self.get("/metrics").await;
        assert_eq!(r.status(), StatusCode::OK);
        assert!(r.headers()[CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/plain; version=0.0.4"));
        parse_metrics(&r.text().await.unwrap())
    }

    async fn stop(self) {
        self.running.shutdown().await.unwrap();
    }
}

/// Asserts `r` is a problem document with `status` and returns it.
async fn problem(r: reqwest::Response, status: u16) -> Value {
    let path = r.url().path().to_string();
    assert_eq!(r.status().as_u16(), status, "{path}");
    assert_eq!(
        r.headers()[CONTENT_TYPE],
        "application/problem+json",
        "{path}"
    );
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["status"], status, "{p}");
    let t = p["type"].as_str().unwrap();
    assert!(t.starts_with("https://graspd.dev/problems/"), "{p}");
    assert!(!p["title"].as_str().unwrap().is_empty(), "{p}");
    assert!(!p["detail"].as_str().unwrap().is_empty(), "{p}");
    assert_eq!(p["instance"], path, "{p}");
    p
}

/// `name{labels} value` lines (comments skipped); panics on any other line.
fn parse_metrics(text: &str) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for line in text.lines() {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (series, value) = line
            .rsplit_once(' ')
            .unwrap_or_else(|| panic!("bad line {line:?}"));
        let name = series.split('{').next().unwrap();
        assert!(
            !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':'),
            "bad metric name in {line:?}"
        );
        if let Some(labels) = series.strip_prefix(name) {
            assert!(
                labels.is_empty() || (labels.starts_with('{') && labels.ends_with('}')),
                "bad labels in {line:?}"
            );
        }
        let v: f64 = value
            .parse()
            .unwrap_or_else(|_| panic!("bad value in {line:?}"));
        out.push((series.to_string(), v));
    }
    out
}

fn metric(m: &[(String, f64)], name: &str) -> f64 {
    m.iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no {name} in {m:?}"))
        .1
}

fn box_grasps() -> Value {
    json!([
        {"contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]},
        {"contacts": [[0.0, -0.02, 0.03], [0.0, 0.02, 0.03]], "normals": [[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]]},
        {"contacts": [[-0.025, 0.0, 0.03], [0.0, 0.02, 0.03]]},
        {"contacts": [[0.0, 0.0, 0.0]]}
    ])
}

fn fast_settings() -> Value {
    json!({
        "metrics": ["force_closure", "gravity_resistance", "ferrari_canny", "robust_force_closure"],
        "samples": 200,
        "seed": 7
    })
}

/// The score without its wall-clock timings.
fn untimed(mut v: Value) -> Value {
    if let Some(o) = v.as_object_mut() {
        o.remove("timing_s");
    }
    v
}

fn sorted_keys(v: &Value) -> BTreeSet<String> {
    v.as_object().unwrap().keys().cloned().collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn upload_detects_formats_converts_units_and_is_idempotent() {
    let s = Server::new().await;
    let all = s.list_all(100).await;
    assert_eq!(all.len(), preloaded());

    // Format detection from the content (STL, no name, no format).
    let r = s.upload("", mesh_bytes("box.stl")).await;
    assert_eq!(r.status(), StatusCode::OK);
    let stl: Value = r.json().await.unwrap();
    assert_eq!(stl["format"], "stl");
    assert_eq!(stl["units"], "m");
    let box_stl = s.id_of("box.stl").await;
    assert_eq!(
        stl["id"],
        box_stl.as_str(),
        "same bytes, same options: same id"
    );

    // Idempotent re-upload: the same id, still listed once.
    let box_obj = s.id_of("box.obj").await;
    let r = s.upload("?name=box.obj", mesh_bytes("box.obj")).await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(
        r.headers()[LOCATION],
        format!("/v1/meshes/{box_obj}").as_str()
    );
    let again: Value = r.json().await.unwrap();
    assert_eq!(again["id"], box_obj.as_str());
    let all = s.list_all(100).await;
    assert_eq!(all.len(), preloaded());
    assert_eq!(
        all.iter().filter(|m| m["id"] == box_obj.as_str()).count(),
        1
    );

    // Explicit format and units: a new mesh, 1000x smaller.
    let r = s
        .upload(
            "?format=obj&units=mm&name=box-mm.obj",
            mesh_bytes("box.obj"),
        )
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    let location = r.headers()[LOCATION].to_str().unwrap().to_string();
    let mm: Value = r.json().await.unwrap();
    let mm_id = mm["id"].as_str().unwrap();
    assert_ne!(mm_id, box_obj);
    assert_eq!(location, format!("/v1/meshes/{mm_id}"));
    assert_eq!(mm["units"], "mm");
    assert_eq!(mm["name"], "box-mm.obj");
    let m: Value = s
        .get(&format!("/v1/meshes/{box_obj}"))
        .await
        .json()
        .await
        .unwrap();
    for k in ["min", "max"] {
        for i in 0..3 {
            let a = m["report"]["bounding_box"][k][i].as_f64().unwrap();
            let b = mm["report"]["bounding_box"][k][i].as_f64().unwrap();
            assert!((a * 1e-3 - b).abs() <= 1e-12, "{k}[{i}]: {a} vs {b}");
        }
    }
    assert_eq!(s.list_all(100).await.len(), preloaded() + 1);

    // GET the new mesh via its Location.
    let r = s.get(&location).await;
    assert_eq!(r.status(), StatusCode::OK);
    let got: Value = r.json().await.unwrap();
    assert_eq!(got, mm);

    // A streamed (chunked) body works like a whole one.
    let bytes = mesh_bytes("sphere.off");
    let chunks: Vec<Result<Vec<u8>, std::io::Error>> =
        bytes.chunks(4096).map(|c| Ok(c.to_vec())).collect();
    let r = s
        .http
        .post(s.url("/v1/meshes?name=sphere.off"))
        .body(reqwest::Body::wrap_stream(futures::stream::iter(chunks)))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let sphere: Value = r.json().await.unwrap();
    assert_eq!(sphere["id"], s.id_of("sphere.off").await.as_str());
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn upload_errors_are_problem_documents() {
    let s = Server::new().await;
    // OBJ bytes read as STL.
    let p = problem(s.upload("?format=stl", mesh_bytes("box.obj")).await, 422).await;
    assert_eq!(p["type"], "https://graspd.dev/problems/invalid_mesh");
    // Empty body.
    let p = problem(s.upload("", Vec::new()).await, 422).await;
    assert!(p["detail"].as_str().unwrap().contains("empty"), "{p}");
    // Bad query parameters name themselves.
    let p = problem(s.upload("?format=dxf", mesh_bytes("box.obj")).await, 400).await;
    assert_eq!(p["field"], "format");
    let p = problem(s.upload("?units=furlong", mesh_bytes("box.obj")).await, 400).await;
    assert_eq!(p["field"], "units");
    let p = problem(s.upload("?colour=red", mesh_bytes("box.obj")).await, 400).await;
    assert!(p["detail"].as_str().unwrap().contains("colour"), "{p}");
    // A multipart form (`curl -F file=@box.obj`) is refused with how to send the bytes.
    let boundary = "graspd-test-boundary";
    let mut form = format!(
        "--{boundary}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"box.obj\"\r\n\r\n"
    )
    .into_bytes();
    form.extend(mesh_bytes("box.obj"));
    form.extend(format!("\r\n--{boundary}--\r\n").into_bytes());
    let r = s
        .http
        .post(s.url("/v1/meshes"))
        .header(
            CONTENT_TYPE,
            format!("multipart/form-data; boundary={boundary}"),
        )
        .body(form)
        .send()
        .await
        .unwrap();
    let p = problem(r, 415).await;
    assert_eq!(
        p["type"],
        "https://graspd.dev/problems/unsupported_media_type"
    );
    assert!(
        p["detail"].as_str().unwrap().contains("--data-binary"),
        "{p}"
    );
    // Nothing was stored.
    assert_eq!(s.list_all(100).await.len(), preloaded());
    s.stop().await;

    // Larger than max_mesh_bytes: 413, streamed or not.
    let small = Server::start(
        ServiceConfig {
            compute_threads: 2,
            mesh_limits: MeshLimits {
                max_bytes: 1000,
                ..MeshLimits::default()
            },
            ..Default::default()
        },
        false,
    )
    .await;
    let p = problem(small.upload("", mesh_bytes("box.obj")).await, 413).await;
    assert_eq!(p["type"], "https://graspd.dev/problems/too_large");
    assert!(
        p["detail"].as_str().unwrap().contains("max_mesh_bytes"),
        "{p}"
    );
    let chunks: Vec<Result<Vec<u8>, std::io::Error>> = mesh_bytes("pawn.obj")
        .chunks(512)
        .map(|c| Ok(c.to_vec()))
        .collect();
    let r = small
        .http
        .post(small.url("/v1/meshes"))
        .body(reqwest::Body::wrap_stream(futures::stream::iter(chunks)))
        .send()
        .await
        .unwrap();
    let p = problem(r, 413).await;
    assert!(
        p["detail"].as_str().unwrap().contains("max_mesh_bytes"),
        "{p}"
    );
    assert_eq!(small.list_all(10).await.len(), 0);
    small.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn get_list_delete() {
    let s = Server::new().await;
    // Unknown and malformed ids.
    let p = problem(
        s.get("/v1/meshes/0123456789abcdef0123456789abcdef").await,
        404,
    )
    .await;
    assert_eq!(p["type"], "https://graspd.dev/problems/not_found");
    let p = problem(s.get("/v1/meshes/not-an-id").await, 400).await;
    assert_eq!(p["field"], "mesh_id");
    let p = problem(
        s.http
            .delete(s.url("/v1/meshes/NOTHEX"))
            .send()
            .await
            .unwrap(),
        400,
    )
    .await;
    assert_eq!(p["field"], "mesh_id");

    // Paging: page_size=2 walks every mesh once, in id order; the last token is empty.
    let all = s.list_all(100).await;
    let paged = s.list_all(2).await;
    assert_eq!(paged, all);
    let ids: Vec<&str> = paged.iter().map(|m| m["id"].as_str().unwrap()).collect();
    let mut sorted = ids.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(ids, sorted, "in id order, each once");
    assert_eq!(ids.len(), preloaded());
    let p = problem(s.get("/v1/meshes?page_size=0").await, 400).await;
    assert_eq!(p["field"], "page_size");
    let p = problem(s.get("/v1/meshes?page_size=lots").await, 400).await;
    assert_eq!(p["field"], "page_size");
    let p = problem(s.get("/v1/meshes?page_token=bogus").await, 400).await;
    assert_eq!(p["field"], "page_token");

    // Delete, then it is gone.
    let id = s.id_of("cylinder.off").await;
    let r = s
        .http
        .delete(s.url(&format!("/v1/meshes/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::NO_CONTENT);
    problem(s.get(&format!("/v1/meshes/{id}")).await, 404).await;
    let r = s
        .http
        .delete(s.url(&format!("/v1/meshes/{id}")))
        .send()
        .await
        .unwrap();
    problem(r, 404).await;
    assert_eq!(s.list_all(3).await.len(), preloaded() - 1);
    let p = problem(
        s.post_json(
            &format!("/v1/meshes/{id}/score"),
            &json!({"grasps": box_grasps()}),
            None,
        )
        .await,
        404,
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains(&id), "{p}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn score_json_and_ndjson_match_the_library() {
    let s = Server::new().await;
    let id = s.id_of("box.obj").await;
    let path = format!("/v1/meshes/{id}/score");
    let body = json!({"grasps": box_grasps(), "settings": fast_settings()});

    // One JSON document, sorted by index.
    let r = s.post_json(&path, &body, None).await;
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers()[CONTENT_TYPE]
        .to_str()
        .unwrap()
        .starts_with("application/json"));
    let doc: Value = r.json().await.unwrap();
    let results = doc["results"].as_array().unwrap();
    assert_eq!(results.len(), 4);
    for (i, item) in results.iter().enumerate() {
        assert_eq!(item["index"], i);
    }

    // The library on the same mesh gives the same numbers.
    let mesh = Mesh::load_bytes(
        &mesh_bytes("box.obj"),
        &LoadOptions {
            format: Some(MeshFormat::Obj),
            units: Units::M,
            limits: MeshLimits::default(),
            name: Some("box.obj".into()),
        },
    )
    .unwrap();
    let settings: ScoreSettings = serde_json::from_value(fast_settings()).unwrap();
    let specs: Vec<GraspSpec> = serde_json::from_value(box_grasps()).unwrap();
    for (i, spec) in specs.iter().enumerate().take(3) {
        let direct = score_spec(&mesh, spec, i, &settings).unwrap();
        let expected: Value =
            serde_json::from_str(&serde_json::to_string(&direct).unwrap()).unwrap();
        assert_eq!(
            untimed(results[i]["score"].clone()),
            untimed(expected),
            "grasp {i}"
        );
        assert!(results[i].get("error").is_none());
    }
    // So does the command line (every door seeds grasp i with seed + i): the first three
    // grasps (the fourth is refused by the CLI's file reader as by the server).
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("grasps.json");
    let three: Vec<Value> = box_grasps().as_array().unwrap()[..3].to_vec();
    std::fs::write(&file, json!({"grasps": three}).to_string()).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_graspd"))
        .args([
            "score",
            "--json",
            "--samples",
            "200",
            "--seed",
            "7",
            "--metrics",
        ])
        .arg("force_closure,gravity_resistance,ferrari_canny,robust_force_closure")
        .arg("--mesh")
        .arg(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/box.obj"))
        .arg("--grasps")
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cli: Value = serde_json::from_slice(&out.stdout).unwrap();
    for i in 0..3 {
        assert_eq!(
            untimed(cli["results"][i].clone()),
            untimed(results[i]["score"].clone()),
            "grasp {i}: the CLI and the server differ"
        );
    }
    // Antipodal contacts on the box are in force closure.
    for i in [0, 1] {
        assert_eq!(results[i]["score"]["force_closure"], true, "grasp {i}");
        assert!(
            results[i]["score"]["robust_force_closure"]["p"]
                .as_f64()
                .unwrap()
                > 0.5
        );
    }
    assert_eq!(results[1]["score"]["normals_from"], "input");
    assert_eq!(results[0]["score"]["normals_from"], "mesh");
    // The one-contact grasp is an error item; the others were still scored.
    assert!(results[3].get("score").is_none());
    assert_eq!(results[3]["error"]["kind"], "invalid_argument");
    assert_eq!(results[3]["error"]["field"], "grasps[3]");

    // NDJSON: one item per line, each index once, the same values.
    let r = s
        .post_json(&path, &body, Some("application/x-ndjson"))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()[CONTENT_TYPE], "application/x-ndjson");
    let text = r.text().await.unwrap();
    let mut lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    lines.sort_by_key(|l| l["index"].as_u64().unwrap());
    for (i, (a, b)) in lines.iter().zip(results).enumerate() {
        assert_eq!(a["index"], i);
        assert_eq!(untimed(a["score"].clone()), untimed(b["score"].clone()));
        assert_eq!(a["error"], b["error"]);
    }

    // lowerCamelCase keys are accepted and mean the same.
    let snake = json!({
        "grasps": [{"tip_pose": [[0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.03], [0.0, 0.0, 0.0, 1.0]], "opening": 0.07}],
        "settings": {"metrics": ["force_closure", "gravity_resistance"], "grip_force_limit": 30.0, "num_facets": 12, "contact_model": "point_with_friction", "gravity_direction": [0.0, 0.0, -1.0], "mesh_id_unused": null}
    });
    let camel = json!({
        "meshId": id,
        "grasps": [{"tipPose": [[0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.03], [0.0, 0.0, 0.0, 1.0]], "opening": 0.07}],
        "settings": {"metrics": ["force_closure", "gravity_resistance"], "gripForceLimit": 30.0, "numFacets": 12, "contactModel": "point_with_friction", "gravityDirection": [0.0, 0.0, -1.0]}
    });
    // (an unknown field in settings is rejected, naming it)
    let p = problem(s.post_json(&path, &snake, None).await, 400).await;
    assert_eq!(p["field"], "settings.mesh_id_unused");
    assert!(
        p["detail"].as_str().unwrap().contains("mesh_id_unused"),
        "{p}"
    );
    let mut snake = snake;
    snake["settings"]
        .as_object_mut()
        .unwrap()
        .remove("mesh_id_unused");
    let a: Value = s.post_json(&path, &snake, None).await.json().await.unwrap();
    let r = s.post_json(&path, &camel, None).await;
    assert_eq!(r.status(), StatusCode::OK);
    let b: Value = r.json().await.unwrap();
    let a = untimed(a["results"][0]["score"].clone());
    assert_eq!(a, untimed(b["results"][0]["score"].clone()));
    assert_eq!(a["normals_from"], "closing_fingers");
    assert!(a["gravity"]["holds"].is_boolean());

    // Malformed bodies.
    let p = problem(
        s.post_json(
            &path,
            &json!({"grasps": box_grasps(), "settings": {"muu": 0.3}}),
            None,
        )
        .await,
        400,
    )
    .await;
    assert_eq!(p["field"], "settings.muu");
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("unknown field `muu`"),
        "{p}"
    );
    let p = problem(
        s.post_json(
            &path,
            &json!({"grasps": box_grasps(), "settings": {"mu": -1}}),
            None,
        )
        .await,
        400,
    )
    .await;
    assert!(p["field"].as_str().unwrap().starts_with("settings."), "{p}");
    let p = problem(
        s.post_json(
            &path,
            &json!({"mesh_id": "0123456789abcdef0123456789abcdef", "grasps": box_grasps()}),
            None,
        )
        .await,
        400,
    )
    .await;
    assert_eq!(p["field"], "mesh_id");
    let p = problem(s.post_json(&path, &json!({"grasps": []}), None).await, 400).await;
    assert_eq!(p["field"], "grasps");
    let r = s
        .http
        .post(s.url(&path))
        .header(CONTENT_TYPE, "application/json")
        .body("{\"grasps\": [\n  {\"contacts\": [[0, 0, 0], [1, 0, 0]]},\n]}")
        .send()
        .await
        .unwrap();
    let p = problem(r, 400).await;
    assert_eq!(p["field"], "body");
    assert!(p["detail"].as_str().unwrap().contains("line 3"), "{p}");
    let r = s
        .http
        .post(s.url(&path))
        .header(CONTENT_TYPE, "text/plain")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    let p = problem(r, 415).await;
    assert_eq!(
        p["type"],
        "https://graspd.dev/problems/unsupported_media_type"
    );
    s.stop().await;
}

fn plan_body() -> Value {
    json!({
        "gripper": "sawyer",
        "candidates": 200,
        "top": 3,
        "d_theta": 0.005,
        "score": {"metrics": ["force_closure", "gravity_resistance", "robust_force_closure"], "samples": 200}
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_json_and_ndjson_on_the_pawn() {
    let s = Server::new().await;
    let id = s.id_of("pawn.obj").await;
    let path = format!("/v1/meshes/{id}/plan");

    let r = s.post_json(&path, &plan_body(), None).await;
    assert_eq!(r.status(), StatusCode::OK);
    let doc: Value = r.json().await.unwrap();
    let grasps = doc["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty(), "{doc}");
    for (i, g) in grasps.iter().enumerate() {
        assert_eq!(g["rank"], i + 1);
        assert_eq!(g["metrics"]["force_closure"], true);
        assert_eq!(g["robot"]["frame_id"], id.as_str());
        assert_eq!(g["robot"]["hand_frame"], "sawyer_hand");
        assert_eq!(g["robot"]["approach"]["desired_distance"], 0.05);
    }
    let summary = &doc["summary"];
    assert_eq!(summary["grasps"], grasps.len());
    assert_eq!(summary["cancelled"], false);
    assert_eq!(summary["gripper"]["name"], "sawyer");
    assert_eq!(summary["stats"]["scored"], 200);
    assert_eq!(summary["mesh_id"], id.as_str());
    assert_eq!(summary["frame_id"], id.as_str());
    assert_eq!(summary["metric"], "lift_probability");
    assert!(summary.get("warnings").is_none(), "{summary}");

    // The stream: progress first, the grasps rank 1..n, the summary last.
    let r = s
        .post_json(&path, &plan_body(), Some("application/x-ndjson"))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()[CONTENT_TYPE], "application/x-ndjson");
    let text = r.text().await.unwrap();
    let events: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(events[0]["event"], "progress", "{}", events[0]);
    let last = events.last().unwrap();
    assert_eq!(last["event"], "summary");
    assert_eq!(events.iter().filter(|e| e["event"] == "summary").count(), 1);
    let streamed: Vec<&Value> = events.iter().filter(|e| e["event"] == "grasp").collect();
    assert_eq!(streamed.len(), grasps.len());
    assert_eq!(last["grasps"], streamed.len());
    for (i, (e, g)) in streamed.iter().zip(grasps).enumerate() {
        assert_eq!(e["rank"], i + 1);
        assert_eq!(
            e["score"], g["score"],
            "the same seed plans the same grasps"
        );
        assert_eq!(e["contacts"], g["contacts"]);
    }
    for e in events.iter().filter(|e| e["event"] == "progress") {
        assert!(["sampled", "scored", "approach_searched"].contains(&e["phase"].as_str().unwrap()));
        assert!(e["done"].as_u64().unwrap() <= e["total"].as_u64().unwrap());
    }

    // An empty body plans with the defaults; camelCase keys are accepted; unknown keys not.
    let p = problem(
        s.post_json(&path, &json!({"candidatez": 5}), None).await,
        400,
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("candidatez"), "{p}");
    let p = problem(
        s.post_json(&path, &json!({"candidates": 0}), None).await,
        400,
    )
    .await;
    assert_eq!(p["field"], "candidates");
    // A huge `top` (schemathesis found one that aborted the server on a 232 TB allocation).
    let p = problem(
        s.post_json(&path, &json!({"top": 29_020_450_999_476_u64}), None)
            .await,
        400,
    )
    .await;
    assert_eq!(p["field"], "top", "{p}");
    // Robot output settings: a frame name must be a name.
    let p = problem(
        s.post_json(&path, &json!({"robot": {"frame_id": " "}}), None)
            .await,
        400,
    )
    .await;
    assert_eq!(p["field"], "robot.frame_id", "{p}");
    let p = problem(
        s.post_json(&path, &json!({"gripper": "robotiq-3f"}), None)
            .await,
        400,
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("robotiq-3f"), "{p}");
    let r = s
        .post_json(
            &path,
            &json!({"gripper": {"name": "sawyer", "maxGripForce": 30}, "candidates": 50, "top": 1, "dTheta": 0.01,
                    "score": {"metrics": ["force_closure"], "samples": 100}}),
            None,
        )
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    let doc: Value = r.json().await.unwrap();
    assert_eq!(doc["summary"]["gripper"]["max_grip_force"], 30.0);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn closing_a_plan_stream_cancels_the_plan() {
    let s = Server::new().await;
    let id = s.id_of("pawn.obj").await;
    let body = json!({"candidates": 100000, "score": {"samples": 1000}});
    let r = s
        .post_json(
            &format!("/v1/meshes/{id}/plan"),
            &body,
            Some("application/x-ndjson"),
        )
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    let mut stream = r.bytes_stream();
    let mut first = Vec::new();
    while !first.contains(&b'\n') {
        first.extend_from_slice(&stream.next().await.unwrap().unwrap());
    }
    let line = first.split(|b| *b == b'\n').next().unwrap();
    let e: Value = serde_json::from_slice(line).unwrap();
    assert_eq!(e["event"], "progress");
    drop(stream);
    let idle = wait_idle(&s).await;
    assert!(idle, "the plan kept running after its client went away");

    // The same for a client waiting for the whole document that gives up.
    let r = s
        .http
        .post(s.url(&format!("/v1/meshes/{id}/plan")))
        .json(&body)
        .timeout(Duration::from_millis(500))
        .send()
        .await;
    assert!(r.unwrap_err().is_timeout());
    assert!(
        wait_idle(&s).await,
        "the plan kept running after its client went away"
    );
    s.stop().await;
}

/// Whether the compute pool drains (a bounded wait, not a timing assertion).
async fn wait_idle(s: &Server) -> bool {
    let compute = s.running.service.telemetry().compute.clone();
    for _ in 0..1200 {
        if compute.jobs_in_flight.get() == 0 {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    false
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_readiness_metrics_and_router_problems() {
    let s = Server::new().await;
    let r = s.get("/healthz").await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.json::<Value>().await.unwrap(), json!({"status": "ok"}));
    let r = s.get("/readyz").await;
    assert_eq!(r.status(), StatusCode::OK);
    s.running.service.set_ready(false);
    let p = problem(s.get("/readyz").await, 503).await;
    assert_eq!(p["type"], "https://graspd.dev/problems/unavailable");
    let m = s.metrics().await;
    assert_eq!(metric(&m, "graspd_ready"), 0.0);
    assert_eq!(s.get("/healthz").await.status(), StatusCode::OK);
    s.running.service.set_ready(true);
    assert_eq!(s.get("/readyz").await.status(), StatusCode::OK);

    // Metrics: every line parses; the gauges agree with the API; counters move.
    let before = s.metrics().await;
    assert_eq!(
        metric(&before, "graspd_meshes_stored") as usize,
        s.list_all(100).await.len()
    );
    let total: u64 = s
        .list_all(100)
        .await
        .iter()
        .map(|m| m["size_bytes"].as_u64().unwrap())
        .sum();
    assert_eq!(metric(&before, "graspd_mesh_bytes_stored") as u64, total);
    assert_eq!(metric(&before, "graspd_compute_threads"), 2.0);
    assert_eq!(metric(&before, "graspd_ready"), 1.0);
    assert_eq!(metric(&before, "graspd_compute_jobs_in_flight"), 0.0);
    for name in [
        "graspd_cache_entries",
        "graspd_cache_bytes",
        "graspd_mesh_parses_total",
        "graspd_compute_busy_seconds_total",
    ] {
        metric(&before, name);
    }
    let id = s.id_of("sphere.ply").await;
    let r = s
        .post_json(
            &format!("/v1/meshes/{id}/score"),
            &json!({"grasps": [{"contacts": [[-0.03, 0.0, 0.03], [0.03, 0.0, 0.03]]}], "settings": fast_settings()}),
            None,
        )
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    let after = s.metrics().await;
    assert!(
        metric(&after, "graspd_compute_jobs_total") > metric(&before, "graspd_compute_jobs_total")
    );
    let lookups = |m: &[(String, f64)]| {
        metric(m, "graspd_cache_hits_total") + metric(m, "graspd_cache_misses_total")
    };
    assert!(lookups(&after) > lookups(&before));
    let r = s
        .http
        .get(s.url("/metrics"))
        .header(ACCEPT, "application/openmetrics-text; version=1.0.0")
        .send()
        .await
        .unwrap();
    assert!(r.headers()[CONTENT_TYPE]
        .to_str()
        .unwrap()
        .starts_with("application/openmetrics-text"));
    assert!(r.text().await.unwrap().trim_end().ends_with("# EOF"));

    // Unknown routes and wrong methods are problem documents too.
    let p = problem(s.get("/v2/nothing").await, 404).await;
    assert!(
        p["detail"].as_str().unwrap().contains("/openapi.json"),
        "{p}"
    );
    let r = s.http.put(s.url("/v1/meshes")).send().await.unwrap();
    let allow = r.headers()["allow"].to_str().unwrap().to_string();
    assert!(allow.contains("GET") && allow.contains("POST"), "{allow}");
    let p = problem(r, 405).await;
    assert_eq!(p["type"], "https://graspd.dev/problems/method_not_allowed");
    let p = problem(
        s.http
            .get(s.url(&format!("/v1/meshes/{id}/score")))
            .send()
            .await
            .unwrap(),
        405,
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("POST"), "{p}");
    s.stop().await;
}

/// Every `$ref` under `v`.
fn refs(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                match (k.as_str(), x) {
                    ("$ref", Value::String(r)) => out.push(r.clone()),
                    _ => refs(x, out),
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|x| refs(x, out)),
        _ => {}
    }
}

/// The object schemas that make up `schema`: itself, or the parts of its `allOf` (following
/// each `$ref` into `components`).
fn object_parts<'a>(doc: &'a Value, schema: &'a Value) -> Vec<&'a Value> {
    let resolve = |s: &'a Value| match s["$ref"].as_str() {
        Some(r) => {
            let name = r.strip_prefix("#/components/schemas/").unwrap();
            &doc["components"]["schemas"][name]
        }
        None => s,
    };
    match schema["allOf"].as_array() {
        Some(parts) => parts
            .iter()
            .flat_map(|p| object_parts(doc, resolve(p)))
            .collect(),
        None => vec![resolve(schema)],
    }
}

/// The names of `schema`'s properties (following a `$ref` into `components`; an `allOf`'s
/// parts together).
fn properties(doc: &Value, name: &str) -> BTreeSet<String> {
    let schema = &doc["components"]["schemas"][name];
    assert!(schema.is_object(), "no schema {name}");
    object_parts(doc, schema)
        .into_iter()
        .flat_map(|p| sorted_keys(&p["properties"]))
        .collect()
}

/// Every key of `value` is a property of schema `name`, and every required property is there.
fn conforms(doc: &Value, name: &str, value: &Value) {
    let schema = &doc["components"]["schemas"][name];
    let props = properties(doc, name);
    let keys = sorted_keys(value);
    assert!(
        keys.is_subset(&props),
        "{name}: {keys:?} not all in {props:?}"
    );
    for part in object_parts(doc, schema) {
        for r in part["required"].as_array().into_iter().flatten() {
            assert!(
                keys.contains(r.as_str().unwrap()),
                "{name}: required {r} missing in {value}"
            );
        }
    }
}

/// The member of the tagged union `union` that `value` is, by the union's discriminator
/// (checked: that schema's tag property allows only the value's tag).
fn member_for(doc: &Value, union: &str, value: &Value) -> String {
    let d = &doc["components"]["schemas"][union]["discriminator"];
    let property = d["propertyName"].as_str().unwrap();
    let tag = &value[property];
    let name = d["mapping"][tag.as_str().unwrap()]
        .as_str()
        .unwrap_or_else(|| panic!("{union}: no member for {tag}"))
        .strip_prefix("#/components/schemas/")
        .unwrap()
        .to_string();
    let schema = &doc["components"]["schemas"][name.as_str()];
    let tags: Vec<&Value> = object_parts(doc, schema)
        .into_iter()
        .filter_map(|p| p["properties"][property]["enum"].as_array())
        .flatten()
        .collect();
    assert_eq!(tags, [tag], "{union}: {name}'s {property}");
    name
}

/// What code generators need of the unions under `v` (openapi-python-client takes the whole
/// document: scripts/openapi-client generates a client with it): a `oneOf` member is a
/// `$ref` or has a `type`; it is not an inline `allOf` (merged before the schemas it names
/// are known); an inline object member has a `title` (its class's name) and no inline
/// object property; a discriminator maps every tag to a schema that exists.
fn generator_friendly(doc: &Value, v: &Value, at: &str) {
    match v {
        Value::Object(o) => {
            for m in o
                .get("oneOf")
                .and_then(Value::as_array)
                .into_iter()
                .flatten()
            {
                if m.get("$ref").is_some() {
                    continue;
                }
                assert!(
                    m.get("allOf").is_none(),
                    "{at}: an inline allOf in a oneOf: {m}"
                );
                assert!(
                    m["type"].is_string(),
                    "{at}: a oneOf member without a type: {m}"
                );
                if m["type"] == "object" {
                    assert!(
                        m["title"].is_string(),
                        "{at}: an untitled object in a oneOf: {m}"
                    );
                    for (k, p) in m["properties"].as_object().into_iter().flatten() {
                        assert!(
                            p.get("$ref").is_some() || p["type"] != "object",
                            "{at}: inline object {k} in a oneOf's object: {m}"
                        );
                    }
                }
            }
            if let Some(mapping) = o.get("discriminator").map(|d| &d["mapping"]) {
                for (tag, r) in mapping.as_object().unwrap() {
                    let name = r
                        .as_str()
                        .and_then(|r| r.strip_prefix("#/components/schemas/"))
                        .unwrap_or_else(|| panic!("{at}: {tag} maps to {r}"));
                    assert!(
                        doc["components"]["schemas"][name].is_object(),
                        "{at}: {tag} maps to a missing {name}"
                    );
                }
            }
            for (k, x) in o {
                generator_friendly(doc, x, &format!("{at}/{k}"));
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                generator_friendly(doc, x, &format!("{at}/{i}"));
            }
        }
        _ => {}
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn openapi_document_describes_the_api() {
    let s = Server::new().await;
    let r = s.get("/openapi.json").await;
    assert_eq!(r.status(), StatusCode::OK);
    let doc: Value = r.json().await.unwrap();
    assert!(doc["openapi"].as_str().unwrap().starts_with("3."));
    let paths = &doc["paths"];
    for (path, methods) in [
        ("/v1/meshes", &["post", "get"][..]),
        ("/v1/meshes/{id}", &["get", "delete"]),
        ("/v1/meshes/{id}/geometry", &["get"]),
        ("/v1/meshes/{id}/score", &["post"]),
        ("/v1/meshes/{id}/plan", &["post"]),
        ("/healthz", &["get"]),
        ("/readyz", &["get"]),
        ("/metrics", &["get"]),
        ("/openapi.json", &["get"]),
    ] {
        for m in methods {
            assert!(paths[path][m].is_object(), "{m} {path} missing");
        }
    }
    assert_eq!(paths.as_object().unwrap().len(), 9);
    // The GLB answers are documented as such.
    assert!(
        paths["/v1/meshes/{id}/geometry"]["get"]["responses"]["200"]["content"]
            ["model/gltf-binary"]
            .is_object()
    );
    assert!(
        paths["/v1/meshes/{id}/plan"]["post"]["responses"]["200"]["content"]["model/gltf-binary"]
            .is_object()
    );
    // Every reference resolves.
    let mut all = Vec::new();
    refs(&doc, &mut all);
    assert!(all.len() > 50);
    for r in &all {
        let name = r
            .strip_prefix("#/components/schemas/")
            .unwrap_or_else(|| panic!("{r}"));
        assert!(
            doc["components"]["schemas"][name].is_object(),
            "dangling {r}"
        );
    }
    // The upload takes raw bytes (a binary string, which generators take as a file) and its
    // query parameters are documented; the GLB answers are binary too.
    let upload = &paths["/v1/meshes"]["post"];
    let binary = json!({"type": "string", "format": "binary"});
    assert_eq!(
        upload["requestBody"]["content"]["application/octet-stream"]["schema"],
        binary
    );
    assert_eq!(
        paths["/v1/meshes/{id}/geometry"]["get"]["responses"]["200"]["content"]
            ["model/gltf-binary"]["schema"],
        binary
    );
    assert_eq!(
        paths["/v1/meshes/{id}/plan"]["post"]["responses"]["200"]["content"]["model/gltf-binary"]
            ["schema"],
        binary
    );
    // Every union is one that code generators can use.
    generator_friendly(&doc, &doc, "");
    let params: BTreeSet<&str> = upload["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        params,
        BTreeSet::from(["format", "units", "name", "timeout_ms"])
    );
    // The streams and the problem documents are documented.
    for p in ["/v1/meshes/{id}/score", "/v1/meshes/{id}/plan"] {
        let ok = &paths[p]["post"]["responses"]["200"]["content"];
        assert!(
            ok["application/json"].is_object() && ok["application/x-ndjson"].is_object(),
            "{p}"
        );
        assert!(
            paths[p]["post"]["responses"]["400"]["content"]["application/problem+json"].is_object()
        );
    }
    assert!(paths["/v1/meshes"]["post"]["responses"]["413"].is_object());
    assert!(paths["/v1/meshes"]["post"]["responses"]["200"]["headers"]["Location"].is_object());

    // The request schemas list exactly the fields the Rust types accept.
    let keys = |v: Value| sorted_keys(&v);
    assert_eq!(
        properties(&doc, "PlanRequest"),
        keys(serde_json::to_value(PlanRequest::default()).unwrap())
    );
    assert_eq!(
        properties(&doc, "ScoreRequest"),
        keys(serde_json::to_value(ScoreRequest::default()).unwrap())
    );
    assert_eq!(
        properties(&doc, "ScoreSettings"),
        keys(serde_json::to_value(ScoreSettings::default()).unwrap())
    );
    let spec = GraspSpec {
        contacts: Some(vec![[0.0; 3]; 2]),
        normals: Some(vec![[0.0; 3]; 2]),
        tip_pose: Some([[0.0; 4]; 4]),
        opening: Some(0.1),
    };
    assert_eq!(
        properties(&doc, "GraspSpec"),
        keys(serde_json::to_value(spec).unwrap())
    );
    // The gripper is a preset name or an object.
    let g = &doc["components"]["schemas"]["PlanRequest"]["properties"]["gripper"];
    let alts = g["oneOf"].as_array().unwrap();
    assert!(alts.iter().any(|a| a["type"] == "string"), "{g}");
    assert!(
        alts.iter()
            .any(|a| a["$ref"] == "#/components/schemas/Gripper"),
        "{g}"
    );
    assert!(properties(&doc, "Gripper").contains("max_opening"));
    let metrics = &doc["components"]["schemas"]["Metric"];
    let names: Vec<&str> = metrics["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap())
        .collect();
    assert_eq!(names, Metric::ALL.map(|m| m.name()));

    // The response schemas match real responses.
    let id = s.id_of("box.obj").await;
    let mesh: Value = s
        .get(&format!("/v1/meshes/{id}"))
        .await
        .json()
        .await
        .unwrap();
    conforms(&doc, "MeshInfo", &mesh);
    conforms(&doc, "MeshReport", &mesh["report"]);
    conforms(&doc, "BoundingBox", &mesh["report"]["bounding_box"]);
    let page: Value = s.get("/v1/meshes?page_size=1").await.json().await.unwrap();
    conforms(&doc, "MeshPage", &page);
    // Every metric, exact Ferrari-Canny included (not in the default set), for their schemas.
    let all: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
    let body = json!({"grasps": box_grasps(), "settings": {"samples": 100, "gripper": "sawyer", "metrics": all}});
    let score: Value = s
        .post_json(&format!("/v1/meshes/{id}/score"), &body, None)
        .await
        .json()
        .await
        .unwrap();
    conforms(&doc, "ScoreResponse", &score);
    let item = &score["results"][0];
    conforms(&doc, "ScoreItem", item);
    conforms(&doc, "GraspScore", &item["score"]);
    conforms(&doc, "ClosureOut", &item["score"]["force_closure_detail"]);
    conforms(&doc, "GravityResistance", &item["score"]["gravity"]);
    conforms(
        &doc,
        "ExactFerrariCanny",
        &item["score"]["ferrari_canny_exact_detail"],
    );
    conforms(&doc, "L1Epsilon", &item["score"]["ferrari_canny_l1_detail"]);
    conforms(&doc, "WrenchVolume", &item["score"]["wrench_volume_detail"]);
    conforms(
        &doc,
        "RobustForceClosure",
        &item["score"]["robust_force_closure"],
    );
    conforms(&doc, "PoseCheck", &item["score"]["collision"]);
    conforms(&doc, "ItemError", &score["results"][3]["error"]);
    let plan: Value = s
        .post_json(&format!("/v1/meshes/{id}/plan"), &plan_body(), None)
        .await
        .json()
        .await
        .unwrap();
    conforms(&doc, "PlanResponse", &plan);
    conforms(&doc, "PlanSummary", &plan["summary"]);
    conforms(&doc, "PlanStats", &plan["summary"]["stats"]);
    conforms(&doc, "Gripper", &plan["summary"]["gripper"]);
    conforms(&doc, "PlannedGrasp", &plan["grasps"][0]);
    // The support plane, resolved for the mesh: `{"custom": Plane}`.
    let plane = &plan["summary"]["support_plane"];
    assert_eq!(sorted_keys(plane), BTreeSet::from(["custom".to_string()]));
    conforms(&doc, "Plane", &plane["custom"]);
    // Each event of a plan stream is the member of PlanStreamEvent its tag names.
    let stream = s
        .post_json(
            &format!("/v1/meshes/{id}/plan"),
            &plan_body(),
            Some("application/x-ndjson"),
        )
        .await
        .text()
        .await
        .unwrap();
    let mut members = BTreeSet::new();
    for line in stream.lines() {
        let event: Value = serde_json::from_str(line).unwrap();
        let name = member_for(&doc, "PlanStreamEvent", &event);
        conforms(&doc, &name, &event);
        members.insert(name);
    }
    assert_eq!(
        members,
        BTreeSet::from(
            ["PlanProgressEvent", "PlanGraspEvent", "PlanSummaryEvent"].map(String::from)
        )
    );
    // Force-closure failures: each the member of FailureOut its kind names, with one message
    // (a rank-deficient reason carries its own).
    let body = json!({
        "grasps": [{"contacts": [[0.0, 0.0, 0.01], [0.005, 0.0, 0.01]], "normals": [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]}],
        "settings": {"metrics": ["force_closure"]}
    });
    let text = s
        .post_json(&format!("/v1/meshes/{id}/score"), &body, None)
        .await
        .text()
        .await
        .unwrap();
    let score: Value = serde_json::from_str(&text).unwrap();
    let failures = score["results"][0]["score"]["force_closure_detail"]["failures"]
        .as_array()
        .unwrap();
    let kinds: BTreeSet<&str> = failures
        .iter()
        .map(|f| f["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains("rank_deficient"), "{kinds:?}");
    for f in failures {
        conforms(&doc, &member_for(&doc, "FailureOut", f), f);
    }
    assert_eq!(
        text.matches("\"message\"").count(),
        failures.len(),
        "{text}"
    );
    let p = problem(s.get("/nowhere").await, 404).await;
    conforms(&doc, "Problem", &p);
    s.stop().await;
}

/// Messages about out-of-range numbers stay short and say what is wrong.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn messages_about_extreme_numbers_are_short_and_say_what_is_wrong() {
    let s = Server::new().await;
    let id = s.id_of("box.obj").await;
    let detail = |p: Value| p["detail"].as_str().unwrap().to_string();
    // A plan's d_theta and standoff far out of range: scientific notation, not 300 digits.
    for (field, value, shown) in [("d_theta", 1e-300, "1e-300"), ("standoff", 1e300, "1e300")] {
        let body = json!({ field: value });
        let p = problem(
            s.post_json(&format!("/v1/meshes/{id}/plan"), &body, None)
                .await,
            400,
        )
        .await;
        let d = detail(p);
        assert!(d.contains(shown) && d.len() < 160, "{field}: {d}");
    }
    // A tip pose opened wider than the gripper: over its maximum, not "open wider".
    let body = json!({"grasps": [{
        "tip_pose": [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.03], [0.0, 0.0, 0.0, 1.0]],
        "opening": 1e308
    }], "settings": {"metrics": ["force_closure"]}});
    let r: Value = s
        .post_json(&format!("/v1/meshes/{id}/score"), &body, None)
        .await
        .json()
        .await
        .unwrap();
    let e = r["results"][0]["error"]["message"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        e.contains("over the gripper's maximum opening") && e.contains("1e308"),
        "{e}"
    );
    // A timeout past u64: too large, with the largest.
    let p = problem(
        s.post_json(
            &format!("/v1/meshes/{id}/score?timeout_ms=99999999999999999999"),
            &json!({"grasps": []}),
            None,
        )
        .await,
        400,
    )
    .await;
    let d = detail(p);
    assert!(
        d.contains("too large") && d.contains("18446744073709551615"),
        "{d}"
    );
    s.stop().await;
}

/// The f32 `POSITION`s and the `u32` indices of a GLB's first mesh primitive, read with the
/// `gltf` crate (independently of graspd's writer).
fn glb_mesh(bytes: &[u8]) -> (gltf::Document, Vec<[f32; 3]>, Vec<u32>) {
    let g = gltf::Gltf::from_slice(bytes).unwrap();
    let blob = g.blob.clone().unwrap();
    let doc = g.document;
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|_| Some(&blob[..]));
    let positions = reader.read_positions().unwrap().collect();
    let indices = reader.read_indices().unwrap().into_u32().collect();
    (doc, positions, indices)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_viewer_its_geometry_and_plan_scenes() {
    let key = "viewer-key";
    let (running, _dir) = in_process::start(
        in_process::two_threads(),
        true,
        OpsConfig {
            api_keys: vec![key.into()],
            ..OpsConfig::default()
        },
    )
    .await;
    let base = format!("http://{}", running.http_addr);
    let http = reqwest::Client::new();
    let get = |path: &str, auth: bool| {
        let r = http.get(format!("{base}{path}"));
        if auth {
            r.bearer_auth(key)
        } else {
            r
        }
    };

    // The page and its assets need no key; each has an ETag that revalidates.
    let r = get("/", false).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()[CONTENT_TYPE], "text/html; charset=utf-8");
    assert!(r.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .contains("script-src 'self'"));
    let etag = r.headers()["etag"].clone();
    assert!(r.text().await.unwrap().contains("/ui/viewer.js"));
    let r = get("/", false)
        .header("if-none-match", etag)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::NOT_MODIFIED);
    for (path, media) in [
        ("/ui/viewer.js", "text/javascript; charset=utf-8"),
        ("/ui/three.min.js", "text/javascript; charset=utf-8"),
        ("/ui/viewer.css", "text/css; charset=utf-8"),
    ] {
        let r = get(path, false).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{path}");
        assert_eq!(r.headers()[CONTENT_TYPE], media, "{path}");
    }
    let p = problem(get("/ui/nothing.js", false).send().await.unwrap(), 404).await;
    assert!(
        p["detail"].as_str().unwrap().contains("/ui/nothing.js"),
        "{p}"
    );

    // The geometry needs the key like the rest of the API.
    let page: Value = get("/v1/meshes?name=pawn.obj", true)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let info = &page["meshes"][0];
    let id = info["id"].as_str().unwrap();
    problem(
        get(&format!("/v1/meshes/{id}/geometry"), false)
            .send()
            .await
            .unwrap(),
        401,
    )
    .await;
    let r = get(&format!("/v1/meshes/{id}/geometry"), true)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()[CONTENT_TYPE], "model/gltf-binary");
    let (_, positions, indices) = glb_mesh(&r.bytes().await.unwrap());
    // The mesh the service uses: the library's own load of the same file.
    let mesh = Mesh::load_bytes(
        &mesh_bytes("pawn.obj"),
        &LoadOptions {
            format: Some(MeshFormat::Obj),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(positions.len(), mesh.vertices().len());
    assert_eq!(indices.len(), 3 * mesh.triangles().len());
    assert_eq!(info["report"]["triangles"], mesh.triangles().len());
    for (p, v) in positions.iter().zip(mesh.vertices()) {
        for i in 0..3 {
            assert_eq!(p[i], v[i] as f32);
        }
    }
    for (t, tri) in indices.chunks(3).zip(mesh.triangles()) {
        assert_eq!([t[0], t[1], t[2]], *tri);
    }

    // A plan as a scene is the plan of the same request as JSON: one node per grasp at its
    // tip position.
    let plan = |accept: &'static str| {
        http.post(format!("{base}/v1/meshes/{id}/plan"))
            .bearer_auth(key)
            .header(ACCEPT, accept)
            .json(&plan_body())
            .send()
    };
    let doc: Value = plan("application/json")
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let grasps = doc["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty());
    let r = plan("model/gltf-binary").await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()[CONTENT_TYPE], "model/gltf-binary");
    let (scene, _, _) = glb_mesh(&r.bytes().await.unwrap());
    let nodes: Vec<_> = scene
        .nodes()
        .filter(|n| {
            n.name()
                .is_some_and(|s| s.starts_with("grasp ") && s[6..].parse::<usize>().is_ok())
        })
        .collect();
    assert_eq!(nodes.len(), grasps.len());
    for (n, g) in nodes.iter().zip(grasps) {
        let (t, _, _) = n.transform().decomposed();
        for i in 0..3 {
            assert_eq!(
                t[i],
                g["position"][i].as_f64().unwrap() as f32,
                "{}",
                n.name().unwrap()
            );
        }
    }

    // Each grasp's closed gripper: the fingers' inner faces at its pad faces, the palm
    // behind them; the support plane the plan checked is the table under the pawn.
    for g in grasps {
        let boxes = g["gripper_boxes"].as_array().unwrap();
        let num = |b: &Value, k: &str, i: usize| b[k][i].as_f64().unwrap();
        let faces = [
            num(&boxes[0], "centre", 1) + num(&boxes[0], "half_extents", 1),
            num(&boxes[1], "centre", 1) - num(&boxes[1], "half_extents", 1),
        ];
        assert_eq!(
            [
                boxes[0]["part"].as_str(),
                boxes[1]["part"].as_str(),
                boxes[2]["part"].as_str()
            ],
            [Some("finger0"), Some("finger1"), Some("palm")]
        );
        for k in 0..2 {
            assert!(
                (faces[k] - g["pad_faces"][k].as_f64().unwrap()).abs() < 1e-12,
                "{g}"
            );
        }
    }
    let plane = &doc["summary"]["support_plane"]["custom"];
    assert_eq!(plane["normal"], json!([0.0, 0.0, 1.0]));
    assert_eq!(plane["point"][2], info["report"]["bounding_box"]["min"][2]);
    running.shutdown().await.unwrap();
}
