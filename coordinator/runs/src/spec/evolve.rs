//! `coordinator evolve`'s spec: the body evolution's flags, as data.

use super::{Settings, Shorter};
use crate::config::EvaluationConfig;
use crate::evolve::{EvolveConfig, Inheritance};
use anyhow::{Context, bail};
#[cfg(feature = "clap")]
use learn::body::by_name;
use learn::body::{Aggregate, EvolutionSettings, Promote, Reads, Rung, Selection};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::PathBuf;

/// `coordinator evolve`: bodies that evolve, each newborn learning in its infancy.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct EvolveSpec {
    /// Target direction(s) in degrees; a body learns once per target, and its fitness is the
    /// mean of what it learned.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_hyphen_values = true, value_delimiter = ',', required = true)
    )]
    pub target: Vec<f64>,
    /// μ: the bodies that survive each generation, and the random bodies of generation 0
    /// [default: 20].
    #[cfg_attr(feature = "clap", arg(long))]
    pub bodies: Option<usize>,
    /// λ: the newborns of each later generation [default: 10].
    #[cfg_attr(feature = "clap", arg(long))]
    pub offspring: Option<usize>,
    /// Generations, counting the random bodies as generation 0 [default: 15: the initial
    /// bodies and 14 generations of newborns].
    #[cfg_attr(feature = "clap", arg(long))]
    pub body_generations: Option<u32>,
    /// At most this many evaluations in all, every infancy counted: the evolution ends after
    /// the last generation that fits [default: 0, no bound but --body-generations].
    #[cfg_attr(feature = "clap", arg(long))]
    pub max_evaluations: Option<usize>,
    /// Infancies each newborn learns, with independent seeds; its fitness aggregates them
    /// (--aggregate) [default: 1].
    #[cfg_attr(feature = "clap", arg(long))]
    pub infancies: Option<usize>,
    /// How a body's infancies make its fitness: mean, or quantile (--quantile, a lower one
    /// favours bodies that learn well every time) [default: mean].
    #[cfg_attr(feature = "clap", arg(long, value_parser = by_name::<Aggregate>))]
    pub aggregate: Option<Aggregate>,
    /// The quantile of --aggregate quantile [default: 0.25].
    #[cfg_attr(feature = "clap", arg(long))]
    pub quantile: Option<f64>,
    /// Re-measure survivors: each generation a survivor learns once more with a fresh seed,
    /// until its fitness is read from this many infancies [default: 0, never].
    #[cfg_attr(feature = "clap", arg(long))]
    pub remeasure_cap: Option<usize>,
    /// Re-measure only the fittest this many survivors a generation [default: 0, all under
    /// the cap].
    #[cfg_attr(feature = "clap", arg(long))]
    pub remeasure_best: Option<usize>,
    /// Lamarckian: each newborn also learns once from scratch, beside its inherited infancies.
    #[cfg_attr(feature = "clap", arg(long))]
    pub scratch_infancy: bool,
    /// Lamarckian: which infancies selection reads: inherited, scratch (needs
    /// --scratch-infancy) or all [default: inherited].
    #[cfg_attr(feature = "clap", arg(long, value_parser = by_name::<Reads>))]
    pub selection_reads: Option<Reads>,
    /// Survivor selection: plus, (μ + λ) on fitness; age_fitness, the Pareto fronts of
    /// fitness and age (generations since birth), which protects newborns [default: plus].
    #[cfg_attr(feature = "clap", arg(long, value_parser = by_name::<Selection>))]
    pub selection: Option<Selection>,
    /// A newborn whose layout equals a living body's is bred again.
    #[cfg_attr(feature = "clap", arg(long))]
    pub distinct: bool,
    /// Evaluations of each newborn's learner, per target (its infancy; with --rung, the last
    /// rung).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 50))]
    #[serde(default = "fifty")]
    pub infancy_evaluations: usize,
    /// A cheap rung before the full infancy, as EVALUATIONSxSECONDS (`10x20`: 10 evaluations
    /// of 20 s, from scratch). Every newborn learns the first rung; the fittest --promote of
    /// each rung's bodies learn the next, and the full infancy (--infancy-evaluations of
    /// --duration) last. A generation breeds enough newborns that --offspring (generation 0:
    /// --bodies) finish it; only those can survive. Repeatable, cheapest first [default:
    /// none, every newborn learns the full infancy].
    #[cfg_attr(feature = "clap", arg(long = "rung", value_name = "NxSECONDS", value_parser = Rung::parse))]
    #[serde(rename = "rung", deserialize_with = "rungs")]
    pub rungs: Vec<Rung>,
    /// The share of a rung's bodies that goes on to the next, as a fraction [default with
    /// --rung: 1/3].
    #[cfg_attr(feature = "clap", arg(long, value_parser = Promote::parse))]
    pub promote: Option<Promote>,
    /// At most this many hours simulated in all (settling and duration of every evaluation
    /// simulated; a cache hit costs nothing): the evolution ends after the last generation
    /// that fits. Deterministic, unlike CPU time [default: no bound].
    #[cfg_attr(feature = "clap", arg(long, conflicts_with = "max_simulated_seconds"))]
    pub max_simulated_hours: Option<f64>,
    /// --max-simulated-hours in seconds, for an exact bound (122000: 2,000 evaluations of
    /// 60 s and 1 s of settling).
    #[cfg_attr(feature = "clap", arg(long))]
    pub max_simulated_seconds: Option<f64>,
    /// What a newborn's learner starts from: darwinian, from scratch (only the body is
    /// inherited); lamarckian, from what its fitter parent learned: the parent's best
    /// controllers on the same target, mapped onto the child's hinges by their places in the
    /// tree, are its first evaluations; with HyperNEAT, the child's first generation is the
    /// parent's CPPNs (its champions, then the generation it had bred next).
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "darwinian"))]
    pub inheritance: Inheritance,
    /// Lamarckian: how many of the parent's best controllers (HyperNEAT: champion CPPNs) the
    /// child evaluates first (counted in its budget; a run keeps its best three).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 3))]
    #[serde(default = "three")]
    pub inherited_samples: usize,
    /// The evolution's one seed (bodies, and every infancy's seed, derived per body and target).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 1))]
    #[serde(default = "super::one")]
    pub seed: u64,
    /// Seconds per evaluation after settling (default: the sim profile's, 60).
    #[cfg_attr(feature = "clap", arg(long))]
    pub duration: Option<f64>,
    /// The learner of every infancy: default bo (without --config), the most sample-efficient
    /// of the five in docs/results/learners. Also: `--set evolution.KEY=VALUE` changes the
    /// body evolution's settings (e.g. evolution.crossover_rate=0.3,
    /// evolution.operators.limits.max_modules=12).
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(skip)]
    pub settings: Settings,
    /// The evolution's folder: evolve.toml, evolution.bin, bodies.csv, generations.csv,
    /// infancy/ (a run folder per newborn and target) and best/.
    #[cfg_attr(feature = "clap", arg(long))]
    pub out: PathBuf,
    /// Continue the evolution in OUT from its checkpoint (and each infancy from its own): the
    /// result is the same as an evolution never interrupted.
    #[cfg_attr(feature = "clap", arg(long))]
    pub resume: bool,
    /// Simulate every evaluation (see `run --no-cache`).
    #[cfg_attr(feature = "clap", arg(long))]
    pub no_cache: bool,
}

fn fifty() -> usize {
    50
}

fn three() -> usize {
    3
}

/// Rungs as the command line writes them (`10x20`), or as evolve.toml stores them.
fn rungs<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Rung>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Given {
        Text(String),
        Rung(Rung),
    }
    Vec::<Given>::deserialize(d)?
        .into_iter()
        .map(|g| match g {
            Given::Text(t) => Rung::parse(&t).map_err(serde::de::Error::custom),
            Given::Rung(r) => Ok(r),
        })
        .collect()
}

impl EvolveSpec {
    /// The evolution's config: the learner's settings resolved (an infancy learns with BO
    /// unless told otherwise; `--set evolution.KEY=VALUE` reaches the body evolution), the
    /// body evolution's settings over the stored ones on resume, all validated.
    pub fn config(&self) -> anyhow::Result<EvolveConfig> {
        let mut evolution = self.evolution_settings()?;
        let settings = self.settings.infancy_default();
        let (experiment, profile) = settings.resolve(&Shorter::duration_only(self.duration), &mut |assignment, rest| match assignment.split_once('.') {
            Some(("evolution", _)) => {
                evolution = protocol::settings::set(&evolution, rest).map_err(anyhow::Error::msg)?;
                Ok(())
            }
            _ => bail!("`--set {assignment}`: the key starts with experiment., profile. or evolution. (e.g. evolution.crossover_rate=0.3)"),
        })?;
        let config = EvolveConfig {
            seed: self.seed,
            targets: self.target.clone(),
            infancy_evaluations: self.infancy_evaluations,
            inheritance: self.inheritance,
            inherited_samples: self.inherited_samples,
            evolution,
            experiment,
            profile,
            evaluation: EvaluationConfig { cache: !self.no_cache },
        };
        config.validate().context("the evolve config")?;
        Ok(config)
    }

    /// The body evolution's settings: on resume, the stored evolution's, so an evolution
    /// resumes with the command that started it even where a default has changed since (the
    /// body limits, issue 34); else the defaults; then what the flags give.
    fn evolution_settings(&self) -> anyhow::Result<EvolutionSettings> {
        let mut e = if self.resume && crate::evolve::is_evolution(&self.out) {
            crate::evolve::read_config(&self.out)?.evolution
        } else {
            EvolutionSettings::default()
        };
        let set =
            |field: &mut usize, value: Option<usize>| value.into_iter().for_each(|v| *field = v);
        set(&mut e.bodies, self.bodies);
        set(&mut e.offspring, self.offspring);
        set(&mut e.max_evaluations, self.max_evaluations);
        set(&mut e.infancies, self.infancies);
        set(&mut e.remeasure_cap, self.remeasure_cap);
        set(&mut e.remeasure_best, self.remeasure_best);
        e.body_generations = self.body_generations.unwrap_or(e.body_generations);
        e.aggregate = self.aggregate.unwrap_or(e.aggregate);
        e.quantile = self.quantile.unwrap_or(e.quantile);
        e.selection_reads = self.selection_reads.unwrap_or(e.selection_reads);
        e.selection = self.selection.unwrap_or(e.selection);
        e.scratch_infancy |= self.scratch_infancy;
        e.distinct |= self.distinct;
        if !self.rungs.is_empty() {
            e.rungs = self.rungs.clone();
        }
        e.promote = self
            .promote
            .or(e.promote)
            .or((!e.rungs.is_empty()).then_some(Promote { numerator: 1, denominator: 3 }));
        if let (Some(_), Some(_)) = (self.max_simulated_hours, self.max_simulated_seconds) {
            bail!("--max-simulated-hours and --max-simulated-seconds: give one of them");
        }
        if let Some(hours) = self.max_simulated_hours {
            if !(hours.is_finite() && hours >= 0.0) {
                bail!("--max-simulated-hours {hours}: expected a number of hours, 0 for no bound");
            }
            e.max_simulated_seconds = hours * 3600.0;
        }
        if let Some(seconds) = self.max_simulated_seconds {
            if !(seconds.is_finite() && seconds >= 0.0) {
                bail!(
                    "--max-simulated-seconds {seconds}: expected a number of seconds, 0 for no bound"
                );
            }
            e.max_simulated_seconds = seconds;
        }
        Ok(e)
    }
}
