//! The README's curl examples, run line by line against a real server (in-process, ephemeral
//! ports, the sample meshes preloaded), and a check that they cover every route of the
//! OpenAPI document.

use crate::common::in_process;
use graspd::server::OpsConfig;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The shell commands of the README's REST examples block (continuations joined).
fn examples() -> Vec<String> {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let begin = readme
        .find("<!-- rest-examples:begin -->")
        .expect("examples block");
    let end = readme
        .find("<!-- rest-examples:end -->")
        .expect("examples block end");
    let block = &readme[begin..end];
    let body = block
        .split("```sh")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .unwrap();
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
    let cmds = examples();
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
