//! `coordinator evolve` with issue 34's options (several infancies, re-measurement, age-fitness
//! selection, a scratch infancy) and issue 43's rungs: each evolution is the same with 1 and 3
//! workers and after kill -9 and --resume; `coordinator relearn` learns the robust
//! evolution's bodies again, resumably, the same on one worker as on several.

use harness::evolutions::*;
use harness::*;
use std::time::Duration;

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
