//! `coordinator relearn`'s spec: which bodies learn again, and how.

use super::{Settings, Shorter};
use crate::config::EvaluationConfig;
use crate::relearn::{RelearnConfig, Source, gather, parse_seeds, prepare};
use crate::run::pool::PlannedRun;
use anyhow::{Context, bail};
use learn::body::BodyOperators;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// `coordinator relearn`: bodies learned again from scratch with fresh seeds.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct RelearnSpec {
    /// An evolution folder whose final population's fittest --top distinct bodies are learned
    /// again; `GROUP=DIR` puts it in a group (several evolutions may share one), else the
    /// folder's name is its group. Repeatable.
    #[cfg_attr(feature = "clap", arg(long, value_name = "[GROUP=]DIR"))]
    pub evolution: Vec<String>,
    /// Bodies taken from each evolution (a layout counted once).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 3))]
    #[serde(default = "three")]
    pub top: usize,
    /// A robot file or built-in robot to learn again; `GROUP=ROBOT` names its group (else
    /// "robots"). Repeatable.
    #[cfg_attr(feature = "clap", arg(long, value_name = "[GROUP=]ROBOT"))]
    pub robot: Vec<String>,
    /// The nine hand-made robots of the paper, as the group "handmade".
    #[cfg_attr(feature = "clap", arg(long))]
    pub handmade: bool,
    /// This many random bodies (distinct layouts, within the default body limits, grown as an
    /// evolution's generation 0 is), as the group "random": the control.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0))]
    pub random: usize,
    /// The seed the random bodies are drawn from.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 1))]
    #[serde(default = "super::one")]
    pub random_seed: u64,
    /// The learning seeds, each body once per seed: `101-105`, `1,2,7`.
    #[cfg_attr(feature = "clap", arg(long, default_value = "101-105"))]
    #[serde(default = "seeds")]
    pub seeds: String,
    /// The target direction in degrees.
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true, default_value_t = 20.0))]
    #[serde(default = "twenty")]
    pub target: f64,
    /// Evaluations of each run (an infancy, as `evolve --infancy-evaluations`).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 50))]
    #[serde(default = "fifty")]
    pub infancy_evaluations: usize,
    /// Seconds per evaluation after settling (default: the sim profile's, 60).
    #[cfg_attr(feature = "clap", arg(long))]
    pub duration: Option<f64>,
    /// The learner: default bo, as an evolution's infancy.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(skip)]
    pub settings: Settings,
    /// The folder: relearn.toml, bodies/, runs/, and the table relearn.md.
    #[cfg_attr(feature = "clap", arg(long))]
    pub out: PathBuf,
    /// Continue the relearning in OUT (each run from its checkpoint).
    #[cfg_attr(feature = "clap", arg(long))]
    pub resume: bool,
    /// Simulate every evaluation (see `run --no-cache`).
    #[cfg_attr(feature = "clap", arg(long))]
    pub no_cache: bool,
}

fn three() -> usize {
    3
}

fn seeds() -> String {
    "101-105".into()
}

fn twenty() -> f64 {
    20.0
}

fn fifty() -> usize {
    50
}

/// `GROUP=VALUE` or `VALUE` (its group `default`).
fn grouped(text: &str, default: impl FnOnce(&str) -> String) -> (String, String) {
    match text.split_once('=') {
        Some((g, v)) if !g.is_empty() && !g.contains('/') => (g.to_string(), v.to_string()),
        _ => (default(text), text.to_string()),
    }
}

impl RelearnSpec {
    /// The runs: every body of every source once per seed, in OUT/runs/, with OUT/bodies/
    /// and relearn.toml written (or on resume compared with the stored ones).
    pub fn plan(&self) -> anyhow::Result<Vec<PlannedRun>> {
        let seeds = parse_seeds(&self.seeds).map_err(anyhow::Error::msg).context("--seeds")?;
        let settings = self.settings.infancy_default();
        let (experiment, profile) =
            settings.resolve(&Shorter::duration_only(self.duration), &mut |assignment, _| {
                bail!("`--set {assignment}`: the key starts with experiment. or profile.")
            })?;
        let sources = self.sources()?;
        if self.infancy_evaluations == 0 {
            bail!("--infancy-evaluations must be at least 1");
        }
        let bodies = gather(&sources, &profile, &self.out)?;
        let experiment = crate::evolve::infancy_experiment(&experiment, self.infancy_evaluations);
        experiment.validate().map_err(anyhow::Error::msg).context("the learner's config")?;
        profile.validate()?;
        let config = RelearnConfig {
            target: self.target,
            seeds,
            infancy_evaluations: self.infancy_evaluations,
            experiment: experiment.clone(),
            profile,
            evaluation: EvaluationConfig { cache: !self.no_cache },
            bodies: bodies.iter().map(|(b, _)| b.clone()).collect(),
        };
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("creating {}", self.out.display()))?;
        let trees: Vec<protocol::Body> = bodies.into_iter().map(|(_, b)| b).collect();
        prepare(&config, &trees, &self.out, self.resume)
    }

    fn sources(&self) -> anyhow::Result<Vec<Source>> {
        let mut sources = Vec::new();
        for e in &self.evolution {
            let (group, dir) = grouped(e, |d| {
                std::path::Path::new(d)
                    .file_name()
                    .map_or("evolution".into(), |n| n.to_string_lossy().into_owned())
            });
            sources.push(Source::Evolution { group, dir: PathBuf::from(dir), top: self.top });
        }
        for r in &self.robot {
            let (group, robot) = grouped(r, |_| "robots".into());
            sources.push(Source::Robot { group, robot });
        }
        if self.handmade {
            sources.extend(
                protocol::robot_file::builtin_names()
                    .iter()
                    .map(|n| Source::Robot { group: "handmade".into(), robot: n.to_string() }),
            );
        }
        if self.random > 0 {
            sources.push(Source::Random {
                group: "random".into(),
                count: self.random,
                seed: self.random_seed,
                operators: BodyOperators::default(),
            });
        }
        if sources.is_empty() {
            bail!(
                "nothing to learn: give --evolution DIR, --robot ROBOT, --handmade or --random N"
            );
        }
        Ok(sources)
    }
}
