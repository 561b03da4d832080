//! The outer loop's state, without IO: every body made so far, the surviving population,
//! and the newborns of the generation being learned. Survivor selection ([`Selection`]),
//! which survivors learn again, and tournament parent selection, all from one seeded
//! generator.

use super::infancy::{Infancy, Learned, Reads, summary};
use super::operators::{CannotVary, Variation};
use super::selection::{Contender, survivors};
use super::tree::{LayoutKey, Node};
use protocol::Geometry;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

#[cfg(test)]
mod tests;

use super::settings::EvolutionSettings;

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
    /// What selection reads of its infancies ([`summary`]): the aggregate fitness, the means
    /// of the rest; None until its first infancy ends.
    pub learned: Option<Learned>,
    /// Every infancy it learned, in the order learned.
    pub infancies: Vec<Infancy>,
    /// What it learned in each cheap rung it reached (issue 43), the first rung first; a
    /// body that did not finish the last has no `learned` and no infancies.
    pub rungs: Vec<Learned>,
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
    pub fn new(
        settings: &EvolutionSettings,
        geometry: &Geometry,
        seed: u64,
    ) -> Result<BodyEvolution, CannotVary> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let count = settings.newborns(0);
        let mut bodies = Vec::with_capacity(count);
        let mut living = std::collections::HashSet::new();
        for id in 0..count as u32 {
            let mut tree = settings.operators.random(geometry, &mut rng)?;
            for _ in 1..settings.operators.attempts {
                if !settings.distinct || living.insert(key_of(&tree, settings, geometry)) {
                    break;
                }
                tree = settings.operators.random(geometry, &mut rng)?;
            }
            bodies.push(BodyRecord {
                id,
                generation: 0,
                parents: [None, None],
                variation: Variation::Random,
                tree,
                learned: None,
                infancies: Vec::new(),
                rungs: Vec::new(),
            });
        }
        let newborns = (0..count as u32).collect();
        Ok(BodyEvolution { generation: 0, bodies, population: Vec::new(), newborns, rng })
    }

    /// The state from its parts (an older checkpoint's, [`super::legacy`]).
    pub(super) fn from_parts(
        generation: u32,
        bodies: Vec<BodyRecord>,
        population: Vec<u32>,
        newborns: Vec<u32>,
        rng: ChaCha8Rng,
    ) -> BodyEvolution {
        BodyEvolution { generation, bodies, population, newborns, rng }
    }

    pub fn body(&self, id: u32) -> &BodyRecord {
        &self.bodies[id as usize]
    }

    /// Records an infancy of body `id` in this generation, and what selection now reads.
    pub fn learned(
        &mut self,
        id: u32,
        index: u32,
        scratch: bool,
        learned: Learned,
        settings: &EvolutionSettings,
    ) {
        let generation = self.generation;
        let body = &mut self.bodies[id as usize];
        body.infancies.push(Infancy { index, scratch, generation, learned });
        body.learned = summary(
            &body.infancies,
            settings.selection_reads,
            settings.aggregate,
            settings.quantile,
        );
    }

    /// Records what body `id` learned in cheap rung `rung` (the rungs in order).
    pub fn rung_learned(&mut self, id: u32, rung: usize, learned: Learned) {
        let body = &mut self.bodies[id as usize];
        assert_eq!(body.rungs.len(), rung, "body {id} learns its rungs in order");
        body.rungs.push(learned);
    }

    /// The newborns that learn rung `rung` this generation, rung `settings.rungs.len()` being
    /// the full infancy: every newborn learns the first; each later rung's are the fittest
    /// of the rung before by its fitness, as many as `settings.cohorts` says (fewer if fewer
    /// have a fitness), the older (lower id) first among equals. Each rung before `rung`
    /// must have been learned.
    pub fn cohort(&self, rung: usize, settings: &EvolutionSettings) -> Vec<u32> {
        let sizes = settings.cohorts(if self.generation == 0 {
            settings.bodies
        } else {
            settings.offspring
        });
        let mut cohort = self.newborns.clone();
        for (k, &size) in sizes.iter().enumerate().take(rung + 1).skip(1) {
            let fitness = |id: u32| self.body(id).rungs[k - 1].fitness;
            let mut ranked: Vec<(u32, f64)> =
                cohort.iter().filter_map(|&id| fitness(id).map(|f| (id, f))).collect();
            ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            cohort = ranked.into_iter().take(size).map(|(id, _)| id).collect();
            cohort.sort_unstable();
        }
        cohort
    }

    /// The newborns that learn the full infancy this generation: all of them without rungs.
    pub fn finalists(&self, settings: &EvolutionSettings) -> Vec<u32> {
        if settings.screened() {
            self.cohort(settings.rungs.len(), settings)
        } else {
            self.newborns.clone()
        }
    }

    /// Whether every newborn that learns the full infancy has learned.
    pub fn all_learned(&self, settings: &EvolutionSettings) -> bool {
        self.finalists(settings).iter().all(|&id| self.body(id).learned.is_some())
    }

    /// The infancies body `id` learns this generation, as (index, from scratch): a newborn's
    /// `infancies` (and, Lamarckian with `scratch_infancy`, one from scratch), a survivor
    /// chosen by [`BodyEvolution::remeasured`] one of the kind selection reads.
    pub fn planned(
        &self,
        id: u32,
        settings: &EvolutionSettings,
        lamarckian: bool,
    ) -> Vec<(u32, bool)> {
        let next = self.body(id).infancies.len() as u32;
        if self.newborns.contains(&id) {
            let mut plan: Vec<(u32, bool)> =
                (0..settings.infancies as u32).map(|i| (i, false)).collect();
            if lamarckian && settings.scratch_infancy {
                plan.push((settings.infancies as u32, true));
            }
            plan
        } else {
            vec![(next, settings.selection_reads == Reads::Scratch)]
        }
    }

    /// The survivors that learn again this generation: those of which selection reads fewer
    /// than `remeasure_cap` infancies, the fittest `remeasure_best` of them (all if 0).
    pub fn remeasured(&self, settings: &EvolutionSettings) -> Vec<u32> {
        if settings.remeasure_cap == 0 {
            return Vec::new();
        }
        let reads = |id: u32| {
            self.body(id).infancies.iter().filter(|i| settings.selection_reads.reads(i)).count()
        };
        let under: Vec<u32> = self
            .population
            .iter()
            .copied()
            .filter(|&id| reads(id) < settings.remeasure_cap)
            .collect();
        let best = if settings.remeasure_best == 0 { under.len() } else { settings.remeasure_best };
        under.into_iter().take(best).collect()
    }

    /// The infancy runs of this generation: the newborns that learn the full infancy and the
    /// re-measured survivors (with rungs, once the cheap rungs are learned).
    pub fn infancy_runs(&self, settings: &EvolutionSettings, lamarckian: bool) -> usize {
        self.finalists(settings)
            .iter()
            .chain(&self.remeasured(settings))
            .map(|&id| self.planned(id, settings, lamarckian).len())
            .sum()
    }

    /// The survivors of the population and the newborns ([`Selection`]), fittest first, the
    /// older (lower id) first among equals; bodies without fitness never survive.
    pub fn select(&mut self, settings: &EvolutionSettings) {
        let pool: Vec<Contender> = self
            .population
            .iter()
            .chain(&self.newborns)
            .map(|&id| Contender {
                id,
                fitness: self.body(id).score(),
                age: self.generation - self.body(id).generation,
            })
            .filter(|c| c.fitness > f64::NEG_INFINITY)
            .collect();
        self.population = survivors(settings.selection, pool, settings.bodies);
    }

    /// The fittest of `tournament` draws from the population.
    fn tournament(&mut self, size: usize) -> u32 {
        let draws: Vec<u32> = (0..size)
            .map(|_| self.population[self.rng.random_range(0..self.population.len())])
            .collect();
        *draws
            .iter()
            .max_by(|&&a, &&b| {
                self.body(a).score().total_cmp(&self.body(b).score()).then(b.cmp(&a))
            })
            .expect("a tournament of at least one")
    }

    /// The next generation's `settings.offspring` newborns, bred from the population; an
    /// error if the population is empty (no body has learned a fitness) or the operators fail.
    pub fn breed(
        &mut self,
        settings: &EvolutionSettings,
        geometry: &Geometry,
    ) -> Result<(), String> {
        if self.population.is_empty() {
            return Err(format!(
                "no body of generation {} or before has a fitness: every evaluation was invalid, so there is nothing to breed from",
                self.generation
            ));
        }
        self.generation += 1;
        let count = settings.newborns(self.generation);
        let mut newborns = Vec::with_capacity(count);
        let mut living: std::collections::HashSet<LayoutKey> = if settings.distinct {
            self.population.iter().map(|&id| self.key(id, settings, geometry)).collect()
        } else {
            Default::default()
        };
        for _ in 0..count {
            let mut tries = 0;
            let (tree, parents, variation) = loop {
                let child = self.child(settings, geometry)?;
                tries += 1;
                if !settings.distinct {
                    break child;
                }
                let key = key_of(&child.0, settings, geometry);
                // Past its tries a duplicate is admitted rather than the evolution stopped.
                if living.insert(key) || tries >= settings.operators.attempts {
                    break child;
                }
            };
            let id = self.bodies.len() as u32;
            self.bodies.push(BodyRecord {
                id,
                generation: self.generation,
                parents,
                variation,
                tree,
                learned: None,
                infancies: Vec::new(),
                rungs: Vec::new(),
            });
            newborns.push(id);
        }
        self.newborns = newborns;
        Ok(())
    }

    fn key(&self, id: u32, settings: &EvolutionSettings, geometry: &Geometry) -> LayoutKey {
        key_of(&self.body(id).tree, settings, geometry)
    }

    /// The distinct layouts among the population.
    pub fn distinct_layouts(&self, settings: &EvolutionSettings, geometry: &Geometry) -> usize {
        self.distinct_among(&self.population, settings, geometry)
    }

    /// The distinct layouts among the bodies `ids`.
    pub fn distinct_among(
        &self,
        ids: &[u32],
        settings: &EvolutionSettings,
        geometry: &Geometry,
    ) -> usize {
        ids.iter()
            .map(|&id| self.key(id, settings, geometry))
            .collect::<std::collections::HashSet<_>>()
            .len()
    }

    /// One child: a tournament's parent mutated, or two parents crossed.
    fn child(
        &mut self,
        settings: &EvolutionSettings,
        geometry: &Geometry,
    ) -> Result<(Node, [Option<u32>; 2], Variation), String> {
        let first = self.tournament(settings.tournament);
        let (tree, parents, variation) = if self.rng.random_bool(settings.crossover_rate) {
            let second = self.tournament(settings.tournament);
            let (a, b) = if self.body(second).score() > self.body(first).score() {
                (second, first)
            } else {
                (first, second)
            };
            let (ta, tb) = (self.body(a).tree.clone(), self.body(b).tree.clone());
            let tree = settings
                .operators
                .crossover(&ta, &tb, geometry, &mut self.rng)
                .map_err(|e| e.to_string())?;
            (tree, [Some(a), Some(b)], Variation::Crossover)
        } else {
            let parent = self.body(first).tree.clone();
            let (tree, variation) = settings
                .operators
                .mutate(&parent, geometry, &mut self.rng)
                .map_err(|e| e.to_string())?;
            (tree, [Some(first), None], variation)
        };
        Ok((tree, parents, variation))
    }
}

/// The layout key of a tree the operators made (so it lays out).
fn key_of(tree: &Node, settings: &EvolutionSettings, geometry: &Geometry) -> LayoutKey {
    let layout = tree
        .check(&settings.operators.limits, geometry)
        .expect("the operators make only bodies that pass the check");
    LayoutKey::of(tree, &layout)
}
