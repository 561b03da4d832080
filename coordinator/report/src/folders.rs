//! The runs a report reads: those a suite plans, the run folders of any folder, or the runs of
//! a folder of suites, each with its config and checkpoint.

use anyhow::{Context, bail};
use runs::config::LearnerName;
use runs::run::{Checkpoint, RunConfig};
use runs::suite::{SUITE_FILE, SuiteConfig};
use std::path::Path;

/// One run as the report sees it.
#[derive(Clone, Debug)]
pub struct RunState {
    pub name: String,
    pub robot: String,
    pub target_deg: f64,
    pub seed: u64,
    pub learner: LearnerName,
    /// Generations done, of how many; None when the run has no checkpoint yet.
    pub progress: Option<(u32, u32)>,
    /// The run's budget of evaluations.
    pub(super) budget: usize,
    pub(super) checkpoint: Option<Checkpoint>,
    pub(super) duration_seconds: f64,
}

impl RunState {
    /// Its target as a key for grouping runs (millidegrees: targets are read from TOML).
    pub(super) fn target_key(&self) -> i64 {
        (self.target_deg * 1000.0).round() as i64
    }

    /// Its best fitness so far, from its checkpoint's summaries; None before a valid one.
    pub(super) fn final_best(&self) -> Option<f64> {
        self.checkpoint
            .as_ref()?
            .summaries
            .iter()
            .map(|s| s.best_fitness)
            .filter(|f| f.is_finite())
            .max_by(f64::total_cmp)
    }
}

/// The mean over `runs` of their best so far: the reference a learner is measured against.
pub(super) fn mean_final_best(runs: &[&RunState]) -> Option<f64> {
    let finals: Vec<f64> = runs.iter().filter_map(|r| r.final_best()).collect();
    (!finals.is_empty()).then(|| super::summary::mean(finals))
}

/// The runs of `dir`: those its `suite.toml` plans, or else every sub-folder with a run in it.
pub(super) fn find_runs(dir: &Path) -> anyhow::Result<Vec<RunState>> {
    let expected = run_names(dir)?;
    if expected.is_empty() {
        // A folder of suites (the paper grid's hyperneat/ and bo/): their runs together, each
        // named by its suite's folder and its own.
        let suites = subfolders(dir, |f| f.join(SUITE_FILE).is_file())?;
        let mut runs = Vec::new();
        for suite in suites {
            for mut run in find_runs(&dir.join(&suite))? {
                run.name = format!("{suite}/{}", run.name);
                runs.push(run);
            }
        }
        if runs.is_empty() {
            bail!("{} holds no suite.toml, no run folders and no suite folders", dir.display());
        }
        return Ok(runs);
    }
    let mut runs = Vec::new();
    for (name, planned) in expected {
        let folder = dir.join(&name);
        let stored: Option<RunConfig> = std::fs::read_to_string(folder.join("config.toml"))
            .ok()
            .and_then(|t| toml::from_str(&t).ok());
        let Some(config) = stored.or(planned) else { continue };
        let checkpoint = Checkpoint::read(&folder.join(runs::run::CHECKPOINT))
            .with_context(|| format!("run {name}"))?;
        let generations = config.experiment.evolution.generations;
        runs.push(RunState {
            name,
            robot: config.robot.clone(),
            target_deg: config.target_deg,
            seed: config.seed,
            learner: config.experiment.learner,
            progress: checkpoint.as_ref().map(|c| (c.done, generations)),
            budget: config.experiment.budget(),
            checkpoint,
            duration_seconds: config.profile.timing.duration_seconds,
        });
    }
    Ok(runs)
}

/// The runs of `dir` by folder name: those its `suite.toml` plans, each with its config, or
/// else every sub-folder with a `config.toml`.
pub fn run_names(dir: &Path) -> anyhow::Result<Vec<(String, Option<RunConfig>)>> {
    if dir.join(SUITE_FILE).is_file() {
        let suite = SuiteConfig::load(&dir.join(SUITE_FILE))?;
        let mut planned = Vec::new();
        for cell in suite.cells() {
            let robot_name = protocol::robot_file::builtin(cell.robot)
                .map_or_else(|| robot_stem(cell.robot), |b| b.name.clone());
            planned.push((cell.name(&robot_name), Some(suite.run_config(&robot_name, &cell))));
        }
        return Ok(planned);
    }
    Ok(subfolders(dir, |f| f.join("config.toml").is_file())?
        .into_iter()
        .map(|n| (n, None))
        .collect())
}

/// The names of `dir`'s sub-folders that `keep` accepts, sorted.
pub fn subfolders(dir: &Path, keep: impl Fn(&Path) -> bool) -> anyhow::Result<Vec<String>> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| keep(&e.path()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    Ok(names)
}

fn robot_stem(robot: &str) -> String {
    Path::new(robot).file_stem().map_or(robot.to_string(), |s| s.to_string_lossy().into_owned())
}
