//! Manual checks on the shared reference objects (skipped when ../shared is absent).
//! Run: `cargo test --release -p graspd-core --test integration mesh_reference -- --ignored --nocapture`

use std::time::Instant;

use graspd_core::mesh::{load_path, LoadOptions, Mesh, RepairOptions};

fn reference(name: &str) -> Option<std::path::PathBuf> {
    let p = crate::common::repo_dir()
        .join("../shared/reference/objects")
        .join(name);
    p.exists().then_some(p)
}

fn describe(name: &str) -> Option<Mesh> {
    let path = reference(name)?;
    let opts = LoadOptions::default();
    // Warm the file cache, then time load + repair + BVH.
    let _ = std::fs::read(&path);
    let mut best = f64::MAX;
    let mut mesh = None;
    for _ in 0..5 {
        let t0 = Instant::now();
        let raw = load_path(&path, &opts).expect("loads");
        let t1 = Instant::now();
        let m = Mesh::from_raw(raw, &RepairOptions::default()).expect("repairs");
        let t2 = Instant::now();
        let total = (t2 - t0).as_secs_f64() * 1e3;
        println!(
            "{name}: parse {:.1} ms, repair+BVH+report {:.1} ms, total {total:.1} ms",
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3
        );
        best = best.min(total);
        mesh = Some(m);
    }
    let m = mesh?;
    println!("{name}: best total {best:.1} ms");
    println!(
        "{}",
        serde_json::to_string_pretty(m.report()).unwrap_or_default()
    );
    Some(m)
}

#[test]
#[ignore = "manual check on ../shared reference objects"]
fn pawn() {
    let Some(m) = describe("pawn.obj") else {
        eprintln!("pawn.obj not found; skipped");
        return;
    };
    let r = m.report();
    assert_eq!(r.components, 1);
    assert!(r.watertight);
    assert!(r.volume > 0.0);
    assert!(r.vertices < 7000);
}

#[test]
#[ignore = "manual check on ../shared reference objects"]
fn nozzle() {
    let Some(m) = describe("nozzle.obj") else {
        eprintln!("nozzle.obj not found; skipped");
        return;
    };
    assert!(m.report().volume > 0.0);
}
