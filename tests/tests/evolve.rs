//! `coordinator evolve`: a small body evolution is the same with 1 and 3 workers and after
//! kill -9 and --resume, with issue 34's options off and on and issue 43's rungs; a bad
//! evolve config is refused
//! with its key named; `coordinator relearn` learns bodies again, resumably.

use harness::*;
use std::path::Path;
use std::time::Duration;

fn evolve(dir: &Path, out: &str, workers: &str, extra: &[&str]) -> Proc {
    let mut args: Vec<String> = [
        "evolve",
        "--target",
        "20",
        "--bodies",
        "4",
        "--offspring",
        "3",
        "--body-generations",
        "4",
        "--infancy-evaluations",
        "10",
        "--duration",
        "4",
        "--seed",
        "3",
        "--local-workers",
        workers,
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.push(dir.join(out).display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    Proc::start(out, &bin("coordinator"), &args, &dir.join(format!("{out}-{}.log", extra.len())))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// Two evolution folders hold the same evolution: the same config, bodies, generations (but
/// wall time), best body, and every infancy the same run; `infancies` infancy folders.
fn assert_same_evolution(a: &Path, b: &Path, infancies: usize) {
    for file in ["evolve.toml", "bodies.csv", "best/body.json"] {
        assert_eq!(
            read(&a.join(file)),
            read(&b.join(file)),
            "{file} of {} and {}",
            a.display(),
            b.display()
        );
    }
    assert_eq!(
        without_columns(&read(&a.join("generations.csv")), &["wall_seconds"]),
        without_columns(&read(&b.join("generations.csv")), &["wall_seconds"])
    );
    let runs = |d: &Path| {
        let mut names: Vec<String> = std::fs::read_dir(d.join("infancy"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let names = runs(a);
    assert_eq!(names.len(), infancies, "{names:?}");
    assert_eq!(names, runs(b));
    for name in names {
        assert_same_run(&a.join("infancy").join(&name), &b.join("infancy").join(&name));
    }
}

/// Each newborn's infancy (every body after generation 0) on target 20 in evolution `out`:
/// its folder, its `config.toml`, and its evaluations' origins in order.
fn newborn_infancies(out: &Path) -> Vec<(std::path::PathBuf, String, Vec<String>)> {
    let bodies = read(&out.join("bodies.csv"));
    let newborns: Vec<u32> = bodies
        .lines()
        .skip(1)
        .filter(|l| !l.split(',').nth(2).unwrap().starts_with('0'))
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(!newborns.is_empty(), "{bodies}");
    newborns
        .into_iter()
        .map(|id| {
            let run = out.join(format!("infancy/b{id:05}_t20"));
            let origins = read(&run.join("evaluations.csv"))
                .lines()
                .skip(1)
                .map(|l| l.split(',').nth(2).unwrap().to_string())
                .collect();
            (run.clone(), read(&run.join("config.toml")), origins)
        })
        .collect()
}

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

/// The infancy runs an evolution's generations.csv says it learned, summed.
fn infancy_runs(out: &Path) -> usize {
    let text = read(&out.join("generations.csv"));
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "infancies").expect("an infancies column");
    text.lines().skip(1).map(|l| l.split(',').nth(column).unwrap().parse::<usize>().unwrap()).sum()
}

fn column(header: &str, name: &str) -> usize {
    header
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {header}"))
}

/// Every robustness option of issue 34 on (two infancies a newborn aggregated by their lower
/// quartile, survivors re-measured, distinct layouts, age-fitness selection, a total budget):
/// the same with 1 and 3 workers, and after kill -9 and a resume that names none of them.
#[test]
fn a_robust_evolution_is_the_same_with_any_workers_and_after_kill_and_resume() {
    let dir = scratch("evolve-robust");
    let options = [
        "--infancies",
        "2",
        "--aggregate",
        "quantile",
        "--remeasure-cap",
        "3",
        "--remeasure-best",
        "2",
        "--distinct",
        "--selection",
        "age_fitness",
        "--max-evaluations",
        "300",
    ];
    evolve(&dir, "one", "1", &options).wait_success(Duration::from_secs(600));
    let one = dir.join("one");
    // Every infancy counts: 80 a generation (4 or 3 newborns x 2, 0 or 2 re-measured, x 10),
    // so the budget of 300 ends it after generation 2, before --body-generations 4.
    let generations = read(&one.join("generations.csv"));
    assert_eq!(generations.lines().count(), 1 + 3, "{generations}");
    let last = generations.lines().last().unwrap();
    let evaluations: usize = last
        .split(',')
        .nth(column(generations.lines().next().unwrap(), "evaluations"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(evaluations, 240, "{generations}");
    assert!(
        generations.lines().skip(2).all(|l| l.ends_with(",2")),
        "two survivors re-measured each later generation: {generations}"
    );
    // bodies.csv: each body's infancies, and `fitness` their lower quartile.
    let bodies = read(&one.join("bodies.csv"));
    let header = bodies.lines().next().unwrap();
    let (fitness, count, list) =
        (column(header, "fitness"), column(header, "infancies"), column(header, "infancy_fitness"));
    let mut remeasured = 0;
    for row in bodies.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        let mut values: Vec<f64> = cells[list].split(';').map(|v| v.parse().unwrap()).collect();
        assert_eq!(values.len(), cells[count].parse::<usize>().unwrap(), "{row}");
        assert!((2..=3).contains(&values.len()), "{row}");
        remeasured += usize::from(values.len() == 3);
        values.sort_by(f64::total_cmp);
        let position = 0.25 * (values.len() - 1) as f64;
        let (lo, hi) = (values[position.floor() as usize], values[position.ceil() as usize]);
        let quartile = lo + (hi - lo) * position.fract();
        assert!((cells[fitness].parse::<f64>().unwrap() - quartile).abs() < 1e-12, "{row}");
    }
    assert!(remeasured > 0, "{bodies}");
    // No living layout twice: the final population's bodies are all different.
    let population: Vec<u32> = bodies
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("2,") && l.contains(",true,"))
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(population.len(), 4, "{bodies}");
    let mut layouts: Vec<String> = population
        .iter()
        .map(|id| read(&one.join(format!("infancy/b{id:05}_t20/body.json"))))
        .collect();
    layouts.sort();
    layouts.dedup();
    assert_eq!(layouts.len(), 4, "four distinct bodies");
    let runs = infancy_runs(&one);
    assert!(one.join("infancy/b00000_t20_i1").is_dir(), "a later infancy has its own folder");

    evolve(&dir, "three", "3", &options).wait_success(Duration::from_secs(600));
    assert_same_evolution(&one, &dir.join("three"), runs);

    let cut = evolve(&dir, "cut", "2", &options);
    let progress = dir.join("cut/generations.csv");
    wait_for("generation 1 to end", Duration::from_secs(600), || lines(&progress) >= 3);
    cut.signal(libc::SIGKILL);
    drop(cut);
    // evolve.toml holds the options: a resume without them continues the same evolution.
    evolve(&dir, "cut", "2", &["--resume"]).wait_success(Duration::from_secs(600));
    assert_same_evolution(&one, &dir.join("cut"), runs);
    let mut changed = evolve(&dir, "cut", "2", &["--resume", "--remeasure-cap", "4"]);
    assert!(!changed.wait(Duration::from_secs(60)).unwrap().success());
    assert!(
        changed.log_text().contains("remeasure_cap: stored 3, now 4"),
        "{}",
        changed.log_text()
    );

    // The final population's top 2 and a hand-made robot, learned again with two seeds;
    // killed, resumed, and the same as a relearning on one worker.
    let relearn = |out: &str, workers: &str, extra: &[&str]| {
        let mut args: Vec<String> = [
            "relearn",
            "--evolution",
            &format!("evolved={}", one.display()),
            "--top",
            "2",
            "--robot",
            "spider9",
            "--seeds",
            "5-6",
            "--infancy-evaluations",
            "10",
            "--duration",
            "4",
            "--local-workers",
            workers,
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        args.push(dir.join(out).display().to_string());
        args.extend(extra.iter().map(|s| s.to_string()));
        Proc::start(
            out,
            &bin("coordinator"),
            &args,
            &dir.join(format!("{out}-{}.log", extra.len())),
        )
    };
    relearn("re-one", "1", &[]).wait_success(Duration::from_secs(600));
    let table = read(&dir.join("re-one/relearn.md"));
    assert!(table.contains("6 of 6 runs finished"), "{table}");
    assert!(table.contains("| evolved | 2 |") && table.contains("| robots | 1 |"), "{table}");
    assert!(table.contains("| evolved | robots |"), "the two groups tested: {table}");
    assert!(dir.join("re-one/relearn.png").is_file());
    let cut = relearn("re-cut", "2", &[]);
    wait_for("a relearning run to finish", Duration::from_secs(600), || {
        std::fs::read_dir(dir.join("re-cut/runs"))
            .map(|d| {
                d.filter_map(Result::ok).any(|e| lines(&e.path().join("generations.csv")) >= 2)
            })
            .unwrap_or(false)
    });
    cut.signal(libc::SIGKILL);
    drop(cut);
    let mut again = relearn("re-cut", "2", &[]);
    assert!(
        !again.wait(Duration::from_secs(60)).unwrap().success(),
        "an existing relearning is not overwritten"
    );
    relearn("re-cut", "2", &["--resume"]).wait_success(Duration::from_secs(600));
    assert_eq!(read(&dir.join("re-one/relearn.csv")), read(&dir.join("re-cut/relearn.csv")));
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

/// Issue 43: a screened infancy (every newborn learns 5 evaluations of 2 s, the fitter half
/// of them the full 10 of 4 s) under a simulated-time budget: the same with 1 and 3 workers
/// and after kill -9 inside a generation's rung and a resume that names none of the options.
#[test]
fn a_screened_evolution_is_the_same_with_any_workers_and_after_kill_and_resume() {
    let dir = scratch("evolve-screened");
    // A generation after the first simulates at most 6 x 5 x 3 s + 3 x 10 x 5 s = 240 s.
    let budget_seconds = 850.0;
    let hours = format!("{}", budget_seconds / 3600.0);
    let options = ["--rung", "5x2", "--promote", "1/2", "--max-simulated-hours", hours.as_str()];
    evolve(&dir, "one", "1", &options).wait_success(Duration::from_secs(600));
    let one = dir.join("one");
    let config = read(&one.join("evolve.toml"));
    assert!(
        config.contains("promote = \"1/2\"") && config.contains("[[evolution.rungs]]"),
        "{config}"
    );
    let generations = read(&one.join("generations.csv"));
    let header = generations.lines().next().unwrap();
    let rows: Vec<Vec<&str>> =
        generations.lines().skip(1).map(|l| l.split(',').collect()).collect();
    // 8 random bodies learn the rung so that 4 finish; then 6 newborns so that 3 do.
    assert_eq!(rows[0][column(header, "rung_bodies")], "8;4", "{generations}");
    assert!(
        rows.iter().skip(1).all(|r| r[column(header, "rung_bodies")] == "6;3"),
        "{generations}"
    );
    assert!(rows.len() < 4, "the budget ends it before --body-generations 4: {generations}");
    // The simulated seconds are what the infancies simulated, and the evolution ended after
    // the last generation that fits.
    let spent = |r: &Vec<&str>| r[column(header, "simulated_seconds")].parse::<f64>().unwrap();
    let mut simulated = 0.0;
    for entry in std::fs::read_dir(one.join("infancy")).unwrap() {
        let run = entry.unwrap().path();
        let text = read(&run.join("generations.csv"));
        let simulations: f64 = text
            .lines()
            .last()
            .unwrap()
            .split(',')
            .nth(column(text.lines().next().unwrap(), "simulations"))
            .unwrap()
            .parse()
            .unwrap();
        let seconds = if run.to_string_lossy().ends_with("_r0") { 3.0 } else { 5.0 };
        simulated += simulations * seconds;
    }
    let last = spent(rows.last().unwrap());
    assert_eq!(last, simulated, "{generations}");
    assert!(
        last + 240.0 > budget_seconds && spent(&rows[rows.len() - 2]) + 240.0 <= budget_seconds,
        "{generations}"
    );
    // bodies.csv: a newborn that stopped at the rung has its rung's fitness and no other.
    let bodies = read(&one.join("bodies.csv"));
    let header = bodies.lines().next().unwrap();
    let (fitness, rung, rung_fitness, survived) = (
        column(header, "fitness"),
        column(header, "rung"),
        column(header, "rung_fitness"),
        column(header, "survived"),
    );
    let stopped: Vec<Vec<&str>> = bodies
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<&str>>())
        .filter(|c| c[rung] == "0")
        .collect();
    assert_eq!(stopped.len(), 4 + 3 * (rows.len() - 1), "{bodies}");
    assert!(
        stopped.iter().all(|c| c[fitness].is_empty()
            && c[survived] == "false"
            && c[rung_fitness].parse::<f64>().is_ok()),
        "{bodies}"
    );
    assert!(
        bodies.lines().skip(1).filter(|l| l.split(',').nth(rung) == Some("1")).all(|l| !l
            .split(',')
            .nth(fitness)
            .unwrap()
            .is_empty())
    );
    assert!(one.join("infancy/b00000_t20_r0").is_dir());
    let runs = std::fs::read_dir(one.join("infancy")).unwrap().count();

    evolve(&dir, "three", "3", &options).wait_success(Duration::from_secs(600));
    assert_same_evolution(&one, &dir.join("three"), runs);

    // Killed inside generation 1's rung (a newborn's rung run has checkpointed a batch).
    let cut = evolve(&dir, "cut", "2", &options);
    let rung_run = dir.join("cut/infancy/b00008_t20_r0/generations.csv");
    wait_for("a rung of generation 1 to begin", Duration::from_secs(600), || lines(&rung_run) >= 2);
    cut.signal(libc::SIGKILL);
    drop(cut);
    evolve(&dir, "cut", "2", &["--resume"]).wait_success(Duration::from_secs(600));
    assert_same_evolution(&one, &dir.join("cut"), runs);
    let mut changed = evolve(&dir, "cut", "2", &["--resume", "--promote", "1/3"]);
    assert!(!changed.wait(Duration::from_secs(60)).unwrap().success());
    assert!(
        changed.log_text().contains("promote: stored \"1/2\", now \"1/3\""),
        "{}",
        changed.log_text()
    );

    // Rungs with two targets, two infancies a finalist, re-measurement and age-fitness: a rung
    // is learned on every target, and only finalists learn infancies.
    let combined = [
        "--rung",
        "5x2",
        "--promote",
        "1/2",
        "--target",
        "-20",
        "--infancies",
        "2",
        "--remeasure-cap",
        "3",
        "--selection",
        "age_fitness",
    ];
    evolve(&dir, "combined", "2", &combined).wait_success(Duration::from_secs(600));
    let bodies = read(&dir.join("combined/bodies.csv"));
    let header = bodies.lines().next().unwrap();
    let (rung, infancies) = (column(header, "rung"), column(header, "infancies"));
    for row in bodies.lines().skip(1).map(|l| l.split(',').collect::<Vec<&str>>()) {
        let n: usize = row[infancies].parse().unwrap();
        // Stopped at the rung: no infancy; else its two, and a re-measured survivor's third.
        let expected = if row[rung] == "0" { 0..=0 } else { 2..=3 };
        assert!(expected.contains(&n), "{row:?}");
    }
    assert!(
        bodies.lines().skip(1).any(|l| l.split(',').nth(infancies) == Some("3")),
        "a survivor was re-measured: {bodies}"
    );
    for target in ["20", "-20"] {
        assert!(
            dir.join(format!("combined/infancy/b00000_t{target}_r0")).is_dir(),
            "the rung on target {target}"
        );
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
