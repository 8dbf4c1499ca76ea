//! The `graspd` binary end to end on the project's generated meshes.

use std::collections::HashSet;
use std::ffi::OsStr;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, ExitStatus, Stdio};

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
    // Exact Ferrari-Canny is a default metric; the L1 epsilon and the volume only when named.
    assert_eq!(r[1]["ferrari_canny_exact"], 0.0, "{}", r[1]);
    assert!(
        r[0]["ferrari_canny_exact_detail"]["certified"]
            .as_bool()
            .unwrap(),
        "{}",
        r[0]
    );
    assert!(r[1].get("ferrari_canny_l1").is_none(), "{}", r[1]);
    assert!(r[1].get("wrench_volume").is_none(), "{}", r[1]);
    let exact = json_of(
        graspd()
            .args([
                "score",
                "--json",
                "--metrics",
                "ferrari_canny_exact",
                "--mesh",
            ])
            .arg(meshes().join("box.stl"))
            .arg("--grasps")
            .arg(&grasps)
            .output()
            .unwrap(),
    );
    assert_eq!(exact["results"][1]["ferrari_canny_exact"], 0.0);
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
fn score_reports_every_grasp_and_fails_when_any_did() {
    let dir = tempfile::tempdir().unwrap();
    let grasps = dir.path().join("g.json");
    // Grasp 1's tip pose is 1 m above the box: its pads close on nothing.
    std::fs::write(
        &grasps,
        r#"{"grasps": [
            {"contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]},
            {"tip_pose": [[-1,0,0,0],[0,1,0,0],[0,0,-1,1.0],[0,0,0,1]], "opening": 0.07},
            {"tip_pose": [[-1,0,0,0],[0,1,0,0],[0,0,-1,0.03],[0,0,0,1]], "opening": 0.07}
        ]}"#,
    )
    .unwrap();
    let out = graspd()
        .args(["score", "--json", "--metrics", "force_closure", "--mesh"])
        .arg(meshes().join("box.stl"))
        .arg("--grasps")
        .arg(&grasps)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "any failed grasp fails the command"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("1 of 3 grasps could not be scored"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = v["results"].as_array().unwrap();
    assert_eq!(r.len(), 3, "every grasp has its result or its error");
    assert_eq!(r[0]["force_closure"], true);
    assert_eq!(r[1]["index"], 1);
    assert_eq!(r[1]["error"]["kind"], "invalid_argument");
    assert_eq!(r[1]["error"]["field"], "grasps[1]");
    assert!(
        r[1]["error"]["message"]
            .as_str()
            .unwrap()
            .contains("nothing"),
        "{}",
        r[1]
    );
    assert_eq!(r[2]["force_closure"], true);
    assert_eq!(r[2]["normals_from"], "closing_fingers");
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

/// The long flags `graspd <command> --help` defines, in order: the first word of each option
/// line (`      --mesh <MESH>`, `  -h, --help`).
fn help_flags(command: &str) -> Vec<String> {
    let out = graspd().args([command, "--help"]).output().unwrap();
    assert!(out.status.success(), "{command} --help failed");
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|line| {
            let line = line.trim_start();
            let line = match line.split_once(", ") {
                Some((short, rest)) if short.len() == 2 && short.starts_with('-') => rest,
                _ => line,
            };
            let flag = line.split([' ', '=']).next()?;
            (flag.starts_with("--") && flag.len() > 2).then(|| flag.to_string())
        })
        .collect()
}

/// The long flags named in `text` (`--name`, then lowercase letters, digits or dashes).
fn flags_in(text: &str) -> HashSet<String> {
    let mut flags = HashSet::new();
    let mut rest = text;
    while let Some(at) = rest.find("--") {
        let name: String = rest[at + 2..]
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '-')
            .collect();
        if !name.is_empty() {
            flags.insert(format!("--{name}"));
        }
        rest = &rest[at + 2 + name.len()..];
    }
    flags
}

#[test]
fn each_command_offers_exactly_its_flags_once() {
    let plan = help_flags("plan");
    let score = help_flags("score");
    let evaluate = help_flags("evaluate");
    for (command, flags) in [("plan", &plan), ("score", &score), ("evaluate", &evaluate)] {
        let mut seen = HashSet::new();
        for f in flags {
            assert!(
                seen.insert(f),
                "`{command} --help` lists {f} more than once"
            );
        }
    }
    // The shared metric and mesh settings are in all three (evaluate has --eval-frame).
    for f in [
        "--mu",
        "--gamma",
        "--samples",
        "--rfc-mode",
        "--seed",
        "--units",
    ] {
        for (command, flags) in [("plan", &plan), ("score", &score), ("evaluate", &evaluate)] {
            assert!(flags.iter().any(|x| x == f), "`{command} --help` lacks {f}");
        }
    }
    let has = |flags: &[String], f: &str| flags.iter().any(|x| x == f);
    // A plan computes each grasp's opening and names its gripper once.
    assert!(has(&plan, "--gripper") && has(&plan, "--frame"));
    assert!(!has(&plan, "--opening"), "{plan:?}");
    // score checks given tip poses: at an opening, against a gripper.
    assert!(has(&score, "--gripper") && has(&score, "--opening") && has(&score, "--frame"));
    // evaluate always uses its --eval-frame and reports no collisions.
    assert!(has(&evaluate, "--opening") && has(&evaluate, "--eval-frame"));
    assert!(!has(&evaluate, "--frame") && !has(&evaluate, "--gripper"));
}

#[test]
fn readme_command_line_section_matches_plan_and_score_flags() {
    let readme =
        std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("README.md"))
            .unwrap();
    let start = readme
        .find("\n## Command line")
        .expect("a Command line section");
    let section = &readme[start + 1..];
    let section = &section[..section.find("\n## ").unwrap_or(section.len())];
    let paragraph = |head: &str| {
        let at = section.find(head).unwrap_or_else(|| panic!("no {head:?}"));
        let p = &section[at..];
        p[..p.find("\n\n").unwrap_or(p.len())].to_string()
    };
    let named = flags_in(section);
    for command in ["plan", "score"] {
        let offered: HashSet<String> = help_flags(command)
            .into_iter()
            .filter(|f| f != "--help")
            .collect();
        // Every flag the command offers is documented ...
        for f in &offered {
            assert!(
                named.contains(f),
                "README's Command line section omits {command} {f}"
            );
        }
        // ... and every flag its paragraph names is one it offers.
        for f in flags_in(&paragraph(&format!("`{command}` options:"))) {
            assert!(
                offered.contains(&f),
                "README: `{command}` options name {f}, which {command} does not offer"
            );
        }
    }
}

/// Runs `graspd args` reading `stdin` on its standard input, with its stdout pipe closed by
/// the reader before the command can print anything: the mesh, read from `/dev/stdin`, is
/// only sent once the pipe is closed, so the first write fails with EPIPE. Returns the exit
/// status and stderr.
#[cfg(unix)]
fn run_with_stdout_closed(args: &[&OsStr], stdin: &[u8]) -> (ExitStatus, String) {
    let mut child = graspd()
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut input = child.stdin.take().unwrap();
    // The command may have failed before reading: ignore a broken pipe here.
    let _ = input.write_all(stdin);
    drop(input);
    let out = child.wait_with_output().unwrap();
    (
        out.status,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[cfg(unix)]
fn assert_quiet_exit(what: &str, (status, stderr): (ExitStatus, String)) {
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{what}: panicked on a closed stdout:\n{stderr}"
    );
    assert_eq!(stderr, "", "{what}: wrote to stderr on a closed stdout");
    assert_eq!(status.code(), Some(0), "{what}: {status}");
}

#[cfg(unix)]
#[test]
fn every_command_exits_quietly_on_a_closed_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let box_stl = std::fs::read(meshes().join("box.stl")).unwrap();
    let stdin = OsStr::new("/dev/stdin");
    let grasps = dir.path().join("g.json");
    std::fs::write(
        &grasps,
        r#"{"grasps": [
            {"object": "box", "mesh": "/dev/stdin", "contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]], "trials": [1,1,1,1,1]},
            {"object": "box", "mesh": "/dev/stdin", "contacts": [[-0.025, 0.015, 0.05], [0.025, -0.015, 0.01]], "trials": [1,0,0,0,0]}
        ]}"#,
    )
    .unwrap();
    let g = grasps.as_os_str();
    let small = ["--samples", "50"].map(OsStr::new);
    let runs: Vec<(&str, Vec<&OsStr>)> = vec![
        ("mesh-info", vec![OsStr::new("mesh-info"), stdin]),
        (
            "mesh-info --json",
            vec!["mesh-info", "--json"]
                .into_iter()
                .map(OsStr::new)
                .chain([stdin])
                .collect(),
        ),
        (
            "score",
            [
                OsStr::new("score"),
                OsStr::new("--mesh"),
                stdin,
                OsStr::new("--grasps"),
                g,
            ]
            .into_iter()
            .chain(small)
            .collect(),
        ),
        (
            "score --json",
            [
                OsStr::new("score"),
                OsStr::new("--json"),
                OsStr::new("--mesh"),
                stdin,
                OsStr::new("--grasps"),
                g,
            ]
            .into_iter()
            .chain(small)
            .collect(),
        ),
        (
            "evaluate",
            [OsStr::new("evaluate"), g]
                .into_iter()
                .chain(small)
                .collect(),
        ),
        (
            "evaluate --json",
            [OsStr::new("evaluate"), OsStr::new("--json"), g]
                .into_iter()
                .chain(small)
                .collect(),
        ),
        (
            "plan",
            ["plan", "--candidates", "50", "--d-theta", "0.02", "--mesh"]
                .into_iter()
                .map(OsStr::new)
                .chain([stdin])
                .chain(small)
                .collect(),
        ),
        (
            "plan --json",
            [
                "plan",
                "--json",
                "--candidates",
                "50",
                "--d-theta",
                "0.02",
                "--mesh",
            ]
            .into_iter()
            .map(OsStr::new)
            .chain([stdin])
            .chain(small)
            .collect(),
        ),
    ];
    for (what, args) in runs {
        assert_quiet_exit(what, run_with_stdout_closed(&args, &box_stl));
    }
    // gen-meshes reads nothing: it writes its files (milliseconds) before it prints.
    let out = dir.path().join("meshes");
    assert_quiet_exit(
        "gen-meshes",
        run_with_stdout_closed(
            &[
                OsStr::new("gen-meshes"),
                OsStr::new("--out"),
                out.as_os_str(),
            ],
            &[],
        ),
    );
}

#[cfg(unix)]
#[test]
fn score_exits_quietly_when_stdout_closes_after_the_first_bytes() {
    // 1500 grasps print about 3 MB of JSON, far more than a pipe holds (64 KiB by default,
    // 1 MiB at most unprivileged): the command is still writing when the reader goes away.
    let dir = tempfile::tempdir().unwrap();
    let grasps = dir.path().join("g.json");
    let one = r#"{"contacts": [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]}"#;
    std::fs::write(
        &grasps,
        format!(r#"{{"grasps": [{}]}}"#, vec![one; 1500].join(",")),
    )
    .unwrap();
    let score = || {
        let mut c = graspd();
        c.args([
            "score",
            "--json",
            "--metrics",
            "force_closure,gravity_resistance",
        ])
        .arg("--mesh")
        .arg(meshes().join("box.stl"))
        .arg("--grasps")
        .arg(&grasps)
        .env("RUST_BACKTRACE", "1");
        c
    };
    let full = score().output().unwrap();
    assert!(full.status.success());
    assert!(full.stdout.len() > 2 << 20, "{} bytes", full.stdout.len());

    let mut child = score()
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 100];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    assert_eq!(&first[..], &full.stdout[..100]);
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_quiet_exit(
        "score --json | head -c 100",
        (
            out.status,
            String::from_utf8_lossy(&out.stderr).into_owned(),
        ),
    );
}
