//! `coordinator evolve`: a small body evolution is the same with 1 and 3 workers and after
//! kill -9 and --resume; Lamarckian children start from their parents; a bad evolve config is
//! refused with its key named; committed evolutions resume with their own command and stay as
//! committed.

use harness::evolutions::*;
use harness::*;
use std::time::Duration;

#[test]
fn an_evolution_is_the_same_with_any_workers_and_after_kill_and_resume() {
    let dir = scratch("evolve");
    evolve(&dir, "one", "1", &[]).wait_success(Duration::from_secs(600));
    let generations = read(&dir.join("one/generations.csv"));
    assert_eq!(generations.lines().count(), 1 + 4, "{generations}");
    let bodies = read(&dir.join("one/bodies.csv"));
    // Generation 0: its 4 bodies; then each generation the 4 survivors and 3 newborns.
    assert_eq!(bodies.lines().count(), 1 + 4 + 3 * 7, "{bodies}");
    assert!(
        bodies.lines().skip(5).any(|l| l.contains(",crossover,"))
            || bodies.lines().skip(5).any(|l| l.contains("_subtree,")
                || l.contains(",rotate,")
                || l.contains(",swap_kind,"))
    );

    evolve(&dir, "three", "3", &[]).wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("three"), 4 + 3 * 3);

    // Killed within generation 2 (an infancy of it has begun), then resumed.
    let cut = evolve(&dir, "cut", "2", &[]);
    let progress = dir.join("cut/generations.csv");
    wait_for("generation 1 to end", Duration::from_secs(600), || lines(&progress) >= 3);
    cut.signal(libc::SIGKILL);
    drop(cut);
    let mut again = evolve(&dir, "cut", "2", &[]);
    assert!(!again.wait(Duration::from_secs(60)).unwrap().success());
    assert!(again.log_text().contains("--resume"), "{}", again.log_text());
    let mut changed =
        evolve(&dir, "cut", "2", &["--resume", "--set", "evolution.crossover_rate=0.2"]);
    assert!(!changed.wait(Duration::from_secs(60)).unwrap().success());
    assert!(
        changed.log_text().contains("evolution.crossover_rate: stored 0.5, now 0.2"),
        "{}",
        changed.log_text()
    );
    evolve(&dir, "cut", "2", &["--resume"]).wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("cut"), 4 + 3 * 3);
    // The best body is a robot file the worker simulates.
    let out = dir.join("simulated");
    let status = std::process::Command::new(bin("worker"))
        .args([
            "simulate",
            &dir.join("cut/best/body.json").display().to_string(),
            "--target",
            "20",
            "--duration",
            "2",
            "--out",
            &out.display().to_string(),
        ])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    assert!(dir.join("cut/best/viewer.html").is_file());
}

#[test]
fn a_lamarckian_child_evaluates_its_parents_best_first() {
    let dir = scratch("evolve-lamarck");
    evolve(&dir, "one", "1", &["--inheritance", "lamarckian"])
        .wait_success(Duration::from_secs(600));
    evolve(&dir, "three", "3", &["--inheritance", "lamarckian"])
        .wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("three"), 4 + 3 * 3);
    // Every newborn after generation 0 has a first parent, and its infancy's first batch
    // begins with that parent's champions (a run keeps three), mapped onto its body.
    for (run, config, origins) in newborn_infancies(&dir.join("one")) {
        assert_eq!(config.matches("[[inherited]]").count(), 3, "{}", run.display());
        assert_eq!(&origins[..3], ["inherited"; 3], "{}", run.display());
        assert!(origins[3..].iter().all(|o| o != "inherited"));
    }
    // The random bodies of generation 0 inherit nothing.
    assert!(!read(&dir.join("one/infancy/b00000_t20/config.toml")).contains("inherited"));
    // The folder of both is reported as a comparison of evolutions.
    let report = std::process::Command::new(bin("coordinator"))
        .args(["report", &dir.display().to_string()])
        .output()
        .unwrap();
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stderr));
    let table = read(&dir.join("report/evolutions.md"));
    let rows: Vec<&str> =
        table.lines().filter(|l| l.starts_with("| one ") || l.starts_with("| three ")).collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert!(rows.iter().all(|r| r.contains("| Lamarckian | 3 | 4 | 130 |")), "{table}");
    assert_eq!(
        rows[0].split('|').skip(7).collect::<Vec<_>>(),
        rows[1].split('|').skip(7).collect::<Vec<_>>(),
        "the same evolution, so the same figures: {table}"
    );
    assert!(
        dir.join("report/evolutions.png").is_file() && dir.join("report/evolutions.svg").is_file()
    );
}

/// HyperNEAT's Lamarckian form: a child's first generation is its parent's CPPNs (its three
/// champions lead), the same with 1 and 3 workers.
#[test]
fn a_lamarckian_hyperneat_child_starts_from_its_parents_cppns() {
    let dir = scratch("evolve-lamarck-hyperneat");
    let extra = ["--inheritance", "lamarckian", "--learner", "hyperneat"];
    evolve(&dir, "one", "1", &extra).wait_success(Duration::from_secs(600));
    evolve(&dir, "three", "3", &extra).wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("three"), 4 + 3 * 3);
    for (run, config, origins) in newborn_infancies(&dir.join("one")) {
        assert!(!config.contains("[[inherited]]"), "{}", run.display());
        // Three champions and the parent's next generation of 10, cut to the child's 10.
        let cppns = config.matches("[[inherited_cppns]]").count();
        assert!((3..=13).contains(&cppns), "{cppns} in {}", run.display());
        let inherited = origins.iter().take_while(|o| *o == "inherited").count();
        assert!(
            inherited >= 3 && origins[inherited..].iter().all(|o| o == "initial"),
            "{origins:?} in {}",
            run.display()
        );
    }
    assert!(!read(&dir.join("one/infancy/b00000_t20/config.toml")).contains("inherited"));
}

/// Lamarckian with a from-scratch infancy beside the inherited one, selection reading both:
/// the same with 1 and 3 workers; the inherited infancy inherits, the other does not.
#[test]
fn a_lamarckian_body_can_also_learn_from_scratch() {
    let dir = scratch("evolve-scratch");
    let options = [
        "--inheritance",
        "lamarckian",
        "--scratch-infancy",
        "--selection-reads",
        "all",
        "--remeasure-cap",
        "3",
        "--distinct",
    ];
    evolve(&dir, "one", "1", &options).wait_success(Duration::from_secs(600));
    evolve(&dir, "three", "3", &options).wait_success(Duration::from_secs(600));
    let runs = infancy_runs(&dir.join("one"));
    assert_same_evolution(&dir.join("one"), &dir.join("three"), runs);
    let bodies = read(&dir.join("one/bodies.csv"));
    let scratch = column(bodies.lines().next().unwrap(), "scratch_fitness");
    assert!(
        bodies.lines().skip(1).all(|l| !l.split(',').nth(scratch).unwrap().is_empty()),
        "every body learned once from scratch: {bodies}"
    );
    for (run, config, _) in newborn_infancies(&dir.join("one")) {
        assert_eq!(config.matches("[[inherited]]").count(), 3, "{}", run.display());
        let from_scratch = read(
            &run.with_file_name(format!("{}_i1", run.file_name().unwrap().to_string_lossy()))
                .join("config.toml"),
        );
        assert!(!from_scratch.contains("inherited"), "{}_i1", run.display());
    }
}

#[test]
fn a_bad_evolve_config_is_refused_with_its_key_named() {
    let dir = scratch("evolve-bad");
    for (extra, says) in [
        (&["--set", "evolution.bogus=1"][..], "no setting `bogus`"),
        (&["--set", "evolution.crossover_rate=2"][..], "crossover_rate 2 must be in [0, 1]"),
        (&["--set", "evolution.operators.limits.max_hinges=0"][..], "max_hinges 0"),
        (
            &["--set", "evolution.operators.limits.max_modules=1000000"][..],
            "at most 100 modules and 48 hinges",
        ),
        (&["--set", "colour.red=1"][..], "experiment., profile. or evolution."),
        (
            &[
                "--inheritance",
                "lamarckian",
                "--learner",
                "hyperneat",
                "--set",
                "experiment.evolution.tournament_size=0",
            ][..],
            "tournament_size",
        ),
        (&["--target", "400"][..], "targets [20.0, 400.0]: expected"),
        (&["--scratch-infancy"][..], "for Lamarckian evolutions"),
        (&["--selection", "tournament"][..], "--selection"),
        (&["--aggregate", "median"][..], "--aggregate"),
        (&["--quantile", "1.5"][..], "quantile 1.5 must be in [0, 1]"),
        (&["--remeasure-best", "2"][..], "remeasure_best 2 needs remeasure_cap"),
        (&["--infancies", "0"][..], "infancies must be at least 1"),
        (
            &["--max-evaluations", "30"][..],
            "evolution.max_evaluations 30: generation 0 alone needs 40",
        ),
        (&["--rung", "0x2"][..], "rung 1 (0x2): a rung needs at least 1 evaluation"),
        (&["--rung", "5x0.5"][..], "rung 1 (5x0.5) lasts 0.5 s, under the settling time (1 s)"),
        (&["--rung", "5"][..], "expected EVALUATIONSxSECONDS"),
        (&["--rung", "5x2", "--promote", "3/2"][..], "the fraction promoted must be in (0, 1]"),
        (&["--rung", "5x2", "--promote", "0"][..], "the fraction promoted must be in (0, 1]"),
        (&["--promote", "1/2"][..], "promote 1/2 needs rungs"),
        (
            &["--rung", "5x2", "--inheritance", "lamarckian"][..],
            "rungs are for Darwinian evolutions",
        ),
        (
            &["--rung", "5x2", "--max-simulated-hours", "0.01"][..],
            "max_simulated_seconds 36: generation 0 alone may simulate",
        ),
        (&["--max-simulated-hours=-1"][..], "--max-simulated-hours -1"),
    ] {
        let mut p = evolve(&dir, "bad", "1", extra);
        let status = p.wait(Duration::from_secs(60)).unwrap();
        assert_eq!(status.code(), Some(2), "{extra:?}");
        assert!(p.log_text().contains(says), "{extra:?}: {}", p.log_text());
        assert!(!dir.join("bad/evolve.toml").exists(), "{extra:?}: nothing written");
    }
}

/// Committed evolutions of issue 26 (evolution.bin version 1, its CSVs without issue 34's
/// columns) and of issue 34 (version 2), resumed with their own commands: they are finished, so
/// the command ends at once and leaves every file of theirs as it was.
#[test]
fn committed_evolutions_resume_with_their_own_command_and_stay_as_committed() {
    let dir = scratch("evolve-committed");
    let results = workspace().join("docs/results");
    let common = [
        "--target",
        "20",
        "--bodies",
        "20",
        "--offspring",
        "10",
        "--infancy-evaluations",
        "50",
        "--learner",
        "bo",
        "--inheritance",
        "darwinian",
        "--seed",
        "1",
        "--local-workers",
        "1",
    ];
    for (committed, extra) in [
        ("evolution/darwinian_s1", &["--body-generations", "15"][..]),
        (
            "evolution_robust/plain_s1",
            &["--body-generations", "100", "--max-evaluations", "8000"][..],
        ),
    ] {
        let from = results.join(committed);
        let out = dir.join(committed.replace('/', "_"));
        std::fs::create_dir_all(&out).unwrap();
        let files = ["evolve.toml", "evolution.bin", "bodies.csv", "generations.csv"];
        for file in files {
            std::fs::copy(from.join(file), out.join(file)).unwrap();
        }
        let mut args: Vec<String> =
            ["evolve"].iter().chain(&common).chain(extra).map(|s| s.to_string()).collect();
        args.extend(["--out".to_string(), out.display().to_string(), "--resume".to_string()]);
        let mut p = Proc::start(
            committed,
            &bin("coordinator"),
            &args,
            &dir.join(format!("{}.log", committed.replace('/', "_"))),
        );
        p.wait_success(Duration::from_secs(120));
        assert!(p.log_text().contains("15 generations, 8000 evaluations"), "{}", p.log_text());
        for file in files {
            assert!(
                std::fs::read(from.join(file)).unwrap() == std::fs::read(out.join(file)).unwrap(),
                "{committed}/{file} changed on the resume"
            );
        }
    }
}
