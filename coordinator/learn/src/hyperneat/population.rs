//! The evolution loop (neat-python's `Population`, paper §3.3):
//!
//! 1. Build each genome's CPPN and query the substrate for its CPG parameters.
//! 2. Have them evaluated (the run loop does, through the ask/tell seam of [`crate`]).
//! 3. Sort the genomes into species; the threshold adapts.
//! 4. Breed the next generation: elites copied, then per species, in proportion to its mean
//!    fitness rank, children of tournament-selected parents, crossed over and mutated.
//!
//! Selection uses ranks and tournaments only, so negative fitness (common in directed
//! locomotion) needs no shifting. Everything random comes from one seeded generator.

use super::cppn::Cppn;
use super::descent::{Descent, Making};
use super::genome::{FIRST_HIDDEN, Genome, INITIAL_CONNECTIONS};
use super::innovation::Innovations;
use super::species::{Speciation, Species};
use super::substrate::Substrate;
use crate::by_fitness;
use crate::config::{EvolutionConfig, ExperimentConfig};
use protocol::CpgParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The learner's whole state between generations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Population {
    /// Not in the checkpoint: the run's `config.toml` is, and a resume checks it is unchanged
    /// (so a key added to the config does not change the checkpoint's layout).
    #[serde(skip)]
    pub config: ExperimentConfig,
    /// The generation the current genomes belong to (0 for the initial one).
    pub generation: u32,
    pub genomes: Vec<Genome>,
    /// How each genome was made.
    pub origins: Vec<Descent>,
    rng: ChaCha8Rng,
    innovations: Innovations,
    speciation: Speciation,
}

impl Population {
    /// The initial population of minimal genomes, from `seed`.
    pub fn new(config: ExperimentConfig, seed: u64) -> Population {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let genomes: Vec<Genome> = (0..config.evolution.population)
            .map(|_| Genome::initial(&mut rng, &config.mutation))
            .collect();
        let speciation = Speciation::new(&config.species);
        Population {
            origins: vec![Descent::INITIAL; genomes.len()],
            config,
            generation: 0,
            genomes,
            rng,
            innovations: Innovations::new(INITIAL_CONNECTIONS, FIRST_HIDDEN),
            speciation,
        }
    }

    /// A newborn body's first generation from its parent's CPPNs (Lamarckian; a CPPN works
    /// on any body): `inherited` first, in their order, repeats left out, up to the
    /// population's size; the initial genomes fill the rest. Innovation numbers and node ids
    /// go on after the highest inherited ones, so that a new gene never takes the number of
    /// an inherited one; species are formed afresh. Refused for a genome the CPPN cannot be
    /// built from (its index named), or if called after the first generation.
    pub fn inherit(&mut self, inherited: &[Genome]) -> Result<usize, String> {
        if self.generation != 0 || self.origins.iter().any(|o| o.making != Making::Initial) {
            return Err("a population inherits only before its first generation".into());
        }
        let mut taken: Vec<Genome> = Vec::new();
        for (i, g) in inherited.iter().enumerate() {
            g.check().map_err(|why| format!("inherited CPPN {i}: {why}"))?;
            if taken.len() < self.genomes.len() && !taken.contains(g) {
                taken.push(g.clone());
            }
        }
        let (mut innovation, mut node) = (INITIAL_CONNECTIONS, FIRST_HIDDEN);
        for g in &taken {
            let (i, n) = g.next_numbers();
            (innovation, node) = (innovation.max(i), node.max(n));
        }
        self.innovations = Innovations::new(innovation, node);
        for (k, g) in taken.iter().enumerate() {
            self.genomes[k] = g.clone();
            self.origins[k] = Descent::INHERITED;
        }
        Ok(taken.len())
    }

    /// Each genome's CPG parameters on `substrate`.
    pub fn cpg_params(&self, substrate: &Substrate) -> Vec<CpgParams> {
        self.genomes
            .iter()
            .map(|g| substrate.cpg_params(&Cppn::new(g, self.config.cppn.recurrent_passes)))
            .collect()
    }

    /// Sorts the evaluated generation into species and breeds the next one from its fitness
    /// (Eq. 5 per individual, −∞ for an invalid evaluation); returns the number of species.
    pub fn select_and_breed(&mut self, fitness: &[f64]) -> usize {
        self.speciation.speciate(&self.genomes, &self.config.species);
        self.speciation.choose_representatives(&self.genomes, fitness);
        let species = self.speciation.species.len();
        self.advance(fitness);
        species
    }

    /// Breeds the next generation from the evaluated one's fitness.
    fn advance(&mut self, fitness: &[f64]) {
        let e = self.config.evolution.clone();
        let n = self.genomes.len();
        self.innovations.new_generation();

        // Ranks 1 (worst) to n (best); equal fitness: the earlier individual ranks higher.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| by_fitness(fitness, a, b));
        let mut rank = vec![0.0; n];
        for (r, &i) in order.iter().enumerate() {
            rank[i] = (r + 1) as f64;
        }

        let (mut next, mut origins): (Vec<Genome>, Vec<Descent>) = order
            .iter()
            .rev()
            .take(e.elitism)
            .map(|&i| {
                (
                    self.genomes[i].clone(),
                    Descent {
                        making: Making::Elite,
                        parents: [Some(i as u32), None],
                        parent_fitness: fitness[i],
                        mutation: None,
                    },
                )
            })
            .unzip();

        let to_breed = n - next.len();
        let counts = offspring_counts(&self.speciation.species, &rank, to_breed);
        for (s, &count) in counts.iter().enumerate() {
            // A copy, since breeding draws from the population's generator and innovations.
            let members = self.speciation.species[s].members.clone();
            for _ in 0..count {
                let (child, descent) = self.child(&members, fitness, &e);
                origins.push(descent);
                next.push(child);
            }
        }
        debug_assert_eq!(next.len(), n);
        self.genomes = next;
        self.origins = origins;
        self.generation += 1;
    }

    /// One child of a species' `members`: a tournament winner, crossed with a second one by
    /// chance, mutated by chance; and its descent.
    fn child(
        &mut self,
        members: &[usize],
        fitness: &[f64],
        e: &EvolutionConfig,
    ) -> (Genome, Descent) {
        let first = tournament(&mut self.rng, members, fitness, e.tournament_size);
        let (mut child, parents) =
            if members.len() >= 2 && self.rng.random_bool(e.crossover_probability) {
                let second = tournament(&mut self.rng, members, fitness, e.tournament_size);
                let (fitter, other) = if fitness[second].total_cmp(&fitness[first]).is_gt() {
                    (second, first)
                } else {
                    (first, second)
                };
                (
                    Genome::crossover(&self.genomes[fitter], &self.genomes[other], &mut self.rng),
                    [fitter, other],
                )
            } else {
                (self.genomes[first].clone(), [first, first])
            };
        let mutation = self.rng.random_bool(e.mutation_probability).then(|| {
            child.mutate(
                &mut self.rng,
                &mut self.innovations,
                &self.config.mutation,
                &self.config.cppn,
            )
        });
        let crossed = parents[0] != parents[1];
        let making = match (crossed, mutation.is_some()) {
            (false, false) => Making::Clone,
            (false, true) => Making::Mutant,
            (true, false) => Making::Crossover,
            (true, true) => Making::CrossoverMutant,
        };
        let second = if crossed { Some(parents[1] as u32) } else { None };
        let descent = Descent {
            making,
            parents: [Some(parents[0] as u32), second],
            parent_fitness: fitness[parents[0]],
            mutation,
        };
        (child, descent)
    }
}

/// Offspring per species in proportion to its members' mean rank, by largest remainder:
/// `to_breed` in all.
fn offspring_counts(species: &[Species], rank: &[f64], to_breed: usize) -> Vec<usize> {
    let scores: Vec<f64> = species
        .iter()
        .map(|s| s.members.iter().map(|&i| rank[i]).sum::<f64>() / s.members.len() as f64)
        .collect();
    let total: f64 = scores.iter().sum();
    let exact: Vec<f64> = scores.iter().map(|s| s / total * to_breed as f64).collect();
    let mut counts: Vec<usize> = exact.iter().map(|x| x.floor() as usize).collect();
    let mut by_remainder: Vec<usize> = (0..species.len()).collect();
    by_remainder.sort_by(|&a, &b| {
        (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())).then(a.cmp(&b))
    });
    let mut short = to_breed - counts.iter().sum::<usize>();
    for &s in by_remainder.iter().cycle() {
        if short == 0 {
            break;
        }
        counts[s] += 1;
        short -= 1;
    }

    counts
}

/// The population as versions 2 and 3 of the checkpoint stored it, so that runs stopped then
/// still resume, exactly. Version 2 predates `Origin::mutation` (it only records) and
/// `SubstrateConfig::coupling_weights` (it did not exist, so it was `Independent`); version 3
/// predates `ExperimentConfig::learner` and `direct` (every run was HyperNEAT's).
pub mod legacy {
    use super::*;
    use crate::config::{
        Coordinates, CouplingWeights, CppnConfig, DiagnosticsConfig, EvolutionConfig, LearnerName,
        MutationConfig, OscillatorWeights, SpeciesConfig, SubstrateConfig,
    };

    #[derive(Deserialize)]
    pub struct SubstrateConfigV2 {
        coordinates: Coordinates,
        oscillator_weights: OscillatorWeights,
    }

    #[derive(Deserialize)]
    pub struct ExperimentConfigV2 {
        evolution: EvolutionConfig,
        mutation: MutationConfig,
        species: SpeciesConfig,
        cppn: CppnConfig,
        substrate: SubstrateConfigV2,
        diagnostics: DiagnosticsConfig,
    }

    #[derive(Deserialize)]
    pub struct ExperimentConfigV3 {
        evolution: EvolutionConfig,
        mutation: MutationConfig,
        species: SpeciesConfig,
        cppn: CppnConfig,
        substrate: SubstrateConfig,
        diagnostics: DiagnosticsConfig,
    }

    impl From<ExperimentConfigV2> for ExperimentConfigV3 {
        fn from(c: ExperimentConfigV2) -> ExperimentConfigV3 {
            let substrate = SubstrateConfig {
                coordinates: c.substrate.coordinates,
                oscillator_weights: c.substrate.oscillator_weights,
                coupling_weights: CouplingWeights::Independent,
            };
            ExperimentConfigV3 {
                evolution: c.evolution,
                mutation: c.mutation,
                species: c.species,
                cppn: c.cppn,
                substrate,
                diagnostics: c.diagnostics,
            }
        }
    }

    impl From<ExperimentConfigV3> for ExperimentConfig {
        fn from(c: ExperimentConfigV3) -> ExperimentConfig {
            ExperimentConfig {
                learner: LearnerName::Hyperneat,
                // Every run of then optimised the paper's fitness.
                fitness: crate::fitness::FitnessName::Directed,
                evolution: c.evolution,
                mutation: c.mutation,
                species: c.species,
                cppn: c.cppn,
                substrate: c.substrate,
                direct: Default::default(),
                cmaes: Default::default(),
                nsga2: Default::default(),
                bo: Default::default(),
                diagnostics: c.diagnostics,
            }
        }
    }

    #[derive(Deserialize)]
    pub struct OriginV2 {
        making: Making,
        parents: [Option<u32>; 2],
        parent_fitness: f64,
    }

    #[derive(Deserialize)]
    pub struct PopulationV2 {
        config: ExperimentConfigV2,
        generation: u32,
        genomes: Vec<Genome>,
        origins: Vec<OriginV2>,
        rng: ChaCha8Rng,
        innovations: Innovations,
        speciation: Speciation,
    }

    #[derive(Deserialize)]
    pub struct PopulationV3 {
        config: ExperimentConfigV3,
        generation: u32,
        genomes: Vec<Genome>,
        origins: Vec<Descent>,
        rng: ChaCha8Rng,
        innovations: Innovations,
        speciation: Speciation,
    }

    impl From<PopulationV2> for PopulationV3 {
        fn from(p: PopulationV2) -> PopulationV3 {
            let origins = p
                .origins
                .into_iter()
                .map(|o| Descent {
                    making: o.making,
                    parents: o.parents,
                    parent_fitness: o.parent_fitness,
                    mutation: None,
                })
                .collect();
            PopulationV3 {
                config: p.config.into(),
                generation: p.generation,
                genomes: p.genomes,
                origins,
                rng: p.rng,
                innovations: p.innovations,
                speciation: p.speciation,
            }
        }
    }

    impl From<PopulationV3> for Population {
        fn from(p: PopulationV3) -> Population {
            Population {
                config: p.config.into(),
                generation: p.generation,
                genomes: p.genomes,
                origins: p.origins,
                rng: p.rng,
                innovations: p.innovations,
                speciation: p.speciation,
            }
        }
    }

    /// Every run of a version-2 or -3 checkpoint was HyperNEAT's.
    impl From<PopulationV3> for crate::LearnerState {
        fn from(p: PopulationV3) -> crate::LearnerState {
            crate::LearnerState::HyperNeat(p.into())
        }
    }
}

/// The best of `size` members drawn with replacement (the earlier of equals).
fn tournament(rng: &mut ChaCha8Rng, members: &[usize], fitness: &[f64], size: usize) -> usize {
    let mut best = members[rng.random_range(0..members.len())];
    for _ in 1..size {
        let c = members[rng.random_range(0..members.len())];
        if by_fitness(fitness, c, best).is_gt() {
            best = c;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::super::genome::FIRST_OUTPUT;
    use super::*;
    use protocol::Layout;

    /// Scores a controller by how close its first oscillator's w_xy is to 3: a landscape the
    /// CPPN must learn, with negative fitness everywhere.
    fn toy(params: &CpgParams) -> f64 {
        -(params.oscillators[0].w_xy - 3.0).abs()
    }

    fn run(seed: u64, generations: u32) -> Vec<(Vec<Genome>, Vec<f64>)> {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let substrate = Substrate::new(&body, &layout, &Default::default());
        let mut p = Population::new(ExperimentConfig::default(), seed);
        let mut history = Vec::new();
        for _ in 0..generations {
            let fitness: Vec<f64> = p.cpg_params(&substrate).iter().map(toy).collect();
            let genomes = p.genomes.clone();
            p.select_and_breed(&fitness);
            history.push((genomes, fitness));
        }
        history
    }

    #[test]
    fn the_same_seed_gives_the_same_run() {
        let a = run(7, 15);
        assert_eq!(a, run(7, 15));
        assert_ne!(a, run(8, 15));
    }

    #[test]
    fn selection_improves_negative_fitness() {
        let h = run(3, 60);
        let best =
            |g: &(Vec<Genome>, Vec<f64>)| g.1.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let first = best(&h[0]);
        let last = best(h.last().unwrap());
        assert!(last > first, "{first} -> {last}");
        assert!(last > -0.2, "the toy optimum is 0; reached {last}");
        // Elitism: the best never gets worse.
        assert!(h.windows(2).all(|w| best(&w[1]) >= best(&w[0])));
        assert!(h.iter().all(|g| g.0.len() == 20));
    }

    /// A child's first generation from its parent's CPPNs: those first, in their order, a
    /// repeat left out, fresh ones after; new genes numbered after the inherited ones; a
    /// malformed CPPN refused with its index.
    #[test]
    fn a_child_population_starts_from_its_parents_cppns() {
        let config = ExperimentConfig::default();
        let mut parent = Population::new(config.clone(), 1);
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let substrate = Substrate::new(
            &body,
            &Layout::new(&body, &Default::default(), Default::default()).unwrap(),
            &Default::default(),
        );
        for _ in 0..30 {
            let fitness: Vec<f64> = parent.cpg_params(&substrate).iter().map(toy).collect();
            parent.select_and_breed(&fitness);
        }
        let grown: Vec<usize> = (0..20)
            .filter(|&i| parent.genomes[i].next_numbers() != (INITIAL_CONNECTIONS, FIRST_HIDDEN))
            .collect();
        assert!(grown.len() >= 2, "thirty generations add genes");
        let (a, b) = (grown[0], grown[1]);
        let inherited =
            [parent.genomes[a].clone(), parent.genomes[a].clone(), parent.genomes[b].clone()];
        let mut child = Population::new(config.clone(), 2);
        let fresh = Population::new(config.clone(), 2);
        assert_eq!(child.inherit(&inherited), Ok(2));
        assert_eq!(child.genomes[..2], [inherited[0].clone(), inherited[2].clone()]);
        assert_eq!(
            child.genomes[2..],
            fresh.genomes[2..],
            "the rest are the child's own initial genomes"
        );
        assert_eq!(
            child.origins[..3].iter().map(|o| o.making).collect::<Vec<_>>(),
            [Making::Inherited, Making::Inherited, Making::Initial]
        );
        let highest = inherited
            .iter()
            .map(Genome::next_numbers)
            .fold((0, 0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        let (n, i, _) = child.innovations.split(u32::MAX);
        assert!(
            i >= highest.0.max(INITIAL_CONNECTIONS) && n >= highest.1.max(FIRST_HIDDEN),
            "{i} {n} after {highest:?}"
        );
        // A population takes inherited CPPNs only at its start, and only well-formed ones.
        let mut broken = inherited[0].clone();
        broken.nodes.retain(|n| n.id != FIRST_OUTPUT);
        let message = Population::new(config.clone(), 2)
            .inherit(&[inherited[0].clone(), broken])
            .unwrap_err();
        assert!(message.contains("inherited CPPN 1: node 7 should be Output"), "{message}");
        let mut late = Population::new(config, 2);
        late.select_and_breed(&[0.0; 20]);
        assert!(late.inherit(&inherited).is_err());
    }
}
