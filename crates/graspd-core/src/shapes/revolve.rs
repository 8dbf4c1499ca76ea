//! Solids of revolution about the z axis from 2-D `(r, z)` profiles (metres).

use nalgebra::Point3;

use super::profile::{check_outline, ShapeError};
use crate::mesh::RawMesh;

/// Revolves an open profile about the z axis into a closed, welded, outward-wound solid.
///
/// `profile` lists `(r, z)` points in metres from the bottom axis point to the top axis
/// point. End points with `r == 0` become poles; an end point with `r > 0` gets a flat cap
/// (an axis point at the same `z` is added). Interior points must have `r > 0`. The outline
/// (profile plus the axis segment joining its ends) must be simple; either direction is
/// accepted and the winding is chosen so normals point out of the solid. `segments` (>= 3)
/// is the number of divisions around the axis; ring vertex `j` sits at angle `2πj/segments`.
///
/// The mesh has `2 + (n - 2) * segments` vertices and `2 * (n - 2) * segments` triangles,
/// where `n` is the profile length after adding caps. Coordinates are used as given, so a
/// profile starting at `z = 0` yields an object resting on `z = 0`.
pub fn solid_of_revolution(profile: &[(f64, f64)], segments: usize) -> Result<RawMesh, ShapeError> {
    check_segments(segments)?;
    for (index, &(r, z)) in profile.iter().enumerate() {
        if !r.is_finite() || !z.is_finite() {
            return Err(ShapeError::NonFinite { index });
        }
        if r < 0.0 {
            return Err(ShapeError::NegativeRadius { index, r });
        }
    }
    let n = profile.len();
    if let Some(index) = (1..n.saturating_sub(1)).find(|&i| profile[i].0 == 0.0) {
        return Err(ShapeError::OnAxis { index });
    }
    let mut pts = Vec::with_capacity(n + 2);
    if let Some(&(r, z)) = profile.first() {
        if r > 0.0 {
            pts.push((0.0, z));
        }
    }
    pts.extend_from_slice(profile);
    if let Some(&(r, z)) = profile.last() {
        if r > 0.0 {
            pts.push((0.0, z));
        }
    }
    if pts.len() < 3 {
        return Err(ShapeError::TooFewPoints {
            got: pts.len(),
            min: 3,
        });
    }
    if check_outline(&pts)? < 0.0 {
        pts.reverse();
    }
    check_size(2 + (pts.len() - 2) * segments)?;
    Ok(build_open(&pts, segments))
}

/// Revolves a closed profile lying strictly off the axis (`r > 0` everywhere) about the z
/// axis into a closed, welded, outward-wound solid of genus 1 (a torus-like ring; for an
/// annular profile the inner faces point into the hole).
///
/// `profile` lists `(r, z)` points in metres around a simple polygon, in either direction
/// (the last point joins the first; repeating the first point at the end is allowed).
/// `segments` (>= 3) is the number of divisions around the axis. The mesh has
/// `n * segments` vertices and `2 * n * segments` triangles for `n` distinct points.
pub fn revolve_closed_profile(
    profile: &[(f64, f64)],
    segments: usize,
) -> Result<RawMesh, ShapeError> {
    check_segments(segments)?;
    for (index, &(r, z)) in profile.iter().enumerate() {
        if !r.is_finite() || !z.is_finite() {
            return Err(ShapeError::NonFinite { index });
        }
        if r < 0.0 {
            return Err(ShapeError::NegativeRadius { index, r });
        }
        if r == 0.0 {
            return Err(ShapeError::OnAxis { index });
        }
    }
    let mut pts = profile.to_vec();
    if pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    if check_outline(&pts)? < 0.0 {
        pts.reverse();
    }
    check_size(pts.len() * segments)?;
    Ok(build_closed(&pts, segments))
}

fn check_segments(segments: usize) -> Result<(), ShapeError> {
    if segments < 3 {
        return Err(ShapeError::TooFewSegments {
            got: segments,
            min: 3,
        });
    }
    Ok(())
}

fn check_size(vertices: usize) -> Result<(), ShapeError> {
    if vertices > u32::MAX as usize {
        return Err(ShapeError::TooLarge { vertices });
    }
    Ok(())
}

/// `(cos, sin)` of `2πj/segments` for each `j`.
fn unit_circle(segments: usize) -> Vec<(f64, f64)> {
    (0..segments)
        .map(|j| {
            let (s, c) = (std::f64::consts::TAU * j as f64 / segments as f64).sin_cos();
            (c, s)
        })
        .collect()
}

/// Builds the solid for an open counter-clockwise outline whose first and last points are
/// taken as poles. Needs `pts.len() >= 3` and `segments >= 1`; does no other checking.
pub(crate) fn build_open(pts: &[(f64, f64)], segments: usize) -> RawMesh {
    let m = pts.len();
    let s = segments;
    let circle = unit_circle(s);
    let mut vertices = Vec::with_capacity(2 + (m - 2) * s);
    vertices.push(Point3::new(0.0, 0.0, pts[0].1));
    for &(r, z) in &pts[1..m - 1] {
        vertices.extend(circle.iter().map(|&(c, sn)| Point3::new(r * c, r * sn, z)));
    }
    vertices.push(Point3::new(0.0, 0.0, pts[m - 1].1));
    let top = (vertices.len() - 1) as u32;
    // Ring k (1..=m-2), angle index j (wrapped).
    let ring = |k: usize, j: usize| (1 + (k - 1) * s + j % s) as u32;
    let mut triangles = Vec::with_capacity(2 * (m - 2) * s);
    for j in 0..s {
        triangles.push([0, ring(1, j + 1), ring(1, j)]);
    }
    for k in 1..m - 2 {
        for j in 0..s {
            let (a, b, c, d) = (
                ring(k, j),
                ring(k, j + 1),
                ring(k + 1, j + 1),
                ring(k + 1, j),
            );
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    for j in 0..s {
        triangles.push([ring(m - 2, j), ring(m - 2, j + 1), top]);
    }
    RawMesh {
        vertices,
        triangles,
    }
}

/// Builds the solid for a closed counter-clockwise outline off the axis. Needs
/// `pts.len() >= 3` and `segments >= 1`; does no other checking.
pub(crate) fn build_closed(pts: &[(f64, f64)], segments: usize) -> RawMesh {
    let m = pts.len();
    let s = segments;
    let circle = unit_circle(s);
    let vertices = pts
        .iter()
        .flat_map(|&(r, z)| {
            circle
                .iter()
                .map(move |&(c, sn)| Point3::new(r * c, r * sn, z))
        })
        .collect();
    let ring = |k: usize, j: usize| ((k % m) * s + j % s) as u32;
    let mut triangles = Vec::with_capacity(2 * m * s);
    for k in 0..m {
        for j in 0..s {
            let (a, b, c, d) = (
                ring(k, j),
                ring(k, j + 1),
                ring(k + 1, j + 1),
                ring(k + 1, j),
            );
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    RawMesh {
        vertices,
        triangles,
    }
}
