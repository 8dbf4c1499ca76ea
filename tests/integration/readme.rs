//! The README's examples: the curl examples, run line by line against a real server
//! (in-process, ephemeral ports, the sample meshes preloaded), with a check that they cover
//! every route of the OpenAPI document; the quickstart, run as one script against another; the
//! command-line block, line by line with the test build's binary. The quickstart and the
//! command lines run in a scratch directory holding links to `meshes/` and `examples/`, so
//! the files they write stay out of the tree.

use crate::common::in_process;
use graspd::server::OpsConfig;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The text of the README's `sh` block between `<!-- NAME:begin -->` and `<!-- NAME:end -->`.
fn block(name: &str) -> String {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let begin = readme
        .find(&format!("<!-- {name}:begin -->"))
        .unwrap_or_else(|| panic!("no {name} block"));
    let end = readme
        .find(&format!("<!-- {name}:end -->"))
        .unwrap_or_else(|| panic!("no end of the {name} block"));
    readme[begin..end]
        .split("```sh")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .unwrap()
        .to_string()
}

/// The shell commands of a README block (continuations joined; comments dropped).
fn commands(name: &str) -> Vec<String> {
    let body = block(name);
    let mut cmds = Vec::new();
    let mut cur = String::new();
    for line in body.lines() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if let Some(part) = l.strip_suffix('\\') {
            cur.push_str(part);
            cur.push(' ');
        } else {
            cur.push_str(l);
            cmds.push(std::mem::take(&mut cur));
        }
    }
    cmds
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn readme_curl_examples_work_and_cover_every_route() {
    if std::process::Command::new("curl")
        .arg("--version")
        .output()
        .is_err()
    {
        panic!("curl is not installed (scripts/test installs it)");
    }
    let (running, _store) =
        in_process::start(in_process::two_threads(), true, OpsConfig::default()).await;
    let host = running.http_addr.to_string();
    let cmds = commands("rest-examples");
    assert!(cmds.len() >= 15, "examples block too short: {cmds:?}");
    for cmd in &cmds {
        let cmd = cmd.replace("localhost:8080", &host);
        let c = cmd.clone();
        let out = tokio::task::spawn_blocking(move || {
            std::process::Command::new("sh")
                .arg("-c")
                .arg(&c)
                .current_dir(ROOT)
                .output()
        })
        .await
        .unwrap()
        .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "README example failed: {cmd}\nstdout: {stdout}\nstderr: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        if !cmd.contains(" -f") {
            // The error examples must show a problem document.
            let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
            assert!(v["status"].as_u64().unwrap() >= 400, "{cmd}: {stdout}");
            assert!(v["detail"].as_str().is_some(), "{cmd}: {stdout}");
        }
    }
    // Every route of the OpenAPI document has an example (path parameters as any id).
    let doc: serde_json::Value = reqwest::get(format!("http://{host}/openapi.json"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let joined = cmds.join("\n");
    for (path, ops) in doc["paths"].as_object().unwrap() {
        let prefix = path.split("{id}").next().unwrap();
        let suffix = path.split("{id}").nth(1).unwrap_or("");
        for method in ops.as_object().unwrap().keys() {
            let found = cmds.iter().any(|c| {
                let m_ok = match method.as_str() {
                    "get" => !c.contains("-X ") && !c.contains(" -d ") && !c.contains("--data"),
                    "post" => c.contains(" -d ") || c.contains("--data-binary"),
                    "delete" => c.contains("-X DELETE"),
                    _ => false,
                };
                m_ok && c.split_whitespace().any(|w| {
                    let w = w.trim_matches('\'');
                    let p = w.strip_prefix("localhost:8080").unwrap_or("");
                    let p = p.split('?').next().unwrap();
                    if path.contains("{id}") {
                        p.starts_with(prefix)
                            && p.ends_with(suffix)
                            && p.len() == prefix.len() + 32 + suffix.len()
                    } else {
                        p == path
                    }
                })
            });
            assert!(found, "no README example for {method} {path}\n{joined}");
        }
    }
    running.shutdown().await.unwrap();
}

/// A scratch directory with links to the project's `meshes/` and `examples/`.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for d in ["meshes", "examples"] {
        std::os::unix::fs::symlink(Path::new(ROOT).join(d), dir.path().join(d)).unwrap();
    }
    dir
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn readme_quickstart_works_as_written() {
    let (running, _store) =
        in_process::start(in_process::two_threads(), true, OpsConfig::default()).await;
    let script = block("quickstart").replace("localhost:8080", &running.http_addr.to_string());
    let dir = scratch();
    let cwd = dir.path().to_path_buf();
    let out = tokio::task::spawn_blocking(move || {
        std::process::Command::new("sh")
            .arg("-ec")
            .arg(&script)
            .current_dir(&cwd)
            .output()
    })
    .await
    .unwrap()
    .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the quickstart failed\nstdout: {stdout}\nstderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // It printed the best grasp's hand pose and fingers, and wrote a plan and a GLB scene.
    assert!(
        stdout.contains("panda_hand") && stdout.contains("panda_finger_joint1"),
        "{stdout}"
    );
    let plan: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("plan.json")).unwrap()).unwrap();
    assert!(!plan["grasps"].as_array().unwrap().is_empty(), "{plan}");
    let glb = std::fs::read(dir.path().join("plan.glb")).unwrap();
    assert_eq!(&glb[..4], b"glTF");
    running.shutdown().await.unwrap();
}

#[test]
fn readme_command_lines_work() {
    let bin = env!("CARGO_BIN_EXE_graspd");
    let cmds = commands("cli-examples");
    assert!(cmds.len() >= 8, "{cmds:?}");
    let dir = scratch();
    for cmd in cmds {
        // The block builds the binary and names it B; the test's build is the binary.
        if cmd.starts_with("cargo build") || cmd.starts_with("B=") {
            continue;
        }
        let cmd = cmd.replace("/tmp/", &format!("{}/", dir.path().display()));
        let out = std::process::Command::new("sh")
            .arg("-c")
            .arg(&cmd)
            .env("B", bin)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README command failed: {cmd}\nstdout: {}\nstderr: {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(dir.path().join("plan.glb").exists());
}
