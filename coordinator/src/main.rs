//! The `coordinator` binary: parses arguments and calls the library.

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use coordinator::config::ExperimentConfig;
use coordinator::evaluator::LocalEvaluator;
use coordinator::run::{GenerationSummary, Progress, RunConfig};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// dirloco's learner: HyperNEAT evolves CPPNs that set a modular robot's CPG so that it walks
/// in a commanded direction (Lan et al., PPSN 2018).
///
/// ROBOT is a built-in robot (spider9, spider13, spider17, gecko7, gecko12, gecko17, babyA,
/// babyB, babyC) or the path of a robot file (Revolve YAML, or this project's JSON).
#[derive(Parser)]
#[command(name = "coordinator", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one learning run and write its folder: config.toml, body.json, generations.csv,
    /// evaluations.csv, best/ and figures (PNG and SVG). Ctrl-C stops after the generation in
    /// flight and keeps what is done.
    Run {
        /// A built-in robot name or the path of a robot file.
        robot: String,
        /// Target direction in degrees relative to the robot's heading; + is to its left.
        #[arg(long, allow_hyphen_values = true)]
        target: f64,
        /// The run's one seed: the same seed and config give the same run.
        #[arg(long)]
        seed: u64,
        /// Generations (default: the config's, 300 as in the paper).
        #[arg(long)]
        generations: Option<u32>,
        /// Population size (default: the config's, 20 as in the paper).
        #[arg(long)]
        population: Option<usize>,
        /// Seconds per evaluation after settling (default: the sim profile's, 60).
        #[arg(long)]
        duration: Option<f64>,
        /// An experiment config TOML file (see experiments/default.toml).
        #[arg(long, value_name = "FILE.toml")]
        config: Option<PathBuf>,
        /// A sim profile TOML file (`worker profile` prints the default).
        #[arg(long, value_name = "FILE.toml")]
        profile: Option<PathBuf>,
        /// Simulations at once on this machine (0: one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// The run folder (created; an existing run there is refused).
        #[arg(long)]
        out: PathBuf,
    },
    /// Re-evaluate a run's stored best controller and check it reproduces the stored fitness
    /// and trajectory exactly.
    Replay {
        /// A run folder written by `coordinator run`.
        dir: PathBuf,
    },
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "error".into()))
        .init();
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("coordinator: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// The progress bar: generation, best fitness and δ, species, ETA.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn generation(&mut self, s: &GenerationSummary, best_ever: f64) {
        self.0.set_position(s.generation as u64 + 1);
        self.0.set_message(format!(
            "best {:.4} (ever {best_ever:.4})  δ {:.1}°  distProjection {:.3} m  species {}",
            s.best_fitness, s.best_delta_deg, s.best_dist_projection, s.species
        ));
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run { robot, target, seed, generations, population, duration, config, profile, threads, out } => {
            let mut experiment = match &config {
                None => ExperimentConfig::default(),
                Some(p) => {
                    let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
                    toml::from_str(&text).with_context(|| format!("{}: not a valid experiment config", p.display()))?
                }
            };
            if let Some(g) = generations {
                experiment.evolution.generations = g;
            }
            if let Some(n) = population {
                experiment.evolution.population = n;
            }
            experiment.validate().map_err(anyhow::Error::msg).context("the experiment config")?;
            let mut sim = match &profile {
                None => protocol::SimProfile::default(),
                Some(p) => worker::profile_edit::load(p)?,
            };
            if let Some(d) = duration {
                sim.timing.duration_seconds = d;
            }
            sim.validate()?;
            if !(target.is_finite() && target.abs() <= 360.0) {
                bail!("--target {target}: expected degrees in [-360, 360]");
            }
            if out.join("config.toml").exists() {
                bail!("{} already holds a run; choose another --out", out.display());
            }
            let body = protocol::robot_file::load(&robot)?;
            protocol::Layout::new(&body, &sim.geometry)?;
            let run_config = RunConfig { robot: body.name.clone(), target_deg: target, seed, experiment, profile: sim };

            let stop = Arc::new(AtomicBool::new(false));
            let flag = stop.clone();
            ctrlc::set_handler(move || {
                if flag.swap(true, Ordering::SeqCst) {
                    std::process::exit(130);
                }
                eprintln!("\ncoordinator: stopping after this generation (Ctrl-C again to quit at once)");
            })
            .context("installing the Ctrl-C handler")?;

            let mut evaluator = LocalEvaluator::new(threads);
            let total = run_config.experiment.evolution.generations;
            let bar = ProgressBar::new(total as u64);
            bar.set_style(
                ProgressStyle::with_template("{prefix} gen {pos}/{len} [{bar:30}] {elapsed_precise} ETA {eta_precise}  {msg}")
                    .expect("a valid template")
                    .progress_chars("=> "),
            );
            bar.set_prefix(format!("{} {:+}° seed {}", run_config.robot, target, seed));
            eprintln!(
                "coordinator: {} generations × {} on {} threads -> {}",
                total,
                run_config.experiment.evolution.population,
                evaluator.threads(),
                out.display()
            );
            let mut progress = Bar(bar.clone());
            let outcome = coordinator::run::run(&run_config, &body, &out, &mut evaluator, &mut progress, &stop)?;
            bar.finish();
            let first = outcome.summaries.first();
            let last = outcome.summaries.last();
            if let (Some(a), Some(b)) = (first, last) {
                println!(
                    "{} {:+}° seed {}: generation 0 best {:.4} (δ {:.1}°), generation {} best {:.4} (δ {:.1}°, distProjection {:.3} m); {} evaluations in {:.0} s{} -> {}",
                    run_config.robot,
                    target,
                    seed,
                    a.best_fitness,
                    a.best_delta_deg,
                    b.generation,
                    b.best_fitness,
                    b.best_delta_deg,
                    b.best_dist_projection,
                    b.evaluations,
                    b.wall_seconds,
                    if outcome.interrupted { " (stopped early)" } else { "" },
                    out.display()
                );
            }
            Ok(if outcome.interrupted { ExitCode::from(130) } else { ExitCode::SUCCESS })
        }
        Command::Replay { dir } => {
            let r = coordinator::run::replay(&dir)?;
            if r.exact() {
                println!("{}: the best controller reproduces fitness {} exactly, trajectory identical", dir.display(), r.stored_fitness);
                Ok(ExitCode::SUCCESS)
            } else {
                println!(
                    "{}: MISMATCH: stored fitness {} ({:016x}), replayed {} ({:016x}), trajectory {}",
                    dir.display(),
                    r.stored_fitness,
                    r.stored_fitness.to_bits(),
                    r.replayed_fitness,
                    r.replayed_fitness.to_bits(),
                    if r.trajectory_identical { "identical" } else { "different" }
                );
                Ok(ExitCode::from(1))
            }
        }
    }
}
