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

mod folder;

use crate::config::{EvaluationConfig, ExperimentConfig};
use crate::run::pool::{Observer, PlannedRun, Pool, key_safe};
use crate::run::{RunConfig, RunOutcome};
use anyhow::{Context, bail};
use learn::Inherited;
use learn::body::{BodyEvolution, Descriptors, EvolutionSettings, Learned, Reads};
use protocol::SimProfile;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// What a newborn's learner starts from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Inheritance {
    /// Every learner starts from scratch: only the body is inherited.
    #[default]
    Darwinian,
    /// The child's learner starts from what its fitter parent learned on the same target: on
    /// the direct encoding, the parent's best controllers, mapped onto the child's hinges by
    /// their places in the tree ([`learn::body::map_controller`]), are its first
    /// evaluations; HyperNEAT's first generation is the parent's CPPNs.
    Lamarckian,
}

/// Everything an evolution uses: written as `evolve.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvolveConfig {
    /// The one seed: bodies, and (derived per body and target) every infancy's.
    pub seed: u64,
    /// Target angles (degrees); a body learns once per target, and its fitness is the mean.
    pub targets: Vec<f64>,
    /// Evaluations per body and target.
    pub infancy_evaluations: usize,
    pub inheritance: Inheritance,
    /// Lamarckian: how many of the parent's best controllers (its run's champions, of which a
    /// run keeps three) the child evaluates first, counted in its budget; for HyperNEAT, how
    /// many of the parent's champion CPPNs lead the child's first generation.
    #[serde(default = "default_inherited_samples")]
    pub inherited_samples: usize,
    pub evolution: EvolutionSettings,
    /// The learner's settings; its population and generations are set from
    /// `infancy_evaluations` (see [`EvolveConfig::infancy_experiment`]).
    pub experiment: ExperimentConfig,
    pub profile: SimProfile,
    #[serde(default)]
    pub evaluation: EvaluationConfig,
}

fn default_inherited_samples() -> usize {
    3
}

impl EvolveConfig {
    pub fn validate(&self) -> anyhow::Result<()> {
        self.evolution.validate().map_err(anyhow::Error::msg).context("evolution")?;
        if self.targets.is_empty()
            || self.targets.iter().any(|t| !(t.is_finite() && t.abs() <= 360.0))
        {
            bail!(
                "targets {:?}: expected at least one angle in degrees in [-360, 360]",
                self.targets
            );
        }
        if self.infancy_evaluations == 0 {
            bail!("infancy_evaluations must be at least 1");
        }
        let e = &self.evolution;
        if self.inheritance == Inheritance::Darwinian
            && (e.scratch_infancy || e.selection_reads != Reads::Inherited)
        {
            bail!(
                "evolution.scratch_infancy and evolution.selection_reads are for Lamarckian evolutions: a Darwinian body learns every infancy from scratch"
            );
        }
        let settle = self.profile.settle_steps() as f64 / f64::from(self.profile.physics.step_hz);
        for (k, rung) in e.rungs.iter().enumerate() {
            if rung.duration_seconds < settle {
                bail!(
                    "evolution.rungs: rung {} ({rung}) lasts {} s, under the settling time ({settle} s): a shorter evaluation measures the fall, not the gait",
                    k + 1,
                    rung.duration_seconds
                );
            }
            infancy_experiment(&self.experiment, rung.evaluations)
                .validate()
                .map_err(anyhow::Error::msg)
                .with_context(|| format!("rung {} ({rung})'s experiment config", k + 1))?;
        }
        if e.screened() && self.lamarckian() {
            bail!(
                "evolution.rungs with --inheritance lamarckian: a cheap rung would measure the parent's inherited gait rather than the newborn's body; rungs are for Darwinian evolutions"
            );
        }
        let first = self.cost(0, 0);
        if e.max_evaluations > 0 && first.evaluations > e.max_evaluations {
            bail!(
                "evolution.max_evaluations {}: generation 0 alone needs {} ({} bodies x {} infancies x {} targets x {} evaluations{})",
                e.max_evaluations,
                first.evaluations,
                e.bodies,
                self.newborn_infancies(),
                self.targets.len(),
                self.infancy_evaluations,
                if e.screened() { ", and the rungs before" } else { "" }
            );
        }
        if e.max_simulated_seconds > 0.0 && first.simulated_seconds > e.max_simulated_seconds {
            bail!(
                "evolution.max_simulated_seconds {}: generation 0 alone may simulate {} s",
                e.max_simulated_seconds,
                first.simulated_seconds
            );
        }
        self.infancy_experiment()
            .validate()
            .map_err(anyhow::Error::msg)
            .context("the infancy's experiment config")?;
        self.profile.validate()?;
        Ok(())
    }

    /// The learner's config for one infancy: a budget of exactly `infancy_evaluations`, as
    /// generations of the largest population that divides it and is at most the config's
    /// (50 evaluations with population 20: 5 generations of 10).
    pub fn infancy_experiment(&self) -> ExperimentConfig {
        infancy_experiment(&self.experiment, self.infancy_evaluations)
    }

    /// The seed of body `id`'s first infancy on target `t` (its index): different for every
    /// run, the same on every machine.
    pub fn infancy_seed(&self, id: u32, t: usize) -> u64 {
        use protocol::fnv::{FNV_OFFSET, fnv1a};
        fnv1a(
            &(t as u64).to_le_bytes(),
            fnv1a(&id.to_le_bytes(), fnv1a(&self.seed.to_le_bytes(), FNV_OFFSET)),
        )
    }

    /// The seed of body `id`'s infancy `index` on target `t`: infancy 0's is
    /// [`EvolveConfig::infancy_seed`], as before there were several.
    pub fn infancy_seed_of(&self, id: u32, t: usize, index: u32) -> u64 {
        match index {
            0 => self.infancy_seed(id, t),
            i => protocol::fnv::fnv1a(&u64::from(i).to_le_bytes(), self.infancy_seed(id, t)),
        }
    }

    /// The infancies a newborn learns.
    fn newborn_infancies(&self) -> usize {
        self.evolution.infancies
            + usize::from(
                self.inheritance == Inheritance::Lamarckian && self.evolution.scratch_infancy,
            )
    }

    /// The most a generation spends: its newborns' rungs and full infancies (generation 0:
    /// enough for μ to finish; later, λ), and `remeasured` survivors' infancies, on every
    /// target, with no cache hit.
    fn cost(&self, generation: u32, remeasured: usize) -> Cost {
        let e = &self.evolution;
        let sizes = e.cohorts(if generation == 0 { e.bodies } else { e.offspring });
        let targets = self.targets.len();
        let mut cost = Cost { evaluations: 0, simulated_seconds: 0.0 };
        for (rung, &bodies) in e.rungs.iter().zip(&sizes) {
            cost.evaluations += bodies * targets * rung.evaluations;
            cost.simulated_seconds += (bodies * targets * rung.evaluations) as f64
                * self.evaluation_seconds(rung.duration_seconds);
        }
        let full = (sizes[sizes.len() - 1] * self.newborn_infancies() + remeasured)
            * targets
            * self.infancy_evaluations;
        cost.evaluations += full;
        cost.simulated_seconds +=
            full as f64 * self.evaluation_seconds(self.profile.timing.duration_seconds);
        cost
    }

    /// The most the next generation spends, with `remeasured` survivors learning again.
    fn next_cost(&self, remeasured: usize) -> Cost {
        self.cost(1, remeasured)
    }

    /// The seconds one evaluation of `duration` simulates: its settling steps and its
    /// duration's, as the simulator steps them.
    pub fn evaluation_seconds(&self, duration: f64) -> f64 {
        let mut profile = self.profile.clone();
        profile.timing.duration_seconds = duration;
        (profile.settle_steps() + profile.duration_steps()) as f64
            / f64::from(profile.physics.step_hz)
    }

    /// The seed of body `id`'s cheap rung `rung` on target `t`: apart from every infancy's.
    pub fn rung_seed(&self, id: u32, t: usize, rung: usize) -> u64 {
        use protocol::fnv::fnv1a;
        fnv1a(&(rung as u64).to_le_bytes(), fnv1a(b"rung", self.infancy_seed(id, t)))
    }

    fn lamarckian(&self) -> bool {
        self.inheritance == Inheritance::Lamarckian
    }
}

/// What a generation spends, at most.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cost {
    evaluations: usize,
    simulated_seconds: f64,
}

/// `experiment` with a budget of exactly `n` evaluations, as generations of the largest
/// population that divides it and is at most the config's.
pub fn infancy_experiment(experiment: &ExperimentConfig, n: usize) -> ExperimentConfig {
    let mut experiment = experiment.clone();
    let population = (1..=experiment.evolution.population.min(n))
        .rev()
        .find(|p| n.is_multiple_of(*p))
        .unwrap_or(1);
    experiment.evolution.population = population;
    experiment.evolution.generations = (n / population) as u32;
    experiment
}

/// Hooks for showing an evolution's progress.
pub trait EvolveObserver: Observer {
    /// A generation's newborns start (or resume) learning.
    fn learning(&self, _generation: u32, _newborns: usize) {}
    /// A generation has ended.
    fn generation(&self, _row: &folder::GenerationRow) {}
    /// The evolution has ended and its best body is in `best` (`best/body.json`); its
    /// infancy's champion on the first target is in `infancy_best` (what the command line
    /// makes the replay page `best/viewer.html` of).
    fn best(&self, _best: &Path, _infancy_best: &Path) -> anyhow::Result<()> {
        Ok(())
    }
}

pub use folder::{GenerationRow, read_config};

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

/// This generation's infancies as (body, index, from scratch): each newborn's, then each
/// re-measured survivor's.
fn planned(config: &EvolveConfig, e: &BodyEvolution) -> Vec<(u32, u32, bool)> {
    let settings = &config.evolution;
    let bodies =
        e.finalists(settings).iter().chain(&e.remeasured(settings)).copied().collect::<Vec<u32>>();
    bodies
        .into_iter()
        .flat_map(|id| {
            e.planned(id, settings, config.lamarckian())
                .into_iter()
                .map(move |(index, scratch)| (id, index, scratch))
        })
        .collect()
}

/// One run per body of `cohort` and target for cheap rung `rung`: from scratch, with the
/// rung's budget and duration, its own seed and folder ([`rung_folder`]).
fn plan_rung(
    config: &EvolveConfig,
    out: &Path,
    e: &BodyEvolution,
    rung: usize,
    cohort: &[u32],
) -> Vec<PlannedRun> {
    let r = config.evolution.rungs[rung];
    let experiment = infancy_experiment(&config.experiment, r.evaluations);
    let mut profile = config.profile.clone();
    profile.timing.duration_seconds = r.duration_seconds;
    let mut runs = Vec::with_capacity(cohort.len() * config.targets.len());
    for &id in cohort {
        let body = e.body(id).tree.to_body(&format!("b{id:05}"));
        for (t, &target) in config.targets.iter().enumerate() {
            let (name, folder) = rung_folder(out, id, target, rung);
            let run = RunConfig {
                robot: body.name.clone(),
                target_deg: target,
                seed: config.rung_seed(id, t, rung),
                experiment: experiment.clone(),
                profile: profile.clone(),
                evaluation: config.evaluation.clone(),
                inherited: Inherited::default(),
            };
            runs.push(PlannedRun {
                name,
                config: run,
                body: body.clone(),
                out: folder,
                resume: true,
            });
        }
    }
    runs
}

/// One run per infancy and target, resumed where its folder has one.
fn plan(
    config: &EvolveConfig,
    out: &Path,
    e: &BodyEvolution,
    infancies: &[(u32, u32, bool)],
) -> anyhow::Result<Vec<PlannedRun>> {
    let experiment = config.infancy_experiment();
    let mut runs = Vec::with_capacity(infancies.len() * config.targets.len());
    for &(id, index, scratch) in infancies {
        let body = e.body(id).tree.to_body(&format!("b{id:05}"));
        for (t, &target) in config.targets.iter().enumerate() {
            let (name, folder) = infancy_folder_of(out, id, target, index);
            let seed = config.infancy_seed_of(id, t, index);
            let inherited = match (config.inheritance, e.body(id).parents[0], scratch) {
                (Inheritance::Lamarckian, Some(parent), false) => {
                    inherit(config, out, e, parent, &body, seed, t)?
                }
                _ => Inherited::default(),
            };
            let run = RunConfig {
                robot: body.name.clone(),
                target_deg: target,
                seed,
                experiment: experiment.clone(),
                profile: config.profile.clone(),
                evaluation: config.evaluation.clone(),
                inherited,
            };
            // A run never started resumes as a fresh one.
            runs.push(PlannedRun {
                name,
                config: run,
                body: body.clone(),
                out: folder,
                resume: true,
            });
        }
    }
    Ok(runs)
}

/// What a child's infancy seeded `seed` inherits from `parent`'s on target `t`
/// ([`learn::body::inheritance`]: `inherited_samples` of the parent's champions;
/// the fresh values of a mapped controller are drawn from a generator seeded from the
/// child's infancy seed). Of a parent's inherited infancies, the one that learned the most
/// (the first of equals; infancy 0 when there is one).
fn inherit(
    config: &EvolveConfig,
    out: &Path,
    e: &BodyEvolution,
    parent: u32,
    body: &protocol::Body,
    seed: u64,
    t: usize,
) -> anyhow::Result<Inherited> {
    let fitness = |i: &learn::body::Infancy| i.learned.fitness.unwrap_or(f64::NEG_INFINITY);
    let best = e.body(parent).infancies.iter().filter(|i| !i.scratch).fold(
        None,
        |b: Option<&learn::body::Infancy>, i| match b {
            Some(b) if fitness(b) >= fitness(i) => Some(b),
            _ => Some(i),
        },
    );
    let index = best.map_or(0, |i| i.index);
    let (_, folder) = infancy_folder_of(out, parent, config.targets[t], index);
    let checkpoint = crate::run::Checkpoint::read(&folder.join(crate::run::CHECKPOINT))?
        .with_context(|| {
            format!("{}: the parent's infancy has no checkpoint to inherit from", folder.display())
        })?;
    let best: Vec<_> = checkpoint
        .champions
        .iter()
        .take(config.inherited_samples)
        .map(|c| (&c.genotype, &c.controller))
        .collect();
    let layout = protocol::Layout::for_profile(body, &config.profile)?;
    let mut rng =
        <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed.rotate_left(17));
    learn::body::inheritance(
        &checkpoint.learner,
        &best,
        body,
        &layout,
        &config.experiment.direct,
        &mut rng,
    )
    .map_err(|why| anyhow::anyhow!("{}: {why}", folder.display()))
}

/// What a body learned over its targets' runs: the means of the best valid fitness, its δ
/// and distProjection, and the gain over the first batch; no fitness if a target had no
/// valid evaluation.
fn learned_of(runs: &[RunOutcome]) -> Learned {
    let mut sum = Learned {
        fitness: Some(0.0),
        delta_deg: 0.0,
        dist_projection: 0.0,
        gain: 0.0,
        evaluations: 0,
    };
    for run in runs {
        sum.evaluations += run.summaries.last().map_or(0, |s| s.evaluations);
        match run.champions.first().and_then(|c| c.result.fitness) {
            None => sum.fitness = None,
            Some(f) => {
                sum.fitness = sum.fitness.map(|s| s + f.fitness);
                sum.delta_deg += f.delta.to_degrees();
                sum.dist_projection += f.dist_projection;
                sum.gain += f.fitness - run.summaries.first().map_or(f64::NAN, |s| s.best_fitness);
            }
        }
    }
    let n = runs.len() as f64;
    match sum.fitness {
        None => Learned {
            fitness: None,
            delta_deg: f64::NAN,
            dist_projection: f64::NAN,
            gain: f64::NAN,
            evaluations: sum.evaluations,
        },
        Some(f) => Learned {
            fitness: Some(f / n),
            delta_deg: sum.delta_deg / n,
            dist_projection: sum.dist_projection / n,
            gain: sum.gain / n,
            evaluations: sum.evaluations,
        },
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{Champion, GenerationSummary};
    use learn::Genotype;
    use protocol::{CpgParams, EvaluationResult, Fitness, Validity};

    fn outcome(fitness: Option<f64>, first_batch_best: f64) -> RunOutcome {
        let result = EvaluationResult {
            trajectory: vec![],
            fitness: fitness.map(|f| Fitness {
                fitness: f,
                delta: 0.5,
                dist_projection: 2.0 * f,
                penalty: 0.0,
                length_tra: 1.0,
            }),
            validity: if fitness.is_some() {
                Validity::Valid
            } else {
                Validity::Invalid("physics out of bounds".into())
            },
            sim_seconds: 1.0,
        };
        let champion = Champion {
            generation: 0,
            individual: 0,
            genotype: Genotype::Direct(vec![]),
            controller: CpgParams { oscillators: vec![], couplings: vec![] },
            result,
        };
        let summary = |best_fitness: f64, evaluations| GenerationSummary {
            best_fitness,
            evaluations,
            simulations: evaluations,
            ..Default::default()
        };
        RunOutcome {
            summaries: vec![summary(first_batch_best, 5), summary(0.0, 10)],
            champions: vec![champion],
            interrupted: false,
            learner_stopped: None,
        }
    }

    #[test]
    fn a_body_learns_the_mean_over_its_targets_and_nothing_if_one_target_never_was_valid() {
        let l = learned_of(&[outcome(Some(0.4), 0.1), outcome(Some(0.2), 0.2)]);
        assert_eq!(l.fitness, Some(0.30000000000000004));
        assert_eq!((l.gain, l.evaluations), (0.15000000000000002, 20));
        assert_eq!(l.delta_deg, 0.5f64.to_degrees());
        let l = learned_of(&[outcome(Some(0.4), 0.1), outcome(None, f64::NAN)]);
        assert_eq!(
            l.fitness, None,
            "a target with no valid evaluation leaves the body without fitness"
        );
        assert!(l.gain.is_nan() && l.delta_deg.is_nan());
    }

    /// A Darwinian evolution of 50-evaluation infancies on `targets`, the rest defaults.
    fn config(targets: &[f64]) -> EvolveConfig {
        EvolveConfig {
            seed: 1,
            targets: targets.to_vec(),
            infancy_evaluations: 50,
            inheritance: Inheritance::Darwinian,
            inherited_samples: 3,
            evolution: Default::default(),
            experiment: Default::default(),
            profile: Default::default(),
            evaluation: Default::default(),
        }
    }

    #[test]
    fn the_infancy_budget_is_exact() {
        let mut config = config(&[20.0]);
        let e = config.infancy_experiment();
        assert_eq!((e.evolution.population, e.evolution.generations, e.budget()), (10, 5, 50));
        config.infancy_evaluations = 60;
        assert_eq!(config.infancy_experiment().evolution.population, 20);
        assert_ne!(config.infancy_seed(1, 0), config.infancy_seed(2, 0));
        assert_ne!(config.infancy_seed(1, 0), config.infancy_seed(1, 1));
    }

    /// The committed issue-26 evolutions: evolve.toml without issue 34's keys means what it
    /// did (one infancy, plain selection, the old limits), and evolution.bin of version 1 is
    /// read, each body's learned fitness its infancy 0.
    #[test]
    fn a_committed_evolution_of_version_1_still_reads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs/results/evolution/lamarckian_s1");
        let config = read_config(&dir).unwrap();
        assert_eq!(
            config.evolution.operators.limits,
            learn::body::BodyLimits { max_modules: 20, max_hinges: 10 }
        );
        assert_eq!(
            (
                config.evolution.infancies,
                config.evolution.remeasure_cap,
                config.evolution.selection
            ),
            (1, 0, learn::body::Selection::Plus)
        );
        let at = folder::Checkpoint::read(&dir).unwrap().unwrap();
        assert!(at.finished);
        assert_eq!((at.state.generation, at.evaluations), (14, 8000));
        assert_eq!(at.state.population.len(), 20);
        for &id in &at.state.population {
            let body = at.state.body(id);
            assert_eq!(body.infancies.len(), 1);
            assert_eq!((body.infancies[0].index, body.infancies[0].scratch), (0, false));
            assert_eq!(body.learned.unwrap().fitness, body.infancies[0].learned.fitness);
        }
        // The first of the final population is the best body RESULTS.md names (b00159, 1.274).
        let best = at.state.population[0];
        assert_eq!(best, 159);
        assert!(
            (at.state.body(best).score() - 1.274).abs() < 5e-4,
            "{}",
            at.state.body(best).score()
        );
    }

    /// Issue 34's committed evolutions: evolution.bin of version 2 reads (no rungs, nothing
    /// simulated counted), and evolve.toml, read and written again, is the same text, so a
    /// resume leaves it as it was.
    #[test]
    fn a_committed_evolution_of_version_2_still_reads_and_its_config_writes_the_same() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs/results/evolution_robust/robust_s1");
        let at = folder::Checkpoint::read(&dir).unwrap().unwrap();
        assert!(at.finished);
        assert_eq!((at.state.generation, at.evaluations, at.simulated_seconds), (10, 7500, 0.0));
        assert!(at.state.bodies.iter().all(|b| b.rungs.is_empty()));
        assert!(
            at.state.population.iter().any(|&id| at.state.body(id).infancies.len() > 1),
            "re-measured survivors keep their infancies"
        );
        let text = std::fs::read_to_string(dir.join("evolve.toml")).unwrap();
        let config = read_config(&dir).unwrap();
        assert!(!config.evolution.screened());
        assert_eq!(toml::to_string(&config).unwrap(), text);
    }

    #[test]
    fn a_generation_costs_its_rungs_and_full_infancies_at_most() {
        let mut config = config(&[20.0, -20.0]);
        assert_eq!(config.evaluation_seconds(60.0), 61.0, "settling (1 s) and the duration");
        // Plain: 20 bodies, then 10 newborns and 3 re-measured survivors, on two targets.
        assert_eq!(config.cost(0, 0), Cost { evaluations: 2000, simulated_seconds: 2000.0 * 61.0 });
        assert_eq!(config.next_cost(3).evaluations, 13 * 2 * 50);
        config.evolution.rungs =
            vec![learn::body::Rung { evaluations: 10, duration_seconds: 20.0 }];
        config.evolution.promote = Some(learn::body::Promote { numerator: 1, denominator: 3 });
        config.validate().unwrap();
        // Screened: 30 newborns learn 10 evaluations of 21 s, 10 of them the full 50 of 61 s.
        assert_eq!(
            config.next_cost(0),
            Cost {
                evaluations: 2 * (300 + 500),
                simulated_seconds: 2.0 * (300.0 * 21.0 + 500.0 * 61.0)
            }
        );
        assert_ne!(config.rung_seed(3, 0, 0), config.infancy_seed(3, 0));
        assert_ne!(config.rung_seed(3, 0, 0), config.rung_seed(3, 0, 1));
        config.evolution.rungs[0].duration_seconds = 0.5;
        assert!(
            format!("{:#}", config.validate().unwrap_err())
                .contains("under the settling time (1 s)")
        );
        config.evolution.rungs[0].duration_seconds = 20.0;
        config.inheritance = Inheritance::Lamarckian;
        assert!(
            format!("{:#}", config.validate().unwrap_err())
                .contains("rungs are for Darwinian evolutions")
        );
    }
}
