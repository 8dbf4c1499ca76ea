//! The `graspd` binary end to end on the project's generated meshes.

use std::path::PathBuf;
use std::process::Command;

fn graspd() -> Command {
    Command::new(env!("CARGO_BIN_EXE_graspd"))
}

/// Asserts the command succeeded (showing its stderr otherwise) and parses its JSON output.
fn json_of(out: std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn meshes() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("meshes")
}

#[test]
fn mesh_info_json_for_every_sample_file() {
    let mut n = 0;
    for entry in std::fs::read_dir(meshes()).unwrap() {
        let path = entry.unwrap().path();
        let out = graspd()
            .arg("mesh-info")
            .arg(&path)
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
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
            assert!(v.get(key).is_some(), "{}: missing {key}", path.display());
        }
        assert_eq!(v["watertight"], true, "{}", path.display());
        assert!(v["volume"].as_f64().unwrap() > 0.0);
        n += 1;
    }
    assert!(n >= 10, "expected the generated sample files, found {n}");
}

#[test]
fn units_flag_scales_and_warns() {
    let out = graspd()
        .args(["mesh-info", "--units", "mm", "--json"])
        .arg(meshes().join("box.stl"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let vol = v["volume"].as_f64().unwrap();
    assert!((vol - 1.2e-4 * 1e-9).abs() < 1e-15, "{vol}");
    let warnings = v["warnings"].to_string();
    assert!(
        warnings.contains("mm") || warnings.contains("units"),
        "{warnings}"
    );
}

#[test]
fn score_box_grasps_json() {
    let dir = tempfile::tempdir().unwrap();
    let grasps = dir.path().join("g.json");
    std::fs::write(
        &grasps,
        r#"{"grasps": [
            {"contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]},
            {"contacts": [[0.025, -0.01, 0.03], [0.025, 0.01, 0.03]], "normals": [[1,0,0],[1,0,0]]},
            {"tip_pose": [[-1,0,0,0],[0,1,0,0],[0,0,-1,0.03],[0,0,0,1]], "opening": 0.07, "trials": [1]}
        ]}"#,
    )
    .unwrap();
    let v = json_of(
        graspd()
            .args(["score", "--json", "--samples", "200", "--mesh"])
            .arg(meshes().join("box.stl"))
            .arg("--grasps")
            .arg(&grasps)
            .output()
            .unwrap(),
    );
    let r = v["results"].as_array().unwrap();
    assert_eq!(r.len(), 3);
    assert_eq!(r[0]["force_closure"], true);
    assert_eq!(r[0]["normals_from"], "mesh");
    let expect = 0.25 * 9.81 * 5f64.sqrt();
    assert!((r[0]["gravity_resistance"].as_f64().unwrap() - expect).abs() < 1e-3);
    assert_eq!(r[1]["force_closure"], false);
    assert_eq!(r[1]["ferrari_canny_exact"], 0.0);
    let msg = r[1]["force_closure_detail"]["failures"][0]["message"]
        .as_str()
        .unwrap();
    assert!(msg.contains("friction cone"), "{msg}");
    // The tip pose closes along world y (the box is 4 cm deep).
    assert_eq!(r[2]["normals_from"], "closing_fingers");
    let c = &r[2]["contacts"];
    assert!(
        (c[0][1].as_f64().unwrap() + 0.02).abs() < 1e-6
            && (c[1][1].as_f64().unwrap() - 0.02).abs() < 1e-6
    );
    let rfc = &r[2]["robust_force_closure"];
    assert!(rfc["ci95"][0].as_f64().unwrap() <= rfc["p"].as_f64().unwrap());
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
    let out = graspd().arg("mesh-info").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("line 3") && err.contains("out of range"),
        "{err}"
    );

    let grasps = dir.path().join("g.json");
    std::fs::write(&grasps, r#"{"grasps": [{"contacts": [[0,0,0]]}]}"#).unwrap();
    let out = graspd()
        .arg("score")
        .arg("--mesh")
        .arg(meshes().join("box.stl"))
        .arg("--grasps")
        .arg(&grasps)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("exactly 2 points"));

    let out = graspd()
        .arg("score")
        .args(["--mu=-1", "--mesh"])
        .arg(meshes().join("box.stl"))
        .arg("--grasps")
        .arg(&grasps)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("mu"));
}

#[test]
fn evaluate_reports_predictive_power() {
    let dir = tempfile::tempdir().unwrap();
    let grasps = dir.path().join("trials.json");
    std::fs::write(
        &grasps,
        r#"{"grasps": [
            {"object": "box", "mesh": "box.stl", "contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]], "trials": [1,1,1,1,1]},
            {"object": "box", "mesh": "box.stl", "contacts": [[-0.025, 0.015, 0.05], [0.025, -0.015, 0.01]], "trials": [1,0,0,0,0]},
            {"object": "box", "mesh": "box.stl", "contacts": [[-0.025, 0.0, 0.055], [0.025, 0.0, 0.03]], "trials": [1,1,0,0,0]}
        ]}"#,
    )
    .unwrap();
    let v = json_of(
        graspd()
            .args(["evaluate", "--samples", "200", "--json"])
            .arg(&grasps)
            .arg("--mesh-dir")
            .arg(meshes())
            .output()
            .unwrap(),
    );
    assert_eq!(v["rows"].as_array().unwrap().len(), 3);
    let rho = v["predictive_power"]["robust_force_closure"]["spearman_all"]
        .as_f64()
        .unwrap();
    assert!((-1.0..=1.0).contains(&rho));
    let text = graspd()
        .args(["evaluate", "--samples", "100"])
        .arg(&grasps)
        .arg("--mesh-dir")
        .arg(meshes())
        .output()
        .unwrap();
    let s = String::from_utf8_lossy(&text.stdout);
    assert!(s.contains("Spearman") && s.contains("ROC AUC"), "{s}");
}

#[test]
fn gen_meshes_reproduces_committed_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = graspd()
        .args(["gen-meshes", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    for entry in std::fs::read_dir(dir.path()).unwrap() {
        let p = entry.unwrap().path();
        let committed = meshes().join(p.file_name().unwrap());
        assert_eq!(
            std::fs::read(&p).unwrap(),
            std::fs::read(&committed).unwrap(),
            "{} differs from the generator",
            committed.display()
        );
    }
}

#[test]
fn plan_json_and_glb_export() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("plan.glb");
    let v = json_of(
        graspd()
            .args([
                "plan",
                "--candidates",
                "100",
                "--samples",
                "100",
                "--top",
                "3",
                "--d-theta",
                "0.01",
                "--json",
                "--mesh",
            ])
            .arg(meshes().join("pawn.obj"))
            .arg("--export")
            .arg(&glb)
            .output()
            .unwrap(),
    );
    let grasps = v["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty() && grasps.len() <= 3);
    for g in grasps {
        for key in [
            "contacts",
            "normals",
            "opening",
            "tip_pose",
            "position",
            "quaternion",
            "approach_angle",
            "clearance_margin",
            "metrics",
        ] {
            assert!(g.get(key).is_some(), "missing {key}");
        }
        let q: Vec<f64> = g["quaternion"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!((q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9);
    }
    assert_eq!(v["gripper"]["name"], "sawyer");
    let bytes = std::fs::read(&glb).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    gltf::Gltf::from_slice(&bytes).unwrap();

    // Custom gripper file, and a clear error for a bad one.
    let g = dir.path().join("g.json");
    let mut custom: serde_json::Value = v["gripper"].clone();
    custom["name"] = "custom".into();
    std::fs::write(&g, custom.to_string()).unwrap();
    let out = graspd()
        .args([
            "plan",
            "--candidates",
            "50",
            "--samples",
            "50",
            "--d-theta",
            "0.02",
            "--json",
            "--mesh",
        ])
        .arg(meshes().join("box.stl"))
        .arg("--gripper")
        .arg(&g)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    custom["min_opening"] = 0.2.into();
    std::fs::write(&g, custom.to_string()).unwrap();
    let out = graspd()
        .args(["plan", "--mesh"])
        .arg(meshes().join("box.stl"))
        .arg("--gripper")
        .arg(&g)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("min_opening"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn score_checks_tip_pose_collisions_with_a_gripper() {
    let dir = tempfile::tempdir().unwrap();
    let grasps = dir.path().join("g.json");
    // From above across the box's 4 cm depth (free), and from below the table (collides).
    std::fs::write(
        &grasps,
        r#"{"grasps": [
            {"tip_pose": [[-1,0,0,0],[0,1,0,0],[0,0,-1,0.03],[0,0,0,1]], "opening": 0.07},
            {"tip_pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0.03],[0,0,0,1]], "opening": 0.07}
        ]}"#,
    )
    .unwrap();
    let v = json_of(
        graspd()
            .args([
                "score",
                "--json",
                "--metrics",
                "force_closure",
                "--gripper",
                "sawyer",
                "--mesh",
            ])
            .arg(meshes().join("box.stl"))
            .arg("--grasps")
            .arg(&grasps)
            .output()
            .unwrap(),
    );
    let r = &v["results"];
    assert_eq!(r[0]["collision"]["collides"], false);
    assert!(r[0]["collision"]["clearance_margin"].as_f64().unwrap() > 0.5);
    assert_eq!(r[1]["collision"]["collides"], true);
    assert_eq!(r[1]["collision"]["clearance_margin"], 0.0);
}
