//! The experiment config: every parameter of the learner, one TOML section per component;
//! each learner's own sections live in its room (`hyperneat/config.rs`, `direct/config.rs`)
//! and are composed here.
//!
//! The defaults are the paper's (Table 1) where it gives them and this project's documented
//! choice elsewhere; `experiments/default.toml` repeats them with the reason for each value.

use crate::fitness::FitnessName;
use serde::{Deserialize, Serialize};

// Each learner owns its sections; they are composed here, under the keys users write.
pub use crate::direct::config::{BoConfig, CmaesConfig, DirectConfig, Nsga2Config};
pub use crate::hyperneat::config::{
    Coordinates, CppnConfig, MutationConfig, SpeciesConfig, SubstrateConfig,
};
pub use crate::learners::LearnerName;

/// How a generation is selected and bred (paper Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvolutionConfig {
    /// Individuals per generation. Paper: 20.
    pub population: usize,
    /// Generations per run. Paper: 300.
    pub generations: u32,
    /// Individuals drawn for each tournament. Paper: 4.
    pub tournament_size: usize,
    /// The probability that a child is mutated. Paper: 0.8.
    pub mutation_probability: f64,
    /// The probability that a child has two parents (when its species has two members).
    pub crossover_probability: f64,
    /// The best individuals of a generation copied unchanged into the next.
    pub elitism: usize,
}

impl Default for EvolutionConfig {
    fn default() -> Self {
        EvolutionConfig {
            population: 20,
            generations: 300,
            tournament_size: 4,
            mutation_probability: 0.8,
            crossover_probability: 0.2,
            elitism: 2,
        }
    }
}

/// How the CPPN sets an oscillator's two weights.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OscillatorWeights {
    /// w_xy and w_yx queried separately (the paper's): an oscillator oscillates only while
    /// the two have opposite signs.
    Independent,
    /// w_xy queried, w_yx = −w_xy: every oscillator on its own is a harmonic oscillator.
    Antisymmetric,
    /// One w_xy for the whole body, queried at the core's cell (0, 0), and w_yx = −w_xy:
    /// every oscillator on its own oscillates, all at one frequency, so the gait is periodic
    /// rather than a beat of incommensurate frequencies.
    Shared,
}

/// How the CPPN sets the two weights of a coupled pair, x_a → x_b and x_b → x_a.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CouplingWeights {
    /// Each direction queried (the paper's).
    Independent,
    /// x_a → x_b queried (a before b in hinge order), x_b → x_a its negative. With
    /// antisymmetric oscillator weights the CPG's matrix is then skew-symmetric: every
    /// eigenvalue is on the imaginary axis, so no mode grows into the state clamp and none
    /// decays away.
    Antisymmetric,
}

impl CouplingWeights {
    /// What a config written before the key existed meant.
    pub(crate) fn absent() -> CouplingWeights {
        CouplingWeights::Independent
    }
}

/// How a run's evaluations are described in its CSVs and figures; no effect on learning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiagnosticsConfig {
    /// An evaluation whose core ends at least this far (m) from where it started at T0 is a
    /// *mover*. Below it, δ is the direction of a shuffle, close to random.
    pub mover_displacement_m: f64,
}

impl Default for DiagnosticsConfig {
    fn default() -> Self {
        DiagnosticsConfig { mover_displacement_m: 0.1 }
    }
}

/// Every learner parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// The learner. Every learner has the budget of `evolution`: population × generations
    /// evaluations, asked for in batches of the population's size.
    pub learner: LearnerName,
    /// The fitness the learner optimises (`crate::fitness`): the paper's Eq. 1-5 unless named;
    /// not written at its default, so configs made before the key stay as they were.
    #[serde(skip_serializing_if = "FitnessName::is_default")]
    pub fitness: FitnessName,
    pub evolution: EvolutionConfig,
    pub mutation: MutationConfig,
    pub species: SpeciesConfig,
    pub cppn: CppnConfig,
    pub substrate: SubstrateConfig,
    pub direct: DirectConfig,
    pub cmaes: CmaesConfig,
    pub nsga2: Nsga2Config,
    pub bo: BoConfig,
    pub diagnostics: DiagnosticsConfig,
}

impl ExperimentConfig {
    /// The evaluations of a run, for every learner: population × generations.
    pub fn budget(&self) -> usize {
        self.evolution.population * self.evolution.generations as usize
    }

    /// Checks every value is usable, naming the first that is not.
    pub fn validate(&self) -> Result<(), String> {
        self.validate_evolution()?;
        let d = self.diagnostics.mover_displacement_m;
        if !(d.is_finite() && d >= 0.0) {
            return Err(format!(
                "diagnostics.mover_displacement_m must be a distance ≥ 0 in metres, not {d}"
            ));
        }
        self.validate_direct()?;
        if self.cppn.hidden_activations.is_empty() {
            return Err("cppn.hidden_activations must list at least one activation".into());
        }
        Ok(())
    }

    /// HyperNEAT's evolution, mutation and species settings.
    fn validate_evolution(&self) -> Result<(), String> {
        let e = &self.evolution;
        if e.population < 2 || e.population > 100_000 {
            return Err(format!("evolution.population must be 2 to 100000, not {}", e.population));
        }
        if e.tournament_size == 0 {
            return Err("evolution.tournament_size must be at least 1".into());
        }
        if e.elitism >= e.population {
            return Err(format!(
                "evolution.elitism ({}) must be below the population ({})",
                e.elitism, e.population
            ));
        }
        let m = &self.mutation;
        let probabilities = [
            ("evolution.mutation_probability", e.mutation_probability),
            ("evolution.crossover_probability", e.crossover_probability),
            ("mutation.weight_perturb_probability", m.weight_perturb_probability),
            ("mutation.weight_replace_probability", m.weight_replace_probability),
            ("mutation.add_connection_probability", m.add_connection_probability),
            ("mutation.add_node_probability", m.add_node_probability),
            ("mutation.activation_probability", m.activation_probability),
        ];
        for (name, p) in probabilities {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{name} must be a probability in [0, 1], not {p}"));
            }
        }
        let s = &self.species;
        let positive = [
            ("mutation.weight_sigma", m.weight_sigma),
            ("mutation.initial_weight_sigma", m.initial_weight_sigma),
            ("mutation.weight_limit", m.weight_limit),
            ("species.initial_threshold", s.initial_threshold),
            ("species.min_threshold", s.min_threshold),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a positive number, not {v}"));
            }
        }
        for (name, v) in [
            ("species.threshold_step", s.threshold_step),
            ("species.excess_coefficient", s.excess_coefficient),
            ("species.disjoint_coefficient", s.disjoint_coefficient),
            ("species.weight_coefficient", s.weight_coefficient),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be a number ≥ 0, not {v}"));
            }
        }
        if s.target_species == 0 {
            return Err("species.target_species must be at least 1".into());
        }
        Ok(())
    }

    /// The direct encoding's limits and its learners' (CMA-ES, NSGA-II, BO) settings.
    fn validate_direct(&self) -> Result<(), String> {
        let x = &self.direct;
        for (name, v) in [
            ("direct.oscillator_weight_limit", x.oscillator_weight_limit),
            ("direct.output_weight_limit", x.output_weight_limit),
            ("direct.bias_limit", x.bias_limit),
            ("direct.coupling_limit", x.coupling_limit),
        ] {
            if !(0.0..=protocol::controller::MAX_PARAMETER).contains(&v) {
                return Err(format!(
                    "{name} must be a number from 0 to {:e}, not {v}",
                    protocol::controller::MAX_PARAMETER
                ));
            }
        }
        let c = &self.cmaes;
        if !(c.initial_sigma.is_finite() && c.initial_sigma > 0.0) {
            return Err(format!(
                "cmaes.initial_sigma must be a positive number, not {}",
                c.initial_sigma
            ));
        }
        if !(c.boundary_penalty.is_finite() && c.boundary_penalty >= 0.0) {
            return Err(format!(
                "cmaes.boundary_penalty must be a number ≥ 0, not {}",
                c.boundary_penalty
            ));
        }
        let g = &self.nsga2;
        if !(0.0..=1.0).contains(&g.crossover_probability) {
            return Err(format!(
                "nsga2.crossover_probability must be a probability in [0, 1], not {}",
                g.crossover_probability
            ));
        }
        for (name, v) in
            [("nsga2.crossover_eta", g.crossover_eta), ("nsga2.mutation_eta", g.mutation_eta)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be a number ≥ 0, not {v}"));
            }
        }
        let b = &self.bo;
        if b.batch == 0 || b.kpls_dim == 0 || b.candidates == 0 || b.max_points < 2 {
            return Err(format!(
                "bo.batch, bo.kpls_dim and bo.candidates must be at least 1 and bo.max_points at least 2, not {}, {}, {} and {}",
                b.batch, b.kpls_dim, b.candidates, b.max_points
            ));
        }
        if b.gp_starts == 1 {
            return Err("bo.gp_starts must be 0 or at least 2: egobox-gp draws a single extra start from the system's entropy, which would make runs irreproducible".into());
        }
        if x.oscillator_weights == OscillatorWeights::Shared {
            return Err("direct.oscillator_weights must be independent or antisymmetric (shared is a substrate setting)".into());
        }
        Ok(())
    }
}
