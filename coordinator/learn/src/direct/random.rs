//! Random search: every candidate a uniform draw from the direct encoding's box, independent
//! of every result. The baseline a learner must beat to have learned anything.

use super::Encoding;
use crate::config::ExperimentConfig;
use crate::{Candidate, Evaluated, Inherited, Learner, LearnerState, Origin, Told, in_batch_order};
use protocol::{Body, Layout};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// What random search keeps between batches: its generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RandomState {
    rng: ChaCha8Rng,
    /// The size of the batch last asked for, to check what it is told.
    asked: usize,
}

pub struct RandomSearch {
    state: RandomState,
    encoding: Encoding,
    batch: usize,
    /// Points to evaluate first (unit box), all in the first batch.
    first: Vec<Vec<f64>>,
}

impl RandomSearch {
    pub fn new(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> RandomSearch {
        RandomSearch::restore(
            RandomState { rng: ChaCha8Rng::seed_from_u64(seed), asked: 0 },
            config,
            body,
            layout,
        )
    }

    pub fn restore(
        state: RandomState,
        config: &ExperimentConfig,
        body: &Body,
        layout: &Layout,
    ) -> RandomSearch {
        RandomSearch {
            state,
            encoding: Encoding::new(body, layout, &config.direct),
            batch: config.evolution.population,
            first: Vec::new(),
        }
    }
}

impl Learner for RandomSearch {
    fn ask(&mut self, limit: usize) -> Vec<Candidate> {
        let n = self.batch.min(limit);
        self.state.asked = n;
        let first = std::mem::take(&mut self.first);
        let inherited = self.encoding.unit_candidates(&first, first.len(), &Origin::INHERITED);
        let drawn: Vec<Candidate> = (inherited.len()..n)
            .map(|_| {
                let point = self.encoding.sample(&mut self.state.rng);
                self.encoding.candidate(point, Origin::SAMPLED)
            })
            .collect();
        inherited.into_iter().chain(drawn).collect()
    }

    fn tell(&mut self, told: &[Evaluated<'_>]) -> anyhow::Result<Told> {
        in_batch_order(told, self.state.asked, "random search")?;
        Ok(Told::default())
    }

    fn state(&self) -> LearnerState {
        LearnerState::Random(self.state.clone())
    }

    fn inherit(&mut self, inherited: &Inherited) -> anyhow::Result<()> {
        self.first = self.encoding.first_points(
            inherited.controllers("random search")?,
            self.batch,
            "random search",
        )?;
        Ok(())
    }
}
