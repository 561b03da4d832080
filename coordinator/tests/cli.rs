//! The `coordinator` command line refuses bad input clearly: every refusal names what it
//! refused and where.

mod common;
use common::*;
use std::process::Command;

#[test]
fn the_cli_refuses_bad_input_clearly() {
    let bin = env!("CARGO_BIN_EXE_coordinator");
    let dir = scratch("cli");
    let out = dir.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", "spider9", "--seed", "1", "--out", out], "--target"),
        (vec!["run", "nosuch", "--target", "0", "--seed", "1", "--out", out], "built-in robots"),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--seed",
                "1",
                "--population",
                "1",
                "--out",
                out,
            ],
            "population",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--seed",
                "1",
                "--config",
                "/nonexistent.toml",
                "--out",
                out,
            ],
            "/nonexistent.toml",
        ),
        (vec!["replay", "/nonexistent-run"], "run folder"),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--seed",
                "1",
                "--local-workers",
                "0",
                "--out",
                out,
            ],
            "--listen",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--seed",
                "1",
                "--cluster",
                "a/b",
                "--out",
                out,
            ],
            "cluster name",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--seed",
                "1",
                "--eval-timeout",
                "0",
                "--out",
                out,
            ],
            "--eval-timeout",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--seed",
                "1",
                "--verify-share",
                "1.5",
                "--out",
                out,
            ],
            "--verify-share 1.5",
        ),
        (vec!["suite", "/nonexistent.toml", "--out", out], "/nonexistent.toml"),
        (vec!["report", "/nonexistent-suite"], "/nonexistent-suite"),
        (vec!["view", "/nonexistent-run/best"], "neither a run's best/ folder nor a run folder"),
        (vec!["bench", "--jobs", "0"], "--jobs"),
        (vec!["bench", "--profile", "/nonexistent-profile.toml"], "/nonexistent-profile.toml"),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--set",
                "mutation.weight_sigma=0.2",
                "--out",
                out,
            ],
            "starts with experiment.",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--set",
                "experiment.mutation.sigma=0.2",
                "--out",
                out,
            ],
            "weight_sigma",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--set",
                "experiment.evolution.mutation_probability=2",
                "--out",
                out,
            ],
            "mutation_probability",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--set",
                "profile.servo.p_gain=fast",
                "--out",
                out,
            ],
            "p_gain",
        ),
        (
            vec!["run", "spider9", "--target", "0", "--learner", "annealing", "--out", out],
            "possible values: hyperneat, random, cmaes, nsga2, bo",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--set",
                "experiment.direct.bias_limit=-1",
                "--out",
                out,
            ],
            "direct.bias_limit",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--set",
                "experiment.cmaes.initial_sigma=0",
                "--out",
                out,
            ],
            "cmaes.initial_sigma",
        ),
        (
            vec![
                "run",
                "spider9",
                "--target",
                "0",
                "--set",
                "experiment.bo.gp_starts=1",
                "--out",
                out,
            ],
            "bo.gp_starts",
        ),
    ];
    for (args, needle) in cases {
        let o = Command::new(bin).args(&args).output().unwrap();
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle) && !err.contains("panicked"), "{args:?}: {err}");
    }
    let o = Command::new(bin)
        .args([
            "run",
            "gecko7",
            "--target",
            "10",
            "--seed",
            "3",
            "--generations",
            "2",
            "--population",
            "4",
            "--duration",
            "2",
            "--out",
            out,
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("seed 3"), "the seed is printed");
    assert!(String::from_utf8_lossy(&o.stdout).contains("generation 1 best"));
    // One target or several, a run goes into OUT/<robot>_t<target>_s<seed>/.
    let run_dir = dir.join("gecko7_t10_s3");
    let run_folder = run_dir.to_str().unwrap();
    assert!(run_dir.join("config.toml").is_file());
    // It writes the replay page and says where it and the figures are.
    assert!(run_dir.join("best/viewer.html").is_file());
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains(&format!("{run_folder}/best/viewer.html"))
            && said.contains(&format!("{run_folder}/delta.png")),
        "{said}"
    );
    let again = Command::new(bin)
        .args(["run", "gecko7", "--target", "10", "--seed", "3", "--out", out])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&again.stderr).contains("already holds a run"));
    // A run folder given as OUT is named, with the --out that continues it.
    let inside = Command::new(bin)
        .args(["run", "gecko7", "--target", "10", "--seed", "3", "--resume", "--out", run_folder])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&inside.stderr);
    assert!(
        !inside.status.success()
            && err.contains("is itself a run folder")
            && err.contains(&format!("--out {out}")),
        "{err}"
    );
    let r = Command::new(bin).args(["replay", run_folder]).output().unwrap();
    assert!(r.status.success() && String::from_utf8_lossy(&r.stdout).contains("exactly"));
    // bench takes the sim profile of --profile.
    let mut short = protocol::SimProfile::default();
    short.timing.duration_seconds = 7.0;
    let profile_file = dir.join("short-profile.toml");
    std::fs::write(&profile_file, toml::to_string(&short).unwrap()).unwrap();
    let b = Command::new(bin)
        .args([
            "bench",
            "--noop",
            "--jobs",
            "4",
            "--rounds",
            "1",
            "--local-workers",
            "1",
            "--profile",
        ])
        .arg(&profile_file)
        .output()
        .unwrap();
    assert!(
        b.status.success() && String::from_utf8_lossy(&b.stdout).contains("7 s evaluations"),
        "{}{}",
        String::from_utf8_lossy(&b.stdout),
        String::from_utf8_lossy(&b.stderr)
    );
    // Without --seed: seed 1, printed and stored; --set values are stored too.
    let unseeded = dir.join("unseeded");
    let o = Command::new(bin)
        .args([
            "run",
            "gecko7",
            "--target",
            "10",
            "--generations",
            "1",
            "--population",
            "4",
            "--duration",
            "2",
        ])
        .args([
            "--set",
            "experiment.mutation.weight_sigma=0.25",
            "--set",
            "profile.servo.p_gain=3",
            "--out",
        ])
        .arg(&unseeded)
        .output()
        .unwrap();
    assert!(
        o.status.success() && String::from_utf8_lossy(&o.stderr).contains("seed 1,"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stored = std::fs::read_to_string(unseeded.join("gecko7_t10_s1/config.toml")).unwrap();
    assert!(
        stored.contains("seed = 1\n")
            && stored.contains("weight_sigma = 0.25\n")
            && stored.contains("p_gain = 3.0\n"),
        "{stored}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
