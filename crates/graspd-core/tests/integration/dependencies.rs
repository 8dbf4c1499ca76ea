//! The core stays a plain synchronous library: no async runtime, transport or store among its
//! normal (non-dev, non-build) dependencies, as `cargo tree` resolves them from `Cargo.lock`.

use std::collections::BTreeSet;
use std::process::Command;

/// Crates that belong to the server, never to the core.
const SERVER_ONLY: [&str; 6] = ["tokio", "tonic", "axum", "hyper", "object_store", "reqwest"];

/// The crate names in `package`'s normal dependency tree (itself included), from
/// `cargo tree -p PACKAGE -e normal --prefix none --offline` run at the workspace root. Panics
/// (the test fails) when cargo cannot be run or reports an error.
fn normal_dependencies(package: &str) -> BTreeSet<String> {
    // Cargo names itself in CARGO for the test binaries it runs; the compile-time value is the
    // same cargo when the binary is run by hand.
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| env!("CARGO").into());
    let out = Command::new(&cargo)
        .args([
            "tree",
            "-p",
            package,
            "-e",
            "normal",
            "--prefix",
            "none",
            "--offline",
        ])
        .current_dir(crate::common::repo_dir())
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cargo:?} tree: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{cargo:?} tree -p {package} failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // One crate a line: `NAME vVERSION [(PATH)] [(*)]`.
    stdout
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

/// The names of `SERVER_ONLY` found among `deps`.
fn server_only_among(deps: &BTreeSet<String>) -> Vec<&'static str> {
    SERVER_ONLY
        .into_iter()
        .filter(|c| deps.contains(*c))
        .collect()
}

#[test]
fn the_core_depends_on_no_runtime_transport_or_store() {
    let deps = normal_dependencies("graspd-core");
    // The listing is the core's: itself and the libraries it is built on.
    for expected in [
        "graspd-core",
        "nalgebra",
        "parry3d-f64",
        "clarabel",
        "rayon",
    ] {
        assert!(deps.contains(expected), "no {expected} in {deps:?}");
    }
    let offenders = server_only_among(&deps);
    assert!(
        offenders.is_empty(),
        "graspd-core depends on {offenders:?} (server-only crates); its normal dependencies: {deps:?}"
    );
}

/// The same reading of the same listing finds every one of them in the server's tree, so the
/// check above can see them.
#[test]
fn the_server_tree_has_every_server_only_crate() {
    let deps = normal_dependencies("graspd");
    assert_eq!(server_only_among(&deps), SERVER_ONLY, "{deps:?}");
}
