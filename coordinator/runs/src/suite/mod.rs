//! A suite: the grid of robots × targets × repeats (seeds) of the paper's experiment, every
//! run in its own folder under the suite's, all learning at once over one worker pool.

use crate::config::{EvaluationConfig, ExperimentConfig, LearnerName};
use crate::run::{PlannedRun, RunConfig};
use anyhow::{Context, bail};
use protocol::SimProfile;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Built-in robot names or robot files (relative to the suite file).
    pub robots: Vec<String>,
    /// Target directions, degrees.
    pub targets: Vec<f64>,
    /// Runs per robot and target; repeat k is named `_s<first_seed + k>`.
    pub repeats: u32,
    #[serde(default = "one")]
    pub first_seed: u64,
    /// How a run's seed follows from its case ([`Seeds`]). Absent from a stored suite.toml
    /// (a suite made before it existed) it means `shared`, what such a suite did; a new suite
    /// whose file does not give it gets `per_case` ([`SuiteConfig::load_for`]).
    #[serde(default)]
    pub seeds: Seeds,
    /// Learners to compare: every cell is run by each, in `<robot>_t<target>_s<seed>_<learner>`.
    /// Empty: the experiment's one learner, in `<robot>_t<target>_s<seed>`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub learners: Vec<LearnerName>,
}

/// One run of the grid: a robot as the suite file gives it, a target, a seed, and the learner
/// when the suite compares learners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell<'a> {
    pub robot: &'a str,
    pub target: f64,
    /// `first_seed + k`, which names the run; its seed is [`Seeds::of`] it.
    pub seed: u64,
    pub learner: Option<LearnerName>,
}

impl Cell<'_> {
    /// The run's name (and folder), for the robot's name.
    pub fn name(&self, robot_name: &str) -> String {
        let name = crate::run::run_name(robot_name, self.target, self.seed);
        match self.learner {
            Some(l) => format!("{name}_{}", l.name()),
            None => name,
        }
    }
}

fn one() -> u64 {
    1
}

/// How the runs of a suite are seeded (issue 34).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Seeds {
    /// Repeat k is seeded `first_seed + k` on every robot and target, so a robot's targets
    /// share their generation 0: runs of one robot are not independent.
    #[default]
    Shared,
    /// Each case (robot × target × repeat) has its own seed, drawn from its name; every
    /// learner of a case the same one, so learners are compared on equal starts.
    PerCase,
}

impl Seeds {
    /// The seed of repeat `repeat_seed` (`first_seed + k`) of `robot_name` on `target`.
    pub fn of(self, robot_name: &str, target: f64, repeat_seed: u64) -> u64 {
        use protocol::fnv::{FNV_OFFSET, fnv1a};
        match self {
            Seeds::Shared => repeat_seed,
            Seeds::PerCase => fnv1a(
                &repeat_seed.to_le_bytes(),
                fnv1a(&target.to_bits().to_le_bytes(), fnv1a(robot_name.as_bytes(), FNV_OFFSET)),
            ),
        }
    }
}

/// A suite file: the grid, the learner config and the sim profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteConfig {
    pub suite: Grid,
    #[serde(default)]
    pub experiment: ExperimentConfig,
    #[serde(default)]
    pub profile: SimProfile,
    /// `[evaluation]`: the result cache (on by default).
    #[serde(default)]
    pub evaluation: EvaluationConfig,
}

/// The file the effective suite config is stored in, in the suite folder.
pub const SUITE_FILE: &str = "suite.toml";

impl SuiteConfig {
    /// Reads a suite file; errors name the file.
    pub fn load(path: &Path) -> anyhow::Result<SuiteConfig> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        SuiteConfig::parse(&text, &path.display().to_string())
    }

    /// Reads the suite file a user gives for the suite folder `out`: where the file does not
    /// say how runs are seeded, a suite being resumed keeps what its stored suite.toml says
    /// (`shared` if it predates the key) and a new suite gets `per_case`.
    pub fn load_for(path: &Path, out: &Path, resume: bool) -> anyhow::Result<SuiteConfig> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut config = SuiteConfig::parse(&text, &path.display().to_string())?;
        let table: toml::Table = toml::from_str(&text)?;
        let given = table.get("suite").and_then(|s| s.get("seeds")).is_some();
        if !given {
            let stored = out.join(SUITE_FILE);
            config.suite.seeds = if resume && stored.is_file() {
                SuiteConfig::load(&stored)?.suite.seeds
            } else {
                Seeds::PerCase
            };
        }
        Ok(config)
    }

    /// Reads a suite file's text; errors name `source`.
    pub fn parse(text: &str, source: &str) -> anyhow::Result<SuiteConfig> {
        let mut table: toml::Table =
            toml::from_str(text).with_context(|| format!("{source}: not valid TOML"))?;
        // A [profile] table may give only the settings it changes: lay it over the default.
        if let Some(given) = table.remove("profile") {
            let mut profile = toml::Value::try_from(SimProfile::default())?;
            overlay(&mut profile, given);
            table.insert("profile".into(), profile);
        }
        toml::Value::Table(table)
            .try_into()
            .with_context(|| format!("{source}: not a valid suite file"))
    }

    /// Checks the grid, the learner config and the profile.
    pub fn validate(&self) -> anyhow::Result<()> {
        let g = &self.suite;
        if g.robots.is_empty() || g.targets.is_empty() || g.repeats == 0 {
            bail!("the suite grid is empty: give at least one robot, one target and one repeat");
        }
        if let Some(t) = g.targets.iter().find(|t| !(t.is_finite() && t.abs() <= 360.0)) {
            bail!("suite target {t}: expected degrees in [-360, 360]");
        }
        self.experiment.validate().map_err(anyhow::Error::msg).context("the experiment config")?;
        self.profile.validate()?;
        Ok(())
    }

    /// The grid's cells in order, robot by robot, target by target, seed by seed, learner by
    /// learner.
    pub fn cells(&self) -> Vec<Cell<'_>> {
        let g = &self.suite;
        let learners: Vec<Option<LearnerName>> = if g.learners.is_empty() {
            vec![None]
        } else {
            g.learners.iter().copied().map(Some).collect()
        };
        let mut cells = Vec::new();
        for robot in &g.robots {
            for &target in &g.targets {
                for k in 0..g.repeats {
                    for &learner in &learners {
                        cells.push(Cell { robot, target, seed: g.first_seed + k as u64, learner });
                    }
                }
            }
        }
        cells
    }

    /// The config of one run of the suite.
    pub fn run_config(&self, robot_name: &str, cell: &Cell) -> RunConfig {
        let mut experiment = self.experiment.clone();
        if let Some(l) = cell.learner {
            experiment.learner = l;
        }
        let seed = self.suite.seeds.of(robot_name, cell.target, cell.seed);
        RunConfig {
            robot: robot_name.to_string(),
            target_deg: cell.target,
            seed,
            experiment,
            profile: self.profile.clone(),
            evaluation: self.evaluation.clone(),
            inherited: Default::default(),
        }
    }

    /// Every run of the grid, in [`SuiteConfig::cells`] order, each in
    /// `out/<robot>_t<target>_s<seed>/`.
    pub fn plan(&self, out: &Path, base: &Path) -> anyhow::Result<Vec<PlannedRun>> {
        let mut bodies: Vec<(&str, protocol::Body)> = Vec::new();
        for robot in &self.suite.robots {
            let body = load_robot(robot, base)?;
            protocol::Layout::for_profile(&body, &self.profile)
                .with_context(|| format!("robot {robot}"))?;
            bodies.push((robot, body));
        }
        let mut runs = Vec::new();
        for cell in self.cells() {
            let body = &bodies.iter().find(|(r, _)| *r == cell.robot).expect("loaded above").1;
            let name = cell.name(&body.name);
            let config = self.run_config(&body.name, &cell);
            runs.push(PlannedRun {
                out: out.join(&name),
                name,
                config,
                body: body.clone(),
                resume: false,
            });
        }
        let mut names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            bail!(
                "two runs of the suite would share the folder {}: a robot or target is listed twice",
                w[0]
            );
        }
        Ok(runs)
    }
}

/// Lays `top`'s keys over `base`, table by table.
fn overlay(base: &mut toml::Value, top: toml::Value) {
    match (base, top) {
        (toml::Value::Table(b), toml::Value::Table(t)) => {
            for (k, v) in t {
                match b.get_mut(&k) {
                    Some(slot) => overlay(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, top) => *slot = top,
    }
}

/// A built-in robot, or a file relative to the suite file's folder.
fn load_robot(robot: &str, base: &Path) -> anyhow::Result<protocol::Body> {
    if protocol::robot_file::builtin(robot).is_some() {
        return Ok(protocol::robot_file::load(robot)?);
    }
    let path: PathBuf = base.join(robot);
    Ok(protocol::robot_file::load(path.to_str().unwrap_or(robot))?)
}

/// Prepares the suite folder: a fresh one gets `suite.toml`; `resume` requires the stored
/// `suite.toml` to equal `config` and names the first difference if not.
pub fn prepare(config: &SuiteConfig, out: &Path, resume: bool) -> anyhow::Result<()> {
    let path = out.join(SUITE_FILE);
    let text = toml::to_string(config)?;
    match std::fs::read_to_string(&path) {
        Ok(stored) if resume => {
            // Read as a suite first, so that a key added since (whose absence means what the
            // code did then) is filled in rather than counted as a difference.
            let stored: SuiteConfig = toml::from_str(&stored).with_context(|| {
                format!("{} is not a suite file this coordinator reads", path.display())
            })?;
            if let Some(d) = crate::run::config_difference(&stored, config)? {
                bail!(
                    "cannot resume {}: the suite config differs from the stored one: {d}",
                    out.display()
                );
            }
            Ok(())
        }
        Ok(_) => bail!(
            "{} already holds a suite: add --resume to continue it, or choose another --out",
            out.display()
        ),
        Err(_) => {
            std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
            protocol::files::write_atomic(&path, &text)
                .with_context(|| format!("writing {}", path.display()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> anyhow::Result<SuiteConfig> {
        let path = std::env::temp_dir().join(format!(
            "dirloco-suite-test-{}-{}.toml",
            std::process::id(),
            text.len()
        ));
        std::fs::write(&path, text).unwrap();
        let r = SuiteConfig::load(&path);
        std::fs::remove_file(&path).unwrap();
        r
    }

    #[test]
    fn the_paper_file_is_the_papers_grid() {
        let paper = SuiteConfig::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml"),
        )
        .unwrap();
        paper.validate().unwrap();
        assert_eq!(paper.suite.robots.len(), 9);
        assert_eq!(paper.suite.targets, [-40.0, -20.0, 0.0, 20.0, 40.0]);
        assert_eq!(paper.suite.repeats, 5);
        assert_eq!(paper.experiment, ExperimentConfig::default());
        assert_eq!(paper.profile, SimProfile::default());
        let runs = paper.plan(Path::new("/x"), Path::new(".")).unwrap();
        assert_eq!(runs.len(), 225);
        assert_eq!(runs[0].out, Path::new("/x/spider9_t-40_s1"));

        // Issue 9's acceptance suite: the same robots at +20°, 100 generations, the default learner.
        let directed = SuiteConfig::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/directed-suite.toml"),
        )
        .unwrap();
        directed.validate().unwrap();
        assert_eq!(
            (directed.suite.robots.clone(), directed.suite.targets.clone(), directed.suite.repeats),
            (paper.suite.robots.clone(), vec![20.0], 1)
        );
        assert_eq!(directed.experiment.evolution.generations, 100);
        assert_eq!(directed.experiment.substrate, ExperimentConfig::default().substrate);
        assert_eq!(directed.plan(Path::new("/x"), Path::new(".")).unwrap().len(), 9);

        // Issue 10's comparison: 3 robots × 2 seeds × 5 learners, 1000 evaluations each.
        let learners = SuiteConfig::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/learners.toml"),
        )
        .unwrap();
        learners.validate().unwrap();
        let runs = learners.plan(Path::new("/x"), Path::new(".")).unwrap();
        assert_eq!(runs.len(), 30);
        assert!(runs.iter().all(|r| r.config.experiment.budget() == 1000));
        assert_eq!(runs[3].name, "spider9_t20_s1_nsga2");
    }

    #[test]
    fn a_learners_axis_runs_every_cell_by_each_learner_in_its_own_folder() {
        let s = load("[suite]\nrobots = [\"gecko7\"]\ntargets = [0.0, 20.0]\nrepeats = 2\nlearners = [\"hyperneat\", \"cmaes\"]\n").unwrap();
        let runs = s.plan(Path::new("/x"), Path::new(".")).unwrap();
        let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(
            names[..4],
            [
                "gecko7_t0_s1_hyperneat",
                "gecko7_t0_s1_cmaes",
                "gecko7_t0_s2_hyperneat",
                "gecko7_t0_s2_cmaes"
            ]
        );
        assert_eq!(runs.len(), 8);
        assert_eq!(runs[1].config.experiment.learner, LearnerName::Cmaes);
        assert_eq!(runs[0].config.experiment.learner, LearnerName::Hyperneat);
        // Without the axis: the experiment's learner and the plain names; suite.toml as before.
        let plain = load("[suite]\nrobots = [\"gecko7\"]\ntargets = [0.0]\nrepeats = 1\n").unwrap();
        assert_eq!(plain.plan(Path::new("/x"), Path::new(".")).unwrap()[0].name, "gecko7_t0_s1");
        assert!(!toml::to_string(&plain).unwrap().contains("learners"));
    }

    #[test]
    fn a_suite_stored_before_a_key_was_added_resumes() {
        let dir = std::env::temp_dir().join(format!("dirloco-suite-old-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let config =
            load("[suite]\nrobots = [\"gecko7\"]\ntargets = [0.0]\nrepeats = 1\n").unwrap();
        prepare(&config, &dir, false).unwrap();
        // The stored file of an older coordinator: without the learner's keys.
        let path = dir.join(SUITE_FILE);
        let mut old: toml::Table =
            toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let experiment = old["experiment"].as_table_mut().unwrap();
        for key in ["learner", "direct", "cmaes", "nsga2", "bo"] {
            experiment.remove(key).unwrap();
        }
        std::fs::write(&path, toml::to_string(&old).unwrap()).unwrap();
        prepare(&config, &dir, true).unwrap();
        let mut other = config.clone();
        other.experiment.evolution.generations = 7;
        assert!(
            format!("{:#}", prepare(&other, &dir, true).unwrap_err())
                .contains("experiment.evolution.generations")
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_new_suite_seeds_each_case_apart_and_an_old_one_keeps_shared_seeds() {
        let dir = std::env::temp_dir().join(format!("dirloco-suite-seeds-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("grid.toml");
        std::fs::write(&file, "[suite]\nrobots = [\"gecko7\", \"spider9\"]\ntargets = [0.0, 20.0]\nrepeats = 2\nlearners = [\"bo\", \"cmaes\"]\n").unwrap();
        let out = dir.join("out");
        let fresh = SuiteConfig::load_for(&file, &out, false).unwrap();
        assert_eq!(fresh.suite.seeds, Seeds::PerCase);
        let runs = fresh.plan(&out, &dir).unwrap();
        let seed = |name: &str| {
            runs.iter().find(|r| r.name == name).unwrap_or_else(|| panic!("{name}")).config.seed
        };
        // Every learner of a case the same seed; every case its own; the names as before.
        assert_eq!(seed("gecko7_t0_s1_bo"), seed("gecko7_t0_s1_cmaes"));
        let cases = [
            "gecko7_t0_s1_bo",
            "gecko7_t20_s1_bo",
            "gecko7_t0_s2_bo",
            "spider9_t0_s1_bo",
            "spider9_t20_s2_bo",
        ];
        let mut seeds: Vec<u64> = cases.iter().map(|c| seed(c)).collect();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(seeds.len(), cases.len());
        // A folder stored before the key: resumed with the same file, its runs keep seed k.
        prepare(&fresh, &out, false).unwrap();
        let stored = out.join(SUITE_FILE);
        let text = std::fs::read_to_string(&stored).unwrap();
        assert!(text.contains("seeds = \"per_case\""), "{text}");
        std::fs::write(&stored, text.replace("seeds = \"per_case\"\n", "")).unwrap();
        let old = SuiteConfig::load_for(&file, &out, true).unwrap();
        assert_eq!(old.suite.seeds, Seeds::Shared);
        prepare(&old, &out, true).unwrap();
        let runs = old.plan(&out, &dir).unwrap();
        assert!(runs.iter().all(|r| r.config.seed == if r.name.contains("_s1") { 1 } else { 2 }));
        // A file that says it wins, and a resume that changes it is refused.
        std::fs::write(
            &file,
            "[suite]\nrobots = [\"gecko7\"]\ntargets = [0.0]\nrepeats = 1\nseeds = \"per_case\"\n",
        )
        .unwrap();
        let given = SuiteConfig::load_for(&file, &out, true).unwrap();
        assert_eq!(given.suite.seeds, Seeds::PerCase);
        assert!(format!("{:#}", prepare(&given, &out, true).unwrap_err()).contains("suite."));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_partial_profile_keeps_the_other_defaults() {
        let s = load("[suite]\nrobots = [\"gecko7\"]\ntargets = [0.0]\nrepeats = 2\n[profile.timing]\nduration_seconds = 5.0\n").unwrap();
        let mut expected = SimProfile::default();
        expected.timing.duration_seconds = 5.0;
        assert_eq!(s.profile, expected);
        assert_eq!(s.suite.first_seed, 1);
    }

    #[test]
    fn bad_suites_say_what_is_wrong() {
        let err = |text: &str| format!("{:#}", load(text).and_then(|s| s.validate()).unwrap_err());
        assert!(err("[suite]\nrobots = []\ntargets = [0.0]\nrepeats = 1\n").contains("empty"));
        assert!(
            err("[suite]\nrobots = [\"spider9\"]\ntargets = [400.0]\nrepeats = 1\n")
                .contains("400")
        );
        assert!(
            err("[suite]\nrobots = [\"spider9\"]\ntargets = [0.0]\nrepeats = 1\ncolour = 3\n")
                .contains("colour")
        );
        assert!(err("[suite]\nrobots = [\"spider9\"]\ntargets = [0.0]\nrepeats = 1\n[profile.timing]\nduration_secs = 5\n").contains("duration_secs"));
        assert!(err("[suite]\nrobots = [\"spider9\"]\ntargets = [0.0]\nrepeats = 1\nlearners = [\"bo2\"]\n").contains("bo2"));
        let twice =
            load("[suite]\nrobots = [\"spider9\", \"spider9\"]\ntargets = [0.0]\nrepeats = 1\n")
                .unwrap();
        assert!(
            format!("{:#}", twice.plan(Path::new("/x"), Path::new(".")).unwrap_err())
                .contains("listed twice")
        );
    }
}
