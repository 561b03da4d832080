//! The `worker` command line as a user runs it: files written, messages on bad input, and
//! results identical across processes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn worker(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_worker")).args(args).output().expect("the worker binary runs")
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dirloco-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn simulate(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "simulate",
        "spider9",
        "--target",
        "-20",
        "--duration",
        "5",
        "--seed",
        "9",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    worker(&args)
}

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

/// spider9's random controller of seed 9, written as a controller file in `dir`.
fn spider9_controller_file(dir: &Path) -> PathBuf {
    let body = protocol::robot_file::builtin("spider9").unwrap();
    let layout = protocol::Layout::new(&body, &Default::default(), Default::default()).unwrap();
    let params = sim::controller::random(&body, &layout, 9);
    let file = dir.join("cpg.json");
    std::fs::write(&file, serde_json::to_string_pretty(&params).unwrap()).unwrap();
    file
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

#[test]
fn cpg_explains_a_controller_hinge_by_hinge() {
    // gecko7's hinges: the first oscillates at 0.5 Hz, the second is pinned by a diverging
    // oscillator (same-sign weights), the third by a large output bias, the fourth barely
    // moves, and the rest are copies of the first.
    let body = text(&worker(&["body", "gecko7", "--json"]).stdout);
    let body: serde_json::Value = serde_json::from_str(&body).unwrap();
    let hinges: Vec<String> = body["modules"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| !m["joint"].is_null())
        .map(|m| m["id"].as_str().unwrap().to_string())
        .collect();
    assert!(hinges.len() >= 5, "{hinges:?}");
    let pi = std::f64::consts::PI;
    let shapes =
        [(pi, -pi, 1.0, 0.0), (1.0, 2.0, 1.0, 0.0), (1.0, -1.0, 1.0, 5.0), (1.0, -1.0, 0.05, 0.0)];
    let oscillators: Vec<serde_json::Value> = hinges
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let (w_xy, w_yx, gain, bias_o) = if i < shapes.len() { shapes[i] } else { shapes[0] };
            serde_json::json!({"hinge": h, "w_xy": w_xy, "w_yx": w_yx, "w_xo": 1.0, "bias_x": 0.0, "bias_y": 0.0, "bias_o": bias_o, "gain": gain})
        })
        .collect();
    let dir = scratch("cpg");
    let file = dir.join("controller.json");
    std::fs::write(
        &file,
        serde_json::json!({"oscillators": oscillators, "couplings": []}).to_string(),
    )
    .unwrap();

    let out = worker(&["cpg", "gecko7", "--controller", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    let oscillating = 1 + hinges.len() - shapes.len();
    assert!(
        table.contains(&format!("{oscillating} of {} hinges oscillate", hinges.len())),
        "{table}"
    );
    assert!(
        table.contains("pinned") && table.contains("still") && table.contains("positive real part"),
        "{table}"
    );

    let out = worker(&["cpg", "gecko7", "--controller", file.to_str().unwrap(), "--json"]);
    let report: serde_json::Value = serde_json::from_str(&text(&out.stdout)).unwrap();
    let motions: Vec<&str> = report["hinges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["motion"].as_str().unwrap())
        .collect();
    assert_eq!(&motions[..4], ["oscillating", "pinned", "pinned", "still"]);
    assert!((report["hinges"][0]["frequency_hz"].as_f64().unwrap() - 0.5).abs() < 0.05);
    assert_eq!(report["eigenvalues"].as_array().unwrap().len(), 2 * hinges.len());

    // A controller for another body is refused, naming what is wrong.
    let out = worker(&["cpg", "spider9", "--controller", file.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("hinge") || text(&out.stderr).contains("oscillator"),
        "{}",
        text(&out.stderr)
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn perturb_probes_the_neighbours_of_a_controller() {
    let dir = scratch("perturb");
    let file = spider9_controller_file(&dir);
    let run = |relative: &str| {
        let out = worker(&[
            "perturb",
            "spider9",
            "--target",
            "-20",
            "--controller",
            file.to_str().unwrap(),
            "--relative",
            relative,
            "--probes",
            "3",
            "--duration",
            "5",
        ]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        text(&out.stdout)
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().to_string())
            .collect::<Vec<_>>()
    };
    let same = run("0");
    assert_eq!(same.len(), 4, "the original and 3 neighbours");
    assert!(same.iter().all(|f| *f == same[0]), "no perturbation, no change: {same:?}");
    let moved = run("0.1");
    assert_eq!(moved[0], same[0], "the original first");
    assert!(moved[1..].iter().all(|f| *f != same[0]), "{moved:?}");
    assert_eq!(moved, run("0.1"), "seeded");
    let bad = worker(&[
        "perturb",
        "spider9",
        "--target",
        "0",
        "--controller",
        file.to_str().unwrap(),
        "--relative=-1",
    ]);
    assert!(
        !bad.status.success()
            && text(&bad.stderr).contains("--relative -1: expected a number >= 0"),
        "{}",
        text(&bad.stderr)
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn step_check_compares_learned_gaits_at_two_steps() {
    let runs = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/results/directed_suite");
    let (a, b) = (format!("{runs}/gecko7_t20_s1"), format!("{runs}/spider9_t20_s1"));
    let out = worker(&["step-check", &a, &b, "--step-hz", "120", "--factor", "2"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let printed = text(&out.stdout);
    assert!(
        printed.contains("at 120 Hz and at 240 Hz")
            && printed.contains("directed_suite/gecko7_t20_s1"),
        "{printed}"
    );
    // The summary follows from the two rows: each error is |coarse − fine| / max(|fine|, 0.05),
    // the median of two is their mean, and two gaits rank alike (+1) or reversed (−1).
    let rows: Vec<[f64; 3]> = printed
        .lines()
        .filter(|l| l.contains("directed_suite/"))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            [
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].trim_end_matches('%').parse().unwrap(),
            ]
        })
        .collect();
    assert_eq!(rows.len(), 2, "{printed}");
    for [coarse, fine, error] in &rows {
        assert!(
            (100.0 * (coarse - fine).abs() / fine.abs().max(0.05) - error).abs() < 0.2,
            "{printed}"
        );
    }
    let alike = (rows[0][0] - rows[1][0]) * (rows[0][1] - rows[1][1]) > 0.0;
    let median = (rows[0][2] + rows[1][2]) / 2.0;
    let summary = printed
        .lines()
        .find(|l| l.starts_with("2 gaits: Spearman"))
        .unwrap_or_else(|| panic!("{printed}"));
    assert!(
        summary.contains(if alike { "Spearman 1.000" } else { "Spearman -1.000" }),
        "{summary}"
    );
    let printed_median: f64 =
        summary.split("median error ").nth(1).unwrap().split('%').next().unwrap().parse().unwrap();
    assert!((printed_median - median).abs() <= 0.15, "median {median} against {summary}");
    // Fewer than the 40 gaits the test asks for never pass, whatever their figures.
    assert!(summary.ends_with("does not pass"), "{summary}");
    // The committed champion's fitness at its own step, to the last digit.
    let result = std::fs::read_to_string(format!("{a}/best/result.json")).unwrap();
    let fitness: f64 = result
        .split("\"fitness\": ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(printed.contains(&format!("{fitness:.4}")), "{fitness} in {printed}");
}
