//! The config sections of the learners on the direct encoding: `[experiment.direct]` (the
//! encoding's box), `[experiment.cmaes]`, `[experiment.nsga2]` and `[experiment.bo]` (the keys
//! users write; [`crate::config`] composes them into the experiment config).

use crate::config::{CouplingWeights, OscillatorWeights};
use serde::{Deserialize, Serialize};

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
