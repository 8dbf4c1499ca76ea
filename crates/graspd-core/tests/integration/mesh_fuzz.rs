//! Malformed input never panics: mutated and truncated files in every format.

use graspd_core::mesh::{
    load_bytes, write_mesh, LoadOptions, Mesh, MeshFormat, RawMesh, RepairOptions,
};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

fn cube() -> RawMesh {
    let vertices = (0..8)
        .map(|i| {
            Point3::new(
                f64::from(i & 1),
                f64::from((i >> 1) & 1),
                f64::from((i >> 2) & 1),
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

fn samples() -> Vec<Vec<u8>> {
    [
        (MeshFormat::Obj, false),
        (MeshFormat::Stl, true),
        (MeshFormat::Stl, false),
        (MeshFormat::Ply, false),
        (MeshFormat::Ply, true),
        (MeshFormat::Off, false),
    ]
    .iter()
    .map(|&(f, b)| {
        let mut out = Vec::new();
        write_mesh(&cube(), f, b, &mut out).expect("write");
        out
    })
    .collect()
}

/// Loads, repairs and queries; any error is fine, a panic is not.
fn exercise(bytes: &[u8], format: Option<MeshFormat>) {
    let opts = LoadOptions {
        format,
        ..LoadOptions::default()
    };
    if let Ok(raw) = load_bytes(bytes, &opts) {
        if let Ok(m) = Mesh::from_raw(raw, &RepairOptions::default()) {
            let p = Point3::new(0.3, 0.2, 0.1);
            let _ = m.closest_point(&p);
            let _ = m.cast_ray(&p, &Vector3::new(1.0, 0.3, 0.2), 10.0);
            let _ = m.contains_point(&p);
            let _ = serde_json::to_string(m.report());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_files_do_not_panic(
        which in 0usize..6,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
        forced in proptest::option::of(0usize..4),
    ) {
        let mut bytes = samples()[which].clone();
        for (at, value) in edits {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len() + 1));
        }
        let format = forced.map(|f| [MeshFormat::Obj, MeshFormat::Stl, MeshFormat::Ply, MeshFormat::Off][f]);
        exercise(&bytes, format);
    }

    #[test]
    fn random_bytes_do_not_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        exercise(&bytes, None);
    }

    #[test]
    fn textual_mutations_do_not_panic(
        which in prop_oneof![Just(0usize), Just(2), Just(3), Just(5)],
        line in any::<prop::sample::Index>(),
        replacement in "[-0-9a-z ./#\n]{0,20}",
    ) {
        let text = String::from_utf8(samples()[which].clone()).unwrap_or_default();
        let mut lines: Vec<&str> = text.lines().collect();
        let i = line.index(lines.len());
        lines[i] = &replacement;
        exercise(lines.join("\n").as_bytes(), None);
    }
}

#[test]
fn random_raw_meshes_do_not_panic() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..500 {
        let nv = (next() % 12) as usize;
        let vertices = (0..nv)
            .map(|_| {
                Point3::new(
                    (next() % 5) as f64,
                    (next() % 5) as f64,
                    (next() % 3) as f64,
                )
            })
            .collect();
        let triangles = (0..(next() % 20))
            .map(|_| {
                [
                    (next() % 13) as u32,
                    (next() % 13) as u32,
                    (next() % 13) as u32,
                ]
            })
            .collect();
        if let Ok(m) = Mesh::from_raw(
            RawMesh {
                vertices,
                triangles,
            },
            &RepairOptions::default(),
        ) {
            let _ = m.closest_point(&Point3::new(1.0, 1.0, 1.0));
            let _ = m.contains_point(&Point3::new(1.0, 1.0, 1.0));
        }
    }
}
