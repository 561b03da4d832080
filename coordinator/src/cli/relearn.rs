//! `coordinator relearn`: bodies learned again from scratch with fresh seeds.

use super::args::{ClusterArgs, DashboardArgs, LearnerArgs, Shorter};
use super::bars::{Stop, launch_runs};
use anyhow::{Context, bail};
use clap::Args;
use learn::body::BodyOperators;
use runs::config::{EvaluationConfig, LearnerName};
use runs::relearn::{RelearnConfig, Source, gather, parse_seeds, prepare};
use std::path::PathBuf;
use std::process::ExitCode;

/// `coordinator relearn`: see its help.
#[derive(Args)]
pub(super) struct RelearnArgs {
    /// An evolution folder whose final population's fittest --top distinct bodies are learned
    /// again; `GROUP=DIR` puts it in a group (several evolutions may share one), else the
    /// folder's name is its group. Repeatable.
    #[arg(long, value_name = "[GROUP=]DIR")]
    evolution: Vec<String>,
    /// Bodies taken from each evolution (a layout counted once).
    #[arg(long, default_value_t = 3)]
    top: usize,
    /// A robot file or built-in robot to learn again; `GROUP=ROBOT` names its group (else
    /// "robots"). Repeatable.
    #[arg(long, value_name = "[GROUP=]ROBOT")]
    robot: Vec<String>,
    /// The nine hand-made robots of the paper, as the group "handmade".
    #[arg(long)]
    handmade: bool,
    /// This many random bodies (distinct layouts, within the default body limits, grown as an
    /// evolution's generation 0 is), as the group "random": the control.
    #[arg(long, default_value_t = 0)]
    random: usize,
    /// The seed the random bodies are drawn from.
    #[arg(long, default_value_t = 1)]
    random_seed: u64,
    /// The learning seeds, each body once per seed: `101-105`, `1,2,7`.
    #[arg(long, default_value = "101-105")]
    seeds: String,
    /// The target direction in degrees.
    #[arg(long, allow_hyphen_values = true, default_value_t = 20.0)]
    target: f64,
    /// Evaluations of each run (an infancy, as `evolve --infancy-evaluations`).
    #[arg(long, default_value_t = 50)]
    infancy_evaluations: usize,
    /// Seconds per evaluation after settling (default: the sim profile's, 60).
    #[arg(long)]
    duration: Option<f64>,
    /// The learner: default bo, as an evolution's infancy.
    #[command(flatten)]
    settings: LearnerArgs,
    /// The folder: relearn.toml, bodies/, runs/, and the table relearn.md.
    #[arg(long)]
    out: PathBuf,
    /// Continue the relearning in OUT (each run from its checkpoint).
    #[arg(long)]
    resume: bool,
    /// Simulate every evaluation (see `run --no-cache`).
    #[arg(long)]
    no_cache: bool,
    #[command(flatten)]
    cluster: ClusterArgs,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

/// `GROUP=VALUE` or `VALUE` (its group `default`).
fn grouped(text: &str, default: impl FnOnce(&str) -> String) -> (String, String) {
    match text.split_once('=') {
        Some((g, v)) if !g.is_empty() && !g.contains('/') => (g.to_string(), v.to_string()),
        _ => (default(text), text.to_string()),
    }
}

pub(super) fn relearn(args: RelearnArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let seeds = parse_seeds(&args.seeds).map_err(anyhow::Error::msg).context("--seeds")?;
    let mut settings = args.settings;
    if settings.learner.is_none() && settings.config.is_none() {
        settings.learner = Some(LearnerName::INFANCY);
    }
    let (experiment, profile) =
        settings.resolve(&Shorter::duration_only(args.duration), &mut |assignment, _| {
            bail!("`--set {assignment}`: the key starts with experiment. or profile.")
        })?;
    let mut sources = Vec::new();
    for e in &args.evolution {
        let (group, dir) = grouped(e, |d| {
            std::path::Path::new(d)
                .file_name()
                .map_or("evolution".into(), |n| n.to_string_lossy().into_owned())
        });
        sources.push(Source::Evolution { group, dir: PathBuf::from(dir), top: args.top });
    }
    for r in &args.robot {
        let (group, robot) = grouped(r, |_| "robots".into());
        sources.push(Source::Robot { group, robot });
    }
    if args.handmade {
        sources.extend(
            protocol::robot_file::builtin_names()
                .iter()
                .map(|n| Source::Robot { group: "handmade".into(), robot: n.to_string() }),
        );
    }
    if args.random > 0 {
        sources.push(Source::Random {
            group: "random".into(),
            count: args.random,
            seed: args.random_seed,
            operators: BodyOperators::default(),
        });
    }
    if sources.is_empty() {
        bail!("nothing to learn: give --evolution DIR, --robot ROBOT, --handmade or --random N");
    }
    if args.infancy_evaluations == 0 {
        bail!("--infancy-evaluations must be at least 1");
    }
    let bodies = gather(&sources, &profile, &args.out)?;
    let experiment = runs::evolve::infancy_experiment(&experiment, args.infancy_evaluations);
    experiment.validate().map_err(anyhow::Error::msg).context("the learner's config")?;
    profile.validate()?;
    let config = RelearnConfig {
        target: args.target,
        seeds,
        infancy_evaluations: args.infancy_evaluations,
        experiment: experiment.clone(),
        profile,
        evaluation: EvaluationConfig { cache: !args.no_cache },
        bodies: bodies.iter().map(|(b, _)| b.clone()).collect(),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let trees: Vec<protocol::Body> = bodies.into_iter().map(|(_, b)| b).collect();
    let runs = prepare(&config, &trees, &args.out, args.resume)?;
    let name = args.out.file_name().map_or("relearn".into(), |n| n.to_string_lossy().into_owned());
    let backend = args.cluster.backend(&name)?;
    let code = launch_runs(&runs, &backend, &args.out, &args.dashboard, stop)?;
    let (done, planned) = report::relearn::write(&args.out).context("the relearning's table")?;
    println!("{done} of {planned} runs finished -> {}", args.out.join("relearn.md").display());
    Ok(code)
}
