//! Durability of the mesh store under the real server process: kill -9 at any moment of an
//! upload leaves the store readable with every acknowledged mesh, and nothing half-written is
//! ever visible (an upload killed between its commit and its answer may be stored, whole);
//! a clean restart keeps every mesh.

use crate::common::process::ServerProcess;
use graspd_core::mesh::write_obj;
use graspd_core::shapes;
use nalgebra::Vector3;
use std::collections::BTreeSet;
use std::time::Duration;

fn obj(n: usize, subdiv: usize) -> Vec<u8> {
    let raw =
        shapes::box_mesh_subdivided(Vector3::new(0.02 + 0.001 * n as f64, 0.04, 0.06), subdiv);
    let mut out = Vec::new();
    write_obj(&raw, &mut out).unwrap();
    out
}

async fn listed(client: &reqwest::Client, s: &ServerProcess) -> BTreeSet<String> {
    let mut ids = BTreeSet::new();
    let mut token = String::new();
    loop {
        let page: serde_json::Value = client
            .get(s.url(&format!("/v1/meshes?page_size=100&page_token={token}")))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        for m in page["meshes"].as_array().unwrap() {
            ids.insert(m["id"].as_str().unwrap().to_string());
        }
        token = page["next_page_token"].as_str().unwrap().to_string();
        if token.is_empty() {
            return ids;
        }
    }
}

/// Scores one grasp on the mesh: forces a parse of the stored bytes.
async fn readable(client: &reqwest::Client, s: &ServerProcess, id: &str) -> bool {
    let body = serde_json::json!({
        "grasps": [{"contacts": [[-0.01, 0.0, 0.03], [0.01, 0.0, 0.03]]}],
        "settings": {"metrics": ["force_closure"]}
    });
    let r = client
        .post(s.url(&format!("/v1/meshes/{id}/score")))
        .json(&body)
        .send()
        .await
        .unwrap();
    r.status().is_success()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_during_uploads_loses_nothing_acknowledged() {
    let store = tempfile::tempdir().unwrap();
    let client = reqwest::Client::new();
    let mut acknowledged = BTreeSet::new();
    let mut n = 0;
    for round in 0..6u64 {
        let s = ServerProcess::spawn(store.path(), &["--no-preload"]);
        // Every mesh acknowledged before is there and parses.
        let ids = listed(&client, &s).await;
        assert!(
            acknowledged.is_subset(&ids),
            "round {round}: lost {:?}",
            acknowledged.difference(&ids).collect::<Vec<_>>()
        );
        // An upload the kill cut after its commit but before its answer is stored without an
        // acknowledgement: at most the one in flight, and whole (it parses); from then on it
        // is kept like the acknowledged ones.
        let unacknowledged: Vec<String> = ids.difference(&acknowledged).cloned().collect();
        assert!(
            unacknowledged.len() <= 1,
            "round {round}: unacknowledged meshes visible: {unacknowledged:?}"
        );
        acknowledged.extend(unacknowledged);
        for id in &acknowledged {
            assert!(
                readable(&client, &s, id).await,
                "round {round}: {id} unreadable"
            );
        }
        // Upload meshes back to back (one big and slow), and kill -9 at a varying moment.
        let killer_delay = Duration::from_millis(40 + 70 * round);
        let uploads = {
            let client = client.clone();
            let url = s.url("/v1/meshes?name=crash.obj");
            let start = n;
            tokio::spawn(async move {
                let mut done = Vec::new();
                for k in start.. {
                    let body = if k % 3 == 2 {
                        // A big mesh sent slowly in chunks, so the kill lands mid-stream.
                        let bytes = obj(k, 40);
                        let chunks: Vec<Result<Vec<u8>, std::io::Error>> =
                            bytes.chunks(16 * 1024).map(|c| Ok(c.to_vec())).collect();
                        let stream = futures::StreamExt::then(
                            futures::stream::iter(chunks),
                            |c| async move {
                                tokio::time::sleep(Duration::from_millis(5)).await;
                                c
                            },
                        );
                        reqwest::Body::wrap_stream(stream)
                    } else {
                        reqwest::Body::from(obj(k, 2))
                    };
                    match client.post(&url).body(body).send().await {
                        Ok(r) if r.status().is_success() => {
                            let v: serde_json::Value = match r.json().await {
                                Ok(v) => v,
                                Err(_) => break,
                            };
                            done.push(v["id"].as_str().unwrap().to_string());
                        }
                        _ => break,
                    }
                }
                done
            })
        };
        tokio::time::sleep(killer_delay).await;
        s.kill9();
        let done = uploads.await.unwrap();
        n += done.len() + 1;
        acknowledged.extend(done);
    }
    assert!(
        acknowledged.len() >= 3,
        "too few uploads completed to mean anything"
    );
    let s = ServerProcess::spawn(store.path(), &["--no-preload"]);
    // As at the start of each round: every acknowledged mesh, and at most the one upload the
    // last kill cut between its commit and its answer.
    let ids = listed(&client, &s).await;
    assert!(
        acknowledged.is_subset(&ids),
        "lost {:?}",
        acknowledged.difference(&ids).collect::<Vec<_>>()
    );
    let unacknowledged: Vec<&String> = ids.difference(&acknowledged).collect();
    assert!(
        unacknowledged.len() <= 1,
        "unacknowledged meshes visible: {unacknowledged:?}"
    );
    for id in &ids {
        assert!(readable(&client, &s, id).await, "{id} unreadable");
    }
    let staging = std::fs::read_dir(store.path().join("staging"))
        .unwrap()
        .count();
    assert_eq!(staging, 0, "staging is emptied at start-up");
    // SIGTERM is a clean exit.
    assert!(s.terminate().success());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn restart_on_the_same_store_keeps_every_mesh_and_preload_is_idempotent() {
    let store = tempfile::tempdir().unwrap();
    let client = reqwest::Client::new();
    let meshes = concat!(env!("CARGO_MANIFEST_DIR"), "/meshes");
    let s = ServerProcess::spawn(store.path(), &["--preload", meshes]);
    let first = listed(&client, &s).await;
    let files = std::fs::read_dir(meshes).unwrap().count();
    assert_eq!(first.len(), files, "one mesh per sample file");
    let r = client
        .post(s.url("/v1/meshes?name=extra.obj"))
        .body(obj(7, 3))
        .send()
        .await
        .unwrap();
    assert!(r.status().is_success());
    assert!(s.terminate().success());
    let s = ServerProcess::spawn(store.path(), &["--preload", meshes]);
    let second = listed(&client, &s).await;
    assert_eq!(second.len(), first.len() + 1);
    assert!(first.is_subset(&second));
}
