//! Body evolution with learning as each newborn's infancy (issue 26): `coordinator evolve`.
//!
//! A generation's newborns each learn, one ordinary run per target and infancy (and, with
//! re-measurement, some survivors learn once more), all at once over one [`Pool`] of
//! evaluators; a body's fitness is an aggregate of what it learned. Then survivor selection
//! and the next newborns ([`learn::body`], which does no IO). The folder:
//!
//! - `evolve.toml`: the config; a resume is refused if it differs;
//! - `evolution.bin`: the checkpoint, written after every generation; within a generation,
//!   each infancy run checkpoints its own batches, so a kill loses only evaluations in flight;
//! - `bodies.csv`: per generation, every body of the population and every newborn;
//! - `generations.csv`: per generation, the population's best and mean learned fitness;
//! - `infancy/b<id>_t<target>/`: each newborn's run folder (`replay`, `view`, `report` work),
//!   `b<id>_t<target>_i<k>/` its infancy k > 0;
//! - `best/`: the final best body as a robot file, and its gait's `viewer.html`.
//!
//! `config.rs` is `evolve.toml`'s type and the costs; `plan.rs` plans a generation's runs;
//! `folder.rs` writes and reads the files above.

mod config;
mod folder;
mod plan;
#[cfg(test)]
mod tests;

pub use config::{EvolveConfig, Inheritance, infancy_experiment};
use plan::{learned_of, plan, plan_rung, planned};

use crate::run::RunOutcome;
use crate::run::pool::{Observer, PlannedRun, Pool, key_safe};
use anyhow::{Context, bail};
use learn::body::{BodyEvolution, Descriptors, EvolutionSettings, Learned};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Hooks for showing an evolution's progress.
pub trait EvolveObserver: Observer {
    /// A generation's newborns start (or resume) learning.
    fn learning(&self, _generation: u32, _newborns: usize) {}
    /// A generation has ended.
    fn generation(&self, _row: &crate::rows::EvolutionRow) {}
    /// The evolution has ended and its best body is in `best` (`best/body.json`); its
    /// infancy's champion on the first target is in `infancy_best` (what the command line
    /// makes the replay page `best/viewer.html` of).
    fn best(&self, _best: &Path, _infancy_best: &Path) -> anyhow::Result<()> {
        Ok(())
    }
}

pub use folder::read_config;

/// How an evolution ended.
#[derive(Clone, Debug)]
pub struct EvolveOutcome {
    /// Generations done.
    pub generations: u32,
    /// The best body's id and learned fitness.
    pub best: Option<(u32, f64)>,
    pub evaluations: usize,
    pub interrupted: bool,
}

/// The run name and folder of body `id`'s first infancy on `target`.
pub fn infancy_folder(out: &Path, id: u32, target: f64) -> (String, PathBuf) {
    infancy_folder_of(out, id, target, 0)
}

/// The run name and folder of body `id`'s infancy `index` on `target`: `b<id>_t<target>` for
/// the first, as before there were several, `b<id>_t<target>_i<index>` for the others.
pub fn infancy_folder_of(out: &Path, id: u32, target: f64, index: u32) -> (String, PathBuf) {
    let name = match index {
        0 => key_safe(&format!("b{id:05}_t{target}")),
        i => key_safe(&format!("b{id:05}_t{target}_i{i}")),
    };
    let folder = out.join("infancy").join(&name);
    (name, folder)
}

/// The run name and folder of body `id`'s cheap rung `rung` (0 the first) on `target`:
/// `b<id>_t<target>_r<rung>`; the full infancy keeps [`infancy_folder`]'s name.
pub fn rung_folder(out: &Path, id: u32, target: f64, rung: usize) -> (String, PathBuf) {
    let name = key_safe(&format!("b{id:05}_t{target}_r{rung}"));
    let folder = out.join("infancy").join(&name);
    (name, folder)
}

/// Runs (or, with `resume`, continues) the evolution of `config` in `out` on `pool`.
pub fn evolve(
    config: &EvolveConfig,
    out: &Path,
    pool: &Pool,
    observer: &dyn EvolveObserver,
    stop: &AtomicBool,
    resume: bool,
) -> anyhow::Result<EvolveOutcome> {
    config.validate()?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    folder::config(out, config, resume)?;
    let geometry = &config.profile.geometry;
    let settings = &config.evolution;
    let mut at = match folder::Checkpoint::read(out)? {
        Some(c) => c,
        None => folder::Checkpoint::new(BodyEvolution::new(settings, geometry, config.seed)?),
    };
    // A finished evolution's CSVs are left as they are (an older one's keep their columns).
    let mut csv = if at.finished { None } else { Some(folder::Csvs::open(out, &at, settings)?) };
    let started = std::time::Instant::now();
    let wall_before = at.wall_seconds;
    let targets = config.targets.len();
    while !at.finished {
        observer.learning(at.state.generation, at.state.newborns.len());
        if !learn_rungs(config, out, pool, observer, stop, &mut at)? {
            return Ok(stopped(&at));
        }
        let infancies = planned(config, &at.state);
        let remeasured = at.state.remeasured(settings).len();
        let runs = plan(config, out, &at.state, &infancies)?;
        let Some(outcomes) = learn_all(pool, &runs, observer, stop, at.state.generation)? else {
            return Ok(stopped(&at));
        };
        let seconds = config.evaluation_seconds(config.profile.timing.duration_seconds);
        for (k, &(id, index, scratch)) in infancies.iter().enumerate() {
            let learned = spend(&mut at, &outcomes[k * targets..(k + 1) * targets], seconds);
            at.state.learned(id, index, scratch, learned, settings);
        }
        let e = &mut at.state;
        let before: Vec<u32> = e.population.clone();
        e.select(settings);
        let wall_seconds = wall_before + started.elapsed().as_secs_f64();
        let spent = folder::Spent {
            evaluations: at.evaluations,
            wall_seconds,
            simulated_seconds: at.simulated_seconds,
        };
        let csv = csv.as_mut().expect("open while the evolution is not finished");
        let row =
            csv.generation(e, &before, spent, geometry, settings, (infancies.len(), remeasured))?;
        observer.generation(&row);
        at.wall_seconds = wall_seconds;
        if last_generation(config, &at) {
            at.finished = true;
        } else {
            at.state.breed(settings, geometry).map_err(anyhow::Error::msg)?;
        }
        at.rows = csv.rows();
        at.write(out)?;
    }
    if let Some((id, _)) = best(&at.state)
        && let Some(infancy_best) = folder::write_best(out, config, &at.state, id)?
    {
        observer.best(&out.join("best"), &infancy_best)?;
    }
    Ok(EvolveOutcome {
        generations: at.state.generation + 1,
        best: best(&at.state),
        evaluations: at.evaluations,
        interrupted: false,
    })
}

/// The cheap rungs of the generation in `at` (issue 43): each rung's cohort is chosen by the
/// one before, so the rungs run one after the other; a resume re-reads the finished runs.
/// False if the evolution was stopped.
fn learn_rungs(
    config: &EvolveConfig,
    out: &Path,
    pool: &Pool,
    observer: &dyn EvolveObserver,
    stop: &AtomicBool,
    at: &mut folder::Checkpoint,
) -> anyhow::Result<bool> {
    let settings = &config.evolution;
    let targets = config.targets.len();
    for rung in 0..settings.rungs.len() {
        let cohort = at.state.cohort(rung, settings);
        let runs = plan_rung(config, out, &at.state, rung, &cohort);
        let Some(outcomes) = learn_all(pool, &runs, observer, stop, at.state.generation)? else {
            return Ok(false);
        };
        let seconds = config.evaluation_seconds(settings.rungs[rung].duration_seconds);
        for (k, &id) in cohort.iter().enumerate() {
            let learned = spend(at, &outcomes[k * targets..(k + 1) * targets], seconds);
            at.state.rung_learned(id, rung, learned);
        }
    }
    Ok(true)
}

/// What one body learned over its targets' runs (`outcomes`), counted into the evolution's
/// evaluations and simulated seconds (`seconds` an evaluation).
fn spend(at: &mut folder::Checkpoint, outcomes: &[RunOutcome], seconds: f64) -> Learned {
    let learned = learned_of(outcomes);
    at.evaluations += learned.evaluations;
    at.simulated_seconds += simulations(outcomes) as f64 * seconds;
    learned
}

/// An evolution stopped inside the generation in `at` (its checkpoint is the one before).
fn stopped(at: &folder::Checkpoint) -> EvolveOutcome {
    EvolveOutcome {
        generations: at.state.generation,
        best: best(&at.state),
        evaluations: at.evaluations,
        interrupted: true,
    }
}

/// Whether the generation just selected is the last: the generations are done, or the next
/// one's newborns and re-measured survivors would not fit in a budget.
fn last_generation(config: &EvolveConfig, at: &folder::Checkpoint) -> bool {
    let settings = &config.evolution;
    let next = config.next_cost(at.state.remeasured(settings).len());
    let over = |spent: f64, next: f64, max: f64| max > 0.0 && spent + next > max;
    at.state.generation + 1 >= settings.body_generations
        || over(at.evaluations as f64, next.evaluations as f64, settings.max_evaluations as f64)
        || over(at.simulated_seconds, next.simulated_seconds, settings.max_simulated_seconds)
}

/// Runs `runs` on the pool: their outcomes in order, or None if the evolution was stopped
/// (the runs checkpoint themselves; the generation's checkpoint is the one before).
fn learn_all(
    pool: &Pool,
    runs: &[PlannedRun],
    observer: &dyn EvolveObserver,
    stop: &AtomicBool,
    generation: u32,
) -> anyhow::Result<Option<Vec<RunOutcome>>> {
    let outcomes = pool.run_all(runs, observer, stop)?;
    let mut failed = Vec::new();
    let mut interrupted = stop.load(Ordering::SeqCst);
    for (run, outcome) in runs.iter().zip(&outcomes) {
        match outcome {
            Err(err) => failed.push(format!("{}: {err:#}", run.name)),
            Ok(o) => interrupted |= o.interrupted,
        }
    }
    if !failed.is_empty() {
        bail!(
            "generation {generation}: {} infancy run(s) failed; the checkpoint of the generation before is intact, and --resume continues:\n  {}",
            failed.len(),
            failed.join("\n  ")
        );
    }
    if interrupted {
        return Ok(None);
    }
    Ok(Some(outcomes.into_iter().map(|o| o.expect("checked above")).collect()))
}

/// The evaluations `runs` simulated (a cache hit is not one).
fn simulations(runs: &[RunOutcome]) -> usize {
    runs.iter().map(|r| r.summaries.last().map_or(0, |s| s.simulations)).sum()
}

/// An evolution folder read back: its config and its state at the last checkpoint (None
/// before the first generation ended).
pub fn read(out: &Path) -> anyhow::Result<(EvolveConfig, Option<BodyEvolution>)> {
    Ok((read_config(out)?, folder::Checkpoint::read(out)?.map(|c| c.state)))
}

/// Whether `dir` holds an evolution.
pub fn is_evolution(dir: &Path) -> bool {
    dir.join(folder::CONFIG).is_file()
}

/// The best body of the population.
fn best(e: &BodyEvolution) -> Option<(u32, f64)> {
    e.population.first().map(|&id| (id, e.body(id).score()))
}

/// A body's descriptors (its tree was checked when it was made, so it lays out).
fn descriptors(
    e: &BodyEvolution,
    id: u32,
    geometry: &protocol::Geometry,
    settings: &EvolutionSettings,
) -> anyhow::Result<Descriptors> {
    let tree = &e.body(id).tree;
    let layout = tree
        .check(&settings.operators.limits, geometry)
        .map_err(|why| anyhow::anyhow!("body {id}: {why}"))?;
    Ok(Descriptors::of(tree, &layout))
}
