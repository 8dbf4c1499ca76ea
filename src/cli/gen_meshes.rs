//! `graspd gen-meshes --out meshes/`: writes the project's sample objects; `--set thin`
//! writes the thin-walled objects (mug, tray, tube, bottle) the simulator benchmark uses.

use super::output::{outln, CliError};
use graspd_core::mesh::{write_mesh, MeshFormat};
use graspd_core::shapes::{sample_objects, thin_objects};
use std::path::PathBuf;

/// Arguments of `gen-meshes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if needed).
    #[arg(long, default_value = "meshes")]
    out: PathBuf,
    /// Which objects: samples (the committed meshes/) or thin (mug, tray, tube, bottle, as
    /// OBJ files).
    #[arg(long, default_value = "samples")]
    set: ObjectSet,
}

/// The object sets of `gen-meshes`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ObjectSet {
    /// The sample objects, in the files of [`FILES`].
    Samples,
    /// The thin-walled objects ([`thin_objects`]), one OBJ file each.
    Thin,
}

/// File name, format and binary flag of every sample file, by object name.
pub const FILES: &[(&str, &str, MeshFormat, bool)] = &[
    ("box", "box.stl", MeshFormat::Stl, true),
    ("box", "box.obj", MeshFormat::Obj, false),
    ("cylinder", "cylinder.ply", MeshFormat::Ply, true),
    ("cylinder", "cylinder.off", MeshFormat::Off, false),
    ("sphere", "sphere.off", MeshFormat::Off, false),
    ("sphere", "sphere.ply", MeshFormat::Ply, false),
    ("pawn", "pawn.obj", MeshFormat::Obj, false),
    ("pawn", "pawn.stl", MeshFormat::Stl, true),
    ("nozzle", "nozzle.stl", MeshFormat::Stl, false),
    ("nozzle", "nozzle.ply", MeshFormat::Ply, true),
];

pub fn run(a: Args) -> Result<(), CliError> {
    std::fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    if a.set == ObjectSet::Thin {
        for obj in thin_objects() {
            let path = a.out.join(format!("{}.obj", obj.name));
            let mut buf = Vec::new();
            write_mesh(&obj.mesh, MeshFormat::Obj, false, &mut buf).map_err(|e| e.to_string())?;
            std::fs::write(&path, buf).map_err(|e| format!("{}: {e}", path.display()))?;
            outln!(
                "wrote {} ({} triangles)",
                path.display(),
                obj.mesh.triangles.len()
            )?;
        }
        return Ok(());
    }
    let objects = sample_objects();
    for (name, file, format, binary) in FILES {
        let obj = objects
            .iter()
            .find(|o| o.name == *name)
            .ok_or_else(|| format!("no sample object named {name}"))?;
        let path = a.out.join(file);
        let mut buf = Vec::new();
        write_mesh(&obj.mesh, *format, *binary, &mut buf).map_err(|e| e.to_string())?;
        std::fs::write(&path, buf).map_err(|e| format!("{}: {e}", path.display()))?;
        outln!(
            "wrote {} ({} triangles)",
            path.display(),
            obj.mesh.triangles.len()
        )?;
    }
    Ok(())
}
