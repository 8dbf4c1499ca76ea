//! Plan grasps of a mesh with graspd-core, and print them ranked.
//!
//! ```sh
//! cargo run --release -p graspd-core --example plan [-- MESH]
//! ```
//!
//! `MESH` (OBJ, STL, PLY or OFF, in metres) defaults to the repository's `meshes/pawn.obj`.
//! The planner samples antipodal contact pairs that fit the Sawyer gripper, ranks them by
//! robust force closure, searches each good one's ring of approach directions with the full
//! gripper geometry (the object stands on a table under its lowest point), and keeps the
//! best distinct grasps.

use graspd_core::mesh::{LoadOptions, Mesh};
use graspd_core::planner::{plan, PlanEvent, PlanRequest, PlanResult};
use std::error::Error;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The repository's sample pawn (3.6 cm wide, 7.5 cm tall), the default mesh.
fn default_mesh() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/pawn.obj")
}

/// Loads `path`, plans three grasps and writes them, best first, to `out`.
pub fn run(path: &Path, out: &mut impl Write) -> Result<PlanResult, Box<dyn Error>> {
    let mesh = Mesh::load_path(path, &LoadOptions::default())?;

    // The report's planner (Sawyer gripper, robust force closure with N = 1000 samples,
    // sigma 5 mm, approach step 1 mrad), with 100 candidates instead of 1000 and the top 3.
    let request = PlanRequest {
        candidates: 100,
        top: 3,
        ..PlanRequest::default()
    };
    // Progress events and each grasp as soon as it is final arrive here; this program
    // prints only the result. Setting `cancel` from another thread stops the plan early.
    let on_event = |_: &PlanEvent| {};
    let cancel = AtomicBool::new(false);
    let result = plan(&mesh, &request, &on_event, &cancel)?;

    writeln!(
        out,
        "{}: {} of {} candidates in force closure, {} grasps in {:.3} s",
        path.display(),
        result.stats.in_force_closure,
        result.stats.scored,
        result.grasps.len(),
        result.stats.total_s
    )?;
    if let Some(reason) = result.reason {
        writeln!(out, "no grasp: {reason:?}")?;
    }
    for g in &result.grasps {
        let rfc = g.metrics.robust_force_closure.as_ref();
        writeln!(
            out,
            "#{} robust force closure {:.3}, width {:.1} mm, tip at {:.4?} m, approach {:.3?}, \
             clear over {:.2} rad",
            g.rank,
            rfc.map_or(g.score, |r| r.p),
            g.contact_distance * 1e3,
            g.position,
            g.approach_direction,
            g.clearance_margin
        )?;
    }
    Ok(result)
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

    /// Three grasps on the pawn, ranked, each consistent with its own contacts and within the
    /// Sawyer gripper's opening range, and printed in rank order.
    #[test]
    fn plans_three_ranked_grasps_on_the_sample_pawn() {
        let mut out = Vec::new();
        let result = run(&default_mesh(), &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(result.grasps.len(), 3, "{text}");
        let gripper = &result.gripper;
        for (i, g) in result.grasps.iter().enumerate() {
            assert_eq!(g.rank, i + 1);
            if i > 0 {
                assert!(g.score <= result.grasps[i - 1].score, "{text}");
            }
            let [a, b] = g.contacts;
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!((d - g.contact_distance).abs() < 1e-9);
            assert!(gripper.min_opening <= d && d <= gripper.max_opening, "{d}");
            // In the tip frame (y the closing axis), contact 0 is on finger 0's side (-y) and
            // contact 1 on finger 1's, each on its pad: within the finger's width across x and
            // between the fingertip and the finger's base along z.
            let local = |p: [f64; 3]| -> [f64; 3] {
                std::array::from_fn(|j| {
                    (0..3)
                        .map(|k| g.tip_pose[k][j] * (p[k] - g.position[k]))
                        .sum()
                })
            };
            for (c, side) in [(local(a), -1.0), (local(b), 1.0)] {
                assert!(c[1] * side > 0.0, "{c:?}");
                assert!(c[0].abs() <= gripper.finger_width / 2.0 + 1e-3, "{c:?}");
                assert!(c[2] <= gripper.contact_depth + 1e-3, "{c:?}");
                assert!(
                    c[2] >= gripper.contact_depth - gripper.finger_length - 1e-3,
                    "{c:?}"
                );
            }
            let line = text
                .lines()
                .position(|l| l.starts_with(&format!("#{} ", g.rank)));
            assert_eq!(line, Some(i + 1), "{text}");
        }
    }
}
