//! HyperNEAT's own config sections: `[experiment.mutation]`, `[experiment.species]`,
//! `[experiment.cppn]` and `[experiment.substrate]` (the keys users write; [`crate::config`]
//! composes them into the experiment config).

use super::activation::Activation;
use crate::config::{CouplingWeights, OscillatorWeights};
use serde::{Deserialize, Serialize};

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
