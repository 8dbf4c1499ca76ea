//! The project's sample objects, sized for a parallel-jaw gripper (3–8 cm), in metres.

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::primitives::{box_mesh_subdivided, cylinder_subdivided, icosphere};
use super::revolve::{revolve_closed_profile, solid_of_revolution};
use crate::mesh::RawMesh;

/// Divisions around the axis for the revolved samples.
const SEGMENTS: usize = 48;
/// Longest profile edge of the revolved samples, metres.
const MAX_EDGE: f64 = 0.003;

/// A named sample mesh (metres, resting on `z = 0`, symmetric about z).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleObject {
    /// Short name, also the intended file stem (`box`, `cylinder`, `sphere`, `pawn`, `nozzle`).
    pub name: &'static str,
    /// The closed, outward-wound, welded mesh.
    pub mesh: RawMesh,
}

/// The sample objects: a 0.05 x 0.04 x 0.06 m box (faces split 10 x 10), a cylinder of
/// radius 0.025 m and height 0.07 m (48 segments, 20 stacks, 7 cap rings), an icosphere of
/// radius 0.03 m (3 subdivisions), the [`pawn`] and the [`nozzle`].
pub fn sample_objects() -> Vec<SampleObject> {
    vec![
        SampleObject {
            name: "box",
            mesh: box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 10),
        },
        SampleObject {
            name: "cylinder",
            mesh: cylinder_subdivided(0.025, 0.07, 48, 20, 7),
        },
        SampleObject {
            name: "sphere",
            mesh: icosphere(0.03, 3),
        },
        SampleObject {
            name: "pawn",
            mesh: pawn(),
        },
        SampleObject {
            name: "nozzle",
            mesh: nozzle(),
        },
    ]
}

/// The `(r, z)` profile (metres) of [`pawn`], bottom pole to top pole, edges at most 3 mm:
/// base disc (radius 17.5 mm, 3 mm thick, bevelled), a flaring waist narrowing to 6.5 mm,
/// a collar (radius 11.2 mm), a short neck and a head sphere of radius 12.5 mm topping
/// out at z = 0.06.
pub fn pawn_profile() -> Vec<(f64, f64)> {
    let mut p = vec![
        (0.0, 0.0),
        (0.0175, 0.0),
        (0.0175, 0.003),
        (0.0170, 0.005),
        (0.0150, 0.0065),
        (0.0130, 0.0075),
    ];
    // Waist: r(z) = 6.5 mm + 6.5 mm * ((27 mm - z) / 19.5 mm)², z from 7.5 to 27 mm.
    let (z0, z1, steps) = (0.0075, 0.027, 12);
    p.extend((1..=steps).map(|i| {
        let z = z0 + (z1 - z0) * i as f64 / steps as f64;
        (0.0065 + 0.0065 * ((z1 - z) / (z1 - z0)).powi(2), z)
    }));
    p.extend([
        (0.0100, 0.0280),
        (0.0112, 0.0295),
        (0.0112, 0.0310),
        (0.0100, 0.0325),
        (0.0065, 0.0335),
    ]);
    // Head: sphere of radius 12.5 mm centred at z = 47.5 mm, from the neck radius to the top.
    let (rh, zc, neck) = (0.0125, 0.0475, 0.0065_f64);
    let theta0 = (neck / rh).asin();
    let steps = 18;
    p.extend((0..steps).map(|i| {
        let t = theta0 + (PI - theta0) * i as f64 / steps as f64;
        (rh * t.sin(), zc - rh * t.cos())
    }));
    p.push((0.0, zc + rh));
    let p: Vec<(f64, f64)> = p
        .into_iter()
        .map(|(r, z)| (r * PAWN_SCALE, z * PAWN_SCALE))
        .collect();
    densify(&p, MAX_EDGE, false)
}

/// Scale of the pawn's profile: 1.3 makes the head (32.5 mm) wider than the Sawyer gripper's
/// 30 mm minimum opening, as the report's pawn is.
pub const PAWN_SCALE: f64 = 1.3;

/// A chess-pawn-like solid of revolution (metres): 0.078 m tall, 0.0455 m base diameter,
/// 0.0325 m head diameter, resting on `z = 0`; see [`pawn_profile`]. Genus 0.
pub fn pawn() -> RawMesh {
    solid_of_revolution(&pawn_profile(), SEGMENTS).expect("the pawn profile is valid")
}

/// The closed `(r, z)` profile (metres) of [`nozzle`], counter-clockwise, edges at most 3 mm:
/// a flange of radius 25 mm up to z = 12 mm, a 20 mm body, a taper to 15 mm between
/// z = 30 and 45 mm, a 15 mm tip to z = 60 mm, and a bore of radius 6 mm all the way through.
pub fn nozzle_profile() -> Vec<(f64, f64)> {
    let p = [
        (0.006, 0.0),
        (0.025, 0.0),
        (0.025, 0.012),
        (0.024, 0.013),
        (0.020, 0.013),
        (0.020, 0.030),
        (0.015, 0.045),
        (0.015, 0.059),
        (0.014, 0.060),
        (0.006, 0.060),
    ];
    densify(&p, MAX_EDGE, true)
}

/// A nozzle-like solid with a through-bore along z (metres): 0.06 m tall, outer radius
/// stepping and tapering from 0.025 m to 0.015 m, bore radius 0.006 m, resting on `z = 0`;
/// see [`nozzle_profile`]. Genus 1; the bore's faces point into the hole.
pub fn nozzle() -> RawMesh {
    revolve_closed_profile(&nozzle_profile(), SEGMENTS).expect("the nozzle profile is valid")
}

/// Splits every edge longer than `max_len` into equal parts no longer than `max_len`
/// (including the closing edge when `closed`).
fn densify(pts: &[(f64, f64)], max_len: f64, closed: bool) -> Vec<(f64, f64)> {
    let n = pts.len();
    let edges = if closed { n } else { n.saturating_sub(1) };
    let mut out = Vec::with_capacity(2 * n);
    for i in 0..edges {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        let parts = ((b.0 - a.0).hypot(b.1 - a.1) / max_len).ceil().max(1.0) as usize;
        out.extend((0..parts).map(|k| {
            let t = k as f64 / parts as f64;
            (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
        }));
    }
    if !closed {
        out.extend(pts.last());
    }
    out
}
