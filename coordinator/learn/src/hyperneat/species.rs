//! Speciation: genomes within a compatibility threshold of a species' representative join it.
//! The threshold adapts each generation towards a target number of species, which suits a
//! population as small as the paper's 20.

use super::genome::Genome;
use crate::config::SpeciesConfig;
use serde::{Deserialize, Serialize};

/// One species: its id, representative and the indices of this generation's members.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Species {
    pub id: u32,
    pub representative: Genome,
    pub members: Vec<usize>,
}

/// The species of a population and the current threshold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Speciation {
    pub threshold: f64,
    pub species: Vec<Species>,
    next_id: u32,
}

impl Speciation {
    pub fn new(config: &SpeciesConfig) -> Self {
        Speciation { threshold: config.initial_threshold, species: Vec::new(), next_id: 0 }
    }

    /// Sorts `genomes` into species: each joins the first existing species (in id order) whose
    /// representative is within the threshold, or founds a new one. Empty species die. Then the
    /// threshold moves one step towards the target species count.
    pub fn speciate(&mut self, genomes: &[Genome], config: &SpeciesConfig) {
        for s in &mut self.species {
            s.members.clear();
        }
        for (i, g) in genomes.iter().enumerate() {
            match self
                .species
                .iter_mut()
                .find(|s| s.representative.distance(g, config) < self.threshold)
            {
                Some(s) => s.members.push(i),
                None => {
                    self.species.push(Species {
                        id: self.next_id,
                        representative: g.clone(),
                        members: vec![i],
                    });
                    self.next_id += 1;
                }
            }
        }
        self.species.retain(|s| !s.members.is_empty());
        let n = self.species.len();
        if n < config.target_species {
            self.threshold = (self.threshold - config.threshold_step).max(config.min_threshold);
        } else if n > config.target_species {
            self.threshold += config.threshold_step;
        }
    }

    /// Makes each species' best member (by `fitness`) its representative for the next generation.
    pub fn choose_representatives(&mut self, genomes: &[Genome], fitness: &[f64]) {
        for s in &mut self.species {
            let best = *s
                .members
                .iter()
                .max_by(|&&a, &&b| crate::by_fitness(fitness, a, b))
                .expect("non-empty");
            s.representative = genomes[best].clone();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MutationConfig;
    use rand::SeedableRng;

    #[test]
    fn the_threshold_adapts_towards_the_target_species_count() {
        // A structurally diverse population: genome k has undergone k mutations.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        // The paper learner's weight mutation (σ 0.8, redraws), so weights differ too.
        let m = MutationConfig {
            add_node_probability: 0.5,
            add_connection_probability: 0.5,
            weight_sigma: 0.8,
            weight_replace_probability: 0.1,
            ..Default::default()
        };
        let c = Default::default();
        let mut innovations = crate::hyperneat::innovation::Innovations::new(
            crate::hyperneat::genome::INITIAL_CONNECTIONS,
            crate::hyperneat::genome::FIRST_HIDDEN,
        );
        let genomes: Vec<Genome> = (0..20)
            .map(|k| {
                let mut g = Genome::initial(&mut rng, &m);
                for _ in 0..k {
                    g.mutate(&mut rng, &mut innovations, &m, &c);
                }
                g
            })
            .collect();
        let config = SpeciesConfig {
            target_species: 4,
            initial_threshold: 3.0,
            threshold_step: 0.1,
            min_threshold: 0.1,
            ..Default::default()
        };
        let mut s = Speciation::new(&config);
        s.speciate(&genomes, &config);
        assert!(s.species.len() < 4, "a wide threshold makes few species");
        let mut counts = Vec::new();
        for _ in 0..400 {
            s.speciate(&genomes, &config);
            counts.push(s.species.len());
        }
        // The threshold falls until the count reaches the target, then hovers around it.
        let tail = &counts[300..];
        assert!(tail.iter().all(|&n| (2..=7).contains(&n)), "{tail:?}");
        let mean = tail.iter().sum::<usize>() as f64 / tail.len() as f64;
        assert!((mean - 4.0).abs() < 1.5, "mean species {mean}");
        // Every genome is in exactly one species.
        let mut all: Vec<usize> = s.species.iter().flat_map(|sp| sp.members.clone()).collect();
        all.sort();
        assert_eq!(all, (0..20).collect::<Vec<_>>());
    }
}
