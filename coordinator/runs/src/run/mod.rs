//! One learning run and its folder: `config.toml`, `body.json`, `generations.csv`,
//! `evaluations.csv` and `best/` (its figures are drawn from these by `report::plots`).
//!
//! - `summary`: the rows of `generations.csv` and the facts measured beside each result;
//! - `folder`: the CSV files (opened to append after what a checkpoint covers), an evaluation's row, and atomic writes;
//! - `checkpoint`: the state a run resumes from;
//! - `best`: the champions, `best/`, and `replay`;
//! - `cache`: the results of the run's own evaluations, served to requests equal to them;
//! - `sources`: where each result of a batch comes from (a simulation, an equal request of the
//!   batch, or the cache).

mod best;
mod cache;
mod checkpoint;
pub(crate) mod folder;
pub mod pool;
mod sources;
mod summary;

pub use best::{Champion, Replay, StoredBest, planar, replay};
pub use cache::{Known, ResultCache};
pub use checkpoint::{CHECKPOINT, Checkpoint};
pub use pool::{Evaluators, Observer, PlannedRun, Pool, Quiet, key_safe, run_name};
pub use summary::{EvaluationFacts, GenerationSummary};

use crate::config::{EvaluationConfig, ExperimentConfig};
use crate::evaluator::Evaluator;
use crate::rows::{self, EvaluationRow, GenerationRow};
use anyhow::{Context, bail};
use learn::{Candidate, Evaluated, Inherited, Learner, Told};
use protocol::{
    Body, CpgParams, EvaluationRequest, EvaluationResult, Layout, SimProfile, Validity,
};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// Everything a run used: written as `config.toml`, read back by `replay`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The robot's name; the body itself is in `body.json` beside this file.
    pub robot: String,
    /// Target angle (degrees, + to the robot's left).
    pub target_deg: f64,
    /// The one seed of the run.
    pub seed: u64,
    pub experiment: ExperimentConfig,
    pub profile: SimProfile,
    /// How the evaluations are got (the cache); absent from runs made before it, whose
    /// resume takes the default.
    #[serde(default)]
    pub evaluation: EvaluationConfig,
    /// What the learner starts from, inherited from a parent body's (Lamarckian); it keeps
    /// the keys `inherited` and `inherited_cppns` of the runs made before the seam took one
    /// value, and is absent for every other run.
    #[serde(flatten)]
    pub inherited: Inherited,
}

/// One evaluated batch: a generation, for HyperNEAT.
#[derive(Clone, Debug)]
pub struct Batch {
    pub number: u32,
    pub candidates: Vec<Candidate>,
    pub results: Vec<EvaluationResult>,
    /// Eq. 5 per individual, −∞ for an invalid evaluation.
    pub fitness: Vec<f64>,
    /// What the learner reported of itself after this batch (its species, its fronts).
    pub told: Told,
}

impl Batch {
    /// The index of the fittest individual (the first of equals).
    pub fn best(&self) -> usize {
        (0..self.fitness.len())
            .max_by(|&a, &b| learn::by_fitness(&self.fitness, a, b))
            .expect("a non-empty batch")
    }
}

/// What a finished (or stopped) run reports.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    pub summaries: Vec<GenerationSummary>,
    /// The best three individuals seen, best first.
    pub champions: Vec<Champion>,
    /// Whether the run was stopped before its last generation.
    pub interrupted: bool,
    /// Why the learner stopped before the budget was spent, if it did.
    pub learner_stopped: Option<String>,
}

/// Hooks for showing progress; the library itself prints nothing.
pub trait Progress {
    fn generation(&mut self, _summary: &GenerationSummary, _best_ever: f64) {}
}

impl Progress for () {}

/// Runs the experiment of `config` on `body`, writing into `out` as it goes. `stop` is checked
/// between generations: when set, the run ends after the generation in flight and keeps what
/// is done.
pub fn run(
    config: &RunConfig,
    body: &Body,
    out: &Path,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
    stop: &AtomicBool,
) -> anyhow::Result<RunOutcome> {
    drive(Job { config, body, out, evaluator, progress, stop }, None)
}

/// Continues the run in `out` from its last checkpoint (or starts it, if it never finished a
/// generation). The result is the same, bit for bit, as a run never interrupted. A `config`
/// that differs from the one stored in `out` is refused, naming the first difference.
pub fn resume(
    config: &RunConfig,
    body: &Body,
    out: &Path,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
    stop: &AtomicBool,
) -> anyhow::Result<RunOutcome> {
    let stored_path = out.join("config.toml");
    let Ok(stored_text) = std::fs::read_to_string(&stored_path) else {
        return drive(Job { config, body, out, evaluator, progress, stop }, None);
    };
    // Read as a config first, so that a key added since (whose absence means what the code did
    // then, CouplingWeights::absent) is filled in rather than counted as a difference.
    let stored: RunConfig = toml::from_str(&stored_text).with_context(|| {
        format!("{} is not a run config this coordinator reads", stored_path.display())
    })?;
    if let Some(difference) = config_difference(&stored, config)? {
        bail!(
            "cannot resume {}: the config differs from the stored one: {difference}",
            out.display()
        );
    }
    let checkpoint = Checkpoint::read(&out.join(CHECKPOINT))?;
    drive(Job { config, body, out, evaluator, progress, stop }, checkpoint)
}

/// The first key where a stored and a given config differ, as `key: stored X, now Y`.
// Compared as JSON values, not TOML ones: a TOML value holds an i64, and a seed (an infancy's
// is a hash) may be any u64, which `toml::Value::try_from` refuses.
pub fn config_difference<T: Serialize>(stored: &T, given: &T) -> anyhow::Result<Option<String>> {
    Ok(first_difference(&serde_json::to_value(stored)?, &serde_json::to_value(given)?, ""))
}

fn first_difference(
    stored: &serde_json::Value,
    given: &serde_json::Value,
    path: &str,
) -> Option<String> {
    use serde_json::Value::Object;
    match (stored, given) {
        (Object(a), Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let key = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => first_difference(x, y, &key),
                    (Some(x), None) => Some(format!("{key}: stored {x}, now absent")),
                    (None, Some(y)) => {
                        Some(format!("{key}: absent from the stored config, now {y}"))
                    }
                    (None, None) => None,
                }
            })
        }
        (a, b) if a == b => None,
        (a, b) => Some(format!("{path}: stored {a}, now {b}")),
    }
}

/// What a run works with besides its state: its config and body, where it writes, who
/// evaluates, who watches, and when to stop.
struct Job<'a> {
    config: &'a RunConfig,
    body: &'a Body,
    out: &'a Path,
    evaluator: &'a mut dyn Evaluator,
    progress: &'a mut dyn Progress,
    stop: &'a AtomicBool,
}

fn drive(job: Job<'_>, checkpoint: Option<Checkpoint>) -> anyhow::Result<RunOutcome> {
    let Job { config, body, out, .. } = job;
    config.experiment.validate().map_err(anyhow::Error::msg).context("the experiment config")?;
    config.profile.validate()?;
    let layout = Layout::for_profile(body, &config.profile)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    folder::write(&out.join("config.toml"), &toml::to_string(config)?)?;
    folder::write(&out.join("body.json"), &protocol::robot_file::to_json(body))?;
    let (learner, summaries, champions, evaluations, first, wall_before, cache) = match checkpoint {
        None => {
            let mut learner = learn::start(&config.experiment, body, &layout, config.seed);
            learner.inherit(&config.inherited).context("the inheritance")?;
            (learner, Vec::new(), Vec::new(), 0, 0, 0.0, ResultCache::default())
        }
        Some(c) => (
            learn::restore(c.learner, &config.experiment, body, &layout)?,
            c.summaries,
            c.champions,
            c.evaluations,
            c.done,
            c.wall_seconds,
            c.cache,
        ),
    };
    let done = Done { learner, summaries, champions, evaluations, first, wall_before, cache };
    learn(job, &layout, done)
}

/// What a run has done so far: nothing, or what its checkpoint holds.
struct Done {
    learner: Box<dyn Learner>,
    summaries: Vec<GenerationSummary>,
    champions: Vec<Champion>,
    evaluations: usize,
    first: u32,
    wall_before: f64,
    cache: ResultCache,
}

/// The run loop: batches asked, evaluated (or served from the run's own results), told,
/// written and checkpointed, until the budget is spent, `stop` is set or the learner stops.
fn learn(job: Job<'_>, layout: &Layout, done: Done) -> anyhow::Result<RunOutcome> {
    let budget = job.config.experiment.budget();
    let mut run = Running::open(job, layout, done)?;
    let mut interrupted = false;
    let mut learner_stopped = None;
    while run.done.evaluations < budget {
        if run.job.stop.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        if let Some(why) = run.done.learner.stopped() {
            tracing::info!(run = %run.job.out.display(), generation = run.number, "the learner stopped with {} of {budget} evaluations spent: {why}", run.done.evaluations);
            learner_stopped = Some(why);
            break;
        }
        run.batch(budget)?;
    }
    let Done { summaries, champions, .. } = run.done;
    if let Some(best) = champions.first() {
        best::write_best(&run.job.out.join("best"), best)?;
    }
    Ok(RunOutcome { summaries, champions, interrupted, learner_stopped })
}

/// A run between two batches: what it has done, its open CSVs and its clock.
struct Running<'a, 'l> {
    job: Job<'a>,
    layout: &'l Layout,
    done: Done,
    /// The next batch's number.
    number: u32,
    simulations: usize,
    generations_csv: std::io::BufWriter<std::fs::File>,
    evaluations_csv: std::io::BufWriter<std::fs::File>,
    started: std::time::Instant,
}

impl<'a, 'l> Running<'a, 'l> {
    fn open(job: Job<'a>, layout: &'l Layout, done: Done) -> anyhow::Result<Self> {
        let out = job.out;
        // Rows written after the checkpoint (a crash between the CSVs and the checkpoint) go:
        // the batch is evaluated again, with the same result.
        let generations_csv =
            folder::open(&out.join("generations.csv"), GenerationRow::HEADER, done.first as usize)?;
        let evaluations_csv =
            folder::open(&out.join("evaluations.csv"), EvaluationRow::HEADER, done.evaluations)?;
        Ok(Running {
            number: done.first,
            simulations: done.summaries.last().map_or(0, |s| s.simulations),
            job,
            layout,
            done,
            generations_csv,
            evaluations_csv,
            started: std::time::Instant::now(),
        })
    }

    /// One batch, from the learner's ask to the checkpoint after it; the steps that stand
    /// alone (the CSV rows, the summary, the champions, the checkpoint) live in the submodules.
    fn batch(&mut self, budget: usize) -> anyhow::Result<()> {
        let (batch, facts, learner_seconds) = self.evaluate(budget)?;
        self.record(&batch, &facts, learner_seconds)?;
        self.number += 1;
        Ok(())
    }

    /// A full disk or a folder gone read-only (here or in the evaluator's dispatch.csv) stops
    /// the run, with the checkpoint of the generation before intact (it is replaced
    /// atomically), so --resume can go on.
    fn stopped(&self) -> impl Fn(anyhow::Error) -> anyhow::Error + Copy + 'a {
        let (out, number) = (self.job.out, self.number);
        move |e: anyhow::Error| {
            e.context(format!(
                "{}: generation {number} stopped; the checkpoint after {} is intact, and --resume continues from it (make room first if the disk is full)",
                out.display(),
                if number == 0 { "no generation".to_string() } else { format!("generation {}", number - 1) }
            ))
        }
    }

    /// The batch asked of the learner, evaluated (or served from the run's own results) and
    /// told; with each result's facts and the learner's own seconds.
    fn evaluate(&mut self, budget: usize) -> anyhow::Result<(Batch, Vec<EvaluationFacts>, f64)> {
        let self_stopped = self.stopped();
        let Running {
            job: Job { config, body, out, evaluator, .. },
            layout,
            done: Done { learner, champions, evaluations, cache, .. },
            number,
            simulations,
            ..
        } = self;
        let (config, body, out, layout, number) = (*config, *body, *out, *layout, *number);
        let caching = config.evaluation.cache;
        // The learner's own time (BO's proposals grow with its data), for generations.csv.
        let asking = std::time::Instant::now();
        let candidates = learner.ask(budget - *evaluations);
        let mut learner_seconds = asking.elapsed().as_secs_f64();
        for warning in learner.take_warnings() {
            tracing::warn!(run = %out.display(), generation = number, "{warning}");
        }
        anyhow::ensure!(
            !candidates.is_empty(),
            "the learner proposed an empty batch with {} evaluations left",
            budget - *evaluations
        );
        let requests: Vec<EvaluationRequest> = candidates
            .iter()
            .map(|c| EvaluationRequest {
                body: body.clone(),
                controller: c.controller.clone(),
                target_deg: config.target_deg,
                profile: config.profile.clone(),
            })
            .collect();
        let stopped = self_stopped;
        let facts_of = |result: &EvaluationResult, controller: &CpgParams| {
            EvaluationFacts::of(result, controller, body, layout, config)
        };
        let (results, facts, simulated) = sources::evaluate(
            number,
            &candidates,
            &requests,
            caching.then_some(&mut *cache),
            champions,
            &mut **evaluator,
            facts_of,
        )
        .map_err(stopped)?;
        *simulations += simulated;
        // The run's fitness from the measures every worker returns (learn::fitness); the
        // cache keeps the measures.
        let results: Vec<EvaluationResult> =
            results.into_iter().map(|r| config.experiment.fitness.apply(r)).collect();
        let telling = std::time::Instant::now();
        let told = learner.tell(&Evaluated::all(&results))?;
        learner_seconds += telling.elapsed().as_secs_f64();
        let batch = Batch {
            number,
            fitness: results.iter().map(EvaluationResult::score).collect(),
            candidates,
            results,
            told,
        };
        Ok((batch, facts, learner_seconds))
    }

    /// The batch's rows, its summary, the champions and the checkpoint after it.
    fn record(
        &mut self,
        batch: &Batch,
        facts: &[EvaluationFacts],
        learner_seconds: f64,
    ) -> anyhow::Result<()> {
        let stopped = self.stopped();
        let Running {
            job: Job { out, progress, .. },
            done: Done { learner, summaries, champions, evaluations, wall_before, cache, .. },
            number,
            simulations,
            generations_csv,
            evaluations_csv,
            started,
            ..
        } = self;
        let (out, number) = (*out, *number);
        *evaluations += batch.results.len();
        let evaluations_path = out.join("evaluations.csv");
        let generations_path = out.join("generations.csv");
        let writing = |path: &Path| format!("writing {}", path.display());
        for (i, (result, facts)) in batch.results.iter().zip(facts).enumerate() {
            evaluations_csv
                .write_all(rows::line(&folder::evaluation_row(batch, i, facts))?.as_bytes())
                .with_context(|| writing(&evaluations_path))
                .map_err(stopped)?;
            if let Validity::Invalid(why) = &result.validity {
                tracing::info!(run = %out.display(), generation = number, individual = i, "invalid evaluation: {why}");
            }
        }
        let wall_seconds = *wall_before + started.elapsed().as_secs_f64();
        let summary = GenerationSummary::of(batch, facts, *evaluations, *simulations, wall_seconds);
        generations_csv
            .write_all(rows::line(&summary.row(learner_seconds))?.as_bytes())
            .and_then(|()| generations_csv.flush())
            .with_context(|| writing(&generations_path))
            .map_err(stopped)?;
        evaluations_csv.flush().with_context(|| writing(&evaluations_path)).map_err(stopped)?;
        best::keep_champions(champions, batch);
        anyhow::ensure!(
            champions.iter().all(|c| !c.result.trajectory.is_empty()),
            "a champion of generation {number} has no trajectory: a cached result was kept without its simulation's"
        );
        Checkpoint {
            done: number + 1,
            learner: learner.state(),
            summaries: [&summaries[..], std::slice::from_ref(&summary)].concat(),
            champions: champions.clone(),
            evaluations: *evaluations,
            wall_seconds,
            cache: cache.clone(),
        }
        .write(&out.join(CHECKPOINT))
        .map_err(stopped)?;
        progress
            .generation(&summary, champions.first().map_or(f64::NEG_INFINITY, Champion::fitness));
        summaries.push(summary);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
