//! `coordinator evolve`: a small body evolution is the same with 1 and 3 workers and after
//! kill -9 and --resume, and a bad evolve config is refused with its key named.

use harness::*;
use std::path::Path;
use std::time::Duration;

fn evolve(dir: &Path, out: &str, workers: &str, extra: &[&str]) -> Proc {
    let mut args: Vec<String> = [
        "evolve", "--target", "20", "--bodies", "4", "--offspring", "3", "--body-generations", "4", "--infancy-evaluations", "10", "--duration", "4", "--seed", "3",
        "--local-workers", workers, "--out",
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
/// wall time), best body, and every infancy the same run.
fn assert_same_evolution(a: &Path, b: &Path) {
    for file in ["evolve.toml", "bodies.csv", "best/body.json"] {
        assert_eq!(read(&a.join(file)), read(&b.join(file)), "{file} of {} and {}", a.display(), b.display());
    }
    assert_eq!(without_columns(&read(&a.join("generations.csv")), &["wall_seconds"]), without_columns(&read(&b.join("generations.csv")), &["wall_seconds"]));
    let runs = |d: &Path| {
        let mut names: Vec<String> = std::fs::read_dir(d.join("infancy")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    };
    let names = runs(a);
    assert_eq!(names.len(), 4 + 3 * 3, "one infancy per body");
    assert_eq!(names, runs(b));
    for name in names {
        assert_same_run(&a.join("infancy").join(&name), &b.join("infancy").join(&name));
    }
}

/// Each newborn's infancy (every body after generation 0) on target 20 in evolution `out`:
/// its folder, its `config.toml`, and its evaluations' origins in order.
fn newborn_infancies(out: &Path) -> Vec<(std::path::PathBuf, String, Vec<String>)> {
    let bodies = read(&out.join("bodies.csv"));
    let newborns: Vec<u32> = bodies.lines().skip(1).filter(|l| !l.split(',').nth(2).unwrap().starts_with('0')).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    assert!(!newborns.is_empty(), "{bodies}");
    newborns
        .into_iter()
        .map(|id| {
            let run = out.join(format!("infancy/b{id:05}_t20"));
            let origins = read(&run.join("evaluations.csv")).lines().skip(1).map(|l| l.split(',').nth(2).unwrap().to_string()).collect();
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
    assert!(bodies.lines().skip(5).any(|l| l.contains(",crossover,")) || bodies.lines().skip(5).any(|l| l.contains("_subtree,") || l.contains(",rotate,") || l.contains(",swap_kind,")));

    evolve(&dir, "three", "3", &[]).wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("three"));

    // Killed within generation 2 (an infancy of it has begun), then resumed.
    let cut = evolve(&dir, "cut", "2", &[]);
    let progress = dir.join("cut/generations.csv");
    wait_for("generation 1 to end", Duration::from_secs(600), || lines(&progress) >= 3);
    cut.signal(libc::SIGKILL);
    drop(cut);
    let mut again = evolve(&dir, "cut", "2", &[]);
    assert!(!again.wait(Duration::from_secs(60)).unwrap().success());
    assert!(again.log_text().contains("--resume"), "{}", again.log_text());
    let mut changed = evolve(&dir, "cut", "2", &["--resume", "--set", "evolution.crossover_rate=0.2"]);
    assert!(!changed.wait(Duration::from_secs(60)).unwrap().success());
    assert!(changed.log_text().contains("evolution.crossover_rate: stored 0.5, now 0.2"), "{}", changed.log_text());
    evolve(&dir, "cut", "2", &["--resume"]).wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("cut"));
    // The best body is a robot file the worker simulates.
    let out = dir.join("simulated");
    let status = std::process::Command::new(bin("worker"))
        .args(["simulate", &dir.join("cut/best/body.json").display().to_string(), "--target", "20", "--duration", "2", "--out", &out.display().to_string()])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    assert!(dir.join("cut/best/viewer.html").is_file());
}

#[test]
fn a_lamarckian_child_evaluates_its_parents_best_first() {
    let dir = scratch("evolve-lamarck");
    evolve(&dir, "one", "1", &["--inheritance", "lamarckian"]).wait_success(Duration::from_secs(600));
    evolve(&dir, "three", "3", &["--inheritance", "lamarckian"]).wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("three"));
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
    let report = std::process::Command::new(bin("coordinator")).args(["report", &dir.display().to_string()]).output().unwrap();
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stderr));
    let table = read(&dir.join("report/evolutions.md"));
    let rows: Vec<&str> = table.lines().filter(|l| l.starts_with("| one ") || l.starts_with("| three ")).collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert!(rows.iter().all(|r| r.contains("| Lamarckian | 3 | 4 | 130 |")), "{table}");
    assert_eq!(rows[0].split('|').skip(7).collect::<Vec<_>>(), rows[1].split('|').skip(7).collect::<Vec<_>>(), "the same evolution, so the same figures: {table}");
    assert!(dir.join("report/evolutions.png").is_file() && dir.join("report/evolutions.svg").is_file());
}

/// HyperNEAT's Lamarckian form: a child's first generation is its parent's CPPNs (its three
/// champions lead), the same with 1 and 3 workers.
#[test]
fn a_lamarckian_hyperneat_child_starts_from_its_parents_cppns() {
    let dir = scratch("evolve-lamarck-hyperneat");
    let extra = ["--inheritance", "lamarckian", "--learner", "hyperneat"];
    evolve(&dir, "one", "1", &extra).wait_success(Duration::from_secs(600));
    evolve(&dir, "three", "3", &extra).wait_success(Duration::from_secs(600));
    assert_same_evolution(&dir.join("one"), &dir.join("three"));
    for (run, config, origins) in newborn_infancies(&dir.join("one")) {
        assert!(!config.contains("[[inherited]]"), "{}", run.display());
        // Three champions and the parent's next generation of 10, cut to the child's 10.
        let cppns = config.matches("[[inherited_cppns]]").count();
        assert!((3..=13).contains(&cppns), "{cppns} in {}", run.display());
        let inherited = origins.iter().take_while(|o| *o == "inherited").count();
        assert!(inherited >= 3 && origins[inherited..].iter().all(|o| o == "initial"), "{origins:?} in {}", run.display());
    }
    assert!(!read(&dir.join("one/infancy/b00000_t20/config.toml")).contains("inherited"));
}

#[test]
fn a_bad_evolve_config_is_refused_with_its_key_named() {
    let dir = scratch("evolve-bad");
    for (extra, says) in [
        (&["--set", "evolution.bogus=1"][..], "no setting `bogus`"),
        (&["--set", "evolution.crossover_rate=2"][..], "crossover_rate 2 must be in [0, 1]"),
        (&["--set", "evolution.operators.limits.max_hinges=0"][..], "max_hinges 0"),
        (&["--set", "colour.red=1"][..], "experiment., profile. or evolution."),
        (&["--inheritance", "lamarckian", "--learner", "hyperneat", "--set", "experiment.evolution.tournament_size=0"][..], "tournament_size"),
        (&["--target", "400"][..], "targets [20.0, 400.0]: expected"),
    ] {
        let mut p = evolve(&dir, "bad", "1", extra);
        let status = p.wait(Duration::from_secs(60)).unwrap();
        assert_eq!(status.code(), Some(2), "{extra:?}");
        assert!(p.log_text().contains(says), "{extra:?}: {}", p.log_text());
        assert!(!dir.join("bad/evolve.toml").exists(), "{extra:?}: nothing written");
    }
}
