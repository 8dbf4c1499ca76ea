//! `graspd mesh-info FILE [--units] [--json]`.

use super::args::MeshArgs;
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

pub fn run(a: Args) -> Result<(), String> {
    let mesh = a.mesh.load(&a.file)?;
    let r = mesh.report();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(r).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    let b = &r.bounding_box;
    println!("{}", a.file.display());
    println!("  triangles       {}", r.triangles);
    println!("  vertices        {}", r.vertices);
    println!("  components      {}", r.components);
    println!("  watertight      {}", r.watertight);
    println!(
        "  bounding box    [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}] m",
        b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]
    );
    println!("  area            {:.6e} m^2", r.area);
    println!("  volume          {:.6e} m^3", r.volume);
    let c = r.center_of_mass;
    println!(
        "  centre of mass  [{:.5}, {:.5}, {:.5}] m",
        c[0], c[1], c[2]
    );
    let i = r.inertia;
    println!(
        "  inertia / kg    diag [{:.4e}, {:.4e}, {:.4e}] m^2",
        i[0][0], i[1][1], i[2][2]
    );
    for w in &r.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}
