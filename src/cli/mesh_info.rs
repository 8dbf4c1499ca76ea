//! `graspd mesh-info FILE [--units] [--json]`.

use super::args::MeshArgs;
use super::output::{outln, CliError};
use std::path::PathBuf;

/// Arguments of `mesh-info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file (OBJ, STL, PLY or OFF).
    file: PathBuf,
    #[command(flatten)]
    mesh: MeshArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let mesh = a.mesh.load(&a.file)?;
    let r = mesh.report();
    if a.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(r).map_err(|e| e.to_string())?
        )?;
        return Ok(());
    }
    let b = &r.bounding_box;
    outln!("{}", a.file.display())?;
    outln!("  triangles       {}", r.triangles)?;
    outln!("  vertices        {}", r.vertices)?;
    outln!("  components      {}", r.components)?;
    outln!("  watertight      {}", r.watertight)?;
    outln!(
        "  bounding box    [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}] m",
        b.min[0],
        b.min[1],
        b.min[2],
        b.max[0],
        b.max[1],
        b.max[2]
    )?;
    outln!("  area            {:.6e} m^2", r.area)?;
    outln!("  volume          {:.6e} m^3", r.volume)?;
    let c = r.center_of_mass;
    outln!(
        "  centre of mass  [{:.5}, {:.5}, {:.5}] m",
        c[0],
        c[1],
        c[2]
    )?;
    let i = r.inertia;
    outln!(
        "  inertia / kg    diag [{:.4e}, {:.4e}, {:.4e}] m^2",
        i[0][0],
        i[1][1],
        i[2][2]
    )?;
    for w in &r.warnings {
        outln!("  warning: {w}")?;
    }
    Ok(())
}
