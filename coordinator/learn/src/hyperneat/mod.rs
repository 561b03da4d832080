//! HyperNEAT (paper §3.2-3.3) behind the ask/tell seam: a generation of CPPN genomes
//! ([`Population`]) queried on the body's [`Substrate`]; told the results, it speciates and
//! breeds the next generation.

pub mod activation;
pub mod config;
pub mod cppn;
pub mod descent;
pub mod genome;
pub mod innovation;
pub mod population;
pub mod species;
pub mod substrate;

use self::population::Population;
use self::substrate::Substrate;
use crate::config::ExperimentConfig;
use crate::{
    Candidate, Evaluated, Genotype, Groups, Inherited, Learner, LearnerState, Told, in_batch_order,
};
use protocol::{Body, Layout};

pub struct HyperNeat {
    population: Population,
    substrate: Substrate,
}

impl HyperNeat {
    pub fn new(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> HyperNeat {
        HyperNeat::restore(Population::new(config.clone(), seed), config, body, layout)
    }

    /// The learner of a stored population, which holds no config: it is the run's.
    pub fn restore(
        mut population: Population,
        config: &ExperimentConfig,
        body: &Body,
        layout: &Layout,
    ) -> HyperNeat {
        population.config = config.clone();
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
            .map(|((controller, genome), origin)| Candidate {
                genotype: Genotype::Cppn(genome.clone()),
                controller,
                origin: origin.origin(),
            })
            .collect()
    }

    fn tell(&mut self, told: &[Evaluated<'_>]) -> anyhow::Result<Told> {
        let results = in_batch_order(told, self.population.genomes.len(), "HyperNEAT")?;
        let fitness: Vec<f64> = results.iter().map(|r| r.score()).collect();
        let species = self.population.select_and_breed(&fitness);
        Ok(Told { groups: Some(Groups { name: "species", count: species }) })
    }

    fn state(&self) -> LearnerState {
        LearnerState::HyperNeat(self.population.clone())
    }

    fn inherit(&mut self, inherited: &Inherited) -> anyhow::Result<()> {
        self.population.inherit(inherited.cppns()?).map_err(anyhow::Error::msg)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checkpoint holds no config, so that a key added to the config later does not change
    /// its layout; restoring takes the run's config.
    #[test]
    fn the_state_holds_no_config_and_restoring_takes_the_runs() {
        let body = protocol::robot_file::builtin("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let config = ExperimentConfig::default();
        let mut other = config.clone();
        other.cmaes.initial_sigma = 0.7;
        other.diagnostics.mover_displacement_m = 0.3;
        let bytes = |c: &ExperimentConfig| {
            postcard::to_stdvec(&HyperNeat::new(c, &body, &layout, 4).state()).unwrap()
        };
        assert_eq!(bytes(&config), bytes(&other));
        let LearnerState::HyperNeat(population) = postcard::from_bytes(&bytes(&other)).unwrap()
        else {
            panic!("a population")
        };
        assert_eq!(HyperNeat::restore(population, &other, &body, &layout).population.config, other);
    }
}
