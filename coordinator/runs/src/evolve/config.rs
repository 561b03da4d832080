//! `evolve.toml`'s config, what an infancy costs, and the infancy's learner settings.

use crate::config::{EvaluationConfig, ExperimentConfig};
use anyhow::{Context, bail};
use learn::body::{EvolutionSettings, Reads};
use protocol::SimProfile;
use serde::{Deserialize, Serialize};

/// What a newborn's learner starts from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Inheritance {
    /// Every learner starts from scratch: only the body is inherited.
    #[default]
    Darwinian,
    /// The child's learner starts from what its fitter parent learned on the same target: on
    /// the direct encoding, the parent's best controllers, mapped onto the child's hinges by
    /// their places in the tree ([`learn::body::map_controller`]), are its first
    /// evaluations; HyperNEAT's first generation is the parent's CPPNs.
    Lamarckian,
}

/// Everything an evolution uses: written as `evolve.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvolveConfig {
    /// The one seed: bodies, and (derived per body and target) every infancy's.
    pub seed: u64,
    /// Target angles (degrees); a body learns once per target, and its fitness is the mean.
    pub targets: Vec<f64>,
    /// Evaluations per body and target.
    pub infancy_evaluations: usize,
    pub inheritance: Inheritance,
    /// Lamarckian: how many of the parent's best controllers (its run's champions, of which a
    /// run keeps three) the child evaluates first, counted in its budget; for HyperNEAT, how
    /// many of the parent's champion CPPNs lead the child's first generation.
    #[serde(default = "default_inherited_samples")]
    pub inherited_samples: usize,
    pub evolution: EvolutionSettings,
    /// The learner's settings; its population and generations are set from
    /// `infancy_evaluations` (see [`EvolveConfig::infancy_experiment`]).
    pub experiment: ExperimentConfig,
    pub profile: SimProfile,
    #[serde(default)]
    pub evaluation: EvaluationConfig,
}

pub(super) fn default_inherited_samples() -> usize {
    3
}

impl EvolveConfig {
    pub fn validate(&self) -> anyhow::Result<()> {
        self.evolution.validate().map_err(anyhow::Error::msg).context("evolution")?;
        if self.targets.is_empty()
            || self.targets.iter().any(|t| !(t.is_finite() && t.abs() <= 360.0))
        {
            bail!(
                "targets {:?}: expected at least one angle in degrees in [-360, 360]",
                self.targets
            );
        }
        if self.infancy_evaluations == 0 {
            bail!("infancy_evaluations must be at least 1");
        }
        let e = &self.evolution;
        if self.inheritance == Inheritance::Darwinian
            && (e.scratch_infancy || e.selection_reads != Reads::Inherited)
        {
            bail!(
                "evolution.scratch_infancy and evolution.selection_reads are for Lamarckian evolutions: a Darwinian body learns every infancy from scratch"
            );
        }
        let settle = self.profile.settle_steps() as f64 / f64::from(self.profile.physics.step_hz);
        for (k, rung) in e.rungs.iter().enumerate() {
            if rung.duration_seconds < settle {
                bail!(
                    "evolution.rungs: rung {} ({rung}) lasts {} s, under the settling time ({settle} s): a shorter evaluation measures the fall, not the gait",
                    k + 1,
                    rung.duration_seconds
                );
            }
            infancy_experiment(&self.experiment, rung.evaluations)
                .validate()
                .map_err(anyhow::Error::msg)
                .with_context(|| format!("rung {} ({rung})'s experiment config", k + 1))?;
        }
        if e.screened() && self.lamarckian() {
            bail!(
                "evolution.rungs with --inheritance lamarckian: a cheap rung would measure the parent's inherited gait rather than the newborn's body; rungs are for Darwinian evolutions"
            );
        }
        let first = self.cost(0, 0);
        if e.max_evaluations > 0 && first.evaluations > e.max_evaluations {
            bail!(
                "evolution.max_evaluations {}: generation 0 alone needs {} ({} bodies x {} infancies x {} targets x {} evaluations{})",
                e.max_evaluations,
                first.evaluations,
                e.bodies,
                self.newborn_infancies(),
                self.targets.len(),
                self.infancy_evaluations,
                if e.screened() { ", and the rungs before" } else { "" }
            );
        }
        if e.max_simulated_seconds > 0.0 && first.simulated_seconds > e.max_simulated_seconds {
            bail!(
                "evolution.max_simulated_seconds {}: generation 0 alone may simulate {} s",
                e.max_simulated_seconds,
                first.simulated_seconds
            );
        }
        self.infancy_experiment()
            .validate()
            .map_err(anyhow::Error::msg)
            .context("the infancy's experiment config")?;
        self.profile.validate()?;
        Ok(())
    }

    /// The learner's config for one infancy: a budget of exactly `infancy_evaluations`, as
    /// generations of the largest population that divides it and is at most the config's
    /// (50 evaluations with population 20: 5 generations of 10).
    pub fn infancy_experiment(&self) -> ExperimentConfig {
        infancy_experiment(&self.experiment, self.infancy_evaluations)
    }

    /// The seed of body `id`'s first infancy on target `t` (its index): different for every
    /// run, the same on every machine.
    pub fn infancy_seed(&self, id: u32, t: usize) -> u64 {
        use protocol::fnv::{FNV_OFFSET, fnv1a};
        fnv1a(
            &(t as u64).to_le_bytes(),
            fnv1a(&id.to_le_bytes(), fnv1a(&self.seed.to_le_bytes(), FNV_OFFSET)),
        )
    }

    /// The seed of body `id`'s infancy `index` on target `t`: infancy 0's is
    /// [`EvolveConfig::infancy_seed`], as before there were several.
    pub fn infancy_seed_of(&self, id: u32, t: usize, index: u32) -> u64 {
        match index {
            0 => self.infancy_seed(id, t),
            i => protocol::fnv::fnv1a(&u64::from(i).to_le_bytes(), self.infancy_seed(id, t)),
        }
    }

    /// The infancies a newborn learns.
    pub(super) fn newborn_infancies(&self) -> usize {
        self.evolution.infancies
            + usize::from(
                self.inheritance == Inheritance::Lamarckian && self.evolution.scratch_infancy,
            )
    }

    /// The most a generation spends: its newborns' rungs and full infancies (generation 0:
    /// enough for μ to finish; later, λ), and `remeasured` survivors' infancies, on every
    /// target, with no cache hit.
    pub(super) fn cost(&self, generation: u32, remeasured: usize) -> Cost {
        let e = &self.evolution;
        let sizes = e.cohorts(if generation == 0 { e.bodies } else { e.offspring });
        let targets = self.targets.len();
        let mut cost = Cost { evaluations: 0, simulated_seconds: 0.0 };
        for (rung, &bodies) in e.rungs.iter().zip(&sizes) {
            cost.evaluations += bodies * targets * rung.evaluations;
            cost.simulated_seconds += (bodies * targets * rung.evaluations) as f64
                * self.evaluation_seconds(rung.duration_seconds);
        }
        let full = (sizes[sizes.len() - 1] * self.newborn_infancies() + remeasured)
            * targets
            * self.infancy_evaluations;
        cost.evaluations += full;
        cost.simulated_seconds +=
            full as f64 * self.evaluation_seconds(self.profile.timing.duration_seconds);
        cost
    }

    /// The most the next generation spends, with `remeasured` survivors learning again.
    pub(super) fn next_cost(&self, remeasured: usize) -> Cost {
        self.cost(1, remeasured)
    }

    /// The seconds one evaluation of `duration` simulates: its settling steps and its
    /// duration's, as the simulator steps them.
    pub fn evaluation_seconds(&self, duration: f64) -> f64 {
        let mut profile = self.profile.clone();
        profile.timing.duration_seconds = duration;
        (profile.settle_steps() + profile.duration_steps()) as f64
            / f64::from(profile.physics.step_hz)
    }

    /// The seed of body `id`'s cheap rung `rung` on target `t`: apart from every infancy's.
    pub fn rung_seed(&self, id: u32, t: usize, rung: usize) -> u64 {
        use protocol::fnv::fnv1a;
        fnv1a(&(rung as u64).to_le_bytes(), fnv1a(b"rung", self.infancy_seed(id, t)))
    }

    pub(super) fn lamarckian(&self) -> bool {
        self.inheritance == Inheritance::Lamarckian
    }
}

/// What a generation spends, at most.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Cost {
    pub(super) evaluations: usize,
    pub(super) simulated_seconds: f64,
}

/// `experiment` with a budget of exactly `n` evaluations, as generations of the largest
/// population that divides it and is at most the config's.
pub fn infancy_experiment(experiment: &ExperimentConfig, n: usize) -> ExperimentConfig {
    let mut experiment = experiment.clone();
    let population = (1..=experiment.evolution.population.min(n))
        .rev()
        .find(|p| n.is_multiple_of(*p))
        .unwrap_or(1);
    experiment.evolution.population = population;
    experiment.evolution.generations = (n / population) as u32;
    experiment
}
