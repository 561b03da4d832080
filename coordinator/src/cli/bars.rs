//! Progress bars for runs and the cluster, and launching planned runs with them.

use super::args::DashboardArgs;
use anyhow::Context;
use cluster::ClusterStatus;
use cluster::backend::Backend;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use runs::run::pool::{Observer, PlannedRun};
use runs::run::{GenerationSummary, Progress, RunOutcome};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// One progress bar per run (up to 16 runs), one for all runs together, and a line for the
/// cluster. They count evaluations, the budget's unit: a learner's batches need not be the
/// evolution's generations (BO spends 50 evaluations in 10 batches of 5).
struct Bars {
    runs: Vec<Option<ProgressBar>>,
    /// Each run's evaluations when it was launched (a resumed run's checkpoint).
    before: Vec<u64>,
    total: ProgressBar,
    cluster: ProgressBar,
}

/// Above this many runs, only the whole and the cluster are shown.
const RUN_BARS: usize = 16;

impl Bars {
    fn new(runs: &[PlannedRun]) -> Bars {
        let multi = MultiProgress::new();
        let style = ProgressStyle::with_template("{prefix:24} evaluations {pos:>5}/{len} [{bar:25}] {elapsed_precise} ETA {eta_precise}  {msg}")
            .expect("a valid template")
            .progress_chars("=> ");
        let runs_bars: Vec<Option<ProgressBar>> = runs
            .iter()
            .map(|r| {
                (runs.len() <= RUN_BARS).then(|| {
                    let bar = multi.add(ProgressBar::new(budget(r)));
                    bar.set_style(style.clone());
                    bar.set_prefix(r.name.clone());
                    bar
                })
            })
            .collect();
        // Evaluations already done by resumed runs count as done.
        let before: Vec<u64> = runs
            .iter()
            .map(|r| match r.resume {
                true => runs::run::Checkpoint::read(&r.out.join(runs::run::CHECKPOINT))
                    .ok()
                    .flatten()
                    .map_or(0, |c| c.evaluations as u64),
                false => 0,
            })
            .collect();
        for (bar, &done) in runs_bars.iter().zip(&before) {
            if let Some(bar) = bar {
                bar.set_position(done);
                bar.reset_eta();
            }
        }
        let total = ProgressBar::new(runs.iter().map(budget).sum());
        total.set_position(before.iter().sum());
        total.reset_eta();
        if runs.len() > 1 {
            multi.add(total.clone());
        }
        total.set_style(
            ProgressStyle::with_template("{prefix:24} evaluations {pos:>7}/{len} [{bar:25}] {elapsed_precise} ETA {eta_precise}  {msg}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        total.set_prefix(format!("all {} runs", runs.len()));
        let cluster = multi.add(ProgressBar::new_spinner());
        cluster.set_style(ProgressStyle::with_template("{msg}").expect("a valid template"));
        Bars { runs: runs_bars, before, total, cluster }
    }

    fn finish(&self) {
        for b in self.runs.iter().flatten() {
            b.finish();
        }
        self.total.finish();
        self.cluster.finish();
    }
}

struct RunBar {
    run: Option<ProgressBar>,
    total: ProgressBar,
    /// The run's evaluations at its last summary.
    done: u64,
}

impl Progress for RunBar {
    fn generation(&mut self, s: &GenerationSummary, best_ever: f64) {
        let done = s.evaluations as u64;
        self.total.inc(done.saturating_sub(self.done));
        self.done = done;
        if let Some(bar) = &self.run {
            bar.set_position(done);
            // Evaluations served from the run's own results need no simulation.
            let cached = s.evaluations.saturating_sub(s.simulations);
            bar.set_message(format!(
                "best {:.4} (ever {best_ever:.4})  δ {:.1}°  distProjection {:.3} m  species {}  simulations {} (cached {cached})",
                s.best_fitness, s.best_delta_deg, s.best_dist_projection, s.species, s.simulations
            ));
        }
    }
}

impl Observer for Bars {
    fn run(&self, index: usize) -> Box<dyn Progress + '_> {
        Box::new(RunBar {
            run: self.runs[index].clone(),
            total: self.total.clone(),
            done: self.before[index],
        })
    }

    fn finished(&self, run: &PlannedRun, outcome: &RunOutcome) -> anyhow::Result<()> {
        report::draw_run(run, outcome)
    }

    fn cluster(&self, s: &ClusterStatus) {
        let waiting = if s.workers == 0 { "  (waiting for workers)" } else { "" };
        let checked = match (s.verified, s.mismatches) {
            (0, _) => String::new(),
            (v, 0) => format!("  checked {v}"),
            (v, m) => format!(
                "  checked {v}, WRONG {m} (workers quarantined {}, results redone {})",
                s.quarantined, s.redone
            ),
        };
        // A slot back after a missed deadline says a worker was paused (swapping, stopped).
        let resumed = if s.resumed == 0 {
            String::new()
        } else {
            format!("  slots back after a pause {}", s.resumed)
        };
        self.cluster.set_message(format!(
            "workers {} ({} slots)  busy {}  queued {}  {:.1} evaluations/s  done {}  re-queued {}  dropped {}{resumed}{checked}{waiting}",
            s.workers,
            s.slots,
            s.busy,
            s.queued,
            s.per_second,
            s.completed,
            s.requeued,
            s.duplicates + s.rejected
        ));
    }
}

/// How a command learns that it should stop after the batch in flight: the first Ctrl-C
/// (SIGINT), SIGTERM (what SLURM sends at a job's time limit, and `kill`) or SIGHUP sets the
/// flag it polls; the second quits at once. Either way `--resume` continues exactly.
pub struct Stop;

impl Stop {
    /// The flag the command polls; the handler can be installed once per process.
    pub(super) fn flag(&self) -> anyhow::Result<Arc<AtomicBool>> {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        ctrlc::set_handler(move || {
            if set.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!(
                "\ncoordinator: stopping after the batch in flight (Ctrl-C or SIGTERM again to quit at once); --resume continues"
            );
        })
        .context("installing the handler of Ctrl-C and SIGTERM")?;
        Ok(flag)
    }
}

/// A run's budget of evaluations: its own config's (a suite's learners axis may differ).
fn budget(run: &PlannedRun) -> u64 {
    run.config.experiment.budget() as u64
}

/// The distinct values, in order, joined by commas: the header's summary of the runs.
fn distinct<T: Ord + ToString>(values: impl Iterator<Item = T>) -> String {
    let mut values: Vec<T> = values.collect();
    values.sort_unstable();
    values.dedup();
    values.iter().map(T::to_string).collect::<Vec<_>>().join(",")
}

/// Runs every planned run at once with progress bars, prints a line per run, and says how it
/// ended: 0 all done, 130 stopped by Ctrl-C, 2 a run failed.
pub(super) fn launch_runs(
    runs: &[PlannedRun],
    backend: &Backend,
    out: &std::path::Path,
    dashboard: &DashboardArgs,
    stop: &Stop,
) -> anyhow::Result<ExitCode> {
    let stop = stop.flag()?;
    let how = backend.describe();
    eprintln!(
        "coordinator: {} run(s) of {} evaluations ({}), seed {}, on {how} -> {}",
        runs.len(),
        distinct(runs.iter().map(budget)),
        distinct(runs.iter().map(|r| r.config.experiment.learner.name())),
        distinct(runs.iter().map(|r| r.config.seed)),
        out.display()
    );
    let pool = backend.start()?;
    pool.write_listening(out)?;
    let page = dashboard.start(out, &pool)?;
    let bars = Bars::new(runs);
    let outcomes = pool.run_all(runs, &bars, &stop);
    pool.shutdown();
    bars.finish();
    drop(page);
    let outcomes = outcomes?;
    let mut failed = false;
    let mut interrupted = false;
    for (r, outcome) in runs.iter().zip(outcomes) {
        match outcome {
            Err(e) => {
                failed = true;
                eprintln!("coordinator: {e:#}");
            }
            Ok(outcome) => {
                let result = runs::spec::RunResult::new(r, outcome);
                interrupted |= result.interrupted;
                if let Some(line) = result.summary_line() {
                    println!("{line}");
                }
            }
        }
    }
    Ok(if failed {
        ExitCode::from(2)
    } else if interrupted {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// BO spends a 50-evaluation budget in batches of 5: the bars follow evaluations, not
    /// batches, and a resumed run starts from its checkpoint's count.
    #[test]
    fn the_bars_count_evaluations_from_where_a_run_resumed() {
        let total = ProgressBar::hidden();
        total.set_length(100);
        total.set_position(20);
        let run = ProgressBar::hidden();
        run.set_length(50);
        run.set_position(20);
        let mut bar = RunBar { run: Some(run.clone()), total: total.clone(), done: 20 };
        for (generation, evaluations) in [(4, 25), (5, 30), (9, 50)] {
            bar.generation(
                &GenerationSummary { generation, evaluations, ..Default::default() },
                0.0,
            );
        }
        assert_eq!((run.position(), total.position()), (50, 50));
    }
}
