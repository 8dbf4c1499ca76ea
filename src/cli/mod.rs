//! The command line (clap): `mesh-info`, `score`, `evaluate`, `plan`, `serve`, `loadgen`,
//! `healthcheck`, `gen-meshes`. Each command parses its arguments (the groups several commands
//! share are in [`args`]), calls the library, and prints JSON (`--json`) or a table.
//!
//! # Exit status
//!
//! 0 on success; 2 with a one-line `graspd: error: ...` on stderr when a command fails
//! (`healthcheck`: 1 when the server is unhealthy); clap's usage errors are 2 as well.
//!
//! **A closed stdout exits 0, quietly.** When the reader of stdout goes away
//! (`graspd score ... | head`), the next write fails with `EPIPE`; the command stops there
//! and exits with status 0, printing nothing on stderr (no panic, no backtrace), as
//! ripgrep does, for one. Every command prints through
//! [`output::outln!`], which returns the write error as [`CliError::StdoutClosed`] instead of
//! panicking like `println!`. We chose that over restoring `SIGPIPE`'s default action at
//! start (which Rust's runtime sets to ignored; the shell would then report 141 = 128 +
//! SIGPIPE): the signal would apply to every descriptor of the process, and `graspd serve`
//! and `graspd loadgen` write to sockets and must see a peer that went away as an error on
//! that one connection, not die of it; it would also need `unsafe` libc calls and has no
//! Windows counterpart. The price is that output must go through the macros: a bare
//! `println!` in a command would panic again on a closed pipe (`tests/cli.rs` closes the
//! pipe on every command that prints and needs no server).

mod args;
mod evaluate;
mod gen_meshes;
mod healthcheck;
mod loadgen;
mod mesh_info;
mod output;
mod plan;
mod score;
mod serve;
mod table;

use clap::{Parser, Subcommand};
use output::CliError;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Grasp planning for parallel-jaw grippers.
#[derive(Debug, Parser)]
#[command(name = "graspd", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Load, repair and describe a mesh.
    MeshInfo(mesh_info::Args),
    /// Score grasps on a mesh with the quality metrics.
    Score(score::Args),
    /// Score grasps that carry robot trial outcomes and measure each metric's predictive power.
    Evaluate(evaluate::Args),
    /// Plan grasps: sample, score, search approaches, rank.
    Plan(plan::Args),
    /// Run the gRPC + REST server (stops on SIGINT / SIGTERM).
    Serve(serve::Args),
    /// Load-test a running server over gRPC or HTTP: throughput, latency percentiles, errors.
    Loadgen(loadgen::Args),
    /// Probe a running server (/healthz, /readyz, gRPC health): exit 0 if healthy, 1 if not.
    Healthcheck(healthcheck::Args),
    /// Write the project's sample meshes (box, cylinder, sphere, pawn, nozzle).
    GenMeshes(gen_meshes::Args),
}

/// Reads a JSON file into `T`, with the file name and serde's line/column on error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &PathBuf) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Runs the command line (see the module docs for the exit status).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::MeshInfo(a) => mesh_info::run(a),
        Command::Score(a) => score::run(a),
        Command::Evaluate(a) => evaluate::run(a),
        Command::GenMeshes(a) => gen_meshes::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Serve(a) => serve::run(a),
        Command::Loadgen(a) => loadgen::run(a),
        Command::Healthcheck(a) => return healthcheck::run(a),
    };
    match result {
        Ok(()) | Err(CliError::StdoutClosed) => ExitCode::SUCCESS,
        Err(CliError::Failed(e)) => {
            // Not `eprintln!`: a closed stderr must not turn the error into a panic.
            let _ = writeln!(std::io::stderr(), "graspd: error: {e}");
            ExitCode::from(2)
        }
    }
}
