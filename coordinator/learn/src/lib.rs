//! The seam every learner sits behind (ask/tell): a learner proposes a batch of candidate
//! controllers for one body, is told their results with their candidates' ids, and is checkpointed as a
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

pub mod body;
pub mod config;
pub mod direct;
pub mod fitness;
pub mod hyperneat;
mod learners;
pub mod legacy;

pub use learners::{LearnerName, LearnerState, restore, start};

use crate::hyperneat::genome::Genome;
use protocol::{CpgParams, EvaluationResult};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// An individual's descent, in its learner's words: how it was made, from which individuals of
/// the previous batch (the fitter parent first), that parent's fitness, and what its mutation
/// changed. The run loop writes it to `evaluations.csv` as it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Origin {
    /// How the learner made it, one word of its own (HyperNEAT's `elite`, `mutant` …; the
    /// direct learners' `sampled`, NSGA-II's `bred`).
    pub making: &'static str,
    pub parents: [Option<u32>; 2],
    /// The first parent's fitness (−∞ if its evaluation was invalid; NaN without a parent).
    pub parent_fitness: f64,
    /// Whether it is a parent carried over unchanged (an elite) rather than a child: it is left
    /// out of the generation's mean child-minus-parent gain.
    pub carried: bool,
    /// What a mutation changed, in the learner's words; None if it was not mutated.
    pub mutation: Option<String>,
}

impl Origin {
    /// A draw of a learner without parents (random search, CMA-ES, Bayesian optimisation).
    pub const SAMPLED: Origin = Origin::without_parents("sampled");
    /// A controller inherited from a parent body (Lamarckian), evaluated first.
    pub const INHERITED: Origin = Origin::without_parents("inherited");

    /// Made by the learner as `making`, from no individual of the previous batch.
    pub const fn without_parents(making: &'static str) -> Origin {
        Origin {
            making,
            parents: [None, None],
            parent_fitness: f64::NAN,
            carried: false,
            mutation: None,
        }
    }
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

/// The id of a candidate: its place in the batch it was asked in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CandidateId(pub u32);

/// A result told to a learner, with the id of the candidate it belongs to.
#[derive(Clone, Copy, Debug)]
pub struct Evaluated<'a> {
    pub id: CandidateId,
    pub result: &'a EvaluationResult,
}

impl<'a> Evaluated<'a> {
    /// The results of a whole batch, in its order.
    pub fn all(results: &'a [EvaluationResult]) -> Vec<Evaluated<'a>> {
        results
            .iter()
            .enumerate()
            .map(|(i, result)| Evaluated { id: CandidateId(i as u32), result })
            .collect()
    }
}

/// The results of a batch of `asked` candidates in the batch's order, whatever order they were
/// told in; refused unless each candidate has exactly one (`who` names the learner).
pub fn in_batch_order<'a>(
    told: &[Evaluated<'a>],
    asked: usize,
    who: &str,
) -> anyhow::Result<Vec<&'a EvaluationResult>> {
    anyhow::ensure!(
        told.len() == asked,
        "{who} was told {} results for a batch of {asked}",
        told.len()
    );
    let mut ordered: Vec<Option<&EvaluationResult>> = vec![None; asked];
    for e in told {
        let slot = ordered.get_mut(e.id.0 as usize).ok_or_else(|| {
            anyhow::anyhow!(
                "{who} was told a result for candidate {}, of a batch of {asked}",
                e.id.0
            )
        })?;
        anyhow::ensure!(slot.is_none(), "{who} was told two results for candidate {}", e.id.0);
        *slot = Some(e.result);
    }
    Ok(ordered.into_iter().flatten().collect())
}

/// Groups a learner sorts its candidates into, in its own word: HyperNEAT's species,
/// NSGA-II's fronts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Groups {
    pub name: &'static str,
    pub count: usize,
}

/// What a learner reports of itself after being told a batch's results.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Told {
    /// Its groups after this batch, if it has any (`generations.csv`'s `species` column, named
    /// for the paper's learner, holds their count; 0 without groups).
    pub groups: Option<Groups>,
}

/// A learner, asked for batches and told their results.
pub trait Learner: Send {
    /// The next batch, of at most `limit` candidates (what is left of the run's budget; a
    /// learner whose batch is a whole generation gives the whole generation).
    fn ask(&mut self, limit: usize) -> Vec<Candidate>;
    /// The results of the batch last asked for, each with its candidate's id, in any order.
    fn tell(&mut self, results: &[Evaluated<'_>]) -> anyhow::Result<Told>;
    /// Everything needed to continue exactly, for the checkpoint.
    fn state(&self) -> LearnerState;
    /// What the learner has to say about its last batch (e.g. a fallback it took), for the run
    /// loop to log: learners do no IO.
    fn take_warnings(&mut self) -> Vec<String> {
        Vec::new()
    }
    /// What a newborn body inherited from its parent's learner, taken before the first `ask`;
    /// refused by a learner that cannot start from it (every learner takes an empty one).
    fn inherit(&mut self, inherited: &Inherited) -> anyhow::Result<()> {
        anyhow::ensure!(inherited.is_empty(), "this learner cannot start from an inheritance");
        Ok(())
    }
    /// Why the learner has nothing more to ask, if it has stopped (it has converged, or has
    /// no candidate left): the run then ends before its budget. None while it goes on.
    fn stopped(&self) -> Option<String> {
        None
    }
}

/// What a newborn body's learner starts from, inherited from its parent's (Lamarckian
/// inheritance, [`body::inheritance`]): for the direct encoding's learners, controllers to
/// evaluate first, mapped onto the child's body; for HyperNEAT, CPPNs for its first generation.
/// Opaque outside this crate: a run stores it in its config (the keys `inherited` and
/// `inherited_cppns`, absent when empty) and hands it to its learner ([`Learner::inherit`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inherited {
    #[serde(default, rename = "inherited", skip_serializing_if = "Vec::is_empty")]
    controllers: Vec<CpgParams>,
    #[serde(default, rename = "inherited_cppns", skip_serializing_if = "Vec::is_empty")]
    cppns: Vec<Genome>,
}

impl Inherited {
    /// Nothing inherited: every run but a Lamarckian newborn's.
    pub fn is_empty(&self) -> bool {
        self.controllers.is_empty() && self.cppns.is_empty()
    }

    /// The controllers a direct learner evaluates first; refused if there are CPPNs (`who`
    /// names the learner).
    fn controllers(&self, who: &str) -> anyhow::Result<&[CpgParams]> {
        anyhow::ensure!(self.cppns.is_empty(), "{who} cannot start from inherited CPPNs");
        Ok(&self.controllers)
    }

    /// The CPPNs HyperNEAT starts from; refused if there are controllers.
    fn cppns(&self) -> anyhow::Result<&[Genome]> {
        anyhow::ensure!(
            self.controllers.is_empty(),
            "HyperNEAT cannot start from inherited controllers"
        );
        Ok(&self.cppns)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ExperimentConfig;
    use protocol::{Fitness, Layout, Validity};

    fn result(fitness: f64) -> EvaluationResult {
        let f = Fitness {
            fitness,
            delta: 0.1,
            dist_projection: fitness,
            penalty: 0.0,
            length_tra: 1.0,
        };
        EvaluationResult {
            trajectory: vec![],
            fitness: Some(f),
            validity: Validity::Valid,
            sim_seconds: 0.0,
        }
    }

    #[test]
    fn results_told_in_any_order_are_put_back_in_the_batchs() {
        let results: Vec<EvaluationResult> = (0..4).map(|i| result(i as f64)).collect();
        let mut told = Evaluated::all(&results);
        told.reverse();
        let ordered = in_batch_order(&told, 4, "test").unwrap();
        assert_eq!(ordered.iter().map(|r| r.score()).collect::<Vec<_>>(), vec![0.0, 1.0, 2.0, 3.0]);
        let twice = [told[0], told[0], told[1], told[2]];
        assert!(
            in_batch_order(&twice, 4, "test")
                .unwrap_err()
                .to_string()
                .contains("two results for candidate 3")
        );
        assert!(
            in_batch_order(&told[..3], 4, "test")
                .unwrap_err()
                .to_string()
                .contains("3 results for a batch of 4")
        );
        let stray = [Evaluated { id: CandidateId(9), result: &results[0] }];
        assert!(in_batch_order(&stray, 1, "test").unwrap_err().to_string().contains("candidate 9"));
    }

    /// Every learner ends in the same state whether a batch's results come in its order or
    /// reversed: `tell` goes by the ids, not the positions.
    #[test]
    fn every_learner_goes_by_the_ids_not_the_order() {
        let body = protocol::robot_file::builtin("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        for &name in LearnerName::ALL {
            let config = ExperimentConfig { learner: name, ..ExperimentConfig::default() };
            let (mut a, mut b) =
                (start(&config, &body, &layout, 3), start(&config, &body, &layout, 3));
            for _ in 0..2 {
                let batch = a.ask(10);
                // Debug, not ==: a parentless origin's parent fitness is NaN.
                assert_eq!(format!("{batch:?}"), format!("{:?}", b.ask(10)), "{}", name.name());
                let results: Vec<EvaluationResult> = batch
                    .iter()
                    .map(|c| {
                        result(c.controller.oscillators.iter().map(|o| o.w_xo).sum::<f64>().sin())
                    })
                    .collect();
                a.tell(&Evaluated::all(&results)).unwrap();
                let mut reversed = Evaluated::all(&results);
                reversed.reverse();
                b.tell(&reversed).unwrap();
                assert_eq!(a.state(), b.state(), "{}", name.name());
            }
        }
    }
}
