//! The work on a thread of its own while the caller waits without the GIL (Ctrl-C stops it
//! after the batch in flight, as the command line's first Ctrl-C does), with a line of
//! progress on stderr at each tenth of a run's budget and the figures the command line draws.

use crate::errors;
use cluster::backend::Backend;
use pyo3::prelude::*;
use runs::evolve::{EvolveConfig, EvolveObserver, EvolveOutcome};
use runs::rows::EvolutionRow;
use runs::run::pool::{Observer, PlannedRun};
use runs::run::{GenerationSummary, Progress, RunOutcome};
use runs::spec::RunResult;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// `work` on its own thread with a stop flag; Ctrl-C sets it and raises KeyboardInterrupt
/// once the work has ended.
fn off_the_gil<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send + 'static,
) -> PyResult<T> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("dirloco-command".into())
        .spawn(move || {
            let _ = tx.send(work(&flag));
        })
        .map_err(|e| errors::CommandError::new_err(format!("starting the work's thread: {e}")))?;
    crate::interrupt::wait(py, rx, || stop.store(true, Ordering::SeqCst), |_| Ok(()))
}

/// Every run at once over `backend`; a run that failed raises CommandError naming it, after
/// the others finished.
pub(super) fn runs(
    py: Python<'_>,
    runs: Vec<PlannedRun>,
    out: &Path,
    backend: Backend,
) -> PyResult<Vec<RunResult>> {
    eprintln!("dirloco: {} run(s) on {}", runs.len(), backend.describe());
    let out = out.to_path_buf();
    let (runs, outcomes) = off_the_gil(py, move |stop| {
        let outcomes = backend.start().and_then(|pool| {
            pool.write_listening(&out)?;
            let outcomes = pool.run_all(&runs, &Lines::new(&runs), stop);
            pool.shutdown();
            outcomes
        });
        (runs, outcomes)
    })?;
    let mut finished = Vec::new();
    let mut failed = Vec::new();
    for (r, outcome) in runs.iter().zip(outcomes.map_err(errors::command)?) {
        match outcome {
            Ok(outcome) => finished.push(RunResult::new(r, outcome)),
            Err(e) => failed.push(format!("{}: {e:#}", r.name)),
        }
    }
    if !failed.is_empty() {
        return Err(errors::CommandError::new_err(failed.join("\n")));
    }
    for line in finished.iter().filter_map(RunResult::summary_line) {
        eprintln!("{line}");
    }
    Ok(finished)
}

/// The replay page of each run's best, as `coordinator run` writes it.
pub(super) fn replay_pages(finished: &[RunResult]) -> PyResult<()> {
    for r in finished.iter().filter(|r| r.folder.join("best/controller.json").is_file()) {
        report::viewer::write(&r.folder.join("best"), None).map_err(|e| {
            errors::command(e.context(format!("the replay page of {}", r.folder.display())))
        })?;
    }
    Ok(())
}

/// The evolution over `backend`, then its figures; also the folder of the best body's
/// infancy (its champion on the first target), once the evolution has one.
pub(super) fn evolution(
    py: Python<'_>,
    config: EvolveConfig,
    out: &Path,
    resume: bool,
    backend: Backend,
) -> PyResult<(EvolveOutcome, Option<PathBuf>)> {
    let folder = out.to_path_buf();
    let (outcome, infancy_best) = off_the_gil(py, move |stop| {
        let observer = Evolution { infancy_best: Mutex::new(None) };
        let outcome = backend.start().and_then(|pool| {
            pool.write_listening(&folder)?;
            let outcome = runs::evolve::evolve(&config, &folder, &pool, &observer, stop, resume);
            pool.shutdown();
            outcome
        });
        (outcome, observer.infancy_best.into_inner().unwrap_or_default())
    })?;
    let outcome = outcome.map_err(errors::command)?;
    if runs::evolve::read(out).map_err(errors::command)?.1.is_some() {
        report::evolution::write(out)
            .map_err(|e| errors::command(e.context("the evolution's figures")))?;
    }
    Ok((outcome, infancy_best))
}

/// Progress as lines on stderr: a notebook shows them, and a log keeps them.
struct Lines {
    budgets: Vec<(String, usize)>,
}

impl Lines {
    fn new(runs: &[PlannedRun]) -> Lines {
        Lines {
            budgets: runs.iter().map(|r| (r.name.clone(), r.config.experiment.budget())).collect(),
        }
    }
}

struct RunLine<'a> {
    name: &'a str,
    budget: usize,
    /// The tenths of the budget already reported.
    tenths: usize,
}

impl Progress for RunLine<'_> {
    fn generation(&mut self, s: &GenerationSummary, best_ever: f64) {
        let tenths = (s.evaluations * 10).checked_div(self.budget).unwrap_or(10);
        if tenths > self.tenths {
            self.tenths = tenths;
            eprintln!(
                "{}: {}/{} evaluations, generation {} best {:.4} (ever {best_ever:.4})",
                self.name, s.evaluations, self.budget, s.generation, s.best_fitness
            );
        }
    }
}

impl Observer for Lines {
    fn run(&self, index: usize) -> Box<dyn Progress + '_> {
        let (name, budget) = &self.budgets[index];
        Box::new(RunLine { name, budget: *budget, tenths: 0 })
    }

    fn finished(&self, run: &PlannedRun, outcome: &RunOutcome) -> anyhow::Result<()> {
        report::draw_run(run, outcome)
    }
}

/// An evolution's observer: its infancies' figures, a line per body generation, its best.
struct Evolution {
    infancy_best: Mutex<Option<PathBuf>>,
}

impl Observer for Evolution {
    fn run(&self, _index: usize) -> Box<dyn Progress + '_> {
        // The infancies: the body generations' lines say enough.
        Box::new(())
    }

    fn finished(&self, run: &PlannedRun, outcome: &RunOutcome) -> anyhow::Result<()> {
        report::draw_run(run, outcome)
    }
}

impl EvolveObserver for Evolution {
    fn generation(&self, row: &EvolutionRow) {
        eprintln!(
            "dirloco: body generation {}: best {:.4} (b{:05}), mean {:.4}, {} evaluations",
            row.generation,
            row.best_fitness.unwrap_or(f64::NAN),
            row.best_body.unwrap_or(0),
            row.mean_fitness.unwrap_or(f64::NAN),
            row.evaluations
        );
    }

    fn best(&self, best: &Path, infancy_best: &Path) -> anyhow::Result<()> {
        report::viewer::write(infancy_best, Some(&best.join("viewer.html")))?;
        *self.infancy_best.lock().expect("one writer") = Some(infancy_best.to_path_buf());
        Ok(())
    }
}
