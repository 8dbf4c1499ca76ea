//! Score one grasp on a mesh with graspd-core, and print its metrics.
//!
//! ```sh
//! cargo run --release -p graspd-core --example score [-- MESH]
//! ```
//!
//! `MESH` (OBJ, STL, PLY or OFF, in metres) defaults to the repository's `meshes/box.stl`.
//! The grasp is given as a gripper tip pose: the fingers approach from above, close along
//! the world y axis through the centre of mass, and stop where their pads (the default
//! Sawyer gripper's) touch the surface.

use graspd_core::grasp::GraspSpec;
use graspd_core::mesh::{LoadOptions, Mesh};
use graspd_core::score::{score_spec, GraspScore, Metric, ScoreSettings};
use std::error::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The repository's sample box (5 x 4 x 6 cm), the default mesh.
fn default_mesh() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/box.stl")
}

/// Loads `path`, scores the centred side grasp and writes its metrics to `out`.
pub fn run(path: &Path, out: &mut impl Write) -> Result<GraspScore, Box<dyn Error>> {
    // Parse, weld, repair, and build the queries (BVH) of the mesh.
    let mesh = Mesh::load_path(path, &LoadOptions::default())?;
    let report = mesh.report();
    writeln!(
        out,
        "{}: {} triangles, watertight {}, volume {:.3e} m³",
        path.display(),
        report.triangles,
        report.watertight,
        report.volume
    )?;

    // The tip frame (4x4, row-major): origin at the centre of mass, y (the closing axis)
    // along world y, z (the approach direction) pointing down. The fingers start 1 cm wider
    // than the object.
    let [x, y, z] = report.center_of_mass;
    let width = report.bounding_box.extents()[1];
    let grasp = GraspSpec {
        tip_pose: Some([
            [-1.0, 0.0, 0.0, x],
            [0.0, 1.0, 0.0, y],
            [0.0, 0.0, -1.0, z],
            [0.0, 0.0, 0.0, 1.0],
        ]),
        opening: Some(width + 0.01),
        ..GraspSpec::default()
    };

    // The defaults are graspd's: mu 0.5, soft fingers, 0.25 kg, g 9.81 m/s², 1000 samples.
    let settings = ScoreSettings {
        metrics: vec![
            Metric::ForceClosure,
            Metric::GravityResistance,
            Metric::FerrariCanny,
            Metric::RobustForceClosure,
        ],
        ..ScoreSettings::default()
    };
    let score = score_spec(&mesh, &grasp, 0, &settings)?;

    let [c0, c1] = score.contacts;
    writeln!(out, "contacts (m): {c0:.4?} {c1:.4?}")?;
    writeln!(out, "force closure: {:?}", score.force_closure)?;
    if let Some(g) = score.gravity_resistance {
        writeln!(
            out,
            "gravity resistance: {g:.3} N (least total contact force)"
        )?;
    }
    if let Some(fc) = score.ferrari_canny {
        writeln!(out, "Ferrari-Canny (sampled): {fc:.4}")?;
    }
    if let Some(r) = &score.robust_force_closure {
        writeln!(
            out,
            "robust force closure: {:.3} (95 % interval {:.3}-{:.3}, {} samples)",
            r.p, r.ci95[0], r.ci95[1], r.samples
        )?;
    }
    Ok(score)
}

fn main() -> Result<(), Box<dyn Error>> {
    let path = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(default_mesh);
    run(&path, &mut std::io::stdout().lock())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the box, the pads close on the two faces y = ±2 cm, pressing from their tips (2 mm
    /// below the centre of mass, z = 2.8 cm) to the box's top (6 cm): the squeeze line runs
    /// through the band's middle, z = 4.4 cm, right above the centre of mass, so each pad
    /// carries half the weight by friction: Σ‖f_i‖ = m g sqrt(1 + 1/mu²).
    #[test]
    fn scores_the_sample_box_as_derived_by_hand() {
        let mut out = Vec::new();
        let score = run(&default_mesh(), &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        for c in score.contacts {
            assert!((c[1].abs() - 0.02).abs() < 1e-6, "{c:?}");
            assert!((c[2] - 0.044).abs() < 1e-6, "{c:?}");
        }
        assert_eq!(score.force_closure, Some(true));
        let (m, g, mu) = (0.25, 9.81, 0.5);
        let expect = m * g * (1.0f64 + 1.0 / (mu * mu)).sqrt();
        let got = score.gravity_resistance.unwrap();
        assert!((got - expect).abs() < 1e-6 * expect, "{got} vs {expect}");
        assert!(
            text.contains(&format!("gravity resistance: {expect:.3} N")),
            "{text}"
        );
        assert!(score.ferrari_canny.unwrap() > 0.0, "{text}");
        assert!(text.contains("robust force closure: "), "{text}");
    }
}
