//! The outer loop's state, without IO: every body made so far, the surviving population,
//! and the newborns of the generation being learned. (μ + λ) survivor selection and
//! tournament parent selection, all from one seeded generator.

use super::operators::{BodyOperators, CannotVary, Variation};
use super::tree::Node;
use protocol::Geometry;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How bodies evolve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvolutionSettings {
    /// μ: the population that survives each generation (and the number of random bodies of
    /// generation 0).
    pub bodies: usize,
    /// λ: the newborns of each generation after the first.
    pub offspring: usize,
    /// Generations, generation 0 (the random bodies) included.
    pub body_generations: u32,
    /// Parents are the fittest of this many bodies of the population, drawn with replacement.
    pub tournament: usize,
    /// The chance that a newborn is the crossover of two parents rather than a mutant of one.
    pub crossover_rate: f64,
    pub operators: BodyOperators,
}

impl Default for EvolutionSettings {
    fn default() -> Self {
        EvolutionSettings { bodies: 20, offspring: 10, body_generations: 15, tournament: 4, crossover_rate: 0.5, operators: BodyOperators::default() }
    }
}

impl EvolutionSettings {
    pub fn validate(&self) -> Result<(), String> {
        if self.bodies < 1 || self.offspring < 1 || self.body_generations < 1 || self.tournament < 1 {
            return Err(format!(
                "bodies ({}), offspring ({}), body_generations ({}) and tournament ({}) must each be at least 1",
                self.bodies, self.offspring, self.body_generations, self.tournament
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_rate) {
            return Err(format!("crossover_rate {} must be in [0, 1]", self.crossover_rate));
        }
        self.operators.validate().map_err(|e| format!("operators: {e}"))
    }
}

/// What a body learned in its infancy (the mean over its targets).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Learned {
    /// The best Eq. 5 fitness learned; None if a target had no valid evaluation.
    pub fitness: Option<f64>,
    /// δ and distProjection of the best.
    pub delta_deg: f64,
    pub dist_projection: f64,
    /// The best at the end of infancy less the best of its first batch.
    pub gain: f64,
    pub evaluations: usize,
}

/// One body ever made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyRecord {
    pub id: u32,
    /// The generation it was born in.
    pub generation: u32,
    /// Its parents' ids, the fitter first.
    pub parents: [Option<u32>; 2],
    pub variation: Variation,
    pub tree: Node,
    /// None until its infancy ends.
    pub learned: Option<Learned>,
}

impl BodyRecord {
    /// Its learned fitness, −∞ if it has none (so it is never selected over one that has).
    pub fn score(&self) -> f64 {
        self.learned.and_then(|l| l.fitness).unwrap_or(f64::NEG_INFINITY)
    }
}

/// The body evolution between two steps: what a checkpoint holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyEvolution {
    /// The generation of `newborns`.
    pub generation: u32,
    /// Every body made, by id.
    pub bodies: Vec<BodyRecord>,
    /// The ids of the survivors of the last generation learned, fittest first.
    pub population: Vec<u32>,
    /// The ids of this generation's bodies, to learn.
    pub newborns: Vec<u32>,
    rng: ChaCha8Rng,
}

impl BodyEvolution {
    /// Generation 0: `settings.bodies` random bodies.
    pub fn new(settings: &EvolutionSettings, geometry: &Geometry, seed: u64) -> Result<BodyEvolution, CannotVary> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut bodies = Vec::with_capacity(settings.bodies);
        for id in 0..settings.bodies as u32 {
            let tree = settings.operators.random(geometry, &mut rng)?;
            bodies.push(BodyRecord { id, generation: 0, parents: [None, None], variation: Variation::Random, tree, learned: None });
        }
        let newborns = (0..settings.bodies as u32).collect();
        Ok(BodyEvolution { generation: 0, bodies, population: Vec::new(), newborns, rng })
    }

    pub fn body(&self, id: u32) -> &BodyRecord {
        &self.bodies[id as usize]
    }

    /// Records what body `id` learned.
    pub fn learned(&mut self, id: u32, learned: Learned) {
        self.bodies[id as usize].learned = Some(learned);
    }

    /// Whether every newborn has learned.
    pub fn all_learned(&self) -> bool {
        self.newborns.iter().all(|&id| self.body(id).learned.is_some())
    }

    /// (μ + λ): the fittest `settings.bodies` of the population and the newborns, the older
    /// (lower id) first among equals; bodies without fitness never survive.
    pub fn select(&mut self, settings: &EvolutionSettings) {
        let mut pool: Vec<u32> = self.population.iter().chain(&self.newborns).copied().filter(|&id| self.body(id).score() > f64::NEG_INFINITY).collect();
        pool.sort_by(|&a, &b| self.body(b).score().total_cmp(&self.body(a).score()).then(a.cmp(&b)));
        pool.truncate(settings.bodies);
        self.population = pool;
    }

    /// The fittest of `tournament` draws from the population.
    fn tournament(&mut self, size: usize) -> u32 {
        let draws: Vec<u32> = (0..size).map(|_| self.population[self.rng.random_range(0..self.population.len())]).collect();
        *draws.iter().max_by(|&&a, &&b| self.body(a).score().total_cmp(&self.body(b).score()).then(b.cmp(&a))).expect("a tournament of at least one")
    }

    /// The next generation's `settings.offspring` newborns, bred from the population; an
    /// error if the population is empty (no body has learned a fitness) or the operators fail.
    pub fn breed(&mut self, settings: &EvolutionSettings, geometry: &Geometry) -> Result<(), String> {
        if self.population.is_empty() {
            return Err(format!("no body of generation {} or before has a fitness: every evaluation was invalid, so there is nothing to breed from", self.generation));
        }
        self.generation += 1;
        let mut newborns = Vec::with_capacity(settings.offspring);
        for _ in 0..settings.offspring {
            let first = self.tournament(settings.tournament);
            let (tree, parents, variation) = if self.rng.random_bool(settings.crossover_rate) {
                let second = self.tournament(settings.tournament);
                let (a, b) = if self.body(second).score() > self.body(first).score() { (second, first) } else { (first, second) };
                let (ta, tb) = (self.body(a).tree.clone(), self.body(b).tree.clone());
                let tree = settings.operators.crossover(&ta, &tb, geometry, &mut self.rng).map_err(|e| e.to_string())?;
                (tree, [Some(a), Some(b)], Variation::Crossover)
            } else {
                let parent = self.body(first).tree.clone();
                let (tree, variation) = settings.operators.mutate(&parent, geometry, &mut self.rng).map_err(|e| e.to_string())?;
                (tree, [Some(first), None], variation)
            };
            let id = self.bodies.len() as u32;
            self.bodies.push(BodyRecord { id, generation: self.generation, parents, variation, tree, learned: None });
            newborns.push(id);
        }
        self.newborns = newborns;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn learned(fitness: Option<f64>) -> Learned {
        Learned { fitness, delta_deg: 0.0, dist_projection: 0.0, gain: 0.0, evaluations: 1 }
    }

    #[test]
    fn the_fittest_survive_and_bodies_without_fitness_never() {
        let settings = EvolutionSettings { bodies: 3, offspring: 2, ..Default::default() };
        let geometry = Geometry::default();
        let mut e = BodyEvolution::new(&settings, &geometry, 5).unwrap();
        for (id, f) in [(0, Some(1.0)), (1, None), (2, Some(0.5))] {
            e.learned(id, learned(f));
        }
        assert!(e.all_learned());
        e.select(&settings);
        assert_eq!(e.population, vec![0, 2], "the body with no fitness is left out");
        e.breed(&settings, &geometry).unwrap();
        assert_eq!((e.generation, e.newborns.clone()), (1, vec![3, 4]));
        assert!(e.newborns.iter().all(|&id| e.body(id).parents[0].is_some_and(|p| p == 0 || p == 2)));
        e.learned(3, learned(Some(2.0)));
        e.learned(4, learned(Some(0.5)));
        e.select(&settings);
        assert_eq!(e.population, vec![3, 0, 2], "of equals (2 and 4 at 0.5), the older");
    }

    #[test]
    fn a_population_with_no_fitness_cannot_breed() {
        let settings = EvolutionSettings { bodies: 2, ..Default::default() };
        let mut e = BodyEvolution::new(&settings, &Geometry::default(), 5).unwrap();
        e.learned(0, learned(None));
        e.learned(1, learned(None));
        e.select(&settings);
        assert!(e.breed(&settings, &Geometry::default()).unwrap_err().contains("every evaluation was invalid"));
    }
}
