//! `coordinator run` and `coordinator suite`: learning runs, one or a grid, over the pool.

use super::args::{ClusterArgs, DashboardArgs, LearnerArgs, Shorter};
use super::bars::{Stop, launch_runs};
use anyhow::{Context, bail};
use clap::Args;
use runs::config::EvaluationConfig;
use runs::run::RunConfig;
use runs::run::pool::{self, PlannedRun};
use runs::suite::SuiteConfig;
use std::path::PathBuf;
use std::process::ExitCode;

/// `coordinator run`: see its help.
#[derive(Args)]
pub(super) struct RunArgs {
    /// A built-in robot name or the path of a robot file.
    robot: String,
    /// Target direction(s) in degrees relative to the robot's heading; + is to its left.
    /// Several, comma-separated, run at once, each in OUT/<robot>_t<target>_s<seed>/.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', required = true)]
    target: Vec<f64>,
    /// The run's one seed: the same seed and config give the same run. It is printed at
    /// the start and stored in config.toml.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    shorter: Shorter,
    #[command(flatten)]
    settings: LearnerArgs,
    /// The folder of the run folders: each run, one per target, goes into
    /// OUT/<robot>_t<target>_s<seed>/ (as a suite's do). An existing run is refused unless
    /// --resume.
    #[arg(long)]
    out: PathBuf,
    /// Continue the run(s) in OUT from their last checkpoint, with the same flags; the
    /// result is the same as a run never interrupted.
    #[arg(long)]
    resume: bool,
    /// Simulate every evaluation, even one whose request (body, controller bits, target,
    /// profile) the run has already evaluated: an elite, an unmutated clone. The run is
    /// the same either way; only the simulations counted in generations.csv differ.
    #[arg(long)]
    no_cache: bool,
    #[command(flatten)]
    cluster: ClusterArgs,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

pub(super) fn run(args: RunArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let RunArgs {
        robot,
        target,
        seed,
        shorter,
        settings,
        out,
        resume,
        no_cache,
        cluster,
        dashboard,
    } = args;
    let (experiment, sim) = settings.resolve(&shorter, &mut |key, _| bail!("`--set {key}`: the key starts with experiment. or profile. (e.g. experiment.mutation.weight_sigma=0.2)"))?;
    if target.iter().any(|t| !(t.is_finite() && t.abs() <= 360.0)) {
        bail!("--target {target:?}: expected degrees in [-360, 360]");
    }
    let body = protocol::robot_file::load(&robot)?;
    protocol::Layout::for_profile(&body, &sim)?;
    let runs: Vec<PlannedRun> = target
        .iter()
        .map(|&t| {
            let name = pool::run_name(&body.name, t, seed);
            let folder = out.join(&name);
            let config = RunConfig {
                robot: body.name.clone(),
                target_deg: t,
                seed,
                experiment: experiment.clone(),
                profile: sim.clone(),
                evaluation: EvaluationConfig { cache: !no_cache },
                inherited: Default::default(),
            };
            PlannedRun { name, config, body: body.clone(), out: folder, resume }
        })
        .collect();
    if out.join("config.toml").exists() {
        let parent =
            out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
        bail!(
            "{} is itself a run folder: --out names the folder that holds the run folders (<robot>_t<target>_s<seed>/); for this run, pass --out {}",
            out.display(),
            parent.display()
        );
    }
    for r in &runs {
        if r.out.join("config.toml").exists() && !resume {
            bail!(
                "{} already holds a run; add --resume to continue it, or choose another --out",
                r.out.display()
            );
        }
    }
    let experiment_name =
        out.file_name().map_or("experiment".into(), |n| n.to_string_lossy().into_owned());
    let backend = cluster.backend(&experiment_name)?;

    let code = launch_runs(&runs, &backend, &out, &dashboard, stop)?;
    // The replay page of each run's best individual, and where to look.
    for r in runs.iter().filter(|r| r.out.join("best/controller.json").is_file()) {
        let v = report::viewer::write(&r.out.join("best"), None)
            .with_context(|| format!("the replay page of {}", r.out.display()))?;
        let d = r.out.display();
        println!(
            "  figures: {d}/fitness.png, {d}/delta.png (Fig. 4), {d}/trajectories.png (Fig. 5)"
        );
        println!("  replay page (open it in a browser): {}", v.file.display());
    }
    Ok(code)
}

/// `coordinator suite`: see its help.
#[derive(Args)]
pub(super) struct SuiteArgs {
    /// The suite file: [suite] robots, targets, repeats, first_seed; optional
    /// [experiment.*] and [profile.*] tables.
    file: PathBuf,
    /// The suite folder.
    #[arg(long)]
    out: PathBuf,
    /// Continue the suite in OUT; refused if the (overridden) config differs from the stored one.
    #[arg(long)]
    resume: bool,
    /// Only these robots (comma-separated).
    #[arg(long, value_delimiter = ',')]
    robots: Option<Vec<String>>,
    /// Only these targets (comma-separated degrees).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    targets: Option<Vec<f64>>,
    /// Repeats (seeds first_seed, first_seed + 1, ...).
    #[arg(long)]
    repeats: Option<u32>,
    /// Simulate every evaluation, as `[evaluation] cache = false` in the suite file (see
    /// `run --no-cache`).
    #[arg(long)]
    no_cache: bool,
    #[command(flatten)]
    shorter: Shorter,
    #[command(flatten)]
    cluster: ClusterArgs,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

pub(super) fn suite(args: SuiteArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let SuiteArgs {
        file,
        out,
        resume,
        robots,
        targets,
        repeats,
        no_cache,
        shorter,
        cluster,
        dashboard,
    } = args;
    let mut suite = SuiteConfig::load_for(&file, &out, resume)?;
    if let Some(r) = robots {
        suite.suite.robots = r;
    }
    if let Some(t) = targets {
        suite.suite.targets = t;
    }
    if let Some(n) = repeats {
        suite.suite.repeats = n;
    }
    if no_cache {
        suite.evaluation.cache = false;
    }
    shorter.apply(&mut suite.experiment, &mut suite.profile);
    suite.validate().with_context(|| format!("{}", file.display()))?;
    let base = file.parent().unwrap_or(std::path::Path::new("."));
    let mut runs = suite.plan(&out, base)?;
    runs::suite::prepare(&suite, &out, resume)?;
    for r in &mut runs {
        r.resume = resume;
    }
    let experiment_name =
        out.file_name().map_or("suite".into(), |n| n.to_string_lossy().into_owned());
    let backend = cluster.backend(&experiment_name)?;
    launch_runs(&runs, &backend, &out, &dashboard, stop)
}
