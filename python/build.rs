//! Generates the gRPC client stubs of the Python package from the repository's proto/ at
//! build time (they are not committed): `python -m grpc_tools.protoc` (grpcio-tools, a build
//! requirement in pyproject.toml) writes `graspd/v1/graspd_pb2.py`, `graspd_pb2.pyi` and
//! `graspd_pb2_grpc.py` into the package source (`graspd/v1/`, ignored by git, added to the
//! wheel by pyproject.toml's `include`), so every build, `pip install ./python` as much as
//! `maturin build`, ships stubs of the proto it was built from.
//!
//! The proto directory is `$GRASPD_PROTO_DIR`, else `../proto` (this repository, and an sdist,
//! where maturin puts the crate under python/), else `proto/` beside this file: the copy of
//! `../proto` this script refreshes at each generation (ignored by git) for sdists, since
//! maturin refuses `..` in include patterns. The interpreter is the one maturin builds for
//! (`PYO3_PYTHON`), else `python3`. Outside a maturin build (`cargo clippy`: no `PYO3_BUILD_EXTENSION_MODULE`), a
//! missing grpcio-tools is a warning, since the in-process API needs no stubs; under maturin
//! it is an error.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const PROTO: &str = "graspd/v1/graspd.proto";

fn main() {
    let here = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=GRASPD_PROTO_DIR");
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
    let proto_dir = proto_dir(&here);
    println!("cargo:rerun-if-changed={}", proto_dir.join(PROTO).display());
    // A stub deleted from the package source is generated again (a missing file is always
    // out of date to cargo).
    println!(
        "cargo:rerun-if-changed={}",
        package_dir(&here).join("v1/graspd_pb2.py").display()
    );
    // maturin (and setuptools-rust) set it for an extension-module build.
    println!("cargo:rerun-if-env-changed=PYO3_BUILD_EXTENSION_MODULE");
    let under_maturin = env::var_os("PYO3_BUILD_EXTENSION_MODULE").is_some();
    if let Err(e) = generate(&here, &proto_dir) {
        if under_maturin {
            panic!("generating the gRPC stubs of graspd: {e}");
        }
        println!("cargo:warning=graspd gRPC stubs not generated ({e}); graspd.Client needs them");
    }
}

/// The directory holding `graspd/v1/graspd.proto`.
fn proto_dir(here: &Path) -> PathBuf {
    if let Some(d) = env::var_os("GRASPD_PROTO_DIR") {
        return PathBuf::from(d);
    }
    let repo = here.join("../proto");
    if repo.join(PROTO).is_file() {
        return repo;
    }
    here.join("proto")
}

fn generate(here: &Path, proto_dir: &Path) -> Result<(), String> {
    let proto = proto_dir.join(PROTO);
    if !proto.is_file() {
        return Err(format!("{} not found", proto.display()));
    }
    let python = env::var("PYO3_PYTHON").unwrap_or_else(|_| "python3".into());
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets it")).join("stubs");
    let _ = fs::remove_dir_all(&out);
    fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let status = Command::new(&python)
        .args(["-m", "grpc_tools.protoc", "-I"])
        .arg(proto_dir)
        .arg(format!("--python_out={}", out.display()))
        .arg(format!("--pyi_out={}", out.display()))
        .arg(format!("--grpc_python_out={}", out.display()))
        .arg(&proto)
        .status()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    if !status.success() {
        return Err(format!(
            "`{python} -m grpc_tools.protoc` failed ({status}): install grpcio-tools (pyproject.toml's build requirement) into that interpreter"
        ));
    }
    // The copy an sdist carries (pyproject.toml includes proto/ in sdists; maturin refuses
    // `..` in include patterns): refreshed from the repository's at every generation.
    let copy = here.join("proto").join(PROTO);
    if proto != copy {
        let text = fs::read(&proto).map_err(|e| format!("{}: {e}", proto.display()))?;
        if let Some(dir) = copy.parent() {
            fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        write_if_changed(&copy, &text)?;
    }
    let dest = package_dir(here).join("v1");
    fs::create_dir_all(&dest).map_err(|e| format!("{}: {e}", dest.display()))?;
    let init = "\"\"\"The gRPC stubs of proto/graspd/v1/graspd.proto, generated at build time by grpcio-tools.\"\"\"\n";
    write_if_changed(&dest.join("__init__.py"), init.as_bytes())?;
    for name in ["graspd_pb2.py", "graspd_pb2.pyi", "graspd_pb2_grpc.py"] {
        let src = out.join("graspd/v1").join(name);
        let bytes = fs::read(&src).map_err(|e| format!("{}: {e}", src.display()))?;
        write_if_changed(&dest.join(name), &bytes)?;
    }
    Ok(())
}

/// The Python package's source directory: `graspd/` beside this file, or, in an sdist (where
/// maturin puts pyproject.toml and the package at the top and this crate under python/), the
/// one above it.
fn package_dir(here: &Path) -> PathBuf {
    let beside = here.join("graspd");
    let above = here.join("../graspd");
    if !beside.join("__init__.py").is_file() && above.join("__init__.py").is_file() {
        return above;
    }
    beside
}

/// Writes `bytes` to `path` unless it already holds them (its mtime then stays).
fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if fs::read(path).ok().as_deref() == Some(bytes) {
        return Ok(());
    }
    fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}
