//! Independent checks of `graspd_core::shapes`: topology, orientation, volumes, areas, bounds,
//! the nozzle's bore and profile validation. All geometry is recomputed here from the
//! raw vertex/triangle lists.

use std::collections::{HashMap, HashSet};
use std::f64::consts::{PI, TAU};

use graspd_core::mesh::RawMesh;
use graspd_core::shapes::*;
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

// ---------- independent mesh measurements ----------

fn tri(m: &RawMesh, t: [u32; 3]) -> [Point3<f64>; 3] {
    t.map(|i| m.vertices[i as usize])
}

/// Panics unless the mesh is closed, watertight, consistently wound, welded and
/// manifold. Returns (V, E, F).
fn check_closed(m: &RawMesh) -> (usize, usize, usize) {
    let nv = m.vertices.len();
    assert!(nv >= 4 && m.triangles.len() >= 4, "too small");
    let mut directed = HashSet::new();
    let mut undirected: HashMap<(u32, u32), usize> = HashMap::new();
    let mut used = vec![false; nv];
    for &t in &m.triangles {
        assert!(
            t.iter().all(|&i| (i as usize) < nv),
            "index out of range {t:?}"
        );
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "degenerate {t:?}"
        );
        let [a, b, c] = tri(m, t);
        assert!(
            (b - a).cross(&(c - a)).norm() > 0.0,
            "zero-area triangle {t:?}"
        );
        for k in 0..3 {
            let (i, j) = (t[k], t[(k + 1) % 3]);
            used[i as usize] = true;
            assert!(directed.insert((i, j)), "directed edge {i}->{j} used twice");
            *undirected.entry((i.min(j), i.max(j))).or_default() += 1;
        }
    }
    for (&(i, j), &n) in &undirected {
        assert_eq!(n, 2, "edge {i}-{j} used by {n} triangles");
        assert!(
            directed.contains(&(j, i)),
            "edge {i}-{j} not traversed both ways"
        );
    }
    assert!(used.iter().all(|&u| u), "unreferenced vertex");
    // Welded: no two vertices share a position.
    let mut keys: Vec<[u64; 3]> = m
        .vertices
        .iter()
        .map(|p| [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits()))
        .collect();
    keys.sort_unstable();
    assert!(
        keys.windows(2).all(|w| w[0] != w[1]),
        "duplicate vertex position"
    );
    // Manifold vertices: the triangles around each vertex form a single fan cycle.
    let mut fans: Vec<HashMap<u32, u32>> = vec![HashMap::new(); nv];
    for &t in &m.triangles {
        for k in 0..3 {
            fans[t[k] as usize].insert(t[(k + 1) % 3], t[(k + 2) % 3]);
        }
    }
    for (v, fan) in fans.iter().enumerate() {
        let start = *fan.keys().next().unwrap();
        let (mut cur, mut len) = (start, 0);
        loop {
            cur = fan[&cur];
            len += 1;
            if cur == start {
                break;
            }
            assert!(len <= fan.len(), "vertex {v} fan does not close");
        }
        assert_eq!(len, fan.len(), "vertex {v} is pinched (several fans)");
    }
    (nv, undirected.len(), m.triangles.len())
}

fn euler(m: &RawMesh) -> i64 {
    let (v, e, f) = check_closed(m);
    v as i64 - e as i64 + f as i64
}

/// Signed volume by the divergence theorem (positive for outward winding).
fn volume(m: &RawMesh) -> f64 {
    m.triangles
        .iter()
        .map(|&t| {
            let [a, b, c] = tri(m, t);
            a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
        })
        .sum()
}

fn area(m: &RawMesh) -> f64 {
    m.triangles
        .iter()
        .map(|&t| {
            let [a, b, c] = tri(m, t);
            0.5 * (b - a).cross(&(c - a)).norm()
        })
        .sum()
}

fn bbox(m: &RawMesh) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in &m.vertices {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    (lo, hi)
}

/// Möller–Trumbore: ray parameter of the hit with triangle `[a, b, c]`, if any.
fn ray_triangle(o: Point3<f64>, d: Vector3<f64>, [a, b, c]: [Point3<f64>; 3]) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-18 {
        return None;
    }
    let s = o - a;
    let u = s.dot(&p) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(&e1);
    let v = d.dot(&q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(&q) / det;
    (t > 0.0).then_some(t)
}

/// Number of triangles hit by the upward vertical ray from `(x, y, -1)`.
fn vertical_hits(m: &RawMesh, x: f64, y: f64) -> usize {
    let (o, d) = (Point3::new(x, y, -1.0), Vector3::z());
    m.triangles
        .iter()
        .filter(|&&t| ray_triangle(o, d, tri(m, t)).is_some())
        .count()
}

/// Exact volume of revolving a closed (r, z) polygon about z (the closing edge is included;
/// for open axis-to-axis profiles it lies on the axis and contributes nothing).
fn revolved_volume(p: &[(f64, f64)]) -> f64 {
    let n = p.len();
    let v: f64 = (0..n)
        .map(|i| {
            let ((r0, z0), (r1, z1)) = (p[i], p[(i + 1) % n]);
            PI / 3.0 * (r0 * r0 + r0 * r1 + r1 * r1) * (z1 - z0)
        })
        .sum();
    v.abs()
}

/// Ratio of a regular inscribed `s`-gon's area to its circle's.
fn polygon_factor(s: usize) -> f64 {
    s as f64 * (TAU / s as f64).sin() / TAU
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------- primitives ----------

#[test]
fn box_is_exact() {
    let size = Vector3::new(0.05, 0.04, 0.06);
    for n in 1..=5 {
        let m = if n == 1 {
            box_mesh(size)
        } else {
            box_mesh_subdivided(size, n)
        };
        assert_eq!(m.vertices.len(), 6 * n * n + 2);
        assert_eq!(m.triangles.len(), 12 * n * n);
        assert_eq!(euler(&m), 2);
        assert!(rel(volume(&m), 0.05 * 0.04 * 0.06) < 1e-12);
        let a = 2.0 * (0.05 * 0.04 + 0.04 * 0.06 + 0.05 * 0.06);
        assert!(rel(area(&m), a) < 1e-12);
        let (lo, hi) = bbox(&m);
        assert_eq!(lo, Vector3::new(-0.025, -0.02, 0.0));
        assert_eq!(hi, Vector3::new(0.025, 0.02, 0.06));
    }
    assert_eq!(box_mesh_subdivided(size, 0), box_mesh(size));
}

#[test]
fn cylinder_matches_polygon_prism() {
    let (r, h) = (0.025, 0.07);
    for s in [3, 4, 8, 48, 200] {
        let prism_v = 0.5 * s as f64 * r * r * (TAU / s as f64).sin() * h;
        let prism_a = 2.0 * prism_v / h + s as f64 * 2.0 * r * (PI / s as f64).sin() * h;
        for m in [cylinder(r, h, s), cylinder_subdivided(r, h, s, 5, 3)] {
            assert_eq!(euler(&m), 2);
            assert!(rel(volume(&m), prism_v) < 1e-12, "s={s}");
            assert!(rel(area(&m), prism_a) < 1e-12, "s={s}");
            // Polygonal error against the true cylinder.
            let err = rel(volume(&m), PI * r * r * h);
            assert!(err <= 1.0 - polygon_factor(s) + 1e-12);
            let (lo, hi) = bbox(&m);
            assert_eq!((lo.z, hi.z), (0.0, h));
            assert!((hi.x - r).abs() < 1e-15 && hi.y <= r);
        }
        let m = cylinder(r, h, s);
        assert_eq!((m.vertices.len(), m.triangles.len()), (2 * s + 2, 4 * s));
    }
    assert_eq!(cylinder(r, h, 1).triangles.len(), 12);
}

#[test]
fn spheres_converge() {
    let r: f64 = 0.03;
    let exact = 4.0 / 3.0 * PI * r.powi(3);
    let check_sphere = |m: &RawMesh| {
        assert_eq!(euler(m), 2);
        for p in &m.vertices {
            assert!(((p - Point3::new(0.0, 0.0, r)).norm() - r).abs() < 1e-15);
        }
        let (lo, hi) = bbox(m);
        assert_eq!(lo.z, 0.0);
        assert!((hi.z - 2.0 * r).abs() < 1e-15);
        let v = volume(m);
        assert!(v > 0.0 && v < exact, "inscribed polyhedron");
        rel(v, exact)
    };
    let mut last = 1.0;
    for n in 0..=4 {
        let m = icosphere(r, n);
        assert_eq!(m.triangles.len(), 20 * 4usize.pow(n));
        assert_eq!(m.vertices.len(), 10 * 4usize.pow(n) + 2);
        let err = check_sphere(&m);
        assert!(err < last, "icosphere error must decrease");
        last = err;
    }
    assert!(last < 0.005, "icosphere(4) volume error {last}");
    let mut last = 1.0;
    for k in [4, 8, 16, 32, 64] {
        let m = uv_sphere(r, k, 2 * k);
        assert_eq!(m.triangles.len(), 2 * (k - 1) * 2 * k);
        let err = check_sphere(&m);
        assert!(err < last, "uv sphere error must decrease");
        last = err;
    }
    assert!(last < 0.005, "uv_sphere(64) volume error {last}");
}

#[test]
fn torus_is_genus_one() {
    let (big, small) = (0.03, 0.01);
    let m = torus(big, small, 64, 32).unwrap();
    assert_eq!(euler(&m), 0);
    let exact = 2.0 * PI * PI * big * small * small;
    assert!(volume(&m) > 0.0 && rel(volume(&m), exact) < 0.01);
    assert_eq!(bbox(&m).0.z, 0.0);
    assert_eq!(vertical_hits(&m, 0.0005, 0.0003), 0);
    assert_eq!(vertical_hits(&m, 0.0301, 0.0003), 2);
    assert!(torus(0.01, 0.01, 16, 8).is_err());
    assert!(torus(0.01, 0.02, 16, 8).is_err());
    assert!(torus(0.03, 0.0, 16, 8).is_err());
    assert!(torus(0.03, f64::NAN, 16, 8).is_err());
    assert!(torus(0.03, 0.01, 2, 8).is_err());
    assert!(torus(0.03, 0.01, 16, 2).is_err());
}

// ---------- revolution ----------

#[test]
fn revolve_volume_is_polygon_scaled_pappus() {
    let vase = [
        (0.0, 0.0),
        (0.02, 0.0),
        (0.015, 0.02),
        (0.025, 0.05),
        (0.01, 0.06),
        (0.0, 0.06),
    ];
    for s in [3, 7, 48] {
        let m = solid_of_revolution(&vase, s).unwrap();
        assert_eq!(euler(&m), 2);
        assert_eq!(m.triangles.len(), 2 * (vase.len() - 2) * s);
        let want = polygon_factor(s) * revolved_volume(&vase);
        assert!(rel(volume(&m), want) < 1e-12);
        // Reversed direction gives the same outward solid.
        let mut rev = vase.to_vec();
        rev.reverse();
        let r = solid_of_revolution(&rev, s).unwrap();
        assert_eq!(euler(&r), 2);
        assert!(rel(volume(&r), want) < 1e-12);
    }
    // Ends off the axis get flat caps: two points make a cylinder.
    let m = solid_of_revolution(&[(0.02, 0.0), (0.02, 0.03)], 16).unwrap();
    assert_eq!(euler(&m), 2);
    assert!(rel(volume(&m), polygon_factor(16) * PI * 0.0004 * 0.03) < 1e-12);
}

#[test]
fn tube_volume_is_exact() {
    let (ri, ro, h) = (0.006, 0.02, 0.05);
    let ring = [(ri, 0.0), (ro, 0.0), (ro, h), (ri, h)];
    for s in [3, 12, 48] {
        let m = revolve_closed_profile(&ring, s).unwrap();
        assert_eq!(euler(&m), 0);
        let want = 0.5 * s as f64 * (TAU / s as f64).sin() * (ro * ro - ri * ri) * h;
        assert!(rel(volume(&m), want) < 1e-12);
        // Clockwise and explicitly closed inputs are accepted too.
        let mut cw = ring.to_vec();
        cw.reverse();
        cw.push(cw[0]);
        let m = revolve_closed_profile(&cw, s).unwrap();
        assert_eq!(m.triangles.len(), 2 * 4 * s);
        assert!(rel(volume(&m), want) < 1e-12);
    }
}

#[test]
fn bad_profiles_are_rejected() {
    let ok = [(0.0, 0.0), (0.02, 0.0), (0.02, 0.03), (0.0, 0.03)];
    assert!(solid_of_revolution(&ok, 3).is_ok());
    let open_cases: Vec<(Vec<(f64, f64)>, usize)> = vec![
        (ok.to_vec(), 2),
        (ok.to_vec(), 0),
        (vec![], 16),
        (vec![(0.0, 0.0)], 16),
        (vec![(0.0, 0.0), (0.0, 0.03)], 16),
        (vec![(0.02, 0.0)], 16),
        (vec![(0.0, 0.0), (f64::NAN, 0.01), (0.0, 0.03)], 16),
        (vec![(0.0, 0.0), (0.02, f64::INFINITY), (0.0, 0.03)], 16),
        (vec![(0.0, 0.0), (-0.02, 0.01), (0.0, 0.03)], 16),
        // Interior point on the axis (pinched surface).
        (
            vec![
                (0.0, 0.0),
                (0.02, 0.01),
                (0.0, 0.02),
                (0.02, 0.03),
                (0.0, 0.04),
            ],
            16,
        ),
        // Duplicate consecutive points.
        (vec![(0.0, 0.0), (0.02, 0.0), (0.02, 0.0), (0.0, 0.03)], 16),
        // Both ends at the same axis point.
        (
            vec![(0.0, 0.0), (0.02, 0.01), (0.02, -0.01), (0.0, 0.0)],
            16,
        ),
        // Self-intersecting (bow tie).
        (vec![(0.0, 0.0), (0.02, 0.03), (0.02, 0.0), (0.0, 0.03)], 16),
        // Folding back on itself.
        (vec![(0.0, 0.0), (0.02, 0.0), (0.01, 0.0), (0.0, 0.03)], 16),
        // Collinear: no area.
        (vec![(0.0, 0.0), (0.0, 0.03)], 16),
    ];
    for (p, s) in &open_cases {
        assert!(
            solid_of_revolution(p, *s).is_err(),
            "accepted {p:?} with {s} segments"
        );
    }
    assert!(matches!(
        solid_of_revolution(&ok, 2),
        Err(ShapeError::TooFewSegments { got: 2, min: 3 })
    ));
    assert!(matches!(
        solid_of_revolution(&[(0.0, 0.0), (-1.0, 0.5), (0.0, 1.0)], 8),
        Err(ShapeError::NegativeRadius { index: 1, .. })
    ));
    assert!(matches!(
        solid_of_revolution(&open_cases[9].0, 8),
        Err(ShapeError::OnAxis { index: 2 })
    ));
    assert!(matches!(
        solid_of_revolution(&open_cases[12].0, 8),
        Err(ShapeError::SelfIntersecting { .. })
    ));
    let ring = [(0.01, 0.0), (0.02, 0.0), (0.02, 0.01), (0.01, 0.01)];
    assert!(revolve_closed_profile(&ring, 3).is_ok());
    let closed_cases: Vec<(Vec<(f64, f64)>, usize)> = vec![
        (ring.to_vec(), 2),
        (vec![(0.01, 0.0), (0.02, 0.0)], 16),
        (vec![(0.0, 0.0), (0.02, 0.0), (0.02, 0.01)], 16),
        (vec![(0.01, 0.0), (0.02, 0.0), (-0.02, 0.01)], 16),
        (vec![(0.01, 0.0), (0.02, f64::NAN), (0.02, 0.01)], 16),
        (
            vec![(0.01, 0.0), (0.02, 0.01), (0.02, 0.0), (0.01, 0.01)],
            16,
        ),
        (vec![(0.01, 0.0), (0.02, 0.0), (0.03, 0.0)], 16),
        (
            vec![(0.01, 0.0), (0.02, 0.0), (0.02, 0.0), (0.02, 0.01)],
            16,
        ),
    ];
    for (p, s) in &closed_cases {
        assert!(
            revolve_closed_profile(p, *s).is_err(),
            "accepted {p:?} with {s} segments"
        );
    }
    // Errors display without panicking.
    let e = revolve_closed_profile(&closed_cases[5].0, 16).unwrap_err();
    assert!(!e.to_string().is_empty());
}

// ---------- samples ----------

#[test]
fn pawn_shape() {
    let m = pawn();
    assert_eq!(euler(&m), 2);
    let v = volume(&m);
    assert!(rel(v, polygon_factor(48) * revolved_volume(&pawn_profile())) < 1e-12);
    let (lo, hi) = bbox(&m);
    assert_eq!(lo.z, 0.0);
    let k = graspd_core::shapes::PAWN_SCALE;
    assert!((hi.z - 0.06 * k).abs() < 1e-12);
    assert!(
        (hi.x - 0.0175 * k).abs() < 1e-12,
        "base diameter 3.5 cm x scale"
    );
    let head = m
        .vertices
        .iter()
        .filter(|p| p.z > 0.04 * k)
        .map(|p| p.x.hypot(p.y))
        .fold(0.0, f64::max);
    assert!(
        (head - 0.0125 * k).abs() < 2e-4 * k,
        "head diameter 2.5 cm, got {}",
        2.0 * head
    );
    let waist = m
        .vertices
        .iter()
        .filter(|p| p.z > 0.01 * k && p.z < 0.027 * k)
        .map(|p| p.x.hypot(p.y))
        .fold(f64::INFINITY, f64::min);
    assert!(waist < 0.009 * k, "waist narrower than base and head");
    assert_eq!(vertical_hits(&m, 0.0011, 0.0007), 2);
}

#[test]
fn nozzle_has_a_bore() {
    let m = nozzle();
    assert_eq!(euler(&m), 0, "genus 1");
    let v = volume(&m);
    assert!(v > 0.0, "outward");
    assert!(rel(v, polygon_factor(48) * revolved_volume(&nozzle_profile())) < 1e-12);
    let (lo, hi) = bbox(&m);
    assert_eq!(lo.z, 0.0);
    assert!((hi.z - 0.06).abs() < 1e-12);
    assert!((hi.x - 0.025).abs() < 1e-12);
    let radii: Vec<f64> = m.vertices.iter().map(|p| p.x.hypot(p.y)).collect();
    let bore = radii.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((bore - 0.006).abs() < 1e-12, "bore radius {bore}");
    let top_outer = m
        .vertices
        .iter()
        .zip(&radii)
        .filter(|(p, _)| p.z > 0.05)
        .map(|(_, &r)| r)
        .fold(0.0, f64::max);
    assert!((top_outer - 0.015).abs() < 1e-12);
    // The axis line passes through the hole; lines through the wall cross it twice.
    assert_eq!(vertical_hits(&m, 0.0, 0.0), 0);
    assert_eq!(vertical_hits(&m, 0.003, 0.0011), 0);
    assert_eq!(vertical_hits(&m, 0.0101, 0.0007), 2);
    assert_eq!(vertical_hits(&m, 0.0223, 0.0007), 2);
    assert_eq!(vertical_hits(&m, 0.0301, 0.0007), 0);
    // Bore faces point into the hole: the face nearest the axis at mid height faces it.
    let mid = m
        .triangles
        .iter()
        .map(|&t| tri(&m, t))
        .filter(|[a, b, c]| (a.z + b.z + c.z) / 3.0 > 0.02 && (a.z + b.z + c.z) / 3.0 < 0.04)
        .min_by(|x, y| {
            let r = |t: &[Point3<f64>; 3]| (t[0].coords + t[1].coords + t[2].coords).xy().norm();
            r(x).total_cmp(&r(y))
        })
        .unwrap();
    let n = (mid[1] - mid[0]).cross(&(mid[2] - mid[0]));
    let c = (mid[0].coords + mid[1].coords + mid[2].coords) / 3.0;
    assert!(
        n.xy().dot(&c.xy()) < 0.0,
        "bore normal points towards the axis"
    );
}

#[test]
fn sample_set() {
    let samples = sample_objects();
    let names: Vec<_> = samples.iter().map(|s| s.name).collect();
    assert_eq!(names, ["box", "cylinder", "sphere", "pawn", "nozzle"]);
    for s in &samples {
        let m = &s.mesh;
        let chi = euler(m);
        assert_eq!(chi, if s.name == "nozzle" { 0 } else { 2 }, "{}", s.name);
        let v = volume(m);
        assert!(v > 0.0, "{} outward", s.name);
        let (lo, hi) = bbox(m);
        assert_eq!(lo.z, 0.0, "{} rests on z = 0", s.name);
        let ext = hi - lo;
        for k in 0..3 {
            assert!((0.03..=0.08).contains(&ext[k]), "{} extent {ext:?}", s.name);
        }
        assert!(
            (lo.x + hi.x).abs() < 1e-9 && (lo.y + hi.y).abs() < 1e-9,
            "{} centred",
            s.name
        );
        let min_tri = m
            .triangles
            .iter()
            .map(|&t| {
                let [a, b, c] = tri(m, t);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(min_tri > 1e-8, "{} has a sliver of {min_tri} m²", s.name);
        println!(
            "{:8} V={:5} F={:5} volume={:.4e} m³ area={:.4e} m² extent={:.4}x{:.4}x{:.4} m",
            s.name,
            m.vertices.len(),
            m.triangles.len(),
            v,
            area(m),
            ext.x,
            ext.y,
            ext.z
        );
    }
    let v = |i: usize| volume(&samples[i].mesh);
    assert!(rel(v(0), 0.05 * 0.04 * 0.06) < 1e-12);
    assert!(rel(v(1), polygon_factor(48) * PI * 0.025 * 0.025 * 0.07) < 1e-12);
    assert!(rel(v(2), 4.0 / 3.0 * PI * 0.03f64.powi(3)) < 0.02);
}

// ---------- properties ----------

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Profiles with strictly increasing z are always valid and give closed outward solids
    /// with the polygon-scaled Pappus volume.
    #[test]
    fn monotone_profiles_revolve(
        radii in prop::collection::vec(0.001f64..0.05, 1..12),
        steps in prop::collection::vec(0.001f64..0.02, 12),
        segments in 3usize..40,
    ) {
        let mut p = vec![(0.0, 0.0)];
        let mut z = 0.0;
        for (k, &r) in radii.iter().enumerate() {
            z += steps[k];
            p.push((r, z));
        }
        p.push((0.0, z + steps[11]));
        let m = solid_of_revolution(&p, segments).unwrap();
        prop_assert_eq!(euler(&m), 2);
        prop_assert!(rel(volume(&m), polygon_factor(segments) * revolved_volume(&p)) < 1e-9);
    }

    /// Arbitrary input never panics; whatever is accepted is a closed outward solid.
    #[test]
    fn arbitrary_profiles_never_panic(
        pts in prop::collection::vec((-0.01f64..0.05, -0.05f64..0.05), 0..8),
        axis_ends in any::<bool>(),
        segments in 0usize..12,
    ) {
        let mut open = pts.clone();
        if axis_ends && !open.is_empty() {
            open[0].0 = 0.0;
            let last = open.len() - 1;
            open[last].0 = 0.0;
        }
        if let Ok(m) = solid_of_revolution(&open, segments) {
            prop_assert_eq!(euler(&m), 2);
            prop_assert!(volume(&m) > 0.0);
        }
        if let Ok(m) = revolve_closed_profile(&pts, segments) {
            prop_assert_eq!(euler(&m), 0);
            prop_assert!(volume(&m) > 0.0);
        }
    }
}
