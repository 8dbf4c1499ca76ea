//! Closed-form primitive solids: box, cylinder, spheres and torus.
//!
//! All meshes are closed, welded and outward-wound, in metres, with the z axis as the axis
//! of symmetry and the lowest point on `z = 0`. Dimensions are expected to be positive and
//! finite; counts below their minimum are raised to it.

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

use nalgebra::{Point3, Vector3};

use super::profile::ShapeError;
use super::revolve::{build_open, revolve_closed_profile};
use crate::mesh::RawMesh;

/// An axis-aligned box of `size` (metres; x, y centred on 0, z from 0 to `size.z`) with
/// 8 vertices and 12 triangles. Negative components are taken as their absolute value.
pub fn box_mesh(size: Vector3<f64>) -> RawMesh {
    box_mesh_subdivided(size, 1)
}

/// The box of [`box_mesh`] with each face split into an `n x n` grid of quads (two
/// triangles each): `6n² + 2` vertices and `12n²` triangles. `n` is raised to at least 1.
pub fn box_mesh_subdivided(size: Vector3<f64>, n: usize) -> RawMesh {
    let n = n.max(1);
    let size = size.abs();
    let mut index: HashMap<[usize; 3], u32> = HashMap::new();
    let mut vertices = Vec::with_capacity(6 * n * n + 2);
    let mut vertex = |l: [usize; 3]| -> u32 {
        *index.entry(l).or_insert_with(|| {
            let t = |i: usize| i as f64 / n as f64;
            vertices.push(Point3::new(
                size.x * (t(l[0]) - 0.5),
                size.y * (t(l[1]) - 0.5),
                size.z * t(l[2]),
            ));
            (vertices.len() - 1) as u32
        })
    };
    let mut triangles = Vec::with_capacity(12 * n * n);
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for side in [0, n] {
            for u in 0..n {
                for v in 0..n {
                    let mut lattice = |du: usize, dv: usize| {
                        let mut l = [0; 3];
                        l[a] = side;
                        l[b] = u + du;
                        l[c] = v + dv;
                        vertex(l)
                    };
                    let (p00, p10, p11, p01) =
                        (lattice(0, 0), lattice(1, 0), lattice(1, 1), lattice(0, 1));
                    // e_b x e_c = e_a: counter-clockwise seen from +a on the far side.
                    if side == n {
                        triangles.push([p00, p10, p11]);
                        triangles.push([p00, p11, p01]);
                    } else {
                        triangles.push([p00, p11, p10]);
                        triangles.push([p00, p01, p11]);
                    }
                }
            }
        }
    }
    RawMesh {
        vertices,
        triangles,
    }
}

/// A capped cylinder of `radius` and `height` (metres) standing on `z = 0`, approximated by
/// a regular `segments`-gon prism (vertices on the circle): `2 * segments + 2` vertices and
/// `4 * segments` triangles. `segments` is raised to at least 3.
pub fn cylinder(radius: f64, height: f64, segments: usize) -> RawMesh {
    cylinder_subdivided(radius, height, segments, 1, 1)
}

/// The cylinder of [`cylinder`] with the side split into `stacks` bands along z and each cap
/// into `rings` concentric rings, so that vertices are spread over the whole surface.
/// The volume and area are those of the `segments`-gon prism whatever `stacks` and `rings`.
/// `segments` is raised to at least 3, `stacks` and `rings` to at least 1.
pub fn cylinder_subdivided(
    radius: f64,
    height: f64,
    segments: usize,
    stacks: usize,
    rings: usize,
) -> RawMesh {
    let (stacks, rings) = (stacks.max(1), rings.max(1));
    let (r, h) = (radius.abs(), height.abs());
    let mut profile = vec![(0.0, 0.0)];
    profile.extend((1..=rings).map(|i| (r * (i as f64 / rings as f64), 0.0)));
    profile.extend((1..=stacks).map(|k| (r, h * (k as f64 / stacks as f64))));
    profile.extend((1..rings).rev().map(|i| (r * (i as f64 / rings as f64), h)));
    profile.push((0.0, h));
    build_open(&profile, segments.max(3))
}

/// A UV (latitude-longitude) sphere of `radius` metres resting on `z = 0` (centre at
/// `z = radius`) with poles on the z axis, `rings` latitude bands and `segments` longitude
/// divisions: `2 + (rings - 1) * segments` vertices, `2 * (rings - 1) * segments` triangles.
/// `rings` is raised to at least 2 and `segments` to at least 3.
pub fn uv_sphere(radius: f64, rings: usize, segments: usize) -> RawMesh {
    let rings = rings.max(2);
    let r = radius.abs();
    let mut profile = vec![(0.0, 0.0)];
    profile.extend((1..rings).map(|k| {
        let (s, c) = (PI * k as f64 / rings as f64).sin_cos();
        (r * s, r * (1.0 - c))
    }));
    profile.push((0.0, 2.0 * r));
    build_open(&profile, segments.max(3))
}

/// An icosphere of `radius` metres resting on `z = 0` (centre at `z = radius`): an
/// icosahedron with vertices at both poles of the z axis, each triangle split into four
/// `subdivisions` times and projected onto the sphere. It has `20 * 4^subdivisions`
/// triangles and `10 * 4^subdivisions + 2` vertices (memory grows as `4^subdivisions`;
/// 7 or fewer is sensible), with more uniform triangles than [`uv_sphere`].
pub fn icosphere(radius: f64, subdivisions: u32) -> RawMesh {
    let r = radius.abs();
    let (zr, rr) = (1.0 / 5f64.sqrt(), 2.0 / 5f64.sqrt());
    let mut dirs = vec![Vector3::new(0.0, 0.0, 1.0)];
    for (z, offset) in [(zr, 0.0), (-zr, 0.5)] {
        dirs.extend((0..5).map(|k| {
            let (s, c) = (TAU * (k as f64 + offset) / 5.0).sin_cos();
            Vector3::new(rr * c, rr * s, z)
        }));
    }
    dirs.push(Vector3::new(0.0, 0.0, -1.0));
    let (up, lo) = (|k: usize| 1 + k % 5, |k: usize| 6 + k % 5);
    let mut tris: Vec<[usize; 3]> = Vec::with_capacity(20);
    for k in 0..5 {
        tris.push([0, up(k), up(k + 1)]);
        tris.push([up(k), lo(k), up(k + 1)]);
        tris.push([up(k + 1), lo(k), lo(k + 1)]);
        tris.push([11, lo(k + 1), lo(k)]);
    }
    // Make every face of the convex, origin-centred icosahedron point away from the origin.
    for t in &mut tris {
        let (a, b, c) = (dirs[t[0]], dirs[t[1]], dirs[t[2]]);
        if (b - a).cross(&(c - a)).dot(&(a + b + c)) < 0.0 {
            t.swap(1, 2);
        }
    }
    for _ in 0..subdivisions {
        let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
        let mut midpoint = |i: usize, j: usize, dirs: &mut Vec<Vector3<f64>>| {
            *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                dirs.push((dirs[i] + dirs[j]).normalize());
                dirs.len() - 1
            })
        };
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let ab = midpoint(a, b, &mut dirs);
            let bc = midpoint(b, c, &mut dirs);
            let ca = midpoint(c, a, &mut dirs);
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        tris = next;
    }
    RawMesh {
        vertices: dirs
            .iter()
            .map(|d| Point3::new(r * d.x, r * d.y, r + r * d.z))
            .collect(),
        triangles: tris
            .iter()
            .map(|t| [t[0] as u32, t[1] as u32, t[2] as u32])
            .collect(),
    }
}

/// A torus about the z axis with tube centre-line radius `major_radius` and tube radius
/// `minor_radius` (metres), resting on `z = 0` (tube centre at `z = minor_radius`), with
/// `major_segments` divisions around the axis and `minor_segments` around the tube
/// (genus 1, `major * minor` vertices, twice as many triangles). Fails unless
/// `0 < minor_radius < major_radius`, both finite, and both counts are at least 3.
pub fn torus(
    major_radius: f64,
    minor_radius: f64,
    major_segments: usize,
    minor_segments: usize,
) -> Result<RawMesh, ShapeError> {
    if minor_radius.is_nan() || minor_radius <= 0.0 {
        return Err(ShapeError::ZeroArea);
    }
    if minor_segments < 3 {
        return Err(ShapeError::TooFewPoints {
            got: minor_segments,
            min: 3,
        });
    }
    let profile: Vec<(f64, f64)> = (0..minor_segments)
        .map(|k| {
            let phi = -0.5 * PI + TAU * k as f64 / minor_segments as f64;
            let (s, c) = phi.sin_cos();
            (
                major_radius + minor_radius * c,
                minor_radius + minor_radius * s,
            )
        })
        .collect();
    revolve_closed_profile(&profile, major_segments)
}
