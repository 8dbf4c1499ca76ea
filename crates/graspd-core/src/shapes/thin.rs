//! Thin-walled sample objects, where a pad's width matters: a mug with a handle, a round
//! tray, a tube and a bottle (metres, resting on `z = 0`, axis along z).
//!
//! The cup bodies are solids of revolution of a wall profile (outer side up, over the rim,
//! inner side down, across the inner bottom to the axis). The mug's handle is a separate
//! closed part: a tube of circular section along a circular arc in the xz-plane, with flat
//! end caps sunk into the middle of the wall (so the two closed parts overlap a little inside
//! the wall; each is watertight and outward-wound).

use std::f64::consts::{PI, TAU};

use nalgebra::{Point3, Vector3};

use super::revolve::{revolve_closed_profile, solid_of_revolution};
use crate::mesh::RawMesh;

/// Divisions around the axis of the thin-walled samples.
const SEGMENTS: usize = 64;

/// A cup: outer radius `radius`, height `height`, wall thickness `wall`, bottom thickness
/// `bottom` (m), open at the top, resting on `z = 0`. Genus 0.
pub fn cup(radius: f64, height: f64, wall: f64, bottom: f64) -> RawMesh {
    let inner = radius - wall;
    let profile = [
        (0.0, 0.0),
        (radius, 0.0),
        (radius, height),
        (inner, height),
        (inner, bottom),
        (0.0, bottom),
    ];
    solid_of_revolution(&densify(&profile, 0.004), SEGMENTS).expect("the cup profile is valid")
}

/// A tube of circular section `tube` (m) along the arc of radius `arc` about `centre` in the
/// xz-plane, its centre line `centre + arc (cos a, 0, sin a)` for `a` from `from` to `to`
/// (rad), closed by flat caps. Outward-wound.
fn arc_tube(centre: Vector3<f64>, arc: f64, tube: f64, from: f64, to: f64) -> RawMesh {
    let (rings, around) = (24usize, 16usize);
    let line = |a: f64| centre + arc * Vector3::new(a.cos(), 0.0, a.sin());
    let mut vertices = Vec::with_capacity(rings * around + 2);
    for i in 0..rings {
        let a = from + (to - from) * i as f64 / (rings - 1) as f64;
        let radial = Vector3::new(a.cos(), 0.0, a.sin());
        for j in 0..around {
            let p = TAU * j as f64 / around as f64;
            vertices.push(Point3::from(
                line(a) + tube * (p.cos() * radial + p.sin() * Vector3::y()),
            ));
        }
    }
    let (start, end) = (vertices.len() as u32, vertices.len() as u32 + 1);
    vertices.push(Point3::from(line(from)));
    vertices.push(Point3::from(line(to)));
    let at = |i: usize, j: usize| (i * around + j % around) as u32;
    let mut triangles = Vec::with_capacity(2 * rings * around);
    for i in 0..rings - 1 {
        for j in 0..around {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
            triangles.push([a, c, b]);
            triangles.push([a, d, c]);
        }
    }
    for j in 0..around {
        triangles.push([start, at(0, j), at(0, j + 1)]);
        triangles.push([end, at(rings - 1, j + 1), at(rings - 1, j)]);
    }
    let mut mesh = RawMesh {
        vertices,
        triangles,
    };
    if signed_volume(&mesh) < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
    }
    mesh
}

/// The signed volume of a closed triangle mesh (positive when outward-wound).
fn signed_volume(m: &RawMesh) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let v = |k: usize| m.vertices[t[k] as usize].coords;
            v(0).dot(&v(1).cross(&v(2))) / 6.0
        })
        .sum()
}

/// Two meshes as one (indices of the second shifted).
fn join(mut a: RawMesh, b: RawMesh) -> RawMesh {
    let base = a.vertices.len() as u32;
    a.vertices.extend(b.vertices);
    a.triangles.extend(
        b.triangles
            .iter()
            .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
    );
    a
}

/// A mug (m): a [`cup`] of outer radius 0.04, height 0.095, wall 0.005 and bottom 0.008,
/// with a handle on the +x side: a 7 mm thick tube along an arc of radius 0.025 about
/// (0.04, 0, 0.05), its ends sunk into the middle of the wall.
pub fn mug() -> RawMesh {
    let (radius, wall, arc) = (0.04, 0.005, 0.025);
    let body = cup(radius, 0.095, wall, 0.008);
    // The ends where the centre line reaches the middle of the wall: x = radius - wall / 2.
    let end = PI / 2.0 + (wall / 2.0 / arc).asin();
    let handle = arc_tube(Vector3::new(radius, 0.0, 0.05), arc, 0.0035, -end, end);
    join(body, handle)
}

/// A round tray (m): a shallow [`cup`] of outer radius 0.09, height 0.025, wall and bottom
/// 0.004 thick.
pub fn tray() -> RawMesh {
    cup(0.09, 0.025, 0.004, 0.004)
}

/// A tube (m): outer radius 0.021, wall 0.003, length 0.12, open at both ends. Genus 1.
pub fn tube() -> RawMesh {
    let (r, wall, h) = (0.021, 0.003, 0.12);
    let profile = [(r - wall, 0.0), (r, 0.0), (r, h), (r - wall, h)];
    revolve_closed_profile(&densify_closed(&profile, 0.004), SEGMENTS)
        .expect("the tube profile is valid")
}

/// A bottle (m, solid): body radius 0.032 up to 0.13, a shoulder to a neck of radius 0.012
/// at 0.17, the neck to 0.2 and a cap of radius 0.014 to 0.215.
pub fn bottle() -> RawMesh {
    let mut profile = vec![(0.0, 0.0), (0.032, 0.0), (0.032, 0.13)];
    // Shoulder: a quarter cosine from the body to the neck.
    profile.extend((1..=10).map(|i| {
        let t = i as f64 / 10.0;
        (
            0.012 + 0.020 * (0.5 + 0.5 * (PI * t).cos()),
            0.13 + 0.04 * t,
        )
    }));
    profile.extend([(0.012, 0.2), (0.014, 0.2), (0.014, 0.215), (0.0, 0.215)]);
    solid_of_revolution(&densify(&profile, 0.004), SEGMENTS).expect("the bottle profile is valid")
}

/// Splits the edges of an open polyline into parts no longer than `max_len`.
fn densify(pts: &[(f64, f64)], max_len: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * pts.len());
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let parts = ((b.0 - a.0).hypot(b.1 - a.1) / max_len).ceil().max(1.0) as usize;
        out.extend((0..parts).map(|k| {
            let t = k as f64 / parts as f64;
            (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
        }));
    }
    out.extend(pts.last());
    out
}

/// [`densify`] for a closed polygon (the last point joins the first).
fn densify_closed(pts: &[(f64, f64)], max_len: f64) -> Vec<(f64, f64)> {
    let mut closed = pts.to_vec();
    closed.extend(pts.first());
    let mut out = densify(&closed, max_len);
    out.pop();
    out
}

/// The thin-walled objects: [`mug`], [`tray`], [`tube`] and [`bottle`] (a thin neck), named
/// as their functions.
pub fn thin_objects() -> Vec<super::SampleObject> {
    [
        ("mug", mug()),
        ("tray", tray()),
        ("tube", tube()),
        ("bottle", bottle()),
    ]
    .into_iter()
    .map(|(name, mesh)| super::SampleObject { name, mesh })
    .collect()
}
