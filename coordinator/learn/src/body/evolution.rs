//! The outer loop's state, without IO: every body made so far, the surviving population,
//! and the newborns of the generation being learned. Survivor selection ([`Selection`]),
//! which survivors learn again, and tournament parent selection, all from one seeded
//! generator.

use super::infancy::{Aggregate, Infancy, Learned, Reads, summary};
use super::operators::{BodyOperators, CannotVary, Variation};
use super::selection::{Contender, Selection, survivors};
use super::tree::{LayoutKey, Node};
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
    // Issue 34. Each default is what an evolution before it did, so an evolve.toml without
    // the key resumes as it began.
    /// Infancies each newborn learns at birth, with independent seeds.
    pub infancies: usize,
    /// How a body's infancies make the fitness selection reads: `mean` or `quantile`.
    pub aggregate: Aggregate,
    /// The quantile `aggregate = "quantile"` takes (0.25: the lower quartile).
    pub quantile: f64,
    /// Re-measurement: each generation a survivor learns once more with a fresh seed, until
    /// selection reads this many of its infancies (0: never).
    pub remeasure_cap: usize,
    /// Re-measure only the fittest this many survivors a generation (0: all under the cap).
    pub remeasure_best: usize,
    /// Lamarckian: each newborn also learns once from scratch, beside its inherited infancies.
    pub scratch_infancy: bool,
    /// Which infancies a Lamarckian body's fitness is read from: `inherited`, `scratch`, `all`.
    pub selection_reads: Reads,
    /// Survivor selection: `plus` ((μ + λ)) or `age_fitness` (Pareto over fitness and age).
    pub selection: Selection,
    /// A newborn whose layout equals a living body's (a survivor's or an earlier newborn's of
    /// its generation) is bred again, up to the operators' `attempts`.
    pub distinct: bool,
    /// The evolution spends at most this many evaluations: it ends after the last
    /// generation that fits (0: no bound but `body_generations`).
    pub max_evaluations: usize,
    // Issue 43. Absent from evolve.toml, each means off, and is not written when off, so an
    // evolution without them writes the files it wrote before.
    /// The cheap rungs of a screened infancy, learned before the full one: every newborn
    /// learns the first, the fittest `promote` of each rung's bodies the next (empty: off).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rungs: Vec<Rung>,
    /// The share of a rung's bodies that goes on to the next rung (`"1/3"`); with rungs only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub promote: Option<Promote>,
    /// The evolution simulates at most this many seconds (settling and duration of every
    /// evaluation simulated; a cache hit costs nothing): it ends after the last generation
    /// that fits (0: no such bound).
    #[serde(skip_serializing_if = "is_zero")]
    pub max_simulated_seconds: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// One cheap rung of a screened infancy (issue 43): each body of its cohort learns
/// `evaluations` evaluations of `duration_seconds` (after settling) each, from scratch.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rung {
    pub evaluations: usize,
    pub duration_seconds: f64,
}

impl Rung {
    /// `10x20`: 10 evaluations of 20 s.
    pub fn parse(text: &str) -> Result<Rung, String> {
        let bad = || {
            format!(
                "rung `{text}`: expected EVALUATIONSxSECONDS, e.g. 10x20 (10 evaluations of 20 s)"
            )
        };
        let (n, d) = text.split_once(['x', 'X']).ok_or_else(bad)?;
        let rung = Rung {
            evaluations: n.trim().parse().map_err(|_| bad())?,
            duration_seconds: d.trim().parse().map_err(|_| bad())?,
        };
        Ok(rung)
    }
}

impl std::fmt::Display for Rung {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.evaluations, self.duration_seconds)
    }
}

/// The share of a rung's bodies promoted to the next, as an exact fraction, so that the
/// cohort sizes are integers on every machine (1/3 as a float would give 31 bodies for 10).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Promote {
    pub numerator: u32,
    pub denominator: u32,
}

impl Promote {
    /// `1/3`, or `1`; refused outside (0, 1].
    pub fn parse(text: &str) -> Result<Promote, String> {
        let bad = |why: &str| format!("promote `{text}`: {why}");
        let (n, d) = text.split_once('/').unwrap_or((text, "1"));
        let (numerator, denominator): (u32, u32) = match (n.trim().parse(), d.trim().parse()) {
            (Ok(n), Ok(d)) => (n, d),
            _ => return Err(bad("expected a fraction such as 1/3")),
        };
        if numerator == 0 || denominator == 0 || numerator > denominator {
            return Err(bad("the fraction promoted must be in (0, 1]"));
        }
        Ok(Promote { numerator, denominator })
    }

    /// The bodies a rung needs so that `promoted` of them go on: ⌈promoted / fraction⌉.
    pub fn cohort(self, promoted: usize) -> usize {
        (promoted * self.denominator as usize).div_ceil(self.numerator as usize)
    }
}

impl TryFrom<String> for Promote {
    type Error = String;
    fn try_from(text: String) -> Result<Promote, String> {
        Promote::parse(&text)
    }
}

impl From<Promote> for String {
    fn from(p: Promote) -> String {
        format!("{}/{}", p.numerator, p.denominator)
    }
}

impl Default for EvolutionSettings {
    fn default() -> Self {
        EvolutionSettings {
            bodies: 20,
            offspring: 10,
            body_generations: 15,
            tournament: 4,
            crossover_rate: 0.5,
            operators: BodyOperators::default(),
            infancies: 1,
            aggregate: Aggregate::Mean,
            quantile: 0.25,
            remeasure_cap: 0,
            remeasure_best: 0,
            scratch_infancy: false,
            selection_reads: Reads::Inherited,
            selection: Selection::Plus,
            distinct: false,
            max_evaluations: 0,
            rungs: Vec::new(),
            promote: None,
            max_simulated_seconds: 0.0,
        }
    }
}

impl EvolutionSettings {
    pub fn validate(&self) -> Result<(), String> {
        if self.bodies < 1 || self.offspring < 1 || self.body_generations < 1 || self.tournament < 1
        {
            return Err(format!(
                "bodies ({}), offspring ({}), body_generations ({}) and tournament ({}) must each be at least 1",
                self.bodies, self.offspring, self.body_generations, self.tournament
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_rate) {
            return Err(format!("crossover_rate {} must be in [0, 1]", self.crossover_rate));
        }
        if self.infancies < 1 {
            return Err("infancies must be at least 1".into());
        }
        if !(0.0..=1.0).contains(&self.quantile) {
            return Err(format!("quantile {} must be in [0, 1]", self.quantile));
        }
        if self.remeasure_cap == 0 && self.remeasure_best > 0 {
            return Err(format!(
                "remeasure_best {} needs remeasure_cap, the most infancies a body is measured by",
                self.remeasure_best
            ));
        }
        if self.selection_reads == Reads::Scratch && !self.scratch_infancy {
            return Err("selection_reads = \"scratch\" needs scratch_infancy = true: there is no infancy from scratch to read".into());
        }
        for (k, rung) in self.rungs.iter().enumerate() {
            if rung.evaluations == 0 {
                return Err(format!("rung {} ({rung}): a rung needs at least 1 evaluation", k + 1));
            }
            if !(rung.duration_seconds.is_finite() && rung.duration_seconds > 0.0) {
                return Err(format!(
                    "rung {} ({rung}): its duration must be a positive number of seconds",
                    k + 1
                ));
            }
        }
        match (self.rungs.is_empty(), self.promote) {
            (false, None) => return Err(
                "rungs need promote, the share of each rung's bodies that goes on (e.g. \"1/3\")"
                    .into(),
            ),
            (true, Some(p)) => {
                return Err(format!(
                    "promote {} needs rungs: without them every newborn learns the full infancy",
                    String::from(p)
                ));
            }
            _ => {}
        }
        if !(self.max_simulated_seconds.is_finite() && self.max_simulated_seconds >= 0.0) {
            return Err(format!(
                "max_simulated_seconds {} must be a number of seconds, 0 for no bound",
                self.max_simulated_seconds
            ));
        }
        self.operators.validate().map_err(|e| format!("operators: {e}"))
    }

    /// Whether newborns learn in rungs (issue 43).
    pub fn screened(&self) -> bool {
        !self.rungs.is_empty()
    }

    /// The bodies that learn each rung, the full infancy last, so that `finishing` finish it:
    /// `[finishing]` without rungs.
    pub fn cohorts(&self, finishing: usize) -> Vec<usize> {
        let mut sizes = vec![finishing];
        if let Some(promote) = self.promote {
            for _ in &self.rungs {
                sizes.push(promote.cohort(*sizes.last().expect("not empty")));
            }
        }
        sizes.reverse();
        sizes
    }

    /// The newborns of a generation: enough for `bodies` (generation 0) or `offspring` to
    /// finish the full infancy.
    pub fn newborns(&self, generation: u32) -> usize {
        self.cohorts(if generation == 0 { self.bodies } else { self.offspring })[0]
    }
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
            e.learned(id, 0, false, learned(f), &settings);
        }
        assert!(e.all_learned(&settings));
        e.select(&settings);
        assert_eq!(e.population, vec![0, 2], "the body with no fitness is left out");
        e.breed(&settings, &geometry).unwrap();
        assert_eq!((e.generation, e.newborns.clone()), (1, vec![3, 4]));
        assert!(
            e.newborns.iter().all(|&id| e.body(id).parents[0].is_some_and(|p| p == 0 || p == 2))
        );
        e.learned(3, 0, false, learned(Some(2.0)), &settings);
        e.learned(4, 0, false, learned(Some(0.5)), &settings);
        e.select(&settings);
        assert_eq!(e.population, vec![3, 0, 2], "of equals (2 and 4 at 0.5), the older");
    }

    #[test]
    fn a_population_with_no_fitness_cannot_breed() {
        let settings = EvolutionSettings { bodies: 2, ..Default::default() };
        let mut e = BodyEvolution::new(&settings, &Geometry::default(), 5).unwrap();
        e.learned(0, 0, false, learned(None), &settings);
        e.learned(1, 0, false, learned(None), &settings);
        e.select(&settings);
        assert!(
            e.breed(&settings, &Geometry::default())
                .unwrap_err()
                .contains("every evaluation was invalid")
        );
    }

    #[test]
    fn survivors_learn_again_up_to_the_cap_the_fittest_first() {
        let settings = EvolutionSettings {
            bodies: 3,
            offspring: 2,
            remeasure_cap: 2,
            remeasure_best: 2,
            ..Default::default()
        };
        let geometry = Geometry::default();
        let mut e = BodyEvolution::new(&settings, &geometry, 5).unwrap();
        assert!(e.remeasured(&settings).is_empty(), "generation 0 has no survivors");
        assert_eq!(e.infancy_runs(&settings, false), 3);
        for (id, f) in [(0, 0.2), (1, 0.9), (2, 0.5)] {
            e.learned(id, 0, false, learned(Some(f)), &settings);
        }
        e.select(&settings);
        e.breed(&settings, &geometry).unwrap();
        assert_eq!(e.remeasured(&settings), vec![1, 2]);
        assert_eq!(e.planned(1, &settings, false), vec![(1, false)]);
        assert_eq!(e.infancy_runs(&settings, false), 4);
        e.learned(1, 1, false, learned(Some(0.1)), &settings);
        assert_eq!(e.body(1).score(), 0.5, "the mean of 0.9 and 0.1");
        assert_eq!(e.body(1).learned.unwrap().evaluations, 2);
        e.learned(2, 1, false, learned(Some(0.5)), &settings);
        e.learned(3, 0, false, learned(Some(0.0)), &settings);
        e.learned(4, 0, false, learned(Some(0.0)), &settings);
        e.select(&settings);
        assert_eq!(e.population, vec![1, 2, 0]);
        e.breed(&settings, &geometry).unwrap();
        assert_eq!(e.remeasured(&settings), vec![0], "1 and 2 are at the cap");
        let lamarckian =
            EvolutionSettings { scratch_infancy: true, infancies: 2, ..settings.clone() };
        assert_eq!(
            e.planned(e.newborns[0], &lamarckian, true),
            vec![(0, false), (1, false), (2, true)]
        );
        assert_eq!(e.planned(e.newborns[0], &lamarckian, false), vec![(0, false), (1, false)]);
    }

    #[test]
    fn with_distinct_no_newborn_repeats_a_living_layout() {
        // Tiny bodies of at most 3 modules: few layouts, so duplicates are common.
        let mut settings = EvolutionSettings { bodies: 6, offspring: 12, ..Default::default() };
        settings.operators.limits = super::super::BodyLimits { max_modules: 4, max_hinges: 2 };
        let geometry = Geometry::default();
        let count = |distinct: bool| {
            let settings = EvolutionSettings { distinct, ..settings.clone() };
            let mut e = BodyEvolution::new(&settings, &geometry, 3).unwrap();
            for id in 0..6 {
                e.learned(id, 0, false, learned(Some(id as f64)), &settings);
            }
            e.select(&settings);
            e.breed(&settings, &geometry).unwrap();
            let mut living: std::collections::HashSet<LayoutKey> =
                e.population.iter().map(|&id| e.key(id, &settings, &geometry)).collect();
            let first: std::collections::HashSet<LayoutKey> =
                (0..6).map(|id| e.key(id, &settings, &geometry)).collect();
            let repeats = e
                .newborns
                .iter()
                .filter(|&&id| !living.insert(e.key(id, &settings, &geometry)))
                .count();
            (first.len(), repeats)
        };
        assert!(count(false).1 > 0, "without the check some newborn repeats a living layout");
        assert_eq!(
            count(true),
            (6, 0),
            "each random body and each of the 12 newborns is unlike every living one"
        );
    }

    #[test]
    fn rungs_promote_an_exact_fraction_the_fittest_first() {
        assert_eq!(
            Promote::parse("1/3").unwrap().cohort(10),
            30,
            "not 31, as 10 / (1.0 / 3.0) would round up to"
        );
        assert_eq!(Promote::parse("1/2").unwrap().cohort(3), 6);
        assert_eq!(Promote::parse("2/3").unwrap().cohort(5), 8);
        assert_eq!(Promote::parse("1").unwrap().cohort(7), 7);
        for bad in ["0", "3/2", "1/0", "a/3", "0.5"] {
            assert!(Promote::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(Rung::parse("10x20").unwrap(), Rung { evaluations: 10, duration_seconds: 20.0 });
        assert!(Rung::parse("10").unwrap_err().contains("EVALUATIONSxSECONDS"));

        let rungs = vec![
            Rung { evaluations: 2, duration_seconds: 5.0 },
            Rung { evaluations: 4, duration_seconds: 10.0 },
        ];
        let settings = EvolutionSettings {
            bodies: 2,
            offspring: 2,
            rungs,
            promote: Some(Promote::parse("1/2").unwrap()),
            ..Default::default()
        };
        settings.validate().unwrap();
        assert_eq!(settings.cohorts(2), vec![8, 4, 2]);
        let geometry = Geometry::default();
        let mut e = BodyEvolution::new(&settings, &geometry, 5).unwrap();
        assert_eq!(e.newborns, (0..8).collect::<Vec<u32>>(), "enough random bodies that μ finish");
        assert_eq!(e.cohort(0, &settings), e.newborns);
        // Rung 0: body 6 has no fitness; 3 and 5 tie.
        for (id, f) in [
            (0, Some(0.1)),
            (1, Some(0.5)),
            (2, Some(0.2)),
            (3, Some(0.4)),
            (4, Some(0.0)),
            (5, Some(0.4)),
            (6, None),
            (7, Some(0.3)),
        ] {
            e.rung_learned(id, 0, learned(f));
        }
        assert_eq!(
            e.cohort(1, &settings),
            vec![1, 3, 5, 7],
            "the fittest half, of equals the older"
        );
        for (id, f) in [(1, Some(0.1)), (3, None), (5, None), (7, Some(0.2))] {
            e.rung_learned(id, 1, learned(f));
        }
        assert_eq!(e.finalists(&settings), vec![1, 7]);
        assert_eq!(e.infancy_runs(&settings, false), 2);
        assert!(!e.all_learned(&settings));
        e.learned(1, 0, false, learned(Some(0.9)), &settings);
        e.learned(7, 0, false, learned(Some(0.8)), &settings);
        assert!(e.all_learned(&settings));
        e.select(&settings);
        assert_eq!(e.population, vec![1, 7], "only bodies that finished the last rung survive");
        e.breed(&settings, &geometry).unwrap();
        assert_eq!(e.newborns.len(), 8, "enough newborns that λ finish");

        // Refused by name.
        let mut bad = settings.clone();
        bad.rungs[1].evaluations = 0;
        assert!(
            bad.validate()
                .unwrap_err()
                .contains("rung 2 (0x10): a rung needs at least 1 evaluation")
        );
        let mut bad = settings.clone();
        bad.promote = None;
        assert!(bad.validate().unwrap_err().contains("rungs need promote"));
        let bad = EvolutionSettings {
            promote: Some(Promote::parse("1/3").unwrap()),
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("promote 1/3 needs rungs"));
    }

    #[test]
    fn without_rungs_the_newborns_are_as_before() {
        let settings = EvolutionSettings { bodies: 5, offspring: 3, ..Default::default() };
        assert_eq!(settings.cohorts(3), vec![3]);
        assert_eq!((settings.newborns(0), settings.newborns(4)), (5, 3));
        let e = BodyEvolution::new(&settings, &Geometry::default(), 2).unwrap();
        assert_eq!(e.finalists(&settings), e.newborns);
    }
}
