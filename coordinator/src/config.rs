//! The experiment config: every parameter of the learner, one TOML section per component.
//!
//! The defaults are the paper's (Table 1) where it gives them and this project's documented
//! choice elsewhere; `experiments/default.toml` repeats them with the reason for each value.

use crate::learner::hyperneat::activation::Activation;
use serde::{Deserialize, Serialize};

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

/// What a mutation of a CPPN does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MutationConfig {
    /// σ of the Gaussian added to a weight when it is perturbed. The original learner's was 0.8.
    pub weight_sigma: f64,
    /// The probability that each weight is perturbed in a mutation.
    pub weight_perturb_probability: f64,
    /// The probability that each weight is replaced by a fresh draw in a mutation.
    pub weight_replace_probability: f64,
    /// σ of fresh weights (initial and replaced).
    pub initial_weight_sigma: f64,
    /// Weights are kept within ± this.
    pub weight_limit: f64,
    /// The probability, per mutation, of adding a connection.
    pub add_connection_probability: f64,
    /// The probability, per mutation, of splitting a connection with a new node.
    pub add_node_probability: f64,
    /// The probability, per mutation, of changing one hidden node's activation.
    pub activation_probability: f64,
}

impl Default for MutationConfig {
    fn default() -> Self {
        MutationConfig {
            weight_sigma: 0.02,
            weight_perturb_probability: 0.8,
            weight_replace_probability: 0.0,
            initial_weight_sigma: 1.0,
            weight_limit: 8.0,
            add_connection_probability: 0.05,
            add_node_probability: 0.03,
            activation_probability: 0.1,
        }
    }
}

/// How genomes are grouped into species.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeciesConfig {
    /// The number of species the threshold adapts towards.
    pub target_species: usize,
    /// The compatibility threshold at the start.
    pub initial_threshold: f64,
    /// How much the threshold moves per generation towards the target.
    pub threshold_step: f64,
    /// The threshold never goes below this.
    pub min_threshold: f64,
    /// Weight of excess genes in the compatibility distance.
    pub excess_coefficient: f64,
    /// Weight of disjoint genes.
    pub disjoint_coefficient: f64,
    /// Weight of the mean weight difference of matching genes.
    pub weight_coefficient: f64,
}

impl Default for SpeciesConfig {
    fn default() -> Self {
        SpeciesConfig {
            target_species: 1,
            initial_threshold: 1.0,
            threshold_step: 0.1,
            min_threshold: 0.2,
            excess_coefficient: 1.0,
            disjoint_coefficient: 1.0,
            weight_coefficient: 0.4,
        }
    }
}

/// The CPPN's structure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CppnConfig {
    /// Activations a hidden node may have.
    pub hidden_activations: Vec<Activation>,
    /// Whether add-connection may close a cycle.
    pub allow_recurrent: bool,
    /// Relaxation passes when the network has cycles.
    pub recurrent_passes: u32,
}

impl Default for CppnConfig {
    fn default() -> Self {
        CppnConfig {
            hidden_activations: vec![
                Activation::Sigmoid,
                Activation::Tanh,
                Activation::Sine,
                Activation::Gaussian,
                Activation::Abs,
                Activation::Linear,
            ],
            allow_recurrent: false,
            recurrent_passes: 3,
        }
    }
}

/// How a hinge's grid cell becomes a CPPN input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Coordinates {
    /// The module-grid cell itself, integers up to ±3 on the nine robots (MODEL.md §5).
    Grid,
    /// The cell divided by the body's largest |coordinate|, so every body spans [−1, 1], as
    /// in canonical HyperNEAT.
    Normalised,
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
    fn absent() -> CouplingWeights {
        CouplingWeights::Independent
    }
}

/// How the CPPN is queried on the CPG's substrate (MODEL.md §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SubstrateConfig {
    pub coordinates: Coordinates,
    pub oscillator_weights: OscillatorWeights,
    #[serde(default = "CouplingWeights::absent")]
    pub coupling_weights: CouplingWeights,
}

impl SubstrateConfig {
    /// The paper's substrate (MODEL.md §5): raw grid cells, independent weights.
    pub const PAPER: SubstrateConfig = SubstrateConfig {
        coordinates: Coordinates::Grid,
        oscillator_weights: OscillatorWeights::Independent,
        coupling_weights: CouplingWeights::Independent,
    };
}

impl Default for SubstrateConfig {
    fn default() -> Self {
        SubstrateConfig {
            coordinates: Coordinates::Normalised,
            oscillator_weights: OscillatorWeights::Antisymmetric,
            coupling_weights: CouplingWeights::Independent,
        }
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

/// How a run gets its evaluations; no effect on what it learns, whichever the learner, so it
/// is the run's setting (`RunConfig::evaluation`, a suite's `[evaluation]`), not one of
/// [`ExperimentConfig`]'s learner parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationConfig {
    /// A candidate whose request (body, controller bits, target, profile) equals one the run
    /// has already evaluated (an elite, an unmutated clone) gets that evaluation's result
    /// without a simulation. Simulations are deterministic, so the run is the same with it off;
    /// only the count of simulations differs.
    pub cache: bool,
}

impl Default for EvaluationConfig {
    fn default() -> Self {
        EvaluationConfig { cache: true }
    }
}

/// Which learner a run uses (`coordinator run --learner`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LearnerName {
    /// HyperNEAT: NEAT evolves CPPNs that are queried on the body's substrate (the paper's).
    #[default]
    Hyperneat,
    /// Uniform draws from the direct encoding's box: the baseline every learner must beat.
    Random,
    /// CMA-ES on the direct encoding: a Gaussian search distribution adapted to the best half.
    Cmaes,
    /// NSGA-II on the direct encoding, with two objectives: distProjection and δ.
    Nsga2,
    /// Bayesian optimisation on the direct encoding: a GP surrogate, q points per batch.
    Bo,
}

impl LearnerName {
    /// The learner of a newborn body's infancy unless told otherwise (`coordinator evolve`):
    /// BO, which reached HyperNEAT's 1,000-evaluation quality in 42-85 evaluations
    /// (docs/results/learners).
    pub const INFANCY: LearnerName = LearnerName::Bo;

    pub fn name(self) -> &'static str {
        match self {
            LearnerName::Hyperneat => "hyperneat",
            LearnerName::Random => "random",
            LearnerName::Cmaes => "cmaes",
            LearnerName::Nsga2 => "nsga2",
            LearnerName::Bo => "bo",
        }
    }

    /// The learner's name in prose and tables.
    pub fn title(self) -> &'static str {
        match self {
            LearnerName::Hyperneat => "HyperNEAT",
            LearnerName::Random => "random search",
            LearnerName::Cmaes => "CMA-ES",
            LearnerName::Nsga2 => "NSGA-II",
            LearnerName::Bo => "BO",
        }
    }
}

/// The direct encoding of a CPG, the search space of the learners other than HyperNEAT
/// (`learner::direct`): which parameters are free, and the box they are drawn from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DirectConfig {
    /// Whether w_yx is free or −w_xy, as for the substrate.
    pub oscillator_weights: OscillatorWeights,
    /// Whether x_b → x_a is free or −(x_a → x_b), as for the substrate.
    pub coupling_weights: CouplingWeights,
    /// |w_xy| (and |w_yx|) at most this: an oscillator's angular frequency, in rad/s.
    pub oscillator_weight_limit: f64,
    /// |w_xo| at most this: with the state of order 1, the output's amplitude.
    pub output_weight_limit: f64,
    /// |bias_x|, |bias_y| and |bias_o| at most this.
    pub bias_limit: f64,
    /// |x_a → x_b| at most this.
    pub coupling_limit: f64,
}

impl Default for DirectConfig {
    fn default() -> Self {
        DirectConfig {
            oscillator_weights: OscillatorWeights::Antisymmetric,
            coupling_weights: CouplingWeights::Independent,
            oscillator_weight_limit: 4.0,
            output_weight_limit: 2.0,
            bias_limit: 1.0,
            coupling_limit: 1.0,
        }
    }
}

/// CMA-ES on the direct encoding (`learner::cmaes`); λ is `evolution.population`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CmaesConfig {
    /// The initial step σ0, in units of each parameter's limit (the box is [−1, 1]).
    pub initial_sigma: f64,
    /// A sample outside the box is ranked by its fitness less this × its squared distance
    /// from the box (in the same units).
    pub boundary_penalty: f64,
}

impl Default for CmaesConfig {
    fn default() -> Self {
        CmaesConfig { initial_sigma: 0.3, boundary_penalty: 1.0 }
    }
}

/// NSGA-II on the direct encoding (`learner::nsga2`); its population is `evolution.population`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Nsga2Config {
    /// The probability that two parents are crossed (simulated binary crossover).
    pub crossover_probability: f64,
    /// The crossover's distribution index η_c: larger keeps children nearer their parents.
    pub crossover_eta: f64,
    /// The polynomial mutation's distribution index η_m.
    pub mutation_eta: f64,
}

impl Default for Nsga2Config {
    fn default() -> Self {
        Nsga2Config { crossover_probability: 0.9, crossover_eta: 15.0, mutation_eta: 20.0 }
    }
}

/// Bayesian optimisation on the direct encoding (`learner::bo`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoConfig {
    /// Points proposed per batch (q), by constant liar: the cluster evaluates them at once.
    pub batch: usize,
    /// The GP's length scales are reduced to this many by KPLS (Bouhlel et al. 2016).
    pub kpls_dim: usize,
    /// Points over which the expected improvement is maximised, per proposed point.
    pub candidates: usize,
    /// The GP is fitted to at most this many evaluations, the fittest: its cost grows with
    /// the cube of the points, and the best region is where the next points are sought.
    pub max_points: usize,
    /// Extra starts of the GP's likelihood maximisation beyond egobox-gp's default guess: 0,
    /// or 2 and more (egobox-gp spreads them by a seeded Latin hypercube). Not 1: egobox-gp
    /// draws a single extra start from the operating system's entropy, so runs would not
    /// repeat.
    pub gp_starts: usize,
}

impl Default for BoConfig {
    fn default() -> Self {
        BoConfig { batch: 5, kpls_dim: 3, candidates: 1000, max_points: 250, gp_starts: 0 }
    }
}

/// Every learner parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// The learner. Every learner has the budget of `evolution`: population × generations
    /// evaluations, asked for in batches of the population's size.
    pub learner: LearnerName,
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
        let e = &self.evolution;
        if e.population < 2 || e.population > 100_000 {
            return Err(format!("evolution.population must be 2 to 100000, not {}", e.population));
        }
        if e.tournament_size == 0 {
            return Err("evolution.tournament_size must be at least 1".into());
        }
        if e.elitism >= e.population {
            return Err(format!("evolution.elitism ({}) must be below the population ({})", e.elitism, e.population));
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
        let d = self.diagnostics.mover_displacement_m;
        if !(d.is_finite() && d >= 0.0) {
            return Err(format!("diagnostics.mover_displacement_m must be a distance ≥ 0 in metres, not {d}"));
        }
        let x = &self.direct;
        for (name, v) in [
            ("direct.oscillator_weight_limit", x.oscillator_weight_limit),
            ("direct.output_weight_limit", x.output_weight_limit),
            ("direct.bias_limit", x.bias_limit),
            ("direct.coupling_limit", x.coupling_limit),
        ] {
            if !(0.0..=protocol::controller::MAX_PARAMETER).contains(&v) {
                return Err(format!("{name} must be a number from 0 to {:e}, not {v}", protocol::controller::MAX_PARAMETER));
            }
        }
        let c = &self.cmaes;
        if !(c.initial_sigma.is_finite() && c.initial_sigma > 0.0) {
            return Err(format!("cmaes.initial_sigma must be a positive number, not {}", c.initial_sigma));
        }
        if !(c.boundary_penalty.is_finite() && c.boundary_penalty >= 0.0) {
            return Err(format!("cmaes.boundary_penalty must be a number ≥ 0, not {}", c.boundary_penalty));
        }
        let g = &self.nsga2;
        if !(0.0..=1.0).contains(&g.crossover_probability) {
            return Err(format!("nsga2.crossover_probability must be a probability in [0, 1], not {}", g.crossover_probability));
        }
        for (name, v) in [("nsga2.crossover_eta", g.crossover_eta), ("nsga2.mutation_eta", g.mutation_eta)] {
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
        if self.cppn.hidden_activations.is_empty() {
            return Err("cppn.hidden_activations must list at least one activation".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_default_file_equals_the_built_in_defaults() {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../experiments/default.toml")).unwrap();
        let file: ExperimentConfig = toml::from_str(&text).unwrap();
        assert_eq!(file, ExperimentConfig::default());
        file.validate().unwrap();
    }

    #[test]
    fn the_paper_learner_and_the_ablation_variants_state_every_key() {
        // They must not follow the defaults when those change: every key of every learner
        // section is in the file.
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../experiments");
        let defaults = toml::Value::try_from(ExperimentConfig::default()).unwrap();
        let mut files = vec![format!("{dir}/paper-learner.toml")];
        for entry in std::fs::read_dir(format!("{dir}/ablation")).unwrap() {
            let path = entry.unwrap().path().display().to_string();
            if path.ends_with(".toml") && !path.ends_with("-profile.toml") {
                files.push(path);
            }
        }
        assert!(files.len() > 5, "{files:?}");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            let parsed: ExperimentConfig = toml::from_str(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
            parsed.validate().unwrap();
            let value: toml::Value = toml::from_str(&text).unwrap();
            for section in ["evolution", "mutation", "species", "cppn", "substrate"] {
                let keys = |v: &toml::Value| v[section].as_table().unwrap().keys().cloned().collect::<Vec<_>>();
                assert_eq!(keys(&value), keys(&defaults), "{file} [{section}]");
            }
        }
        let paper: ExperimentConfig = toml::from_str(&std::fs::read_to_string(format!("{dir}/paper-learner.toml")).unwrap()).unwrap();
        assert_eq!((paper.mutation.weight_sigma, paper.substrate.oscillator_weights), (0.8, OscillatorWeights::Independent));
    }

    #[test]
    fn partial_files_keep_defaults_and_unknown_keys_are_refused() {
        let c: ExperimentConfig = toml::from_str("[evolution]\ngenerations = 7\n").unwrap();
        assert_eq!(c.evolution.generations, 7);
        assert_eq!(c.evolution.population, 20);
        assert!(toml::from_str::<ExperimentConfig>("[evolution]\ngenerashuns = 7\n").is_err());
        let mut bad = ExperimentConfig::default();
        bad.evolution.mutation_probability = 1.5;
        assert!(bad.validate().unwrap_err().contains("mutation_probability"));
    }
}
