//! The command line (clap): `mesh-info`, `score`, `evaluate`, `plan`, `serve`, `loadgen`,
//! `healthcheck`, `gen-meshes`. Each command parses its arguments (the groups several commands
//! share are in [`args`]), calls the library, and prints JSON (`--json`) or a table.

mod args;
mod evaluate;
mod gen_meshes;
mod healthcheck;
mod loadgen;
mod mesh_info;
mod plan;
mod score;
mod serve;
mod table;

use clap::{Parser, Subcommand};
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

/// Runs the command line; errors go to stderr with exit code 2.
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
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("graspd: error: {e}");
            ExitCode::from(2)
        }
    }
}
