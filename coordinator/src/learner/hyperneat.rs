//! HyperNEAT (paper §3.2-3.3) behind the ask/tell seam: a generation of CPPN genomes
//! ([`Population`]) queried on the body's [`Substrate`]; told the results, it speciates and
//! breeds the next generation.

use super::{Candidate, Genotype, Learner, LearnerState, Told};
use crate::config::ExperimentConfig;
use crate::population::Population;
use crate::substrate::Substrate;
use protocol::{Body, EvaluationResult, Layout};

pub struct HyperNeat {
    population: Population,
    substrate: Substrate,
}

impl HyperNeat {
    pub fn new(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> HyperNeat {
        HyperNeat::restore(Population::new(config.clone(), seed), config, body, layout)
    }

    pub fn restore(population: Population, config: &ExperimentConfig, body: &Body, layout: &Layout) -> HyperNeat {
        HyperNeat { population, substrate: Substrate::new(body, layout, &config.substrate) }
    }
}

impl Learner for HyperNeat {
    /// The whole current generation, whatever `limit`: the budget is whole generations.
    fn ask(&mut self, _limit: usize) -> Vec<Candidate> {
        let p = &self.population;
        p.cpg_params(&self.substrate)
            .into_iter()
            .zip(&p.genomes)
            .zip(&p.origins)
            .map(|((controller, genome), origin)| Candidate { genotype: Genotype::Cppn(genome.clone()), controller, origin: *origin })
            .collect()
    }

    fn tell(&mut self, results: &[EvaluationResult]) -> anyhow::Result<Told> {
        let n = self.population.genomes.len();
        anyhow::ensure!(results.len() == n, "HyperNEAT was told {} results for a generation of {n}", results.len());
        let fitness: Vec<f64> = results.iter().map(EvaluationResult::score).collect();
        let species = self.population.select_and_breed(&fitness);
        Ok(Told { species })
    }

    fn state(&self) -> LearnerState {
        LearnerState::HyperNeat(self.population.clone())
    }
}
