//! The typed specs of `coordinator run`, `suite`, `evolve` and `relearn`: what each command's
//! flags say, as data. The command line parses its flags into them (with the `clap`
//! feature, each spec is its command's arguments, help included); the Python package builds
//! them from keyword arguments. Each spec turns itself into the planned runs (or the
//! evolution's config) that [`crate::run::pool::Pool`] and [`crate::evolve::evolve`] take,
//! refusing what the command line refuses, with the same messages.

mod evolve;
mod relearn;

pub use evolve::EvolveSpec;
pub use relearn::RelearnSpec;

use crate::config::{EvaluationConfig, ExperimentConfig};
use crate::run::pool::{self, PlannedRun};
use crate::run::{GenerationSummary, RunConfig, RunOutcome};
use crate::suite::SuiteConfig;
use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Overrides that shorten an experiment.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct Shorter {
    /// Generations per run (default: the config's, 300 as in the paper).
    #[cfg_attr(feature = "clap", arg(long))]
    pub generations: Option<u32>,
    /// Population size (default: the config's, 20 as in the paper).
    #[cfg_attr(feature = "clap", arg(long))]
    pub population: Option<usize>,
    /// Seconds per evaluation after settling (default: the sim profile's, 60).
    #[cfg_attr(feature = "clap", arg(long))]
    pub duration: Option<f64>,
}

impl Shorter {
    /// Only the evaluations' duration (a body's infancy sets its own generations and population).
    pub fn duration_only(duration: Option<f64>) -> Shorter {
        Shorter { generations: None, population: None, duration }
    }

    pub fn apply(&self, experiment: &mut ExperimentConfig, profile: &mut protocol::SimProfile) {
        if let Some(g) = self.generations {
            experiment.evolution.generations = g;
        }
        if let Some(n) = self.population {
            experiment.evolution.population = n;
        }
        if let Some(d) = self.duration {
            profile.timing.duration_seconds = d;
        }
    }
}

/// The learner's and the simulation's settings.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// The learner (default: the config's `learner`, hyperneat). Every learner gets the
    /// same budget, population × generations evaluations, in batches of the population.
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub learner: Option<crate::config::LearnerName>,
    /// The fitness the learner optimises (default: the config's `fitness`, directed, the
    /// paper's Eq. 1-5; projection is the distance along the target only).
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub fitness: Option<learn::fitness::FitnessName>,
    /// An experiment config TOML file (see experiments/default.toml).
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE.toml"))]
    pub config: Option<PathBuf>,
    /// A sim profile TOML file (`worker profile` prints the default).
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE.toml"))]
    pub profile: Option<PathBuf>,
    /// Change one setting, after --config, --learner and --profile: `experiment.SECTION.KEY=VALUE`
    /// (e.g. experiment.mutation.weight_sigma=0.2) or `profile.SECTION.KEY=VALUE` (e.g.
    /// profile.servo.p_gain=2). Repeatable; stored in config.toml like every setting.
    #[cfg_attr(feature = "clap", arg(long = "set", value_name = "KEY=VALUE"))]
    pub set: Vec<String>,
}

impl Settings {
    /// The experiment config and sim profile: the defaults, then --config, --profile, the
    /// shortening flags, --learner and each --set in order. A --set key that starts neither
    /// with `experiment.` nor `profile.` goes to `other` (a command's own sections), which
    /// refuses it or applies it.
    pub fn resolve(
        &self,
        shorter: &Shorter,
        other: &mut dyn FnMut(&str, &str) -> anyhow::Result<()>,
    ) -> anyhow::Result<(ExperimentConfig, protocol::SimProfile)> {
        let mut experiment = match &self.config {
            None => ExperimentConfig::default(),
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading {}", p.display()))?;
                toml::from_str(&text)
                    .with_context(|| format!("{}: not a valid experiment config", p.display()))?
            }
        };
        let mut sim = sim_profile(self.profile.as_deref())?;
        shorter.apply(&mut experiment, &mut sim);
        if let Some(l) = self.learner {
            experiment.learner = l;
        }
        if let Some(f) = self.fitness {
            experiment.fitness = f;
        }
        for assignment in &self.set {
            match assignment.split_once('.') {
                Some(("experiment", rest)) => {
                    experiment =
                        protocol::settings::set(&experiment, rest).map_err(anyhow::Error::msg)?
                }
                Some(("profile", rest)) => {
                    sim = protocol::settings::set(&sim, rest).map_err(anyhow::Error::msg)?
                }
                _ => other(assignment, assignment.split_once('.').map_or("", |(_, rest)| rest))?,
            }
        }
        experiment.validate().map_err(anyhow::Error::msg).context("the experiment config")?;
        sim.validate()?;
        Ok((experiment, sim))
    }

    /// An infancy's learner where none is given: BO, unless a config file names one.
    fn infancy_default(&self) -> Settings {
        let mut settings = self.clone();
        if settings.learner.is_none() && settings.config.is_none() {
            settings.learner = Some(crate::config::LearnerName::INFANCY);
        }
        settings
    }
}

/// The sim profile of `--profile FILE`, or the default.
pub fn sim_profile(file: Option<&Path>) -> anyhow::Result<protocol::SimProfile> {
    file.map_or_else(
        || Ok(protocol::SimProfile::default()),
        |f| Ok(protocol::files::load_profile(f)?),
    )
}

/// The name a command's evaluations go under on the cluster: OUT's last component.
pub fn experiment_name(out: &Path, default: &str) -> String {
    out.file_name().map_or(default.into(), |n| n.to_string_lossy().into_owned())
}

/// `coordinator run`: one robot learning towards one or several targets.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct RunSpec {
    /// A built-in robot name or the path of a robot file.
    pub robot: String,
    /// Target direction(s) in degrees relative to the robot's heading; + is to its left.
    /// Several, comma-separated, run at once, each in OUT/<robot>_t<target>_s<seed>/.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_hyphen_values = true, value_delimiter = ',', required = true)
    )]
    pub target: Vec<f64>,
    /// The run's one seed: the same seed and config give the same run. It is printed at
    /// the start and stored in config.toml.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 1))]
    #[serde(default = "one")]
    pub seed: u64,
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(skip)]
    pub shorter: Shorter,
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(skip)]
    pub settings: Settings,
    /// The folder of the run folders: each run, one per target, goes into
    /// OUT/<robot>_t<target>_s<seed>/ (as a suite's do). An existing run is refused unless
    /// --resume.
    #[cfg_attr(feature = "clap", arg(long))]
    pub out: PathBuf,
    /// Continue the run(s) in OUT from their last checkpoint, with the same flags; the
    /// result is the same as a run never interrupted.
    #[cfg_attr(feature = "clap", arg(long))]
    pub resume: bool,
    /// Simulate every evaluation, even one whose request (body, controller bits, target,
    /// profile) the run has already evaluated: an elite, an unmutated clone. The run is
    /// the same either way; only the simulations counted in generations.csv differ.
    #[cfg_attr(feature = "clap", arg(long))]
    pub no_cache: bool,
}

fn one() -> u64 {
    1
}

impl RunSpec {
    /// The runs, one per target, each in OUT/<robot>_t<target>_s<seed>/. Refused: a target
    /// outside ±360°, a robot the profile cannot build, OUT that is itself a run folder, and
    /// an existing run without `resume`.
    pub fn plan(&self) -> anyhow::Result<Vec<PlannedRun>> {
        let (experiment, sim) = self.settings.resolve(&self.shorter, &mut |key, _| bail!("`--set {key}`: the key starts with experiment. or profile. (e.g. experiment.mutation.weight_sigma=0.2)"))?;
        let target = &self.target;
        if target.is_empty() {
            bail!("--target: give at least one target direction in degrees");
        }
        if target.iter().any(|t| !(t.is_finite() && t.abs() <= 360.0)) {
            bail!("--target {target:?}: expected degrees in [-360, 360]");
        }
        let body = protocol::robot_file::load(&self.robot)?;
        protocol::Layout::for_profile(&body, &sim)?;
        let out = &self.out;
        let runs: Vec<PlannedRun> = target
            .iter()
            .map(|&t| {
                let name = pool::run_name(&body.name, t, self.seed);
                let folder = out.join(&name);
                let config = RunConfig {
                    robot: body.name.clone(),
                    target_deg: t,
                    seed: self.seed,
                    experiment: experiment.clone(),
                    profile: sim.clone(),
                    evaluation: EvaluationConfig { cache: !self.no_cache },
                    inherited: Default::default(),
                };
                PlannedRun { name, config, body: body.clone(), out: folder, resume: self.resume }
            })
            .collect();
        if out.join("config.toml").exists() {
            let parent =
                out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            bail!(
                "{} is itself a run folder: --out names the folder that holds the run folders (<robot>_t<target>_s<seed>/); for this run, pass --out {}",
                out.display(),
                parent.display()
            );
        }
        for r in &runs {
            if r.out.join("config.toml").exists() && !self.resume {
                bail!(
                    "{} already holds a run; add --resume to continue it, or choose another --out",
                    r.out.display()
                );
            }
        }
        Ok(runs)
    }
}

/// `coordinator suite`: the grid of a suite file.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct SuiteSpec {
    /// The suite file: [suite] robots, targets, repeats, first_seed; optional
    /// [experiment.*] and [profile.*] tables.
    pub file: PathBuf,
    /// The suite folder.
    #[cfg_attr(feature = "clap", arg(long))]
    pub out: PathBuf,
    /// Continue the suite in OUT; refused if the (overridden) config differs from the stored one.
    #[cfg_attr(feature = "clap", arg(long))]
    pub resume: bool,
    /// Only these robots (comma-separated).
    #[cfg_attr(feature = "clap", arg(long, value_delimiter = ','))]
    pub robots: Option<Vec<String>>,
    /// Only these targets (comma-separated degrees).
    #[cfg_attr(feature = "clap", arg(long, value_delimiter = ',', allow_hyphen_values = true))]
    pub targets: Option<Vec<f64>>,
    /// Repeats (seeds first_seed, first_seed + 1, ...).
    #[cfg_attr(feature = "clap", arg(long))]
    pub repeats: Option<u32>,
    /// Simulate every evaluation, as `[evaluation] cache = false` in the suite file (see
    /// `run --no-cache`).
    #[cfg_attr(feature = "clap", arg(long))]
    pub no_cache: bool,
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(skip)]
    pub shorter: Shorter,
}

impl SuiteSpec {
    /// Every run of the (overridden) grid, and the suite folder prepared (suite.toml
    /// stored, or on `resume` compared with the stored one).
    pub fn plan(&self) -> anyhow::Result<Vec<PlannedRun>> {
        let (file, out, resume) = (&self.file, &self.out, self.resume);
        let mut suite = SuiteConfig::load_for(file, out, resume)?;
        if let Some(r) = &self.robots {
            suite.suite.robots = r.clone();
        }
        if let Some(t) = &self.targets {
            suite.suite.targets = t.clone();
        }
        if let Some(n) = self.repeats {
            suite.suite.repeats = n;
        }
        if self.no_cache {
            suite.evaluation.cache = false;
        }
        self.shorter.apply(&mut suite.experiment, &mut suite.profile);
        suite.validate().with_context(|| format!("{}", file.display()))?;
        let base = file.parent().unwrap_or(Path::new("."));
        let mut runs = suite.plan(out, base)?;
        crate::suite::prepare(&suite, out, resume)?;
        for r in &mut runs {
            r.resume = resume;
        }
        Ok(runs)
    }
}

/// What one run of a command gave: its folder, its best, and its history.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub name: String,
    pub folder: PathBuf,
    pub body: protocol::Body,
    pub target_deg: f64,
    /// Every generation's summary, as generations.csv holds them.
    pub history: Vec<GenerationSummary>,
    /// The best three individuals seen, best first (empty if no generation ended).
    pub champions: Vec<crate::run::Champion>,
    /// Whether the run was stopped before its last generation.
    pub interrupted: bool,
    /// Why the learner stopped before the budget was spent, if it did.
    pub learner_stopped: Option<String>,
}

impl RunResult {
    pub fn new(run: &PlannedRun, outcome: RunOutcome) -> RunResult {
        RunResult {
            name: run.name.clone(),
            folder: run.out.clone(),
            body: run.body.clone(),
            target_deg: run.config.target_deg,
            history: outcome.summaries,
            champions: outcome.champions,
            interrupted: outcome.interrupted,
            learner_stopped: outcome.learner_stopped,
        }
    }

    /// The line the command line prints when the run ends; None before its first generation.
    pub fn summary_line(&self) -> Option<String> {
        let (a, b) = (self.history.first()?, self.history.last()?);
        // A learner without elites (BO, CMA-ES) can end below its best batch.
        let ever = self.history.iter().map(|s| s.best_fitness).fold(f64::NEG_INFINITY, f64::max);
        Some(format!(
            "{}: generation 0 best {:.4} (δ {:.1}°), generation {} best {:.4} (δ {:.1}°, distProjection {:.3} m), best ever {ever:.4}; {} evaluations ({} simulated, the rest cached) in {:.0} s{} -> {}",
            self.name,
            a.best_fitness,
            a.best_delta_deg,
            b.generation,
            b.best_fitness,
            b.best_delta_deg,
            b.best_dist_projection,
            b.evaluations,
            b.simulations,
            b.wall_seconds,
            if self.interrupted { " (stopped early)" } else { "" },
            self.folder.display()
        ))
    }
}
