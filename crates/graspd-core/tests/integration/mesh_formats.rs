//! Format round trips, typed errors, repair and queries of `graspd_core::mesh`.

use graspd_core::mesh::{
    load_bytes, write_mesh, write_obj, write_stl_binary, LoadOptions, Mesh, MeshError, MeshFormat,
    MeshLimits, RawMesh, RepairOptions, Units,
};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

/// Axis-aligned box [0,a]x[0,b]x[0,c], 8 vertices, 12 outward (CCW) triangles.
fn box_mesh(a: f64, b: f64, c: f64) -> RawMesh {
    let vertices = (0..8)
        .map(|i| {
            Point3::new(
                a * f64::from(i & 1),
                b * f64::from((i >> 1) & 1),
                c * f64::from((i >> 2) & 1),
            )
        })
        .collect();
    let triangles = vec![
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    RawMesh {
        vertices,
        triangles,
    }
}

fn cube() -> RawMesh {
    box_mesh(1.0, 1.0, 1.0)
}

fn written(raw: &RawMesh, format: MeshFormat, binary: bool) -> Vec<u8> {
    let mut out = Vec::new();
    write_mesh(raw, format, binary, &mut out).expect("write to a Vec");
    out
}

fn load(bytes: &[u8]) -> Result<RawMesh, MeshError> {
    load_bytes(bytes, &LoadOptions::default())
}

fn mesh(raw: RawMesh) -> Mesh {
    Mesh::from_raw(raw, &RepairOptions::default()).expect("valid mesh")
}

const ALL: [(MeshFormat, bool); 6] = [
    (MeshFormat::Obj, false),
    (MeshFormat::Stl, true),
    (MeshFormat::Stl, false),
    (MeshFormat::Ply, false),
    (MeshFormat::Ply, true),
    (MeshFormat::Off, false),
];

#[test]
fn every_format_round_trips_the_cube() {
    for (format, binary) in ALL {
        let bytes = written(&cube(), format, binary);
        assert_eq!(
            MeshFormat::detect(&bytes, None).unwrap(),
            format,
            "{format} binary={binary}"
        );
        let raw = load(&bytes).unwrap_or_else(|e| panic!("{format} binary={binary}: {e}"));
        assert_eq!(raw.triangles.len(), 12, "{format}");
        let m = mesh(raw);
        let r = m.report();
        assert_eq!(r.triangles, 12, "{format}");
        assert_eq!(r.vertices, 8, "{format}");
        assert!(r.watertight, "{format}");
        assert_eq!(r.components, 1);
        assert!((r.volume - 1.0).abs() < 1e-9, "{format}: {}", r.volume);
        assert!((r.area - 6.0).abs() < 1e-9);

        let mm = LoadOptions {
            units: Units::Mm,
            ..LoadOptions::default()
        };
        let m = Mesh::load_bytes(&bytes, &mm).unwrap();
        let v = m.report().volume;
        assert!((v - 1e-9).abs() < 1e-18, "{format} mm: {v}");
    }
}

#[test]
fn explicit_format_and_extension_hint() {
    let bytes = written(&cube(), MeshFormat::Off, false);
    let opts = LoadOptions {
        format: Some(MeshFormat::Off),
        name: Some("cube.off".into()),
        ..LoadOptions::default()
    };
    let m = Mesh::load_bytes(&bytes, &opts).unwrap();
    assert_eq!(m.name(), Some("cube.off"));
    // Forcing the wrong format gives a parse error, not a panic.
    let wrong = LoadOptions {
        format: Some(MeshFormat::Ply),
        ..LoadOptions::default()
    };
    assert!(matches!(
        load_bytes(&bytes, &wrong),
        Err(MeshError::Parse { .. })
    ));
}

#[test]
fn big_endian_ply_with_extra_properties_in_any_order() {
    let c = cube();
    let mut b = format!(
        "ply\nformat binary_big_endian 1.0\nelement vertex {}\nproperty float z\nproperty uchar red\n\
         property float x\nproperty double y\nelement face {}\nproperty uchar flags\n\
         property list uchar uint vertex_index\nend_header\n",
        c.vertices.len(),
        c.triangles.len()
    )
    .into_bytes();
    for p in &c.vertices {
        b.extend((p.z as f32).to_be_bytes());
        b.push(200);
        b.extend((p.x as f32).to_be_bytes());
        b.extend(p.y.to_be_bytes());
    }
    for t in &c.triangles {
        b.push(7);
        b.push(3);
        for i in t {
            b.extend(i.to_be_bytes());
        }
    }
    let m = mesh(load(&b).unwrap());
    assert!((m.report().volume - 1.0).abs() < 1e-9);
}

#[test]
fn ascii_ply_quads_and_off_variants() {
    let ply = "ply\nformat ascii 1.0\ncomment quad faces\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n\
element face 6\nproperty list uchar int vertex_indices\nend_header\n\
0 0 0 1\n1 0 0 1\n0 1 0 1\n1 1 0 1\n0 0 1 1\n1 0 1 1\n0 1 1 1\n1 1 1 1\n\
4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
    let m = mesh(load(ply.as_bytes()).unwrap());
    assert_eq!(m.report().triangles, 12);
    assert!((m.report().volume - 1.0).abs() < 1e-12);

    let coff = "# a comment\nCOFF 8 6 0\n0 0 0 255 0 0 255\n1 0 0 255 0 0 255\n0 1 0 255 0 0 255\n1 1 0 255 0 0 255 # trailing\n\
0 0 1 1 1 1 1\n1 0 1 1 1 1 1\n\n0 1 1 1 1 1 1\n1 1 1 1 1 1 1\n\
4 0 2 3 1 255 0 0\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
    assert_eq!(
        MeshFormat::detect(coff.as_bytes(), None).unwrap(),
        MeshFormat::Off
    );
    let m = mesh(load(coff.as_bytes()).unwrap());
    assert!((m.report().volume - 1.0).abs() < 1e-12);

    let noff = "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n";
    let raw = load(noff.as_bytes()).unwrap();
    assert_eq!(raw.triangles, vec![[0, 1, 2]]);
}

#[test]
fn obj_with_colours_negative_indices_quads_and_ignored_statements() {
    let obj = "# cube with colours\nmtllib does_not_exist.mtl\no cube\ng box\ns 1\nusemtl red\n\
v 0 0 0 1 0 0\nv 1 0 0 1 0 0\nv 0 1 0 1 0 0\nv 1 1 0 1 0 0\n\
v 0 0 1 0 1 0\nv 1 0 1 0 1 0\nv 0 1 1 0 1 0\nv 1 1 1 0 1 0\n\
vn 0 0 1\nvt 0 0\nvt 1 1\n\
f 1/1/1 3/2/1 4/1/1 2/2/1\nf -4//1 -3//1 -1//1 -2//1\nf 1/1 2/1 6/1 5/1\n\
f 3 7 8 4\nf -8 -4 -2 -6\nf 2 4 8\nf 2 8 6\n";
    let raw = load(obj.as_bytes()).unwrap();
    assert_eq!(raw.vertices.len(), 8);
    assert_eq!(raw.triangles.len(), 12);
    let m = mesh(raw);
    assert!(m.report().watertight);
    assert!((m.report().volume - 1.0).abs() < 1e-12);
}

#[test]
fn binary_stl_whose_header_starts_with_solid_loads() {
    let mut bytes = written(&cube(), MeshFormat::Stl, true);
    bytes[..20].copy_from_slice(b"solid cube facet xyz");
    assert_eq!(MeshFormat::detect(&bytes, None).unwrap(), MeshFormat::Stl);
    let m = mesh(load(&bytes).unwrap());
    assert_eq!(m.report().triangles, 12);
    assert!((m.report().volume - 1.0).abs() < 1e-9);
}

#[test]
fn empty_and_whitespace_are_empty() {
    assert!(matches!(load(b""), Err(MeshError::Empty)));
    assert!(matches!(load(b"  \n\t\r\n "), Err(MeshError::Empty)));
    assert!(matches!(
        MeshFormat::detect(b"\n\n", None),
        Err(MeshError::Empty)
    ));
}

#[test]
fn non_finite_vertices() {
    for bad in ["nan", "inf", "-inf", "1e400"] {
        let obj = format!("v 0 0 0\nv 1 0 0\nv 0 {bad} 0\nf 1 2 3\n");
        match load(obj.as_bytes()) {
            Err(MeshError::NonFinite {
                vertex: 2,
                line: Some(3),
                ..
            }) => {}
            other => panic!("{bad}: {other:?}"),
        }
    }
    let off = "OFF\n3 1 0\n0 0 0\nNaN 0 0\n0 1 0\n3 0 1 2\n";
    assert!(matches!(
        load(off.as_bytes()),
        Err(MeshError::NonFinite {
            vertex: 1,
            line: Some(4),
            ..
        })
    ));
    let mut stl = written(&cube(), MeshFormat::Stl, true);
    stl[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(matches!(
        load(&stl),
        Err(MeshError::NonFinite { vertex: 0, .. })
    ));
    // Finite in the file but not in metres.
    let huge = "v 0 0 0\nv 1e308 0 0\nv 0 1 0\nf 1 2 3\n";
    let opts = LoadOptions {
        units: Units::Inch,
        ..LoadOptions::default()
    };
    assert!(load_bytes(huge.as_bytes(), &opts).is_ok());
    let raw = RawMesh {
        vertices: vec![Point3::new(f64::NAN, 0.0, 0.0); 3],
        triangles: vec![[0, 1, 2]],
    };
    assert!(matches!(
        Mesh::from_raw(raw, &RepairOptions::default()),
        Err(MeshError::NonFinite { .. })
    ));
}

#[test]
fn index_out_of_range_says_where() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n# faces\nf 1 2 3\nf 1 2 9\n";
    let e = load(obj.as_bytes()).unwrap_err();
    assert!(matches!(
        e,
        MeshError::IndexOutOfRange {
            index: 9,
            vertex_count: 4,
            line: Some(7),
            ..
        }
    ));
    assert_eq!(
        e.to_string(),
        "OBJ line 7: face index 9 out of range (file has 4 vertices)"
    );
    let neg = "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n";
    assert!(matches!(
        load(neg.as_bytes()),
        Err(MeshError::IndexOutOfRange {
            index: -3,
            vertex_count: 2,
            line: Some(3),
            ..
        })
    ));
    let zero = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n";
    assert!(matches!(
        load(zero.as_bytes()),
        Err(MeshError::Parse {
            format: MeshFormat::Obj,
            line: Some(4),
            ..
        })
    ));
    let off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
    assert!(matches!(
        load(off.as_bytes()),
        Err(MeshError::IndexOutOfRange {
            index: 3,
            line: Some(6),
            ..
        })
    ));
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n";
    assert!(matches!(
        load(ply.as_bytes()),
        Err(MeshError::IndexOutOfRange {
            index: -1,
            face: Some(0),
            ..
        })
    ));
    let raw = RawMesh {
        vertices: vec![Point3::origin(); 3],
        triangles: vec![[0, 1, 3]],
    };
    assert!(matches!(
        Mesh::from_raw(raw, &RepairOptions::default()),
        Err(MeshError::IndexOutOfRange {
            index: 3,
            face: Some(0),
            ..
        })
    ));
}

#[test]
fn truncated_and_overclaiming_binary_stl() {
    let full = written(&cube(), MeshFormat::Stl, true);
    assert_eq!(full.len(), 84 + 50 * 12);
    let cut = &full[..400];
    assert_eq!(MeshFormat::detect(cut, None).unwrap(), MeshFormat::Stl);
    match load(cut) {
        Err(MeshError::Truncated {
            format: MeshFormat::Stl,
            expected: 684,
            got: 400,
        }) => {}
        other => panic!("{other:?}"),
    }
    let mut claims = full.clone();
    claims[80..84].copy_from_slice(&1000u32.to_le_bytes());
    match load(&claims) {
        Err(MeshError::HeaderCountMismatch {
            claimed: 1000,
            available: 12,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    claims[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        load(&claims),
        Err(MeshError::HeaderCountMismatch { .. })
    ));
    // Shorter than a header, with the extension as the only clue.
    let opts = LoadOptions {
        name: Some("x.stl".into()),
        ..LoadOptions::default()
    };
    assert!(matches!(
        load_bytes(&full[..50], &opts),
        Err(MeshError::Truncated {
            expected: 84,
            got: 50,
            ..
        })
    ));
}

#[test]
fn header_counts_larger_than_the_data() {
    let ascii = String::from_utf8(written(&cube(), MeshFormat::Ply, false)).unwrap();
    let lie = ascii.replace("element vertex 8", "element vertex 1000000000");
    assert!(matches!(
        load(lie.as_bytes()),
        Err(MeshError::HeaderCountMismatch {
            claimed: 1_000_000_000,
            ..
        })
    ));
    let lie = ascii.replace("element face 12", "element face 4000000000");
    assert!(matches!(
        load(lie.as_bytes()),
        Err(MeshError::HeaderCountMismatch {
            claimed: 4_000_000_000,
            ..
        })
    ));
    let mut bin = written(&cube(), MeshFormat::Ply, true);
    let pos = bin
        .windows(16)
        .position(|w| w == b"element vertex 8")
        .unwrap();
    bin.splice(pos..pos + 16, b"element vertex 9".iter().copied());
    assert!(matches!(
        load(&bin),
        Err(MeshError::HeaderCountMismatch { claimed: 9, .. })
            | Err(MeshError::Parse {
                format: MeshFormat::Ply,
                ..
            })
    ));
    let mut bin = written(&cube(), MeshFormat::Ply, true);
    bin.splice(pos..pos + 16, b"element vertex 999".iter().copied());
    assert!(matches!(
        load(&bin),
        Err(MeshError::HeaderCountMismatch { claimed: 999, .. })
    ));
    let off = String::from_utf8(written(&cube(), MeshFormat::Off, false)).unwrap();
    let lie = off.replace("8 12 0", "8000000 12 0");
    assert!(matches!(
        load(lie.as_bytes()),
        Err(MeshError::HeaderCountMismatch {
            claimed: 8_000_000,
            ..
        })
    ));
    let lie = off.replace("8 12 0", "8 13 0");
    assert!(matches!(
        load(lie.as_bytes()),
        Err(MeshError::HeaderCountMismatch {
            claimed: 13,
            available: 12,
            ..
        })
    ));
}

#[test]
fn size_and_count_caps() {
    let bytes = written(&cube(), MeshFormat::Stl, true);
    let small = LoadOptions {
        limits: MeshLimits {
            max_bytes: 100,
            ..MeshLimits::default()
        },
        ..LoadOptions::default()
    };
    assert!(matches!(
        load_bytes(&bytes, &small),
        Err(MeshError::TooLarge {
            bytes: 684,
            max: 100
        })
    ));
    let few = LoadOptions {
        limits: MeshLimits {
            max_triangles: 5,
            ..MeshLimits::default()
        },
        ..LoadOptions::default()
    };
    for (format, binary) in ALL {
        let bytes = written(&cube(), format, binary);
        assert!(
            matches!(
                load_bytes(&bytes, &few),
                Err(MeshError::TooManyTriangles { max: 5, .. })
            ),
            "{format}"
        );
    }
    let few_v = LoadOptions {
        limits: MeshLimits {
            max_vertices: 5,
            ..MeshLimits::default()
        },
        ..LoadOptions::default()
    };
    for (format, binary) in ALL {
        let bytes = written(&cube(), format, binary);
        assert!(
            matches!(
                load_bytes(&bytes, &few_v),
                Err(MeshError::TooManyVertices { .. })
            ),
            "{format}"
        );
    }
}

#[test]
fn not_a_mesh_is_unknown_format() {
    let mut state = 0x1234_5678_9abc_def0u64;
    let random: Vec<u8> = (0..1000)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 24) as u8
        })
        .collect();
    assert!(matches!(
        load(&random),
        Err(MeshError::UnknownFormat { .. })
    ));
    let sentence = b"The quick brown fox jumps over the lazy dog.\n";
    assert!(matches!(
        load(sentence),
        Err(MeshError::UnknownFormat { .. })
    ));
    // Even with a mesh extension.
    let opts = LoadOptions {
        name: Some("fox.obj".into()),
        ..LoadOptions::default()
    };
    assert!(matches!(
        load_bytes(sentence, &opts),
        Err(MeshError::UnknownFormat { .. })
    ));
    let e = load(sentence).unwrap_err().to_string();
    assert!(e.contains("not a recognised mesh"), "{e}");
}

#[test]
fn no_faces_and_all_degenerate() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    match load(obj.as_bytes()) {
        Err(e @ MeshError::NoTriangles { vertices: 3, .. }) => {
            assert!(e.to_string().contains("no faces"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    let only_comments = LoadOptions {
        name: Some("a.obj".into()),
        ..LoadOptions::default()
    };
    assert!(matches!(
        load_bytes(b"# nothing\no empty\n", &only_comments),
        Err(MeshError::NoTriangles { vertices: 0, .. })
    ));
    assert!(matches!(
        load(b"solid empty\nendsolid empty\n"),
        Err(MeshError::NoTriangles { .. })
    ));
    let flat = "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n";
    assert!(matches!(
        Mesh::load_bytes(flat.as_bytes(), &LoadOptions::default()),
        Err(MeshError::AllDegenerate { dropped: 2 })
    ));
}

#[test]
fn inward_cube_is_flipped_outward() {
    let mut raw = cube();
    for t in &mut raw.triangles {
        t.swap(0, 1);
    }
    let m = mesh(raw);
    let r = m.report();
    assert!((r.volume - 1.0).abs() < 1e-12);
    assert!(r.watertight);
    assert!(
        r.warnings
            .iter()
            .any(|w| w == "flipped 12 triangles to face outward"),
        "{:?}",
        r.warnings
    );
    let centre = Vector3::new(0.5, 0.5, 0.5);
    for (t, n) in m.triangles().iter().zip(m.triangle_normals()) {
        let c = m.vertices()[t[0] as usize].coords - centre;
        assert!(n.dot(&c) > 0.0);
    }
}

#[test]
fn inconsistent_winding_is_made_consistent() {
    let mut raw = cube();
    for t in raw.triangles.iter_mut().step_by(3) {
        t.swap(1, 2);
    }
    let m = mesh(raw);
    assert!(m.report().watertight);
    assert!((m.report().volume - 1.0).abs() < 1e-12);
}

#[test]
fn triangle_soup_welds_to_eight_vertices() {
    let c = cube();
    let mut soup = RawMesh::default();
    for t in &c.triangles {
        let base = soup.vertices.len() as u32;
        for &i in t {
            // Tiny noise well below the default tolerance (1e-9 x diagonal).
            let jitter = 1e-13 * f64::from(base % 7);
            soup.vertices
                .push(c.vertices[i as usize] + Vector3::repeat(jitter));
        }
        soup.triangles.push([base, base + 1, base + 2]);
    }
    // A duplicate triangle (reversed) and a degenerate one.
    soup.triangles.push([2, 1, 0]);
    soup.triangles.push([0, 0, 1]);
    let m = mesh(soup);
    let r = m.report();
    assert_eq!(r.vertices, 8);
    assert_eq!(r.triangles, 12);
    assert!(r.watertight);
    assert_eq!(r.components, 1);
    assert!((r.volume - 1.0).abs() < 1e-9);
    assert!(
        r.warnings
            .iter()
            .any(|w| w == "welded 28 duplicate vertices"),
        "{:?}",
        r.warnings
    );
    assert!(r
        .warnings
        .iter()
        .any(|w| w.contains("1 duplicate triangle")));
    assert!(r
        .warnings
        .iter()
        .any(|w| w.contains("1 degenerate triangle")));
}

#[test]
fn open_and_multi_component_meshes_are_reported() {
    let mut raw = cube();
    raw.triangles.truncate(10);
    let m = mesh(raw);
    let r = m.report();
    assert!(!r.watertight);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("not watertight: 4 boundary edges")),
        "{:?}",
        r.warnings
    );

    let mut two = cube();
    let other = box_mesh(1.0, 1.0, 1.0);
    two.vertices.extend(
        other
            .vertices
            .iter()
            .map(|p| p + Vector3::new(3.0, 0.0, 0.0)),
    );
    two.triangles.extend(
        other
            .triangles
            .iter()
            .map(|t| [t[0] + 8, t[2] + 8, t[1] + 8]),
    );
    let m = mesh(two);
    assert_eq!(m.report().components, 2);
    assert!(m.report().watertight);
    assert!((m.report().volume - 2.0).abs() < 1e-12);
    assert!((m.report().center_of_mass[0] - 2.0).abs() < 1e-12);
}

#[test]
fn flat_surface_falls_back_to_surface_centroid() {
    let raw = RawMesh {
        vertices: vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.1, 0.1, 0.0),
            Point3::new(0.0, 0.1, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let r = mesh(raw).report().clone();
    assert!((r.center_of_mass[0] - 0.05).abs() < 1e-12);
    assert!((r.center_of_mass[1] - 0.05).abs() < 1e-12);
    assert!(r.warnings.iter().any(|w| w.contains("encloses no volume")));
    // Thin square plate of side s about its centre: Izz per kg = s^2 / 6.
    assert!((r.inertia[2][2] - 0.01 / 6.0).abs() < 1e-12);
}

#[test]
fn large_box_warns_about_units() {
    let m = mesh(box_mesh(40.0, 10.0, 10.0));
    assert!(
        m.report()
            .warnings
            .iter()
            .any(|w| w
                == "bounding box is 40 m across: were the units mm? (give the file's units: `--units mm` on the command line, `?units=mm` over REST, `units` in gRPC)"),
        "{:?}",
        m.report().warnings
    );
    assert!(mesh(cube()).report().warnings.is_empty());
    let tiny = mesh(box_mesh(5e-4, 2e-4, 2e-4));
    assert!(
        tiny.report()
            .warnings
            .iter()
            .any(|w| w.starts_with("bounding box is only 0.50 mm across")),
        "{:?}",
        tiny.report().warnings
    );
}

#[test]
fn closest_point_and_ray_normals_point_outward() {
    let m = mesh(cube());
    let s = m.closest_point(&Point3::new(0.5, 0.4, 2.0));
    assert!((s.point - Point3::new(0.5, 0.4, 1.0)).norm() < 1e-12);
    assert!((s.normal - Vector3::z()).norm() < 1e-12);
    assert!((s.distance - 1.0).abs() < 1e-12);
    assert_eq!(m.triangle_normal(s.triangle), Some(s.normal));

    // From inside: nearest wall, outward normal, unsigned distance.
    let s = m.closest_point(&Point3::new(0.5, 0.4, 0.9));
    assert!((s.normal - Vector3::z()).norm() < 1e-12);
    assert!((s.distance - 0.1).abs() < 1e-12);

    // Nearest feature is an edge / a vertex: a triangle containing it, normal outward.
    let s = m.closest_point(&Point3::new(2.0, 0.5, 1.5));
    assert!((s.point - Point3::new(1.0, 0.5, 1.0)).norm() < 1e-12);
    assert!(s.normal.dot(&Vector3::new(1.0, 0.0, 1.0)) > 0.7);
    assert!(m.triangles()[s.triangle as usize]
        .iter()
        .any(
            |&v| (m.vertices()[v as usize] - Point3::new(1.0, 0.0, 1.0)).norm() < 1e-12
                || (m.vertices()[v as usize] - Point3::new(1.0, 1.0, 1.0)).norm() < 1e-12
        ));
    let s = m.closest_point(&Point3::new(3.0, 1.5, 1.2));
    assert!((s.point - Point3::new(1.0, 1.0, 1.0)).norm() < 1e-12);
    assert!((s.normal - Vector3::x()).norm() < 1e-12, "{:?}", s.normal);

    let hit = m
        .cast_ray(&Point3::new(0.5, 0.5, -1.0), &Vector3::z(), f64::INFINITY)
        .unwrap();
    assert!((hit.toi - 1.0).abs() < 1e-12);
    assert!((hit.normal + Vector3::z()).norm() < 1e-12);
    assert!((hit.point - Point3::new(0.5, 0.5, 0.0)).norm() < 1e-12);
    // From inside, hitting the back of the +x wall: still the outward normal.
    let hit = m
        .cast_ray(
            &Point3::new(0.5, 0.5, 0.5),
            &Vector3::new(2.0, 0.0, 0.0),
            10.0,
        )
        .unwrap();
    assert!((hit.toi - 0.25).abs() < 1e-12);
    assert!((hit.normal - Vector3::x()).norm() < 1e-12);
    assert!(m
        .cast_ray(&Point3::new(0.5, 0.5, -1.0), &Vector3::z(), 0.5)
        .is_none());
    assert!(m
        .cast_ray(&Point3::new(0.5, 0.5, -1.0), &Vector3::zeros(), 5.0)
        .is_none());
    assert!(m
        .cast_ray(&Point3::new(f64::NAN, 0.5, -1.0), &Vector3::z(), 5.0)
        .is_none());

    assert!(m.intersects_segment(&Point3::new(0.5, 0.5, 0.5), &Point3::new(0.5, 0.5, 1.5)));
    assert!(!m.intersects_segment(&Point3::new(0.2, 0.5, 0.5), &Point3::new(0.8, 0.5, 0.5)));
    assert!(m.contains_point(&Point3::new(0.5, 0.5, 0.5)));
    assert!(m.contains_point(&Point3::new(0.01, 0.99, 0.5)));
    assert!(!m.contains_point(&Point3::new(1.5, 0.5, 0.5)));
    assert!(!m.contains_point(&Point3::new(2.0, 2.0, 2.0)));
    assert!(!m.contains_point(&Point3::new(f64::NAN, 0.0, 0.0)));
    assert!(m
        .closest_point(&Point3::new(f64::INFINITY, 0.0, 0.0))
        .distance
        .is_nan());
    assert!(m
        .try_closest_point(&Point3::new(f64::NAN, 0.0, 0.0))
        .is_none());
}

fn assert_mat_close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) {
    assert!((a - b).abs().max() < tol, "{a} vs {b}");
}

#[test]
fn box_mass_properties() {
    let (a, b, c) = (0.1, 0.2, 0.3);
    let mut raw = box_mesh(a, b, c);
    let offset = Vector3::new(5.0, -2.0, 1.0);
    for p in &mut raw.vertices {
        *p += offset;
    }
    let m = mesh(raw);
    let props = m.mass_properties();
    assert!(props.solid);
    assert!((props.volume - a * b * c).abs() < 1e-15);
    let com = Point3::new(a / 2.0, b / 2.0, c / 2.0) + offset;
    assert!((props.center_of_mass - com).norm() < 1e-12);
    let expected = Matrix3::from_diagonal(&Vector3::new(
        (b * b + c * c) / 12.0,
        (a * a + c * c) / 12.0,
        (a * a + b * b) / 12.0,
    ));
    assert_mat_close(&props.inertia_per_kg, &expected, 1e-12);
    let r = m.report();
    assert!((r.inertia[0][0] - expected[(0, 0)]).abs() < 1e-12);
    assert!((r.area - 2.0 * (a * b + b * c + a * c)).abs() < 1e-12);
    assert_eq!(r.bounding_box.min, [5.0, -2.0, 1.0]);

    // Rigid motion: volume kept, COM moved, inertia rotated.
    let iso = Isometry3::from_parts(
        Translation3::new(0.3, -0.7, 2.0),
        UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0),
    );
    let t = m.transformed(&iso);
    let tp = t.mass_properties();
    assert!((tp.volume - props.volume).abs() < 1e-14);
    assert!((tp.center_of_mass - iso * props.center_of_mass).norm() < 1e-12);
    let rot = iso.rotation.to_rotation_matrix().into_inner();
    assert_mat_close(
        &tp.inertia_per_kg,
        &(rot * expected * rot.transpose()),
        1e-12,
    );
    let q = Point3::new(5.05, -1.9, 2.0);
    let s0 = m.closest_point(&q);
    let s1 = t.closest_point(&(iso * q));
    assert!((s0.distance - s1.distance).abs() < 1e-12);
    assert!((iso * s0.normal - s1.normal).norm() < 1e-12);
}

#[test]
fn surface_samples_lie_on_the_surface_area_weighted() {
    use rand::SeedableRng;
    let m = mesh(box_mesh(1.0, 2.0, 3.0));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let n = 20_000;
    let mut on_z_faces = 0;
    for _ in 0..n {
        let (p, normal, t) = m.sample_surface(&mut rng);
        let s = m.closest_point(&p);
        assert!(s.distance < 1e-12);
        assert_eq!(m.triangle_normal(t), Some(normal));
        if normal.z.abs() > 0.5 {
            on_z_faces += 1;
        }
    }
    // z faces: 2 * (1 * 2) = 4 of 22 m^2.
    let frac = f64::from(on_z_faces) / f64::from(n);
    assert!((frac - 4.0 / 22.0).abs() < 0.02, "{frac}");
}

#[test]
fn names_parse() {
    assert_eq!("OBJ".parse::<MeshFormat>().unwrap(), MeshFormat::Obj);
    assert_eq!(".stl".parse::<MeshFormat>().unwrap(), MeshFormat::Stl);
    assert_eq!("ply".parse::<MeshFormat>().unwrap(), MeshFormat::Ply);
    assert_eq!("off".parse::<MeshFormat>().unwrap(), MeshFormat::Off);
    assert!(matches!(
        "gltf".parse::<MeshFormat>(),
        Err(MeshError::InvalidFormatName { .. })
    ));
    assert_eq!("m".parse::<Units>().unwrap(), Units::M);
    assert_eq!("mm".parse::<Units>().unwrap(), Units::Mm);
    assert_eq!("cm".parse::<Units>().unwrap(), Units::Cm);
    assert_eq!("in".parse::<Units>().unwrap(), Units::Inch);
    assert_eq!("inch".parse::<Units>().unwrap(), Units::Inch);
    assert!(matches!(
        "ft".parse::<Units>(),
        Err(MeshError::InvalidUnits { .. })
    ));
    assert_eq!(Units::Inch.to_metres_factor(), 0.0254);
}

#[test]
fn report_serialises_with_the_documented_field_names() {
    let r = mesh(cube()).report().clone();
    let v = serde_json::to_value(&r).unwrap();
    for key in [
        "triangles",
        "vertices",
        "components",
        "watertight",
        "bounding_box",
        "area",
        "volume",
        "center_of_mass",
        "inertia",
        "warnings",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert!(v["bounding_box"].get("min").is_some());
    let back: graspd_core::mesh::MeshReport = serde_json::from_value(v).unwrap();
    assert_eq!(back, r);
}

#[test]
fn writers_reject_bad_indices_without_panicking() {
    let raw = RawMesh {
        vertices: vec![Point3::origin(); 2],
        triangles: vec![[0, 1, 2]],
    };
    assert!(write_obj(&raw, Vec::new()).is_err());
    assert!(write_stl_binary(&raw, Vec::new()).is_err());
    for (format, binary) in ALL {
        assert!(write_mesh(&raw, format, binary, Vec::new()).is_err());
    }
}

#[test]
fn load_path_reads_files_and_reports_io_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cube.stl");
    std::fs::write(&path, written(&cube(), MeshFormat::Stl, true)).unwrap();
    let m = Mesh::load_path(&path, &LoadOptions::default()).unwrap();
    assert_eq!(m.name(), Some("cube.stl"));
    assert_eq!(m.report().triangles, 12);
    let missing = dir.path().join("missing.obj");
    let e = Mesh::load_path(&missing, &LoadOptions::default()).unwrap_err();
    assert!(matches!(e, MeshError::Io { .. }));
    assert!(e.to_string().contains("missing.obj"));
    let small = LoadOptions {
        limits: MeshLimits {
            max_bytes: 10,
            ..MeshLimits::default()
        },
        ..LoadOptions::default()
    };
    assert!(matches!(
        Mesh::load_path(&path, &small),
        Err(MeshError::TooLarge {
            bytes: 684,
            max: 10
        })
    ));
}

/// `tests/data/carton.obj`: a 7 x 7 x 19 cm box whose top face is split at two edge midpoints
/// while the sides keep the whole edges, the T-junctions closed by two zero-area triangles of
/// three distinct collinear vertices (a 242-triangle low-poly carton STL has seven).
#[test]
fn collinear_slivers_that_close_t_junctions_keep_the_mesh_closed() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/carton.obj");
    let m = Mesh::load_path(&path, &LoadOptions::default()).unwrap();
    let r = m.report();
    // Nothing opened: each sliver is replaced by a split of the side triangle across its
    // junction (16 triangles still), closed, the box's exact volume and area.
    assert_eq!(r.triangles, 16, "{:?}", r.warnings);
    assert!(r.watertight, "{:?}", r.warnings);
    let (w, h) = (0.07, 0.19);
    assert!((r.volume - w * w * h).abs() < 1e-15, "{}", r.volume);
    assert!(
        (r.area - (2.0 * w * w + 4.0 * w * h)).abs() < 1e-15,
        "{}",
        r.area
    );
    assert!(
        r.warnings
            .iter()
            .any(|x| x.contains("closed 2 T-junctions")),
        "{:?}",
        r.warnings
    );
    assert!(
        !r.warnings
            .iter()
            .any(|x| x.contains("not watertight") || x.contains("approximate")),
        "{:?}",
        r.warnings
    );
    // Every triangle has area and faces out of the box.
    let centre = Vector3::new(w / 2.0, w / 2.0, h / 2.0);
    for (i, (t, n)) in m.triangles().iter().zip(m.triangle_normals()).enumerate() {
        assert!(m.triangle_area(i as u32).unwrap() > 0.0, "{t:?}");
        let c = m.vertices()[t[0] as usize].coords - centre;
        assert!(
            (n.norm() - 1.0).abs() < 1e-12 && n.dot(&c) > 0.0,
            "{t:?} {n:?}"
        );
    }
    // Queries along the sliver edges: inside just below the top edge, outside just above,
    // and the surface point nearest a point above the edge has a unit normal.
    for p in [Point3::new(w / 2.0, w, h), Point3::new(w, w / 4.0, h)] {
        let towards = Vector3::new(w / 2.0, w / 2.0, h / 2.0) - p.coords;
        let inside = p + towards.normalize() * 1e-4;
        assert!(m.contains_point(&inside), "{inside:?}");
        let above = p + Vector3::new(0.0, 0.0, 1e-3);
        assert!(!m.contains_point(&above), "{above:?}");
        let q = m.closest_point(&above);
        assert!((q.distance - 1e-3).abs() < 1e-9, "{q:?}");
        assert!((q.normal.norm() - 1.0).abs() < 1e-12, "{q:?}");
    }
    // Samples never land on a sliver.
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7);
    for _ in 0..2000 {
        let (_, n, t) = m.sample_surface(&mut rng);
        assert!(m.triangle_area(t).unwrap() > 0.0 && (n.norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_sliver_that_cannot_be_split_away_is_kept_without_normal_or_samples() {
    // Two triangles along the x axis and a sliver across their bottom edges: its long edge
    // (0,0,0)-(2,0,0) belongs to no other triangle, so nothing can be split instead.
    let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4\nf 2 3 5\nf 1 3 2\n";
    let m = Mesh::load_bytes(obj.as_bytes(), &LoadOptions::default()).unwrap();
    let r = m.report();
    assert_eq!(r.triangles, 3, "{:?}", r.warnings);
    assert!(
        r.warnings
            .iter()
            .any(|x| x.contains("kept 1 sliver triangle")),
        "{:?}",
        r.warnings
    );
    assert!((r.area - 1.0).abs() < 1e-15);
    let sliver = (0..3u32)
        .find(|&i| m.triangle_area(i) == Some(0.0))
        .unwrap();
    assert_eq!(m.triangle_normals()[sliver as usize], Vector3::zeros());
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
    for _ in 0..1000 {
        assert_ne!(m.sample_surface(&mut rng).2, sliver);
    }
}

/// A unit cube as a Stanford-style PLY: no `face` element, its six faces as triangle strips
/// of four vertices, separated by -1 and spread over two `tristrips` lists.
#[test]
fn ply_triangle_strips_are_decoded_with_their_winding() {
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n\
         property float z\nelement tristrips 2\nproperty list int int vertex_indices\nend_header\n",
    );
    for i in 0..8 {
        ply += &format!("{} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1);
    }
    ply += "14 2 3 0 1 -1 5 7 4 6 -1 1 5 0 4\n";
    ply += "14 6 7 2 3 -1 4 6 0 2 -1 3 7 1 5\n";
    let raw = load(ply.as_bytes()).unwrap();
    assert_eq!(raw.triangles.len(), 12);
    // Kept as written (no re-orientation): closed, outward, volume 1.
    let m = Mesh::from_raw(
        raw,
        &RepairOptions {
            orient: false,
            ..RepairOptions::default()
        },
    )
    .unwrap();
    let r = m.report();
    assert!(r.watertight, "{:?}", r.warnings);
    assert!((r.volume - 1.0).abs() < 1e-12, "{}", r.volume);
    let centre = Vector3::repeat(0.5);
    for (t, n) in m.triangles().iter().zip(m.triangle_normals()) {
        assert!(
            n.dot(&(m.vertices()[t[0] as usize].coords - centre)) > 0.0,
            "{t:?}"
        );
    }
    // An index past the vertices names the list and the restart marker.
    let bad = ply.replace("3 7 1 5\n", "3 7 1 9\n");
    let e = load(bad.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("tristrips list 1") && e.contains("9"), "{e}");
}

/// A binary STL whose float32 coordinates are finite but absurd (3e38 m) is refused, naming
/// the value and the units option; one at the 1 km bound loads.
#[test]
fn coordinates_beyond_a_kilometre_are_refused() {
    let mut raw = cube();
    for p in &mut raw.vertices {
        *p *= 3e38;
    }
    let stl = written(&raw, MeshFormat::Stl, true);
    let e = Mesh::load_bytes(&stl, &LoadOptions::default()).unwrap_err();
    assert!(matches!(e, MeshError::OutOfBounds { .. }), "{e:?}");
    let text = e.to_string();
    assert!(
        text.contains("3.000e38 m") && text.contains("units"),
        "{text}"
    );
    // Millimetres read as metres stay in bounds up to 1 km; a 2 km object is refused.
    let mut big = cube();
    for p in &mut big.vertices {
        *p *= 1000.0;
    }
    assert!(Mesh::from_raw(big.clone(), &RepairOptions::default()).is_ok());
    for p in &mut big.vertices {
        *p *= 2.0;
    }
    assert!(matches!(
        Mesh::from_raw(big, &RepairOptions::default()),
        Err(MeshError::OutOfBounds { limit, .. }) if limit == graspd_core::mesh::MAX_COORDINATE
    ));
}

#[test]
fn parts_far_apart_are_solids_with_their_own_inertia() {
    // Two 5 cm cubes 100 m apart along z (issue: hardening, item 6): each part is judged by
    // its own size, not the bounding box of both.
    let a = 0.05;
    let mut two = box_mesh(a, a, a);
    let other = box_mesh(a, a, a);
    let n = two.vertices.len() as u32;
    two.vertices.extend(
        other
            .vertices
            .iter()
            .map(|p| p + Vector3::new(0.0, 0.0, 100.0)),
    );
    two.triangles.extend(
        other
            .triangles
            .iter()
            .map(|t| [t[0] + n, t[1] + n, t[2] + n]),
    );
    let m = mesh(two);
    let r = m.report();
    assert_eq!(r.components, 2);
    assert!(m.mass_properties().solid);
    assert!(
        !r.warnings.iter().any(|w| w.contains("encloses no volume")),
        "{:?}",
        r.warnings
    );
    assert!((r.volume - 2.0 * a.powi(3)).abs() < 1e-15, "{}", r.volume);
    // About the common centre: a²/6 per kg about z; 50 m off it along z for x and y.
    assert!(
        (r.inertia[2][2] - a * a / 6.0).abs() < 1e-12,
        "{:?}",
        r.inertia
    );
    assert!((r.inertia[0][0] - (a * a / 6.0 + 2500.0)).abs() < 1e-9);
}
