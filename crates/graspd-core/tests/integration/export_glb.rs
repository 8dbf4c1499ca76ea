//! Round-trip tests of `graspd_core::export::write_glb` through the `gltf` crate.

use std::collections::{HashMap, HashSet};
use std::io::ErrorKind;

use crate::common::read_glb;
use graspd_core::export::{write_glb, SceneBox, SceneGroup, SceneMesh, ScenePoint};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

const GREY: [f32; 4] = [0.7, 0.7, 0.7, 1.0];
const BLUE: [f32; 4] = [0.1, 0.3, 0.9, 1.0];
const GREEN: [f32; 4] = [0.1, 0.8, 0.2, 0.5];
const RED: [f32; 4] = [0.9, 0.1, 0.1, 1.0];

/// A 4 cm x 6 cm x 8 cm box, off the origin, as 8 vertices and 12 outward triangles.
fn cuboid() -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let (lo, hi) = (
        Vector3::new(0.01, -0.03, 0.0),
        Vector3::new(0.05, 0.03, 0.08),
    );
    let v = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, t)
}

fn pose(t: [f64; 3], axis: Vector3<f64>, angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_scaled_axis(axis.normalize() * angle),
    )
}

/// Group `k` (1-based): a gripper with two fingers and a palm, and two contact points.
fn grasp(k: usize, finger: [f32; 4]) -> SceneGroup {
    let gp = pose(
        [0.03, 0.0, 0.04 + 0.01 * k as f64],
        Vector3::new(1.0, 2.0, 0.5 * k as f64),
        0.4 * k as f64,
    );
    let width = 0.05;
    let finger_box = |s: f64, name: &str| SceneBox {
        name: format!("grasp {k} {name}"),
        pose: pose([0.0, s * width / 2.0, -0.02], Vector3::z(), 0.0),
        half_extents: Vector3::new(0.005, 0.004, 0.02),
        color: finger,
    };
    let contacts = [-1.0, 1.0].map(|s| gp * Point3::new(0.0, s * 0.03, 0.0));
    SceneGroup {
        name: format!("grasp {k}"),
        pose: Some(gp),
        boxes: vec![
            finger_box(1.0, "finger left"),
            finger_box(-1.0, "finger right"),
            SceneBox {
                name: format!("grasp {k} palm"),
                pose: pose([0.0, 0.0, 0.005], Vector3::x(), 0.3),
                half_extents: Vector3::new(0.01, 0.03, 0.005),
                color: GREY,
            },
        ],
        points: contacts
            .iter()
            .enumerate()
            .map(|(i, &p)| ScenePoint {
                name: format!("grasp {k} contact {}", i + 1),
                position: p,
                radius: 0.002,
                color: GREEN,
            })
            .collect(),
    }
}

fn scene() -> (Vec<Point3<f64>>, Vec<[u32; 3]>, Vec<SceneGroup>) {
    let (v, t) = cuboid();
    (v, t, vec![grasp(1, BLUE), grasp(2, RED)])
}

fn glb(object: &SceneMesh, groups: &[SceneGroup]) -> Vec<u8> {
    let mut out = Vec::new();
    write_glb(object, groups, &mut out).expect("write_glb");
    out
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// Local transform of a node as an isometry (f64) plus its scale.
fn local(node: &gltf::Node) -> (Isometry3<f64>, [f32; 3]) {
    let (t, r, s) = node.transform().decomposed();
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        r[3] as f64,
        r[0] as f64,
        r[1] as f64,
        r[2] as f64,
    ));
    (
        Isometry3::from_parts(Translation3::new(t[0] as f64, t[1] as f64, t[2] as f64), q),
        s,
    )
}

fn assert_pose_eq(got: &Isometry3<f64>, want: &Isometry3<f64>, what: &str) {
    let dt = (got.translation.vector - want.translation.vector).norm();
    assert!(dt < 1e-6, "{what}: translation off by {dt}");
    let da = got.rotation.angle_to(&want.rotation);
    assert!(da < 1e-6, "{what}: rotation off by {da} rad");
}

#[test]
fn container_is_well_formed() {
    let (v, t, groups) = scene();
    let object = SceneMesh {
        name: "cuboid",
        vertices: &v,
        triangles: &t,
        color: GREY,
    };
    let b = glb(&object, &groups);
    assert_eq!(&b[0..4], b"glTF");
    assert_eq!(u32_at(&b, 4), 2);
    assert_eq!(u32_at(&b, 8) as usize, b.len());
    let json_len = u32_at(&b, 12) as usize;
    assert_eq!(&b[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let json = std::str::from_utf8(&b[20..20 + json_len]).unwrap();
    let parsed: serde_json::Value = serde_json::from_str(json.trim_end_matches(' ')).unwrap();
    assert_eq!(parsed["asset"]["version"], "2.0");
    assert_eq!(parsed["asset"]["generator"], "graspd");
    let bin_at = 20 + json_len;
    assert_eq!(bin_at % 4, 0);
    let bin_len = u32_at(&b, bin_at) as usize;
    assert_eq!(&b[bin_at + 4..bin_at + 8], b"BIN\0");
    assert_eq!(bin_len % 4, 0);
    assert_eq!(bin_at + 8 + bin_len, b.len());
    assert!(parsed["buffers"][0]["byteLength"].as_u64().unwrap() as usize <= bin_len);
    // Every buffer view starts 4-byte aligned.
    for view in parsed["bufferViews"].as_array().unwrap() {
        assert_eq!(view["byteOffset"].as_u64().unwrap() % 4, 0);
    }
}

#[test]
fn scene_round_trips_through_gltf() {
    let (v, t, groups) = scene();
    let object = SceneMesh {
        name: "cuboid",
        vertices: &v,
        triangles: &t,
        color: GREY,
    };
    let b = glb(&object, &groups);
    let gltf = gltf::Gltf::from_slice(&b).expect("valid glTF");
    let (doc, buffers) = read_glb(&b);
    assert_eq!(doc.nodes().count(), gltf.document.nodes().count());

    // Nodes: root, object, and per group 1 + 3 boxes + 2 points.
    assert_eq!(doc.nodes().count(), 2 + 2 * 6);
    let names: Vec<&str> = doc.nodes().map(|n| n.name().unwrap()).collect();
    let mut want = vec!["graspd", "cuboid"];
    for g in &groups {
        want.push(&g.name);
        want.extend(g.boxes.iter().map(|b| b.name.as_str()));
        want.extend(g.points.iter().map(|p| p.name.as_str()));
    }
    assert_eq!(
        names.iter().copied().collect::<HashSet<_>>(),
        want.iter().copied().collect::<HashSet<_>>()
    );
    assert_eq!(names.len(), want.len());

    let scene = doc.default_scene().unwrap();
    let roots: Vec<_> = scene.nodes().collect();
    assert_eq!(roots.len(), 1);
    let root = &roots[0];
    // Z-up -> Y-up: object +Z becomes +Y and +Y becomes -Z.
    let (root_pose, root_scale) = local(root);
    assert_eq!(root_scale, [1.0; 3]);
    assert!((root_pose * Vector3::z() - Vector3::y()).norm() < 1e-6);
    assert!((root_pose * Vector3::y() + Vector3::z()).norm() < 1e-6);
    assert_eq!(root_pose.translation.vector, Vector3::zeros());
    let children: Vec<_> = root.children().collect();
    assert_eq!(children.len(), 1 + groups.len());

    // Object mesh.
    let obj = &children[0];
    assert_eq!(obj.name(), Some("cuboid"));
    assert_eq!(local(obj).0, Isometry3::identity());
    let mesh = obj.mesh().unwrap();
    let prims: Vec<_> = mesh.primitives().collect();
    assert_eq!(prims.len(), 1);
    let prim = &prims[0];
    assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
    assert_eq!(prim.indices().unwrap().count(), t.len() * 3);
    let pos_acc = prim.get(&gltf::Semantic::Positions).unwrap();
    assert_eq!(pos_acc.count(), v.len());
    let reader = prim.reader(|buf| Some(&buffers[buf.index()]));
    let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    for (p, q) in pos.iter().zip(&v) {
        assert_eq!(*p, [q.x as f32, q.y as f32, q.z as f32]);
    }
    let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
    assert_eq!(idx, t.iter().flatten().copied().collect::<Vec<_>>());
    let color = prim.material().pbr_metallic_roughness().base_color_factor();
    assert_eq!(color, GREY);

    // Groups, boxes and points.
    let mut cube_positions = HashSet::new();
    for (g, node) in groups.iter().zip(&children[1..]) {
        assert_eq!(node.name(), Some(g.name.as_str()));
        assert!(node.mesh().is_none());
        let (gp, gs) = local(node);
        assert_eq!(gs, [1.0; 3]);
        assert_pose_eq(&gp, g.pose.as_ref().unwrap(), &g.name);
        let kids: Vec<_> = node.children().collect();
        assert_eq!(kids.len(), g.boxes.len() + g.points.len());
        for (b, kid) in g.boxes.iter().zip(&kids) {
            assert_eq!(kid.name(), Some(b.name.as_str()));
            let (bp, bs) = local(kid);
            assert_pose_eq(&bp, &b.pose, &b.name);
            assert_eq!(bs, [0, 1, 2].map(|k| (2.0 * b.half_extents[k]) as f32));
            let prim = kid.mesh().unwrap().primitives().next().unwrap();
            assert_eq!(kid.mesh().unwrap().primitives().count(), 1);
            let pos = prim.get(&gltf::Semantic::Positions).unwrap();
            assert_eq!(pos.count(), 24);
            assert_eq!(prim.get(&gltf::Semantic::Normals).unwrap().count(), 24);
            assert_eq!(prim.indices().unwrap().count(), 36);
            cube_positions.insert(pos.index());
            assert_eq!(
                prim.material().pbr_metallic_roughness().base_color_factor(),
                b.color
            );
        }
        for (p, kid) in g.points.iter().zip(&kids[g.boxes.len()..]) {
            assert_eq!(kid.name(), Some(p.name.as_str()));
            let (pp, ps) = local(kid);
            // The world position (under the group) is the given object-frame point.
            let world = gp * pp * Point3::origin();
            assert!((world - p.position).norm() < 1e-6, "{}", p.name);
            assert_eq!(ps, [p.radius as f32; 3]);
            let prim = kid.mesh().unwrap().primitives().next().unwrap();
            assert_eq!(prim.get(&gltf::Semantic::Positions).unwrap().count(), 42);
            assert_eq!(prim.get(&gltf::Semantic::Normals).unwrap().count(), 42);
            assert_eq!(prim.indices().unwrap().count(), 240);
            let mat = prim.material();
            assert_eq!(mat.pbr_metallic_roughness().base_color_factor(), p.color);
            assert_eq!(mat.alpha_mode(), gltf::material::AlphaMode::Blend);
        }
    }
    // All boxes share one unit-cube POSITION accessor.
    assert_eq!(cube_positions.len(), 1);

    // One material per distinct colour: GREY, BLUE, RED, GREEN.
    assert_eq!(doc.materials().count(), 4);

    // Every POSITION accessor's min/max are exactly the data's bounds.
    for mesh in doc.meshes() {
        for prim in mesh.primitives() {
            let acc = prim.get(&gltf::Semantic::Positions).unwrap();
            let reader = prim.reader(|buf| Some(&buffers[buf.index()]));
            let data: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
            let as_f32 = |v: gltf::json::Value| -> Vec<f32> {
                v.as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_f64().unwrap() as f32)
                    .collect()
            };
            let (lo, hi) = (as_f32(acc.min().unwrap()), as_f32(acc.max().unwrap()));
            for k in 0..3 {
                let dlo = data.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min);
                let dhi = data.iter().map(|p| p[k]).fold(f32::NEG_INFINITY, f32::max);
                assert_eq!((lo[k], hi[k]), (dlo, dhi), "mesh {:?}", mesh.name());
            }
            // Normals, where present, are unit length.
            if let Some(normals) = reader.read_normals() {
                for n in normals {
                    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                    assert!((l - 1.0).abs() < 1e-5);
                }
            }
        }
    }
}

#[test]
fn group_without_pose_has_identity_transform() {
    let (v, t) = cuboid();
    let object = SceneMesh {
        name: "cuboid",
        vertices: &v,
        triangles: &t,
        color: GREY,
    };
    let mut g = grasp(1, BLUE);
    g.pose = None;
    let b = glb(&object, std::slice::from_ref(&g));
    let (doc, _) = read_glb(&b);
    let node = doc.nodes().find(|n| n.name() == Some("grasp 1")).unwrap();
    assert_eq!(local(&node).0, Isometry3::identity());
    let point = doc
        .nodes()
        .find(|n| n.name() == Some("grasp 1 contact 1"))
        .unwrap();
    let world = local(&point).0 * Point3::origin();
    assert!((world - g.points[0].position).norm() < 1e-6);
}

#[test]
fn empty_scene_is_valid() {
    let object = SceneMesh {
        name: "nothing",
        vertices: &[],
        triangles: &[],
        color: GREY,
    };
    let b = glb(&object, &[]);
    assert_eq!(u32_at(&b, 8) as usize, b.len());
    assert_eq!(b.len(), 20 + u32_at(&b, 12) as usize); // no BIN chunk
    let gltf = gltf::Gltf::from_slice(&b).unwrap();
    assert_eq!(gltf.document.nodes().count(), 2);
    assert_eq!(gltf.document.meshes().count(), 0);
    read_glb(&b);
}

fn expect_invalid(object: &SceneMesh, groups: &[SceneGroup], needle: &str) {
    let mut out = Vec::new();
    let err = write_glb(object, groups, &mut out).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::InvalidInput);
    let msg = err.to_string();
    assert!(msg.contains(needle), "{msg:?} should mention {needle:?}");
    assert!(out.is_empty(), "nothing is written on error");
}

#[test]
fn invalid_input_is_rejected() {
    let (mut v, t, groups) = scene();
    let good = v.clone();
    v[3].y = f64::NAN;
    let object = |v: &'static [Point3<f64>], t: &'static [[u32; 3]]| SceneMesh {
        name: "cuboid",
        vertices: v,
        triangles: t,
        color: GREY,
    };
    let leak = |v: Vec<Point3<f64>>| -> &'static [Point3<f64>] { Vec::leak(v) };
    let tt: &'static [[u32; 3]] = Vec::leak(t.clone());
    expect_invalid(&object(leak(v.clone()), tt), &groups, "vertex 3");
    let mut big = good.clone();
    big[0].x = 1e300; // finite in f64, infinite in f32
    expect_invalid(&object(leak(big), tt), &groups, "vertex 0");

    let ok = object(leak(good), tt);
    let mut bad_tri = t.clone();
    bad_tri[5][1] = 8;
    expect_invalid(
        &object(ok.vertices, Vec::leak(bad_tri)),
        &groups,
        "triangle 5 uses vertex 8",
    );
    expect_invalid(
        &SceneMesh {
            color: [0.0, 0.0, f32::NAN, 1.0],
            ..ok
        },
        &groups,
        "colour",
    );

    let mut g = groups.clone();
    g[1].boxes[2].half_extents.z = f64::INFINITY;
    expect_invalid(&ok, &g, "grasp 2 palm");
    let mut g = groups.clone();
    g[0].boxes[0].half_extents.x = -0.01;
    expect_invalid(&ok, &g, "half_extents");
    let mut g = groups.clone();
    g[0].boxes[1].pose.translation.vector.x = f64::NAN;
    expect_invalid(&ok, &g, "grasp 1 finger right");
    let mut g = groups.clone();
    g[0].pose.as_mut().unwrap().translation.vector.z = f64::NEG_INFINITY;
    expect_invalid(&ok, &g, "group 'grasp 1': pose");
    let mut g = groups.clone();
    g[1].points[1].radius = f64::NAN;
    expect_invalid(&ok, &g, "radius");
    let mut g = groups.clone();
    g[1].points[0].position.x = f64::INFINITY;
    expect_invalid(&ok, &g, "grasp 2 contact 1");
    let mut g = groups.clone();
    g[1].points[0].color = [1.5, 0.0, 0.0, 1.0];
    expect_invalid(&ok, &g, "colour");

    // And the untouched scene still writes.
    glb(&ok, &groups);
}

/// A `n x n` grid of quads (2 n² triangles) on a 10 cm square, gently curved.
fn grid(n: u32) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 / n as f64 * 0.1, j as f64 / n as f64 * 0.1);
            v.push(Point3::new(
                x,
                y,
                0.02 * (x * 30.0).sin() * (y * 30.0).cos(),
            ));
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (v, t)
}

#[test]
fn size_of_a_5000_triangle_scene() {
    let (v, t) = grid(50);
    assert_eq!(t.len(), 5000);
    let object = SceneMesh {
        name: "grid",
        vertices: &v,
        triangles: &t,
        color: GREY,
    };
    let colors = [BLUE, RED, BLUE, RED, BLUE];
    let groups: Vec<_> = (1..=5).map(|k| grasp(k, colors[k - 1])).collect();
    let b = glb(&object, &groups);
    let (doc, _) = read_glb(&b);
    assert_eq!(doc.nodes().count(), 2 + 5 * 6);
    let mut by_mesh: HashMap<usize, usize> = HashMap::new();
    for n in doc.nodes() {
        if let Some(m) = n.mesh() {
            *by_mesh.entry(m.index()).or_default() += 1;
        }
    }
    // object + box in {BLUE, RED, GREY} + point in GREEN.
    assert_eq!(by_mesh.len(), 5);
    // Geometry: 2601 vertices * 12 B + 15000 indices * 4 B, plus the small shared meshes.
    let geometry = v.len() * 12 + t.len() * 12;
    assert!(
        b.len() > geometry && b.len() < geometry + 20_000,
        "{} bytes",
        b.len()
    );
    println!(
        "GLB for {} triangles + 5 groups: {} bytes",
        t.len(),
        b.len()
    );
}
