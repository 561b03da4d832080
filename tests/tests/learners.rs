//! Every learner behind the ask/tell seam, end to end through the real binaries: the same run
//! in process and on three worker processes, and after the coordinator is killed with -9 and
//! resumed. The seam keeps the learners out of the run loop, so what holds for HyperNEAT
//! (tests/cluster.rs, tests/suite.rs) must hold for each learner too.

use harness::*;
use std::path::Path;
use std::time::Duration;

const GENERATIONS: u32 = 6;
const POPULATION: u32 = 20;
const TIMEOUT: Duration = Duration::from_secs(300);

/// The run of `learner` with the shared experiment, in OUT; returns the run folder.
fn start(dir: &Path, name: &str, learner: &str, extra: &[&str]) -> (Proc, std::path::PathBuf) {
    let out = dir.join(name);
    let mut args = experiment_args(GENERATIONS, &out);
    // Batches of the population for every learner, so that dispatch.csv has the same shape.
    args.extend(
        ["--learner", learner, "--set", "experiment.bo.batch=20"]
            .iter()
            .chain(extra)
            .map(|s| s.to_string()),
    );
    (
        Proc::start(
            name,
            &bin("coordinator"),
            &args,
            &dir.join(format!("{name}-{}.log", extra.len())),
        ),
        out.join(RUN),
    )
}

fn same_everywhere(learner: &str) {
    let dir = scratch(&format!("learner-{learner}"));
    let (mut reference, whole) =
        start(&dir, "reference", learner, &["--in-process", "--local-workers", "1"]);
    reference.wait_success(TIMEOUT);
    assert!(
        std::fs::read_to_string(whole.join("config.toml"))
            .unwrap()
            .contains(&format!("learner = \"{learner}\""))
    );

    let port = free_port();
    let listen = format!("tcp/127.0.0.1:{port}");
    let (mut c, three) = start(
        &dir,
        "three",
        learner,
        &["--local-workers", "0", "--listen", &listen, "--cluster", "test"],
    );
    let _w: Vec<Proc> =
        (0..3).map(|i| worker(&dir, &format!("{learner}{i}"), port, 1, &[])).collect();
    c.wait_success(TIMEOUT);
    assert_same_run(&whole, &three);
    assert_counted_once(&three, GENERATIONS, POPULATION);

    let (cut, killed) = start(&dir, "killed", learner, &["--local-workers", "2"]);
    wait_for("two generations", TIMEOUT, || lines(&killed.join("generations.csv")) > 2);
    cut.signal(libc::SIGKILL);
    drop(cut);
    assert!(
        lines(&killed.join("generations.csv")) <= GENERATIONS as usize,
        "killed before the end"
    );
    let (mut resumed, _) = start(&dir, "killed", learner, &["--local-workers", "1", "--resume"]);
    resumed.wait_success(TIMEOUT);
    assert_same_run(&whole, &killed);
    assert_counted_once(&killed, GENERATIONS, POPULATION);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn hyperneat_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("hyperneat");
}

#[test]
fn random_search_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("random");
}

#[test]
fn cmaes_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("cmaes");
}

const COMPARISON: &str = r#"
[suite]
robots = ["spider9"]
targets = [20.0]
repeats = 2
learners = ["hyperneat", "random", "cmaes", "nsga2", "bo"]

[experiment.evolution]
population = 10
generations = 4

[experiment.bo]
batch = 10

[profile.timing]
duration_seconds = 4.0
"#;

#[test]
fn a_suite_with_a_learners_axis_runs_each_and_the_report_compares_them_per_evaluation() {
    let dir = scratch("learner-suite");
    std::fs::write(dir.join("compare.toml"), COMPARISON).unwrap();
    let out = dir.join("suite");
    let args: Vec<String> = vec![
        "suite".into(),
        dir.join("compare.toml").display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--local-workers".into(),
        "2".into(),
    ];
    Proc::start("suite", &bin("coordinator"), &args, &dir.join("suite.log")).wait_success(TIMEOUT);
    for seed in [1, 2] {
        for learner in ["hyperneat", "random", "cmaes", "nsga2", "bo"] {
            let run = out.join(format!("spider9_t20_s{seed}_{learner}"));
            let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
            assert!(config.contains(&format!("learner = \"{learner}\"")), "{}", run.display());
            assert_counted_once(&run, 4, 10);
        }
    }
    let report =
        std::process::Command::new(bin("coordinator")).arg("report").arg(&out).output().unwrap();
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stderr));
    let report_dir = out.join("report");
    assert!(std::fs::metadata(report_dir.join("learners_spider9_t20.png")).unwrap().len() > 1000);
    let md = std::fs::read_to_string(report_dir.join("learners.md")).unwrap();
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| spider9 |")).collect();
    assert_eq!(rows.len(), 5, "{md}");
    assert!(
        rows[0].contains("| hyperneat | 2 |")
            && rows[2].contains("| cmaes | 2 |")
            && rows[3].contains("| nsga2 | 2 |"),
        "{md}"
    );
    assert!(
        md.contains("best at 10:") && md.contains("best at 40:"),
        "a quarter and all of the budget: {md}"
    );
    let csv = std::fs::read_to_string(report_dir.join("learners.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 5 * 3, "{csv}");
    // Every run's front of its evaluations, and a hypervolume for each learner.
    let front = std::fs::read_to_string(report_dir.join("front_spider9_t20_s1_nsga2.csv")).unwrap();
    assert!(
        front.starts_with("dist_projection_m,delta_deg,fitness\n") && front.lines().count() > 1,
        "{front}"
    );
    assert!(
        report_dir.join("front_spider9_t20_s1_nsga2.png").is_file()
            && report_dir.join("front_spider9_t20_s1_nsga2.svg").is_file(),
        "the front's figure"
    );
    // The run folder shows it too, as `coordinator run --learner nsga2` alone leaves it.
    let run = out.join("spider9_t20_s1_nsga2");
    assert_eq!(
        std::fs::read_to_string(run.join("front.csv")).unwrap(),
        front,
        "the run's front is the report's"
    );
    assert!(run.join("front.png").is_file() && run.join("front.svg").is_file());
    // Per row: …, evaluations to 50% and 90%, hypervolume, the front's best fitness.
    let fields = |l: &str| l.split(',').map(str::to_string).collect::<Vec<String>>();
    assert!(
        csv.lines().next().unwrap().ends_with(",hypervolume_m_deg,front_best_fitness"),
        "{csv}"
    );
    for row in csv.lines().skip(1).map(fields) {
        assert_eq!(row.len(), 12, "{row:?}");
        assert!(row[10].parse::<f64>().is_ok_and(|h| h > 0.0), "hypervolume: {row:?}");
        assert!(row[11].parse::<f64>().is_ok_and(f64::is_finite), "front's best: {row:?}");
    }
    // The evaluations to 50% and 90% of HyperNEAT's final best, worked out again from the runs'
    // generations.csv: each run's best so far, the mean of their last, the first batch at
    // or above the share (the mean over runs if every run got there, else inf).
    let curve = |learner: &str, seed: u32| -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(
            out.join(format!("spider9_t20_s{seed}_{learner}/generations.csv")),
        )
        .unwrap();
        let mut best = f64::NEG_INFINITY;
        text.lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                best = best.max(f[1].parse().unwrap_or(f64::NEG_INFINITY));
                (f[13].parse().unwrap(), best)
            })
            .collect()
    };
    let reference =
        [1, 2].iter().map(|&s| curve("hyperneat", s).last().unwrap().1).sum::<f64>() / 2.0;
    for learner in ["hyperneat", "random", "cmaes", "nsga2", "bo"] {
        let row = fields(csv.lines().find(|l| l.contains(&format!(",{learner},"))).unwrap());
        for (column, share) in [(8, 0.5), (9, 0.9)] {
            let reached: Vec<f64> = [1, 2]
                .iter()
                .filter_map(|&s| {
                    curve(learner, s).into_iter().find(|p| p.1 >= share * reference).map(|p| p.0)
                })
                .collect();
            let expected = if reached.len() == 2 {
                format!("{}", reached.iter().sum::<f64>() / 2.0)
            } else {
                "inf".into()
            };
            assert_eq!(row[column], expected, "{learner} to {share} of {reference}: {row:?}");
        }
    }
    assert!(md.contains("| best fitness on the front |"), "{md}");
    let html = std::fs::read_to_string(report_dir.join("index.html")).unwrap();
    assert!(html.contains("learners_spider9_t20.png") && html.contains("learners.md"));
    // The cases side by side: per run, its best and the evaluations to HyperNEAT's final best
    // (100%, worked out again from generations.csv as above).
    let cases = std::fs::read_to_string(report_dir.join("cases.csv")).unwrap();
    assert!(cases.starts_with("robot,target_deg,learner,seed,best_fitness,delta_deg,dist_projection_m,speed_m_per_s,length_tra_m,evaluations_to_hyperneat_final_best\n"), "{cases}");
    assert_eq!(cases.lines().count(), 1 + 5 * 2, "{cases}");
    // A suite seeds each case apart: the table gives a run's own seed, its folder the repeat.
    let seed_of = |learner: &str, repeat: u32| -> u64 {
        let config = std::fs::read_to_string(
            out.join(format!("spider9_t20_s{repeat}_{learner}/config.toml")),
        )
        .unwrap();
        config.lines().find_map(|l| l.strip_prefix("seed = ")).unwrap().parse().unwrap()
    };
    for row in cases.lines().skip(1).map(fields) {
        let (learner, seed): (&str, u64) = (&row[2], row[3].parse().unwrap());
        let repeat = [1, 2]
            .into_iter()
            .find(|&r| seed_of(learner, r) == seed)
            .unwrap_or_else(|| panic!("no run of {learner} with seed {seed}"));
        let expected = curve(learner, repeat)
            .into_iter()
            .find(|p| p.1 >= reference)
            .map_or("never".to_string(), |p| p.0.to_string());
        assert_eq!(row[9], expected, "{row:?}");
    }
    // The time to HyperNEAT's result: a row per learner and seed, and one for the two side by
    // side; HyperNEAT's first seed spent the CPU of its dispatch.csv up to the batch that
    // reached the reference (all of it if it never did).
    let md = std::fs::read_to_string(report_dir.join("cases.md")).unwrap();
    let time_rows: Vec<&str> =
        md.lines().filter(|l| l.starts_with("| ") && l.contains(" of 1 |")).collect();
    assert_eq!(time_rows.len(), 5 * 3, "{md}");
    let first = curve("hyperneat", 1);
    let upto = first.iter().position(|p| p.1 >= reference).unwrap_or(first.len() - 1);
    let dispatch =
        std::fs::read_to_string(out.join("spider9_t20_s1_hyperneat/dispatch.csv")).unwrap();
    let cpu: f64 = dispatch
        .lines()
        .skip(1)
        .map(fields)
        .filter(|f| f[0].parse::<usize>().unwrap() <= upto)
        .filter_map(|f| f[6].parse::<f64>().ok())
        .sum();
    let row = time_rows.iter().find(|l| l.starts_with("| HyperNEAT | 1 |")).unwrap();
    let cells: Vec<&str> = row.split(" | ").collect();
    assert_eq!(cells[3], format!("{}", first[upto].0), "{row}");
    assert_eq!(cells[5], format!("{cpu:.1}"), "{row}");
    assert!(md.contains("| BO | any of 1-2 |"), "{md}");
    // Fig. 4's grid per learner; Fig. 5 in the robot's frame, a panel per learner.
    for file in ["fig4.png", "fig4_random.png", "fig4_cmaes.svg", "fig4_nsga2.png", "fig4_bo.png"] {
        assert!(report_dir.join(file).is_file(), "report/{file}");
    }
    let png = std::fs::read(report_dir.join("fig5_spider9.png")).unwrap();
    assert_eq!(
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        5 * 800,
        "five panels side by side"
    );
    // Fig. 4 and the table split by learner.
    let summary = std::fs::read_to_string(report_dir.join("summary.md")).unwrap();
    assert!(summary.contains("| spider9 · cmaes | +20° | 2/2 |"), "{summary}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn nsga2_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("nsga2");
}

#[test]
fn bayesian_optimisation_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("bo");
}
