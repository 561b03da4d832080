//! The `worker` command line as a user runs it: files written, messages on bad input, and
//! results identical across processes.

mod common;
use common::*;
use std::path::Path;

#[test]
fn simulate_writes_a_trajectory_and_a_result() {
    let dir = scratch("simulate");
    let out = simulate(&dir, &[]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let summary = text(&out.stdout);
    assert!(
        summary.contains("spider9") && summary.contains("fitness") && summary.contains("δ"),
        "{summary}"
    );

    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x,y,z,heading"));
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 51, "10 Hz over 5 s, T0 included");
    assert_eq!(rows[0][0], 0.0);
    assert!((rows[0][4] + std::f64::consts::FRAC_PI_2).abs() < 0.05, "the robot starts facing -y");

    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    for key in [
        "fitness",
        "delta",
        "delta_deg",
        "dist_projection",
        "penalty",
        "length_tra",
        "target_deg",
        "valid",
        "reason",
        "sim_seconds",
        "wall_seconds",
    ] {
        assert!(result.get(key).is_some(), "result.json lacks {key}: {result}");
    }
    assert_eq!(result["valid"], true);
    assert_eq!(result["reason"], serde_json::Value::Null);
    assert_eq!(result["target_deg"], -20.0);
    assert_eq!(result["sim_seconds"], 5.0);
    assert!(result["fitness"].as_f64().unwrap().is_finite());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn two_processes_give_bit_identical_results() {
    let (a, b) = (scratch("det-a"), scratch("det-b"));
    assert!(simulate(&a, &[]).status.success());
    assert!(simulate(&b, &[]).status.success());
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&a, "trajectory.csv"), read(&b, "trajectory.csv"));
    let fitness = |d: &Path| {
        serde_json::from_str::<serde_json::Value>(&read(d, "result.json")).unwrap()["fitness"]
            .clone()
    };
    assert_eq!(fitness(&a), fitness(&b));
    // And equal to the same evaluation in this process.
    let body = protocol::robot_file::builtin("spider9").unwrap();
    let layout = protocol::Layout::new(&body, &Default::default(), Default::default()).unwrap();
    let mut profile = protocol::SimProfile::default();
    profile.timing.duration_seconds = 5.0;
    let request = protocol::EvaluationRequest {
        controller: sim::controller::random(&body, &layout, 9),
        body,
        target_deg: -20.0,
        profile,
    };
    let here = sim::evaluate::evaluate(&request).unwrap();
    assert_eq!(worker::output::trajectory_csv(&here.trajectory), read(&a, "trajectory.csv"));
    std::fs::remove_dir_all(a).unwrap();
    std::fs::remove_dir_all(b).unwrap();
}

#[test]
fn a_controller_file_drives_the_robot() {
    let dir = scratch("controller");
    let file = spider9_controller_file(&dir);
    let from_file = dir.join("from-file");
    let out = simulate(&from_file, &["--controller", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let random = dir.join("random");
    assert!(simulate(&random, &[]).status.success());
    // The file holds seed 9's random controller, so the runs agree.
    assert_eq!(
        std::fs::read_to_string(from_file.join("trajectory.csv")).unwrap(),
        std::fs::read_to_string(random.join("trajectory.csv")).unwrap()
    );

    // A controller for another robot is refused, naming the mismatch.
    let gecko = protocol::robot_file::builtin("gecko7").unwrap();
    let other = sim::controller::random(
        &gecko,
        &protocol::Layout::new(&gecko, &Default::default(), Default::default()).unwrap(),
        1,
    );
    std::fs::write(&file, serde_json::to_string(&other).unwrap()).unwrap();
    let out = simulate(&dir.join("x"), &["--controller", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("hinges"), "{}", text(&out.stderr));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_input_gets_a_clear_message_and_a_non_zero_exit() {
    let dir = scratch("bad");
    let out_dir = dir.join("out");
    let o = out_dir.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["simulate", "spider9", "--out", o], "--target"),
        (vec!["simulate", "spider9", "--target", "north", "--out", o], "north"),
        (vec!["simulate", "nosuchbot", "--target", "0", "--out", o], "built-in robots"),
        (
            vec![
                "simulate",
                "spider9",
                "--target",
                "0",
                "--controller",
                "/nonexistent/cpg.json",
                "--out",
                o,
            ],
            "/nonexistent/cpg.json",
        ),
        (
            vec!["simulate", "spider9", "--target", "0", "--step-hz", "100", "--out", o],
            "controller_hz",
        ),
        (
            vec!["simulate", "spider9", "--target", "0", "--set", "servo.gain=3", "--out", o],
            "p_gain",
        ),
        (vec!["simulate", "spider9", "--target", "1000", "--out", o], "target"),
        (vec!["bench", "spider9", "--joints", "springs"], "springs"),
        (
            vec!["bench", "spider9", "--mujoco-python", "/nonexistent/python"],
            "cannot run /nonexistent/python",
        ),
        (
            vec!["bench", "spider9", "--mujoco-python", "python3", "--mujoco-dir", "/nonexistent"],
            "mujoco_time.py is not there",
        ),
        (vec!["body"], "ROBOT"),
        (vec!["step-check", "/nonexistent-run", "--step-hz", "80"], "/nonexistent-run/body.json"),
    ];
    for (args, needle) in cases {
        let out = worker(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = text(&out.stderr);
        assert!(err.contains(needle), "{args:?}: expected `{needle}` in: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }

    let robot = dir.join("broken.yaml");
    std::fs::write(&robot, "body:\n  id: Core\n  type: Core\n  children:\n    2:\n      id: Wheel0\n      type: Wheel\n").unwrap();
    let out = worker(&["simulate", robot.to_str().unwrap(), "--target", "0", "--out", o]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("broken.yaml")
            && err.contains("Wheel0")
            && err.contains("Core/2:Wheel0")
            && err.contains("unknown module type"),
        "{err}"
    );
    assert!(!out_dir.join("result.json").exists(), "nothing is written for bad input");

    // A body that folds back onto its core parses, but cannot be laid out.
    let folded = dir.join("folded.yaml");
    std::fs::write(
        &folded,
        "body:\n  id: Core\n  type: Core\n  children:\n    2:\n      id: A\n      type: FixedBrick\n      children:\n        2:\n          id: B\n          type: FixedBrick\n          children:\n            2:\n              id: C\n              type: FixedBrick\n              children:\n                2: {id: D, type: FixedBrick}\n",
    )
    .unwrap();
    for args in [
        vec!["bench", folded.to_str().unwrap(), "--evaluations", "1"],
        vec!["simulate", folded.to_str().unwrap(), "--target", "0", "--out", o],
    ] {
        let out = worker(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = text(&out.stderr);
        assert!(
            err.contains("module `D`") && err.contains("already taken by `Core`"),
            "{args:?}: {err}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn body_json_has_the_documented_shape() {
    let out = worker(&["body", "spider9", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["robot"], "spider9");
    let modules = v["modules"].as_array().unwrap();
    assert_eq!(modules.len(), 17);
    let core = &modules[0];
    assert_eq!(core["type"], "Core");
    assert_eq!(core["parent"], serde_json::Value::Null);
    assert_eq!(core["slot"], serde_json::Value::Null);
    assert_eq!(core["joint"], serde_json::Value::Null);
    assert_eq!(core["grid"], serde_json::json!([0, 0]));
    let hip = &modules[1];
    assert_eq!(hip["id"], "Leg00Joint");
    assert_eq!(hip["type"], "ActiveHinge");
    assert_eq!(hip["parent"], "Core");
    assert_eq!(hip["slot"], 0);
    assert_eq!(hip["joint"]["axis"], serde_json::json!([0.0, 0.0, 1.0]));
    assert_eq!(hip["rotation"].as_array().unwrap().len(), 3);
    let anchor: Vec<f64> =
        hip["joint"]["anchor"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((anchor[1] + 0.06015).abs() < 1e-9, "{anchor:?}");
    let couplings = v["couplings"].as_array().unwrap();
    assert_eq!(couplings.len(), 10);
    let mut pairs: Vec<(String, String)> = couplings
        .iter()
        .map(|c| {
            let (a, b) = (c[0].as_str().unwrap().to_string(), c[1].as_str().unwrap().to_string());
            if a < b { (a, b) } else { (b, a) }
        })
        .collect();
    pairs.sort();
    pairs.dedup();
    assert_eq!(pairs.len(), 10, "each coupled pair once");

    assert_eq!(v["coupling_rule"], "common-module");

    let top = worker(&["body", "gecko7"]);
    assert!(top.status.success());
    let listing = text(&top.stdout);
    assert!(
        listing.contains("gecko7: 13 modules, 6 hinges, 7 couplings (common-module rule)"),
        "{listing}"
    );
    assert_eq!(
        listing
            .lines()
            .skip_while(|l| !l.starts_with("Couplings (common-module rule):"))
            .skip(1)
            .filter(|l| l.contains(" <-> "))
            .count(),
        7,
        "{listing}"
    );
    let grid = worker(&["body", "gecko7", "--couplings", "grid-distance-2"]);
    assert!(
        text(&grid.stdout).contains("7 couplings (grid-distance-2 rule)"),
        "{}",
        text(&grid.stdout)
    );
    let bad = worker(&["body", "gecko7", "--couplings", "grid"]);
    assert!(
        !bad.status.success() && text(&bad.stderr).contains("common-module"),
        "{}",
        text(&bad.stderr)
    );
}

#[test]
fn the_profile_prints_and_reads_back() {
    let dir = scratch("profile");
    let out = worker(&["profile", "--set", "servo.p_gain=2.5"]);
    assert!(out.status.success());
    let file = dir.join("p.toml");
    std::fs::write(&file, &out.stdout).unwrap();
    let read: protocol::SimProfile = toml::from_str(&text(&out.stdout)).unwrap();
    assert_eq!(read.servo.p_gain, 2.5);
    let again = worker(&["profile", "--profile", file.to_str().unwrap()]);
    assert_eq!(again.stdout, out.stdout);
    std::fs::write(&file, "version = 1\n[physics]\nstep_hz = 120\n").unwrap();
    let bad = worker(&["profile", "--profile", file.to_str().unwrap()]);
    assert!(!bad.status.success());
    assert!(text(&bad.stderr).contains("p.toml"), "{}", text(&bad.stderr));
    std::fs::remove_dir_all(dir).unwrap();
}
