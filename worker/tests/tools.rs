//! The worker's tools for a researcher: `cpg` explains a controller hinge by hinge, `perturb`
//! probes its neighbours, `step-check` compares learned gaits at two physics steps.

mod common;
use common::*;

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
