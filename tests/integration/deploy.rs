//! The deployment files under deploy/ (Kubernetes + kustomize, compose, Envoy, Prometheus)
//! against each other, against the Dockerfile and against the server itself: every YAML file
//! parses; kustomizations name files that exist; probes use routes the server has; ports,
//! names and selectors agree; every GRASPD_* variable is one `graspd serve` reads; the
//! security context, shutdown timing, autoscaling and disruption budget hold; Envoy balances
//! per request with a ring hash on x-mesh-id; compose runs two replicas on the S3 store.

use serde_yaml_ng::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn deploy() -> PathBuf {
    repo().join("deploy")
}

fn files_under(dir: &Path, keep: &dyn Fn(&Path) -> bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if keep(&p) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn is_yaml(p: &Path) -> bool {
    matches!(p.extension().and_then(|e| e.to_str()), Some("yaml" | "yml"))
}

/// Every document of a YAML file, merge keys (`<<: *anchor`) applied.
fn documents(path: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_yaml_ng::Deserializer::from_str(&text)
        .map(|d| {
            let mut v = <Value as serde::Deserialize>::deserialize(d)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            v.apply_merge()
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            v
        })
        .filter(|v| !v.is_null())
        .collect()
}

fn one_document(path: &Path) -> Value {
    let mut docs = documents(path);
    assert_eq!(docs.len(), 1, "{}", path.display());
    docs.remove(0)
}

fn s<'a>(v: &'a Value, what: &str) -> &'a str {
    v.as_str()
        .unwrap_or_else(|| panic!("{what}: not a string: {v:?}"))
}

fn seq<'a>(v: &'a Value, what: &str) -> &'a Vec<Value> {
    v.as_sequence()
        .unwrap_or_else(|| panic!("{what}: not a list: {v:?}"))
}

fn n(v: &Value, what: &str) -> i64 {
    v.as_i64()
        .unwrap_or_else(|| panic!("{what}: not an integer: {v:?}"))
}

/// A mapping of strings (labels, ConfigMap data, compose environment).
fn string_map(v: &Value, what: &str) -> BTreeMap<String, String> {
    v.as_mapping()
        .unwrap_or_else(|| panic!("{what}: not a mapping: {v:?}"))
        .iter()
        .map(|(k, v)| {
            let value = match v {
                Value::String(s) => s.clone(),
                Value::Number(n) => n.to_string(),
                Value::Bool(b) => b.to_string(),
                other => panic!("{what}: {k:?} = {other:?}"),
            };
            (s(k, what).to_string(), value)
        })
        .collect()
}

/// `15s`, `500ms`, `2m`, or seconds.
fn duration(t: &str) -> Duration {
    let t = t.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let x: f64 = num.parse().unwrap_or_else(|_| panic!("duration {t:?}"));
    Duration::from_secs_f64(
        x * match unit {
            "" | "s" => 1.0,
            "ms" => 1e-3,
            "m" => 60.0,
            u => panic!("duration unit {u:?}"),
        },
    )
}

/// The GRASPD_* variables `graspd serve` reads: its `[env: NAME=]` flags, plus GRASPD_LOG
/// (the log filter, read by the subscriber and named in the help of --log-format).
fn serve_env_vars() -> BTreeSet<String> {
    let out = Command::new(env!("CARGO_BIN_EXE_graspd"))
        .args(["serve", "--help"])
        .output()
        .expect("graspd serve --help");
    assert!(out.status.success());
    let help = String::from_utf8(out.stdout).unwrap();
    let mut vars: BTreeSet<String> = help
        .split("[env: ")
        .skip(1)
        // `[env: NAME=value]`, or `[env: NAME]` with hide_env_values.
        .map(|rest| rest.split(['=', ']']).next().unwrap().to_string())
        .collect();
    assert!(vars.len() >= 10, "{vars:?}");
    assert!(vars.contains("GRASPD_STORE") && vars.contains("GRASPD_SHUTDOWN_GRACE"));
    if help.contains("GRASPD_LOG=") || help.contains("GRASPD_LOG,") {
        vars.insert("GRASPD_LOG".into());
    }
    vars
}

/// GRASPD_* names in a text (a trailing `_` is prose such as `GRASPD_*`).
fn graspd_vars_in(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = text;
    while let Some(i) = rest.find("GRASPD_") {
        let tail = &rest[i..];
        let end = tail
            .find(|c: char| !(c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_'))
            .unwrap_or(tail.len());
        let name = &tail[..end];
        if !name.ends_with('_') {
            out.insert(name.to_string());
        }
        rest = &tail[end..];
    }
    out
}

/// The REST routes of the server, from its OpenAPI document.
fn rest_routes() -> BTreeSet<String> {
    let doc: serde_json::Value =
        serde_json::from_str(&graspd::rest::openapi::document_json()).unwrap();
    let routes: BTreeSet<String> = doc["paths"]
        .as_object()
        .expect("paths")
        .keys()
        .cloned()
        .collect();
    assert!(routes.contains("/v1/meshes"), "{routes:?}");
    routes
}

/// The Kubernetes objects of a directory, by (kind, name).
fn k8s_objects(dir: &Path) -> BTreeMap<(String, String), Value> {
    let mut out = BTreeMap::new();
    for f in files_under(dir, &|p| is_yaml(p) && !p.ends_with("kustomization.yaml")) {
        for d in documents(&f) {
            let kind = s(&d["kind"], "kind").to_string();
            let name = s(&d["metadata"]["name"], "metadata.name").to_string();
            assert!(
                out.insert((kind.clone(), name.clone()), d).is_none(),
                "{kind}/{name} twice"
            );
        }
    }
    out
}

struct Base {
    objects: BTreeMap<(String, String), Value>,
}

impl Base {
    fn load() -> Base {
        Base {
            objects: k8s_objects(&deploy().join("k8s/base")),
        }
    }

    fn only(&self, kind: &str) -> &Value {
        let all: Vec<&Value> = self
            .objects
            .iter()
            .filter(|((k, _), _)| k == kind)
            .map(|(_, v)| v)
            .collect();
        assert_eq!(all.len(), 1, "one {kind}");
        all[0]
    }

    fn all(&self, kind: &str) -> Vec<&Value> {
        self.objects
            .iter()
            .filter(|((k, _), _)| k == kind)
            .map(|(_, v)| v)
            .collect()
    }

    fn get(&self, kind: &str, name: &str) -> &Value {
        self.objects
            .get(&(kind.to_string(), name.to_string()))
            .unwrap_or_else(|| panic!("no {kind}/{name} in the base"))
    }

    fn deployment(&self) -> &Value {
        self.only("Deployment")
    }

    fn container(&self) -> &Value {
        let cs = seq(
            &self.deployment()["spec"]["template"]["spec"]["containers"],
            "containers",
        );
        assert_eq!(cs.len(), 1);
        &cs[0]
    }

    /// Container port name → number.
    fn ports(&self) -> BTreeMap<String, i64> {
        seq(&self.container()["ports"], "ports")
            .iter()
            .map(|p| {
                (
                    s(&p["name"], "port name").to_string(),
                    n(&p["containerPort"], "containerPort"),
                )
            })
            .collect()
    }

    /// A probe's or Service's port (a name or a number) → the container port number.
    fn resolve_port(&self, v: &Value) -> i64 {
        let ports = self.ports();
        match v {
            Value::String(name) => *ports
                .get(name)
                .unwrap_or_else(|| panic!("no container port named {name}: {ports:?}")),
            Value::Number(_) => {
                let p = n(v, "port");
                assert!(
                    ports.values().any(|&c| c == p),
                    "{p} is not a container port"
                );
                p
            }
            other => panic!("port {other:?}"),
        }
    }

    fn config(&self) -> BTreeMap<String, String> {
        string_map(&self.only("ConfigMap")["data"], "ConfigMap data")
    }

    fn pod_labels(&self) -> BTreeMap<String, String> {
        string_map(
            &self.deployment()["spec"]["template"]["metadata"]["labels"],
            "pod labels",
        )
    }

    fn selects_pods(&self, selector: &Value, what: &str) {
        let sel = string_map(selector, what);
        assert!(!sel.is_empty(), "{what}: empty selector");
        let labels = self.pod_labels();
        for (k, v) in &sel {
            assert_eq!(
                labels.get(k),
                Some(v),
                "{what} selects {k}={v}; pods: {labels:?}"
            );
        }
    }
}

fn addr_port(config: &BTreeMap<String, String>, var: &str) -> i64 {
    let a: SocketAddr = config
        .get(var)
        .unwrap_or_else(|| panic!("no {var}"))
        .parse()
        .unwrap_or_else(|e| panic!("{var}: {e}"));
    assert!(
        a.ip().is_unspecified(),
        "{var}={a}: pods must listen on every interface"
    );
    i64::from(a.port())
}

#[test]
fn every_yaml_file_parses_and_kustomizations_name_existing_files() {
    let files = files_under(&deploy(), &is_yaml);
    assert!(files.len() >= 14, "{files:?}");
    for f in &files {
        assert!(!documents(f).is_empty(), "{}: empty", f.display());
    }
    let kustomizations: Vec<&PathBuf> = files
        .iter()
        .filter(|f| f.ends_with("kustomization.yaml"))
        .collect();
    assert_eq!(kustomizations.len(), 2, "{kustomizations:?}");
    for k in kustomizations {
        let doc = one_document(k);
        let dir = k.parent().unwrap();
        assert_eq!(s(&doc["kind"], "kind"), "Kustomization");
        let resources = seq(&doc["resources"], "resources");
        assert!(!resources.is_empty());
        for r in resources {
            let p = dir.join(s(r, "resource"));
            if p.is_dir() {
                assert!(p.join("kustomization.yaml").is_file(), "{}", p.display());
            } else {
                assert!(
                    p.is_file(),
                    "{} names a missing {}",
                    k.display(),
                    p.display()
                );
            }
        }
        for p in doc["patches"].as_sequence().into_iter().flatten() {
            let path = dir.join(s(&p["path"], "patch path"));
            assert!(
                path.is_file(),
                "{} names a missing {}",
                k.display(),
                path.display()
            );
        }
    }
}

#[test]
fn the_overlay_patches_objects_of_the_base() {
    let base = Base::load();
    let dir = deploy().join("k8s/overlays/example");
    let k = one_document(&dir.join("kustomization.yaml"));
    assert!(k["namespace"].as_str().is_some_and(|ns| !ns.is_empty()));
    assert!(seq(&k["resources"], "resources")
        .iter()
        .any(|r| r.as_str() == Some("../../base")));
    let patches = seq(&k["patches"], "patches");
    assert!(!patches.is_empty());
    for p in patches {
        let doc = one_document(&dir.join(s(&p["path"], "path")));
        let (kind, name) = (s(&doc["kind"], "kind"), s(&doc["metadata"]["name"], "name"));
        base.get(kind, name);
        if kind == "ConfigMap" {
            for key in string_map(&doc["data"], "patch data").keys() {
                assert!(
                    !key.starts_with("GRASPD_") || serve_env_vars().contains(key),
                    "{key}"
                );
            }
        }
        if kind == "HorizontalPodAutoscaler" {
            assert!(n(&doc["spec"]["minReplicas"], "minReplicas") >= 2);
        }
    }
    // The image override names the base's image.
    let image = s(&base.container()["image"], "image");
    let name = image.rsplit_once(':').map_or(image, |(n, _)| n);
    assert!(
        seq(&k["images"], "images")
            .iter()
            .any(|i| i["name"].as_str() == Some(name)),
        "the overlay's images: do not name {name}"
    );
    for r in seq(&k["replicas"], "replicas") {
        assert!(n(&r["count"], "count") >= 2);
        base.get("Deployment", s(&r["name"], "name"));
    }
}

/// `kubectl kustomize` renders the overlay (skipped without kubectl).
#[test]
fn the_overlay_renders_with_kubectl_kustomize() {
    let Ok(out) = Command::new("kubectl")
        .arg("kustomize")
        .arg(deploy().join("k8s/overlays/example"))
        .output()
    else {
        eprintln!("no kubectl: not rendered");
        return;
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let docs: Vec<Value> = serde_yaml_ng::Deserializer::from_str(&text)
        .map(|d| <Value as serde::Deserialize>::deserialize(d).unwrap())
        .collect();
    let find = |kind: &str| -> &Value {
        docs.iter()
            .find(|d| d["kind"].as_str() == Some(kind))
            .unwrap_or_else(|| panic!("no {kind} rendered"))
    };
    let ns = s(&find("Namespace")["metadata"]["name"], "namespace");
    for d in &docs {
        if d["kind"].as_str() != Some("Namespace") {
            assert_eq!(d["metadata"]["namespace"].as_str(), Some(ns), "{d:?}");
        }
    }
    let dep = find("Deployment");
    let hpa = find("HorizontalPodAutoscaler");
    assert!(n(&dep["spec"]["replicas"], "replicas") >= n(&hpa["spec"]["minReplicas"], "min"));
    let image = s(
        &dep["spec"]["template"]["spec"]["containers"][0]["image"],
        "image",
    );
    assert!(
        !image.starts_with("ghcr.io/example/"),
        "image not overridden: {image}"
    );
    let cm = string_map(&find("ConfigMap")["data"], "data");
    assert_eq!(cm["GRASPD_STORE"], "s3://graspd/meshes");
    assert!(cm["AWS_ENDPOINT"].starts_with("http://"));
    assert_eq!(cm["AWS_ALLOW_HTTP"], "true");
}

#[test]
fn the_deployment_runs_two_hardened_replicas_with_probes_on_real_routes() {
    let base = Base::load();
    let routes = rest_routes();
    let dep = base.deployment();
    let pod = &dep["spec"]["template"]["spec"];
    let c = base.container();
    assert_eq!(n(&dep["spec"]["replicas"], "replicas"), 2);
    base.selects_pods(
        &dep["spec"]["selector"]["matchLabels"],
        "Deployment selector",
    );

    // Ports: the container's = the ConfigMap's listen addresses.
    let config = base.config();
    let ports = base.ports();
    let grpc = addr_port(&config, "GRASPD_GRPC_ADDR");
    let http = addr_port(&config, "GRASPD_HTTP_ADDR");
    assert_eq!(ports.get("grpc"), Some(&grpc), "{ports:?}");
    assert_eq!(ports.get("http"), Some(&http), "{ports:?}");
    assert_eq!(ports.len(), 2);

    // Probes: readiness on the gRPC health service (or /readyz), liveness on /healthz.
    let ready = &c["readinessProbe"];
    if !ready["grpc"].is_null() {
        assert_eq!(n(&ready["grpc"]["port"], "grpc probe port"), grpc);
    } else {
        assert_eq!(s(&ready["httpGet"]["path"], "path"), "/readyz");
        assert_eq!(base.resolve_port(&ready["httpGet"]["port"]), http);
    }
    let live = &c["livenessProbe"]["httpGet"];
    assert_eq!(s(&live["path"], "liveness path"), "/healthz");
    assert_eq!(base.resolve_port(&live["port"]), http);
    for probe in ["livenessProbe", "readinessProbe", "startupProbe"] {
        if let Some(path) = c[probe]["httpGet"]["path"].as_str() {
            assert!(
                routes.contains(path),
                "{probe} {path}: not a route of the server"
            );
            assert_eq!(base.resolve_port(&c[probe]["httpGet"]["port"]), http);
        }
    }
    assert!(routes.contains("/healthz") && routes.contains("/readyz"));

    // Prometheus scrape annotations on the pods.
    let ann = string_map(
        &dep["spec"]["template"]["metadata"]["annotations"],
        "annotations",
    );
    assert_eq!(ann["prometheus.io/scrape"], "true");
    assert_eq!(ann["prometheus.io/port"], http.to_string());
    assert!(routes.contains(&ann["prometheus.io/path"]));

    // Security: non-root uid 65532 (the Dockerfile's USER), read-only root, no privilege
    // escalation, no capabilities.
    let (psc, csc) = (&pod["securityContext"], &c["securityContext"]);
    let effective = |key: &str| {
        if csc[key].is_null() {
            psc[key].clone()
        } else {
            csc[key].clone()
        }
    };
    assert_eq!(effective("runAsNonRoot").as_bool(), Some(true));
    assert_eq!(effective("runAsUser").as_i64(), Some(65532));
    let dockerfile = std::fs::read_to_string(repo().join("Dockerfile")).unwrap();
    let user = dockerfile
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("USER "))
        .expect("USER in the Dockerfile");
    assert_eq!(user.split(':').next().unwrap().trim(), "65532");
    assert_eq!(csc["readOnlyRootFilesystem"].as_bool(), Some(true));
    assert_eq!(csc["allowPrivilegeEscalation"].as_bool(), Some(false));
    assert!(seq(&csc["capabilities"]["drop"], "drop")
        .iter()
        .any(|d| d.as_str() == Some("ALL")));

    // /tmp is a writable emptyDir, and the upload staging directory is in it.
    let mounts = seq(&c["volumeMounts"], "volumeMounts");
    let tmp = mounts
        .iter()
        .find(|m| m["mountPath"].as_str() == Some("/tmp"))
        .expect("a volume at /tmp");
    let vol = seq(&pod["volumes"], "volumes")
        .iter()
        .find(|v| v["name"] == tmp["name"])
        .expect("the /tmp volume");
    assert!(vol["emptyDir"].is_mapping(), "{vol:?}");
    let staging = config
        .get("GRASPD_STAGING_DIR")
        .map_or("/tmp", String::as_str);
    assert!(
        staging.starts_with("/tmp"),
        "staging {staging} on the read-only root"
    );

    // Shutdown: the kubelet waits longer than preStop + the server's grace.
    let grace = duration(&config["GRASPD_SHUTDOWN_GRACE"]);
    let pre_stop = c["lifecycle"]["preStop"]["sleep"]["seconds"]
        .as_u64()
        .unwrap_or(0);
    let termination = n(
        &pod["terminationGracePeriodSeconds"],
        "terminationGracePeriodSeconds",
    );
    assert!(
        Duration::from_secs(termination as u64) > grace + Duration::from_secs(pre_stop),
        "terminationGracePeriodSeconds {termination} <= {grace:?} + {pre_stop}s"
    );

    // Resources.
    for side in ["requests", "limits"] {
        for r in ["cpu", "memory"] {
            assert!(!c["resources"][side][r].is_null(), "resources.{side}.{r}");
        }
    }
    if let Some(threads) = config.get("GRASPD_COMPUTE_THREADS") {
        assert_ne!(
            threads, "0",
            "one thread per node core ignores the CPU limit"
        );
    }

    // Settings come from the ConfigMap; secrets from a Secret the base does not ship (the
    // example overlay does): the pod requires it and its API key, so a deployment without
    // real credentials does not start.
    let env_from = seq(&c["envFrom"], "envFrom");
    let cm = s(&base.only("ConfigMap")["metadata"]["name"], "name");
    assert!(base.all("Secret").is_empty(), "the base ships a Secret");
    let secret = one_document(&deploy().join("k8s/overlays/example/secret.yaml"));
    assert_eq!(s(&secret["kind"], "kind"), "Secret");
    let secret_name = s(&secret["metadata"]["name"], "name");
    assert!(env_from
        .iter()
        .any(|e| e["configMapRef"]["name"].as_str() == Some(cm)));
    let from_secret = env_from
        .iter()
        .find(|e| e["secretRef"]["name"].as_str() == Some(secret_name))
        .expect("envFrom the Secret");
    assert_ne!(from_secret["secretRef"]["optional"].as_bool(), Some(true));
    let key_ref = seq(&c["env"], "env")
        .iter()
        .find(|e| e["name"].as_str() == Some("GRASPD_API_KEY"))
        .map(|e| &e["valueFrom"]["secretKeyRef"])
        .expect("GRASPD_API_KEY from a secretKeyRef");
    assert_eq!(key_ref["name"].as_str(), Some(secret_name));
    assert_eq!(key_ref["key"].as_str(), Some("GRASPD_API_KEY"));
    assert_ne!(key_ref["optional"].as_bool(), Some(true));
    let overlay = one_document(&deploy().join("k8s/overlays/example/kustomization.yaml"));
    assert!(seq(&overlay["resources"], "resources")
        .iter()
        .any(|r| r.as_str() == Some("secret.yaml")));
    let secret_keys = string_map(&secret["stringData"], "stringData");
    for key in [
        "GRASPD_API_KEY",
        "AWS_ACCESS_KEY_ID",
        "AWS_SECRET_ACCESS_KEY",
    ] {
        assert!(secret_keys.contains_key(key), "Secret without {key}");
        assert!(!config.contains_key(key), "{key} in the ConfigMap");
    }
    assert_eq!(config["GRASPD_STORE"], "s3://graspd/meshes");
}

#[test]
fn services_hpa_and_pdb_select_the_deployment() {
    let base = Base::load();
    let config = base.config();
    let grpc = addr_port(&config, "GRASPD_GRPC_ADDR");
    let services = base.all("Service");
    assert_eq!(services.len(), 3);
    let mut headless = 0;
    let mut grpc_services = 0;
    for svc in &services {
        let name = s(&svc["metadata"]["name"], "name");
        base.selects_pods(&svc["spec"]["selector"], name);
        for p in seq(&svc["spec"]["ports"], "ports") {
            let target = base.resolve_port(&p["targetPort"]);
            assert!(
                p["targetPort"].is_string(),
                "{name}: use the named container ports"
            );
            if target == grpc {
                assert_eq!(s(&p["name"], "name"), "grpc");
                assert_eq!(s(&p["appProtocol"], "appProtocol"), "kubernetes.io/h2c");
                grpc_services += 1;
            }
        }
        if svc["spec"]["clusterIP"].as_str() == Some("None") {
            headless += 1;
        }
    }
    assert_eq!(
        headless, 1,
        "one headless Service for client-side balancing"
    );
    assert!(grpc_services >= 2, "a gRPC Service and the headless one");

    let dep_name = s(&base.deployment()["metadata"]["name"], "name");
    let hpa = base.only("HorizontalPodAutoscaler");
    assert_eq!(s(&hpa["apiVersion"], "apiVersion"), "autoscaling/v2");
    let target = &hpa["spec"]["scaleTargetRef"];
    assert_eq!(s(&target["kind"], "kind"), "Deployment");
    assert_eq!(s(&target["name"], "name"), dep_name);
    assert_eq!(n(&hpa["spec"]["minReplicas"], "minReplicas"), 2);
    assert!(n(&hpa["spec"]["maxReplicas"], "maxReplicas") > 2);
    assert!(seq(&hpa["spec"]["metrics"], "metrics")
        .iter()
        .any(|m| m["resource"]["name"].as_str() == Some("cpu")));

    let pdb = base.only("PodDisruptionBudget");
    assert_eq!(n(&pdb["spec"]["minAvailable"], "minAvailable"), 1);
    base.selects_pods(&pdb["spec"]["selector"]["matchLabels"], "PDB");
}

#[test]
fn every_graspd_variable_in_the_deployment_files_is_read_by_graspd_serve() {
    let known = serve_env_vars();
    let mut files = files_under(&deploy(), &|p| {
        is_yaml(p) || p.file_name().is_some_and(|n| n == "Dockerfile")
    });
    files.push(repo().join("Dockerfile"));
    let mut used = BTreeSet::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for v in graspd_vars_in(&text) {
            assert!(
                known.contains(&v),
                "{}: {v} is not a variable of graspd serve: {known:?}",
                f.display()
            );
            used.insert(v);
        }
    }
    for v in [
        "GRASPD_STORE",
        "GRASPD_GRPC_ADDR",
        "GRASPD_HTTP_ADDR",
        "GRASPD_SHUTDOWN_GRACE",
    ] {
        assert!(used.contains(v), "{v} unused: {used:?}");
    }
    assert_eq!(
        graspd_vars_in("GRASPD_* and GRASPD_STORE=x, GRASPD_LOG."),
        ["GRASPD_LOG", "GRASPD_STORE"].map(String::from).into()
    );
}

struct Compose {
    dir: PathBuf,
    doc: Value,
}

impl Compose {
    fn load() -> Compose {
        let dir = deploy().join("compose");
        let doc = one_document(&dir.join("compose.yaml"));
        Compose { dir, doc }
    }

    /// The services built from the repository's Dockerfile.
    fn graspd(&self) -> Vec<(String, &Value)> {
        self.doc["services"]
            .as_mapping()
            .unwrap()
            .iter()
            .filter(|(_, svc)| {
                let ctx = svc["build"]["context"].as_str().unwrap_or("");
                let file = svc["build"]["dockerfile"].as_str().unwrap_or("Dockerfile");
                let dockerfile = self.dir.join(ctx).join(file);
                dockerfile.canonicalize().ok() == repo().join("Dockerfile").canonicalize().ok()
            })
            .map(|(k, v)| (s(k, "service").to_string(), v))
            .collect()
    }

    fn env(svc: &Value) -> BTreeMap<String, String> {
        string_map(&svc["environment"], "environment")
    }
}

#[test]
fn compose_runs_two_replicas_on_the_s3_store_with_healthchecks_and_prometheus() {
    let compose = Compose::load();
    let replicas = compose.graspd();
    assert_eq!(replicas.len(), 2, "two graspd replicas");
    let services = compose.doc["services"].as_mapping().unwrap();
    let mut http_targets = BTreeSet::new();
    for (name, svc) in &replicas {
        let env = Compose::env(svc);
        assert_eq!(env["GRASPD_STORE"], "s3://graspd/meshes", "{name}");
        let endpoint = url::Url::parse(&env["AWS_ENDPOINT"]).expect("AWS_ENDPOINT");
        let host = endpoint.host_str().unwrap();
        let s3 = &compose.doc["services"][host];
        assert!(
            s3.is_mapping(),
            "AWS_ENDPOINT host {host} is not a compose service"
        );
        // The S3 server listens on the endpoint's port.
        let args: Vec<&str> = seq(&s3["command"], "s3 command")
            .iter()
            .map(|a| a.as_str().unwrap())
            .collect();
        let port = args
            .windows(2)
            .find(|w| w[0] == "--port")
            .map(|w| w[1])
            .expect("s3s-fs --port");
        assert_eq!(Some(port.parse::<u16>().unwrap()), endpoint.port());
        assert!(args.windows(2).any(|w| w == ["--host", "0.0.0.0"]));
        // Its trial credentials stay on this machine: published on loopback, if at all.
        for p in s3["ports"].as_sequence().into_iter().flatten() {
            let p = p.as_str().expect("ports as strings");
            assert!(
                p.starts_with("127.0.0.1:"),
                "{host} publishes {p} beyond loopback"
            );
        }
        assert_eq!(env["AWS_ALLOW_HTTP"], "true");
        for key in ["AWS_ACCESS_KEY_ID", "AWS_SECRET_ACCESS_KEY", "AWS_REGION"] {
            assert!(env.contains_key(key), "{name}: no {key}");
        }
        // The healthcheck is the image's binary, exec form.
        let test: Vec<&str> = seq(&svc["healthcheck"]["test"], "healthcheck")
            .iter()
            .map(|a| a.as_str().unwrap())
            .collect();
        assert_eq!(&test[..3], ["CMD", "/usr/local/bin/graspd", "healthcheck"]);
        // Waits for the bucket.
        assert!(
            svc["depends_on"][host].is_mapping(),
            "{name} does not wait for {host}"
        );
        let http: SocketAddr = env["GRASPD_HTTP_ADDR"].parse().unwrap();
        assert!(http.ip().is_unspecified());
        http_targets.insert(format!("{name}:{}", http.port()));
    }
    // The one-shot bucket creation: a directory named after the bucket under s3s-fs's root.
    let init = services
        .iter()
        .map(|(_, v)| v)
        .find(|v| {
            v["entrypoint"]
                .as_sequence()
                .is_some_and(|e| e.iter().any(|a| a.as_str() == Some("mkdir")))
        })
        .expect("a bucket-creation service");
    let entry: Vec<&str> = seq(&init["entrypoint"], "entrypoint")
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert_eq!(
        entry.last(),
        Some(&"/data/graspd"),
        "the bucket of s3://graspd/..."
    );
    assert!(compose.dir.join("s3/Dockerfile").is_file());
    let s3_dockerfile = std::fs::read_to_string(compose.dir.join("s3/Dockerfile")).unwrap();
    assert!(s3_dockerfile.contains("s3s-fs@0.14.1 --features binary --locked"));

    // Prometheus scrapes each replica's /metrics on its HTTP port.
    let prom = one_document(&compose.dir.join("prometheus.yml"));
    let job = seq(&prom["scrape_configs"], "scrape_configs")
        .iter()
        .find(|j| j["job_name"].as_str() == Some("graspd"))
        .expect("a graspd job");
    let path = job["metrics_path"].as_str().unwrap_or("/metrics");
    assert!(rest_routes().contains(path), "{path}");
    let targets: BTreeSet<String> = seq(&job["static_configs"], "static_configs")
        .iter()
        .flat_map(|c| seq(&c["targets"], "targets").iter())
        .map(|t| s(t, "target").to_string())
        .collect();
    assert_eq!(targets, http_targets);
}

/// The Envoy clusters by name.
fn envoy_clusters(envoy: &Value) -> BTreeMap<String, &Value> {
    seq(&envoy["static_resources"]["clusters"], "clusters")
        .iter()
        .map(|c| (s(&c["name"], "cluster name").to_string(), c))
        .collect()
}

fn cluster_endpoints(c: &Value) -> Vec<(String, i64)> {
    seq(&c["load_assignment"]["endpoints"], "endpoints")
        .iter()
        .flat_map(|e| seq(&e["lb_endpoints"], "lb_endpoints").iter())
        .map(|e| {
            let a = &e["endpoint"]["address"]["socket_address"];
            (
                s(&a["address"], "address").to_string(),
                n(&a["port_value"], "port_value"),
            )
        })
        .collect()
}

#[test]
fn envoy_balances_per_request_with_a_ring_hash_on_x_mesh_id() {
    let compose = Compose::load();
    let envoy = one_document(&compose.dir.join("envoy.yaml"));
    let clusters = envoy_clusters(&envoy);
    let routes = rest_routes();
    let replicas = compose.graspd();
    let env = Compose::env(replicas[0].1);
    let grpc_port = i64::from(
        env["GRASPD_GRPC_ADDR"]
            .parse::<SocketAddr>()
            .unwrap()
            .port(),
    );
    let http_port = i64::from(
        env["GRASPD_HTTP_ADDR"]
            .parse::<SocketAddr>()
            .unwrap()
            .port(),
    );
    let names: BTreeSet<&str> = replicas.iter().map(|(n, _)| n.as_str()).collect();

    let listeners = seq(&envoy["static_resources"]["listeners"], "listeners");
    assert_eq!(listeners.len(), 2, "a gRPC and an HTTP listener");
    let mut upstream_ports = BTreeSet::new();
    for l in listeners {
        let hcm = &l["filter_chains"][0]["filters"][0]["typed_config"];
        let vhosts = seq(&hcm["route_config"]["virtual_hosts"], "virtual_hosts");
        let mut hashed = false;
        for route in vhosts
            .iter()
            .flat_map(|v| seq(&v["routes"], "routes").iter())
        {
            let cluster_name = s(&route["route"]["cluster"], "route cluster");
            let cluster = clusters
                .get(cluster_name)
                .unwrap_or_else(|| panic!("route to a missing cluster {cluster_name}"));
            assert_eq!(s(&cluster["lb_policy"], "lb_policy"), "RING_HASH");
            if let Some(policy) = route["route"]["hash_policy"].as_sequence() {
                assert_eq!(
                    policy[0]["header"]["header_name"].as_str(),
                    Some("x-mesh-id"),
                    "the x-mesh-id header comes first"
                );
                hashed = true;
            }
            let endpoints = cluster_endpoints(cluster);
            let hosts: BTreeSet<&str> = endpoints.iter().map(|(h, _)| h.as_str()).collect();
            assert_eq!(hosts, names, "{cluster_name}: the compose replicas");
            let ports: BTreeSet<i64> = endpoints.iter().map(|(_, p)| *p).collect();
            assert_eq!(ports.len(), 1);
            let port = *ports.iter().next().unwrap();
            upstream_ports.insert(port);
            let h2 = &cluster["typed_extension_protocol_options"]
                ["envoy.extensions.upstreams.http.v3.HttpProtocolOptions"]["explicit_http_config"]
                ["http2_protocol_options"];
            let hc = seq(&cluster["health_checks"], "health_checks");
            if port == grpc_port {
                assert!(!h2.is_null(), "{cluster_name}: gRPC needs HTTP/2 upstream");
                assert!(hc.iter().any(|h| h["grpc_health_check"].is_mapping()));
            } else {
                assert_eq!(port, http_port, "{cluster_name}");
                let path = hc
                    .iter()
                    .find_map(|h| h["http_health_check"]["path"].as_str())
                    .expect("an HTTP health check");
                assert!(routes.contains(path), "{path}");
            }
            // Hash by host name: the same mesh lands on the same replica on both clusters.
            assert_eq!(
                cluster["common_lb_config"]["consistent_hashing_lb_config"]
                    ["use_hostname_for_hashing"]
                    .as_bool(),
                Some(true)
            );
        }
        assert!(hashed, "listener {:?} has no hash policy", l["name"]);
    }
    assert_eq!(upstream_ports, [grpc_port, http_port].into());

    // Envoy's listener ports are published by compose.
    let published: BTreeSet<String> = seq(&compose.doc["services"]["envoy"]["ports"], "ports")
        .iter()
        .map(|p| s(p, "port").rsplit(':').next().unwrap().to_string())
        .collect();
    for l in listeners {
        let port = n(&l["address"]["socket_address"]["port_value"], "port");
        assert!(
            published.contains(&port.to_string()),
            "{port}: {published:?}"
        );
    }
}
