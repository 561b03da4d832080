//! The chaos soak: a small suite run again and again on worker processes that are killed,
//! restarted, paused and resumed at random, with the coordinator itself killed twice in
//! every suite and resumed, each suite compared at the end with an undisturbed run of it.
//!
//! `cargo run --profile ci -p dirloco-tests --bin chaos -- --minutes 30` runs it; CI runs a
//! one-minute version (`tests/tests/chaos.rs`).

use crate::{Proc, bin, free_port, lines, run_differences};
use anyhow::{Context, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What a soak does.
#[derive(Clone, Debug)]
pub struct ChaosOptions {
    /// Suites are started until this much time has passed (the last one runs to its end).
    pub duration: Duration,
    /// Worker processes kept running (one slot each).
    pub workers: usize,
    /// Seeds the disturbances (which worker, what, when).
    pub seed: u64,
    /// Where the suites, the reference and the logs go.
    pub out: PathBuf,
    /// Generations of each run of the suite.
    pub generations: u32,
}

/// What a soak saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChaosReport {
    pub suites: usize,
    pub seconds: f64,
    pub worker_kills: usize,
    pub worker_pauses: usize,
    pub coordinator_kills: usize,
    /// Jobs given to another worker after a failure (the coordinators' `re-queued` log lines).
    pub requeued: usize,
    /// Evaluations of the undisturbed runs missing from the disturbed ones.
    pub lost: usize,
    /// Evaluations that appear more than once in a disturbed run's evaluations.csv.
    pub counted_twice: usize,
    /// Every way a disturbed suite differs from the undisturbed one (empty when none does).
    pub differences: Vec<String>,
}

/// The suite every soak runs: two bodies at +20°, short evaluations.
fn suite_file(generations: u32) -> String {
    format!(
        "[suite]\nrobots = [\"spider9\", \"gecko7\"]\ntargets = [20.0]\nrepeats = 1\nfirst_seed = 5\n\n\
         [experiment.evolution]\npopulation = 20\ngenerations = {generations}\n\n\
         [profile.timing]\nduration_seconds = 2.0\n"
    )
}

const RUNS: [&str; 2] = ["spider9_t20_s5", "gecko7_t20_s5"];

/// Runs the soak.
pub fn soak(options: &ChaosOptions, progress: &mut dyn FnMut(&str)) -> anyhow::Result<ChaosReport> {
    if options.workers < 2 {
        bail!("a soak needs at least 2 workers, so that one survives a disturbance");
    }
    std::fs::create_dir_all(&options.out)
        .with_context(|| format!("creating {}", options.out.display()))?;
    let file = options.out.join("suite.toml");
    std::fs::write(&file, suite_file(options.generations))?;
    let reference = options.out.join("reference");
    let _ = std::fs::remove_dir_all(&reference);
    progress("the undisturbed reference suite, in-process");
    let mut p = Proc::start(
        "reference",
        &bin("coordinator"),
        &suite_args(&file, &reference, &["--in-process"]),
        &options.out.join("reference.log"),
    );
    if !p.wait(Duration::from_secs(1800))?.success() {
        bail!("the reference suite failed; its log:\n{}", p.log_text());
    }

    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut report = ChaosReport::default();
    while report.suites == 0 || started.elapsed() < options.duration {
        let n = report.suites;
        let out = options.out.join(format!("suite-{n}"));
        let _ = std::fs::remove_dir_all(&out);
        progress(&format!(
            "suite {n} (at {:.0} s of {:.0} s)",
            started.elapsed().as_secs_f64(),
            options.duration.as_secs_f64()
        ));
        disturbed_suite(options, &file, &out, n, &mut rng, &mut report)?;
        for run in RUNS {
            let (a, b) = (out.join(run), reference.join(run));
            report
                .differences
                .extend(run_differences(&a, &b).into_iter().map(|d| format!("suite {n}: {d}")));
            let (lost, twice) =
                evaluation_counts(&a.join("evaluations.csv"), &b.join("evaluations.csv"))?;
            report.lost += lost;
            report.counted_twice += twice;
        }
        // From the coordinators' logs, which are written at once: a killed coordinator's
        // dispatch.csv loses the rows it had not written out.
        for entry in std::fs::read_dir(options.out.join(format!("suite-{n}-logs")))? {
            let path = entry?.path();
            if path.file_name().is_some_and(|f| f.to_string_lossy().starts_with("coordinator-")) {
                report.requeued += std::fs::read_to_string(&path)?
                    .lines()
                    .filter(|l| l.contains("re-queued:"))
                    .count();
            }
        }
        report.suites += 1;
    }
    report.seconds = started.elapsed().as_secs_f64();
    Ok(report)
}

fn suite_args(file: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a = vec![
        "suite".to_string(),
        file.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// One suite under chaos: workers killed and restarted or paused every 1-3 s, and the
/// coordinator killed and resumed once a third and once two thirds of the suite is done.
fn disturbed_suite(
    options: &ChaosOptions,
    file: &Path,
    out: &Path,
    n: usize,
    rng: &mut ChaCha8Rng,
    report: &mut ChaosReport,
) -> anyhow::Result<()> {
    let port = free_port();
    let logs = options.out.join(format!("suite-{n}-logs"));
    std::fs::create_dir_all(&logs)?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let start_worker = |k: usize, generation: usize| {
        let name = format!("w{k}-{generation}");
        let args: Vec<String> = [
            "serve",
            "--cluster",
            "chaos",
            "--name",
            &name,
            "--slots",
            "1",
            "--connect",
            &endpoint,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        Proc::start(&name, &bin("worker"), &args, &logs.join(format!("{name}.log")))
    };
    let coordinator_args = |resume: bool| {
        let mut extra = vec![
            "--local-workers",
            "0",
            "--listen",
            &endpoint,
            "--cluster",
            "chaos",
            "--eval-timeout",
            "3",
        ];
        if resume {
            extra.push("--resume");
        }
        suite_args(file, out, &extra)
    };
    let mut workers: Vec<Proc> = (0..options.workers).map(|k| start_worker(k, 0)).collect();
    let mut restarts = vec![0usize; options.workers];
    // Paused workers and when they go on.
    let mut paused: BTreeMap<usize, Instant> = BTreeMap::new();
    let mut incarnation = 0;
    let mut coordinator = Proc::start(
        "coordinator",
        &bin("coordinator"),
        &coordinator_args(false),
        &logs.join("coordinator-0.log"),
    );
    let total = RUNS.len() * options.generations as usize;
    let done = || {
        RUNS.iter()
            .map(|r| lines(&out.join(r).join("generations.csv")).saturating_sub(1))
            .sum::<usize>()
    };
    let mut next_disturbance = Instant::now() + Duration::from_millis(rng.random_range(1000..3000));
    let suite_started = Instant::now();
    loop {
        if let Some(status) = coordinator.child.try_wait()? {
            if !status.success() {
                bail!(
                    "suite {n}: the coordinator failed ({status}); its log:\n{}",
                    coordinator.log_text()
                );
            }
            break;
        }
        if suite_started.elapsed() > Duration::from_secs(1800) {
            bail!(
                "suite {n} did not finish within 30 minutes; the coordinator's log:\n{}",
                coordinator.log_text()
            );
        }
        // The coordinator: killed once a third, then two thirds, of the generations are done.
        if incarnation < 2 && done() * 3 >= total * (incarnation + 1) {
            coordinator.signal(libc::SIGKILL);
            let _ = coordinator.child.wait();
            incarnation += 1;
            report.coordinator_kills += 1;
            coordinator = Proc::start(
                "coordinator",
                &bin("coordinator"),
                &coordinator_args(true),
                &logs.join(format!("coordinator-{incarnation}.log")),
            );
        }
        let now = Instant::now();
        paused.retain(|&k, until| {
            let keep = now < *until;
            if !keep {
                workers[k].signal(libc::SIGCONT);
            }
            keep
        });
        if now >= next_disturbance {
            let k = rng.random_range(0..options.workers);
            // At least one worker is left untouched at any time.
            if !paused.contains_key(&k) && paused.len() + 1 < options.workers {
                if rng.random_bool(0.5) {
                    workers[k].signal(libc::SIGKILL);
                    let _ = workers[k].child.wait();
                    restarts[k] += 1;
                    workers[k] = start_worker(k, restarts[k]);
                    report.worker_kills += 1;
                } else {
                    // From a short pause, within Zenoh's 10 s lease, to one past it.
                    workers[k].signal(libc::SIGSTOP);
                    paused.insert(k, now + Duration::from_millis(rng.random_range(500..12_000)));
                    report.worker_pauses += 1;
                }
            }
            next_disturbance = now + Duration::from_millis(rng.random_range(1000..3000));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

/// Evaluations of `reference` missing from `disturbed`, and rows of `disturbed` that repeat a
/// (generation, individual) pair.
fn evaluation_counts(disturbed: &Path, reference: &Path) -> anyhow::Result<(usize, usize)> {
    let keys = |path: &Path| -> anyhow::Result<Vec<(String, String)>> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Ok(text
            .lines()
            .skip(1)
            .map(|l| {
                let mut f = l.split(',');
                (f.next().unwrap_or("").to_string(), f.next().unwrap_or("").to_string())
            })
            .collect())
    };
    let (d, r) = (keys(disturbed)?, keys(reference)?);
    let mut seen = std::collections::BTreeSet::new();
    let twice = d.iter().filter(|k| !seen.insert((*k).clone())).count();
    let lost = r.iter().filter(|k| !seen.contains(*k)).count();
    Ok((lost, twice))
}
