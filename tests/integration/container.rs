//! The container image, without a container engine: the final stage of the repository's
//! Dockerfile is parsed (ENV, USER, EXPOSE, VOLUME, ENTRYPOINT, CMD, HEALTHCHECK, COPY), its
//! invariants are checked, and the built binary is run exactly as the image would run it: the
//! ENTRYPOINT + CMD arguments and only the Dockerfile's ENV, with the image paths mapped to
//! host paths. The image's HEALTHCHECK command must fail before the server listens and pass
//! once it is up; SIGTERM (what `docker stop` and Kubernetes send) must exit 0.

use crate::common::process::ServerProcess;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The final stage of a Dockerfile.
#[derive(Debug, Default)]
struct Stage {
    env: BTreeMap<String, String>,
    user: Option<String>,
    expose: Vec<u16>,
    volumes: Vec<String>,
    entrypoint: Vec<String>,
    cmd: Vec<String>,
    healthcheck: Vec<String>,
    /// (sources, destination) of every COPY / ADD, flags left out.
    copies: Vec<(Vec<String>, String)>,
}

/// Logical instructions: comments dropped, `\` continuations joined.
fn instructions(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut current = String::new();
    for line in text.lines() {
        let t = line.trim();
        if current.is_empty() && (t.is_empty() || t.starts_with('#')) {
            continue;
        }
        if t.starts_with('#') {
            continue; // a comment inside a continued instruction
        }
        if let Some(head) = t.strip_suffix('\\') {
            current.push_str(head);
            current.push(' ');
            continue;
        }
        current.push_str(t);
        let (kw, rest) = current
            .split_once(char::is_whitespace)
            .unwrap_or((&current, ""));
        out.push((kw.to_ascii_uppercase(), rest.trim().to_string()));
        current.clear();
    }
    out
}

/// An exec-form (JSON array) argument list; panics on the shell form, which needs a shell
/// the runtime image does not have.
fn exec_form(what: &str, s: &str) -> Vec<String> {
    serde_json::from_str(s.trim())
        .unwrap_or_else(|e| panic!("{what} must be exec form (a JSON array): {s:?}: {e}"))
}

/// `A=1 B="two words"` (or the legacy `KEY value`).
fn env_pairs(s: &str) -> Vec<(String, String)> {
    if !s.split_whitespace().next().unwrap_or("").contains('=') {
        let (k, v) = s.split_once(char::is_whitespace).expect("ENV KEY VALUE");
        return vec![(k.to_string(), v.trim().to_string())];
    }
    let mut pairs = Vec::new();
    let mut chars = s.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| c.is_whitespace()) {
            chars.next();
        }
        if chars.peek().is_none() {
            return pairs;
        }
        let key: String = chars.by_ref().take_while(|&c| c != '=').collect();
        let mut value = String::new();
        let mut quote = None;
        while let Some(c) = chars.next() {
            match (quote, c) {
                (None, '"' | '\'') => quote = Some(c),
                (Some(q), c) if c == q => quote = None,
                (None, c) if c.is_whitespace() => break,
                (_, '\\') => value.extend(chars.next()),
                (_, c) => value.push(c),
            }
        }
        pairs.push((key, value));
    }
}

/// Drops leading `--flag[=value]` words.
fn without_flags(s: &str) -> &str {
    let mut rest = s.trim();
    while rest.starts_with("--") {
        rest = rest
            .split_once(char::is_whitespace)
            .map_or("", |(_, r)| r)
            .trim_start();
    }
    rest
}

fn final_stage(dockerfile: &str) -> Stage {
    let all = instructions(dockerfile);
    let last_from = all
        .iter()
        .rposition(|(k, _)| k == "FROM")
        .expect("a FROM instruction");
    let mut st = Stage::default();
    for (kw, rest) in &all[last_from + 1..] {
        match kw.as_str() {
            "ENV" => st.env.extend(env_pairs(rest)),
            "USER" => st.user = Some(rest.clone()),
            "EXPOSE" => st.expose.extend(rest.split_whitespace().map(|p| {
                p.trim_end_matches("/tcp")
                    .parse::<u16>()
                    .unwrap_or_else(|_| panic!("EXPOSE {p}"))
            })),
            "VOLUME" => {
                if rest.starts_with('[') {
                    st.volumes.extend(exec_form("VOLUME", rest));
                } else {
                    st.volumes.extend(rest.split_whitespace().map(String::from));
                }
            }
            "ENTRYPOINT" => st.entrypoint = exec_form("ENTRYPOINT", rest),
            "CMD" => st.cmd = exec_form("CMD", rest),
            "HEALTHCHECK" => {
                let cmd = without_flags(rest);
                let args = cmd
                    .strip_prefix("CMD")
                    .unwrap_or_else(|| panic!("HEALTHCHECK without CMD: {rest:?}"));
                st.healthcheck = exec_form("HEALTHCHECK CMD", args);
            }
            "COPY" | "ADD" => {
                let words: Vec<String> = if without_flags(rest).starts_with('[') {
                    exec_form("COPY", without_flags(rest))
                } else {
                    without_flags(rest)
                        .split_whitespace()
                        .map(String::from)
                        .collect()
                };
                let (dest, sources) = words.split_last().expect("COPY SRC DEST");
                st.copies.push((sources.to_vec(), dest.clone()));
            }
            _ => {}
        }
    }
    st
}

fn stage() -> Stage {
    let text = std::fs::read_to_string(repo().join("Dockerfile")).expect("read the Dockerfile");
    final_stage(&text)
}

fn addr(st: &Stage, var: &str) -> SocketAddr {
    st.env
        .get(var)
        .unwrap_or_else(|| panic!("the Dockerfile sets no {var}"))
        .parse()
        .unwrap_or_else(|e| panic!("{var}: {e}"))
}

#[test]
fn the_parser_reads_continuations_quotes_and_flags() {
    let st = final_stage(
        "FROM a AS b\nENV X=1\nFROM c\n# c\nENV A=1 \\\n    B=\"two words\"\nENV C 3\n\
         COPY --from=b --chown=1:1 /x /y\nHEALTHCHECK --interval=5s \\\n  CMD [\"/bin/h\", \"ok\"]\n",
    );
    assert_eq!(st.env.get("X"), None, "only the final stage");
    assert_eq!(st.env["A"], "1");
    assert_eq!(st.env["B"], "two words");
    assert_eq!(st.env["C"], "3");
    assert_eq!(st.copies, vec![(vec!["/x".to_string()], "/y".to_string())]);
    assert_eq!(st.healthcheck, ["/bin/h", "ok"]);
}

#[test]
fn the_final_stage_is_non_root_and_consistent() {
    let st = stage();
    // USER uid[:gid], numeric (Kubernetes' runAsNonRoot can only verify a numeric uid), not 0.
    let user = st.user.as_deref().expect("a USER in the final stage");
    let (uid, gid) = user.split_once(':').unwrap_or((user, "0"));
    let uid: u32 = uid.parse().expect("a numeric uid");
    let _: u32 = gid.parse().expect("a numeric gid");
    assert_ne!(uid, 0, "runs as root");
    assert_eq!(uid, 65532, "the uid the Kubernetes manifests run as");

    let (grpc, http) = (addr(&st, "GRASPD_GRPC_ADDR"), addr(&st, "GRASPD_HTTP_ADDR"));
    assert!(
        grpc.ip().is_unspecified() && http.ip().is_unspecified(),
        "{grpc} {http}"
    );
    let mut exposed = st.expose.clone();
    exposed.sort_unstable();
    let mut ports = vec![grpc.port(), http.port()];
    ports.sort_unstable();
    assert_eq!(exposed, ports, "EXPOSE = the ports of the listen addresses");

    assert_eq!(
        st.volumes,
        [st.env["GRASPD_STORE"].clone()],
        "VOLUME = GRASPD_STORE"
    );
    assert_eq!(
        st.env.get("GRASPD_LOG_FORMAT").map(String::as_str),
        Some("json")
    );

    let preload = &st.env["GRASPD_PRELOAD"];
    assert!(
        st.copies
            .iter()
            .any(|(src, dest)| dest.trim_end_matches('/') == preload && src == &["meshes"]),
        "GRASPD_PRELOAD {preload} is the COPY destination of meshes/: {:?}",
        st.copies
    );
    let binary = st.entrypoint.first().expect("an exec-form ENTRYPOINT");
    assert!(
        st.copies.iter().any(|(_, dest)| dest == binary),
        "the entrypoint {binary} is copied into the image"
    );
    assert_eq!(st.entrypoint.len(), 1, "{:?}", st.entrypoint);
    assert_eq!(st.cmd, ["serve"]);
    assert_eq!(
        st.healthcheck.first(),
        Some(binary),
        "the HEALTHCHECK runs the entrypoint binary"
    );
    assert_eq!(
        st.healthcheck.get(1).map(String::as_str),
        Some("healthcheck")
    );
}

/// A port that was free a moment ago, on the interface the image listens on.
fn free_port() -> u16 {
    TcpListener::bind("0.0.0.0:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// How the image's paths and ports map onto this host.
struct HostMapping {
    /// Image path → host path, longest first.
    paths: Vec<(String, PathBuf)>,
    /// Image port → host port.
    ports: BTreeMap<u16, u16>,
}

impl HostMapping {
    fn path(&self, s: &str) -> String {
        for (image, host) in &self.paths {
            if s == image {
                return host.to_str().unwrap().to_string();
            }
        }
        s.to_string()
    }

    /// An environment value: a mapped path, or HOST:PORT with a mapped port.
    fn value(&self, s: &str) -> String {
        if let Ok(a) = s.parse::<SocketAddr>() {
            if let Some(p) = self.ports.get(&a.port()) {
                return SocketAddr::new(a.ip(), *p).to_string();
            }
        }
        self.path(s)
    }

    fn env(&self, st: &Stage) -> Vec<(String, String)> {
        st.env
            .iter()
            .map(|(k, v)| (k.clone(), self.value(v)))
            .collect()
    }

    /// argv[0] of the image → the binary cargo built.
    fn command(&self, st: &Stage, argv: &[String]) -> Command {
        let (bin, args) = argv.split_first().expect("a command");
        assert_eq!(bin, &st.entrypoint[0]);
        let mut c = Command::new(env!("CARGO_BIN_EXE_graspd"));
        c.args(args.iter().map(|a| self.path(a)))
            .env_clear()
            .envs(self.env(st));
        c
    }
}

fn healthcheck(map: &HostMapping, st: &Stage) -> Output {
    map.command(st, &st.healthcheck)
        .stdin(Stdio::null())
        .output()
        .expect("run the HEALTHCHECK command")
}

#[test]
fn the_image_entrypoint_serves_preloads_passes_its_healthcheck_and_stops_on_sigterm() {
    let st = stage();
    let store = tempfile::tempdir().unwrap();
    let (grpc, http) = (addr(&st, "GRASPD_GRPC_ADDR"), addr(&st, "GRASPD_HTTP_ADDR"));
    let map = HostMapping {
        paths: vec![
            // The VOLUME → a fresh directory; the meshes COPY destination → the repo's meshes/.
            (st.env["GRASPD_STORE"].clone(), store.path().to_path_buf()),
            (st.env["GRASPD_PRELOAD"].clone(), repo().join("meshes")),
        ],
        // Only the port numbers change (the bind address stays 0.0.0.0): the image's fixed
        // ports could clash with other tests or servers running on this host at the same time.
        ports: [(grpc.port(), free_port()), (http.port(), free_port())].into(),
    };

    // Nothing listens yet: the health check fails, with a reason.
    let before = healthcheck(&map, &st);
    assert_eq!(before.status.code(), Some(1), "{before:?}");
    let reason = String::from_utf8_lossy(&before.stderr);
    assert!(reason.contains("unhealthy"), "{reason}");
    assert_eq!(reason.trim().lines().count(), 1, "one line: {reason}");

    let argv: Vec<String> = st.entrypoint.iter().chain(&st.cmd).cloned().collect();
    let mut child = map
        .command(&st, &argv)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the entrypoint");
    let mut stderr = child.stderr.take().unwrap();
    let logs = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let (bound_grpc, bound_http) = crate::common::process::listening(&line);
    assert_eq!(bound_grpc.to_string(), map.value(&grpc.to_string()));
    assert_eq!(bound_http.to_string(), map.value(&http.to_string()));
    assert!(
        bound_http.ip().is_unspecified(),
        "listens on all interfaces"
    );

    // Up: the image's health check passes (0.0.0.0 probed on loopback), and so do the
    // readiness and gRPC health checks of the same command.
    let t0 = Instant::now();
    loop {
        let out = healthcheck(&map, &st);
        if out.status.success() {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "still unhealthy: {out:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let ready = map
        .command(
            &st,
            &[
                st.entrypoint[0].clone(),
                "healthcheck".into(),
                "--ready".into(),
                "--grpc".into(),
            ],
        )
        .output()
        .unwrap();
    assert!(ready.status.success(), "{ready:?}");

    // The sample meshes copied into the image were preloaded.
    let loopback = graspd_loopback(bound_http);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let page: serde_json::Value = rt.block_on(async {
        reqwest::get(format!("http://{loopback}/v1/meshes?page_size=100"))
            .await
            .unwrap()
            .json()
            .await
            .unwrap()
    });
    let listed: Vec<&str> = page["meshes"]
        .as_array()
        .unwrap_or_else(|| panic!("{page}"))
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    let samples = mesh_files(&repo().join("meshes"));
    assert!(samples.len() >= 5, "{samples:?}");
    for name in &samples {
        assert!(
            listed.contains(&name.as_str()),
            "{name} not preloaded: {listed:?}"
        );
    }
    // The store is the mapped volume.
    assert!(
        std::fs::read_dir(store.path()).unwrap().next().is_some(),
        "empty store"
    );

    // docker stop / Kubernetes: SIGTERM, exit 0.
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("no exit within 30 s of SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status:?}");
    let logs = logs.join().unwrap();
    // GRASPD_LOG_FORMAT=json: every log line is a JSON object.
    assert!(!logs.trim().is_empty(), "no logs");
    for l in logs.lines().filter(|l| !l.trim().is_empty()) {
        let v: serde_json::Value =
            serde_json::from_str(l).unwrap_or_else(|e| panic!("not a JSON log line: {l:?}: {e}"));
        assert!(v.is_object(), "{l}");
    }
    // And down again.
    assert_eq!(healthcheck(&map, &st).status.code(), Some(1));
}

fn graspd_loopback(a: SocketAddr) -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], a.port()))
}

fn mesh_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| {
            ["obj", "stl", "ply", "off"]
                .iter()
                .any(|ext| n.ends_with(&format!(".{ext}")))
        })
        .collect();
    names.sort();
    names
}

fn healthcheck_with(env: &[(&str, &str)], args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_graspd"))
        .arg("healthcheck")
        .args(args)
        .env_clear()
        .envs(env.iter().copied())
        .output()
        .unwrap()
}

#[test]
fn the_healthcheck_probes_a_tls_server_trusting_graspd_tls_cert() {
    let dir = tempfile::tempdir().unwrap();
    // A certificate for a name the probe never uses: it connects to an IP address and checks
    // the certificate itself, not the name.
    let ck = rcgen::generate_simple_self_signed(vec!["graspd.internal.example".into()]).unwrap();
    let (cert, key) = (dir.path().join("cert.pem"), dir.path().join("key.pem"));
    std::fs::write(&cert, ck.cert.pem()).unwrap();
    std::fs::write(&key, ck.signing_key.serialize_pem()).unwrap();
    let (cert, key) = (cert.to_str().unwrap(), key.to_str().unwrap());
    let server = ServerProcess::spawn(
        &dir.path().join("store"),
        &["--no-preload", "--tls-cert", cert, "--tls-key", key],
    );
    let (http, grpc) = (server.http.to_string(), server.grpc.to_string());
    let env = [
        ("GRASPD_HTTP_ADDR", http.as_str()),
        ("GRASPD_GRPC_ADDR", grpc.as_str()),
        ("GRASPD_TLS_CERT", cert),
    ];
    let ok = healthcheck_with(&env, &["--ready", "--grpc"]);
    assert!(ok.status.success(), "{ok:?}");
    // Plain HTTP against the TLS listener: unhealthy.
    let plain = healthcheck_with(&env[..2], &[]);
    assert_eq!(plain.status.code(), Some(1), "{plain:?}");
    // Another certificate: not trusted.
    let other = rcgen::generate_simple_self_signed(vec!["other.example".into()]).unwrap();
    let other_path = dir.path().join("other.pem");
    std::fs::write(&other_path, other.cert.pem()).unwrap();
    let wrong = healthcheck_with(
        &[
            env[0],
            env[1],
            ("GRASPD_TLS_CERT", other_path.to_str().unwrap()),
        ],
        &[],
    );
    assert_eq!(wrong.status.code(), Some(1), "{wrong:?}");
    // The gRPC check against the HTTP port: not a gRPC health service.
    let not_grpc = healthcheck_with(
        &[env[0], ("GRASPD_GRPC_ADDR", http.as_str()), env[2]],
        &["--grpc"],
    );
    assert_eq!(not_grpc.status.code(), Some(1), "{not_grpc:?}");
    assert!(server.terminate().success());
}

#[test]
fn the_healthcheck_gives_up_after_its_timeout() {
    // A listener that accepts and never answers: the probe gives up after --timeout.
    let silent = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = silent.local_addr().unwrap().to_string();
    let t0 = Instant::now();
    let out = healthcheck_with(&[("GRASPD_HTTP_ADDR", &addr)], &["--timeout", "300ms"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(t0.elapsed() < Duration::from_secs(3), "{:?}", t0.elapsed());
    drop(silent);
}

/// The top-level paths of the repository that `cargo build --bin graspd` reads: the
/// manifests, the workspace members' folders and every folder a source file of `src/`
/// embeds with `include_bytes!` / `include_str!` (the web viewer's `ui/`).
fn build_inputs() -> std::collections::BTreeSet<String> {
    let mut inputs: std::collections::BTreeSet<String> =
        ["Cargo.toml", "Cargo.lock", "build.rs", "src", "proto"]
            .map(String::from)
            .into();
    let manifest = std::fs::read_to_string(repo().join("Cargo.toml")).unwrap();
    let members = manifest
        .lines()
        .find(|l| l.starts_with("members"))
        .expect("a workspace members line");
    for m in members.split('"').skip(1).step_by(2) {
        inputs.insert(m.split('/').next().unwrap().to_string());
    }
    let mut dirs = vec![repo().join("src")];
    while let Some(dir) = dirs.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            for pat in ["include_bytes!(\"", "include_str!(\""] {
                for (i, _) in text.match_indices(pat) {
                    let rel: String = text[i + pat.len()..]
                        .chars()
                        .take_while(|c| *c != '"')
                        .collect();
                    let target = path.parent().unwrap().join(rel);
                    let target = target
                        .canonicalize()
                        .unwrap_or_else(|e| panic!("{target:?}: {e}"));
                    let top = target.strip_prefix(repo().canonicalize().unwrap()).unwrap();
                    inputs.insert(top.iter().next().unwrap().to_string_lossy().into_owned());
                }
            }
        }
    }
    inputs
}

#[test]
fn the_build_stage_copies_everything_the_build_reads() {
    let text = std::fs::read_to_string(repo().join("Dockerfile")).unwrap();
    // The build stage: the text before the second FROM, parsed as a one-stage Dockerfile.
    let second = text
        .match_indices("\nFROM ")
        .nth(1)
        .map_or(text.len(), |(i, _)| i);
    let build = final_stage(&text[..second]);
    let copied: std::collections::BTreeSet<String> = build
        .copies
        .iter()
        .flat_map(|(sources, _)| sources.iter().map(|s| s.trim_end_matches('/').to_string()))
        .collect();
    let ignore = std::fs::read_to_string(repo().join(".dockerignore")).unwrap();
    let admitted: Vec<&str> = ignore
        .lines()
        .filter_map(|l| l.trim().strip_prefix('!'))
        .map(|l| l.trim_end_matches('/'))
        .collect();
    let inputs = build_inputs();
    assert!(
        inputs.contains("crates") && inputs.contains("ui"),
        "{inputs:?}"
    );
    for input in &inputs {
        assert!(
            copied.contains(input),
            "the build stage does not COPY {input} (copies {copied:?})"
        );
        assert!(
            admitted.contains(&input.as_str()),
            ".dockerignore keeps {input} out of the build context"
        );
    }
}
