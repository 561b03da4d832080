//! The seam every learner sits behind (ask/tell): a learner proposes a batch of candidate
//! controllers for one body, is told their results in batch order, and is checkpointed as a
//! [`LearnerState`]. The run loop, the CSVs, checkpoint and resume, the cluster, `report` and
//! `view` see only this seam, so they work for every learner alike.
//!
//! - [`hyperneat`]: the paper's learner, NEAT over CPPNs queried on the body's substrate;
//! - [`direct`]: the direct encoding of a CPG, and the learners on it: [`direct::random`]
//!   (uniform draws from its box, the baseline), [`direct::cmaes`] (CMA-ES),
//!   [`direct::nsga2`] (NSGA-II, distProjection and δ as two objectives) and [`direct::bo`]
//!   (Bayesian optimisation, a GP surrogate).
//!
//! **Invariant:** a learner does no IO and draws randomness only from its own seeded generator,
//! which is part of its state; so the same seed and results give the same batches, and a
//! restored state continues exactly.

pub mod direct;
pub mod hyperneat;

use crate::config::{ExperimentConfig, LearnerName};
use crate::learner::hyperneat::genome::{Genome, Mutation};
use crate::learner::hyperneat::population::Population;
use protocol::{Body, CpgParams, EvaluationResult, Layout};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How an individual was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Making {
    /// A genome of the first generation.
    Initial,
    /// One of the previous generation's best, copied unchanged.
    Elite,
    /// A tournament winner copied without mutation.
    Clone,
    /// A tournament winner, mutated.
    Mutant,
    /// The crossover of two tournament winners, not mutated.
    Crossover,
    /// The crossover of two tournament winners, mutated.
    CrossoverMutant,
    /// A draw of a learner without parents (random search, CMA-ES, Bayesian optimisation).
    Sampled,
    /// Made by a learner's own operators from earlier candidates that are not all in the
    /// previous batch (NSGA-II's offspring of its parent population).
    Bred,
}

impl Making {
    pub fn name(self) -> &'static str {
        match self {
            Making::Initial => "initial",
            Making::Elite => "elite",
            Making::Clone => "clone",
            Making::Mutant => "mutant",
            Making::Crossover => "crossover",
            Making::CrossoverMutant => "crossover_mutant",
            Making::Sampled => "sampled",
            Making::Bred => "bred",
        }
    }
}

/// An individual's descent: how it was made, from which individuals of the previous batch
/// (the fitter parent first), that parent's fitness, and what its mutation changed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Origin {
    pub making: Making,
    pub parents: [Option<u32>; 2],
    /// The first parent's fitness (−∞ if its evaluation was invalid; NaN without a parent).
    pub parent_fitness: f64,
    /// What the mutation changed, for `Mutant` and `CrossoverMutant`; None for the others, and
    /// for mutants bred before it was recorded (a run resumed from a version-2 checkpoint).
    pub mutation: Option<Mutation>,
}

impl Origin {
    pub const INITIAL: Origin = Origin { making: Making::Initial, parents: [None, None], parent_fitness: f64::NAN, mutation: None };
    pub const SAMPLED: Origin = Origin { making: Making::Sampled, parents: [None, None], parent_fitness: f64::NAN, mutation: None };
}

/// What a learner searches over, for one individual.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Genotype {
    /// A CPPN's genome (HyperNEAT).
    Cppn(Genome),
    /// A point of the direct encoding, in its parameter order ([`direct::Encoding::names`]).
    Direct(Vec<f64>),
}

/// One controller a learner asks to have evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    pub genotype: Genotype,
    /// The CPG parameters the genotype stands for on this body.
    pub controller: CpgParams,
    pub origin: Origin,
}

/// What a learner reports after being told a batch's results.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Told {
    /// The species the batch was sorted into (HyperNEAT); 0 for learners without species.
    pub species: usize,
}

/// A learner, asked for batches and told their results.
pub trait Learner: Send {
    /// The next batch, of at most `limit` candidates (what is left of the run's budget; a
    /// learner whose batch is a whole generation gives the whole generation).
    fn ask(&mut self, limit: usize) -> Vec<Candidate>;
    /// The results of the batch last asked for, in its order.
    fn tell(&mut self, results: &[EvaluationResult]) -> anyhow::Result<Told>;
    /// Everything needed to continue exactly, for the checkpoint.
    fn state(&self) -> LearnerState;
    /// What the learner has to say about its last batch (e.g. a fallback it took), for the run
    /// loop to log: learners do no IO.
    fn take_warnings(&mut self) -> Vec<String> {
        Vec::new()
    }
}

/// A learner's whole state between batches: what the checkpoint stores. One per run, moved
/// once per batch, so the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LearnerState {
    HyperNeat(Population),
    Random(direct::random::RandomState),
    Cmaes(direct::cmaes::CmaState),
    Nsga2(direct::nsga2::Nsga2State),
    Bo(direct::bo::BoState),
}

impl LearnerState {
    fn name(&self) -> LearnerName {
        match self {
            LearnerState::HyperNeat(_) => LearnerName::Hyperneat,
            LearnerState::Random(_) => LearnerName::Random,
            LearnerState::Cmaes(_) => LearnerName::Cmaes,
            LearnerState::Nsga2(_) => LearnerName::Nsga2,
            LearnerState::Bo(_) => LearnerName::Bo,
        }
    }
}

/// Orders individuals by fitness; of equals, the earlier (lower index) counts as fitter.
pub fn by_fitness(fitness: &[f64], a: usize, b: usize) -> std::cmp::Ordering {
    fitness[a].total_cmp(&fitness[b]).then(b.cmp(&a))
}

/// A Gaussian draw (Box-Muller on the seeded generator, with pinned transcendentals, so that
/// a learner's draws are the same on every machine).
pub fn gaussian(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random();
    sigma * libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * std::f64::consts::PI * u2)
}

/// The learner `config` names, for `body`, from `seed`.
pub fn start(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> Box<dyn Learner> {
    match config.learner {
        LearnerName::Hyperneat => Box::new(hyperneat::HyperNeat::new(config, body, layout, seed)),
        LearnerName::Random => Box::new(direct::random::RandomSearch::new(config, body, layout, seed)),
        LearnerName::Cmaes => Box::new(direct::cmaes::Cmaes::new(config, body, layout, seed)),
        LearnerName::Nsga2 => Box::new(direct::nsga2::Nsga2::new(config, body, layout, seed)),
        LearnerName::Bo => Box::new(direct::bo::Bo::new(config, body, layout, seed)),
    }
}

/// The learner of a stored state; refused if the state is of another learner than `config`
/// names.
pub fn restore(state: LearnerState, config: &ExperimentConfig, body: &Body, layout: &Layout) -> anyhow::Result<Box<dyn Learner>> {
    anyhow::ensure!(
        state.name() == config.learner,
        "the checkpoint holds the state of learner `{}`, but the config names `{}`",
        state.name().name(),
        config.learner.name()
    );
    Ok(match state {
        LearnerState::HyperNeat(population) => Box::new(hyperneat::HyperNeat::restore(population, config, body, layout)),
        LearnerState::Random(state) => Box::new(direct::random::RandomSearch::restore(state, config, body, layout)),
        LearnerState::Cmaes(state) => Box::new(direct::cmaes::Cmaes::restore(state, config, body, layout)),
        LearnerState::Nsga2(state) => Box::new(direct::nsga2::Nsga2::restore(state, config, body, layout)),
        LearnerState::Bo(state) => Box::new(direct::bo::Bo::restore(state, config, body, layout)),
    })
}
