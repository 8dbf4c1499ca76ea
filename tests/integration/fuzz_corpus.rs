//! The fuzz targets' seed corpus and every input that ever crashed them (`fuzz/corpus/`,
//! `fuzz/regressions/`: `scripts/fuzz` copies a new crash there), replayed through the same
//! entry points (`graspd::fuzzing`) on every test run, without the fuzzer.

use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut out = Vec::new();
    for dir in ["corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir).join(target)) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_file() && p.file_name().is_some_and(|n| n != ".gitkeep") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_fuzz_corpus_and_past_crashes_run_clean() {
    for (target, run, at_least) in [
        ("mesh", graspd::fuzzing::mesh_bytes as fn(&[u8]), 7),
        ("json_body", graspd::fuzzing::json_body as fn(&[u8]), 7),
    ] {
        let files = inputs(target);
        assert!(
            files.len() >= at_least,
            "{target}: only {} inputs",
            files.len()
        );
        for f in files {
            let data = std::fs::read(&f).unwrap();
            // A panic here names the input: `cargo fuzz run --fuzz-dir fuzz TARGET FILE`
            // replays it under the fuzzer.
            eprintln!("{target}: {}", f.display());
            run(&data);
        }
    }
}
