//! The `coordinator` binary: parses arguments and calls the library.

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};
use coordinator::cluster::{ClusterOptions, ClusterStatus};
use coordinator::config::{EvaluationConfig, ExperimentConfig};
use coordinator::suite::launch::{self, Backend, Observer, PlannedRun};
use coordinator::run::{GenerationSummary, Progress, RunConfig};
use coordinator::suite::SuiteConfig;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::time::Duration;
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
    /// Log lines as text or as JSON objects (one per line), on stderr. RUST_LOG sets the
    /// level (default `warn,coordinator=info`: warnings, and the coordinator's workers
    /// joining and leaving, slots retired, jobs re-queued and invalid evaluations).
    #[arg(long, global = true, value_enum, default_value_t = LogFormat::Text)]
    log_format: LogFormat,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum LogFormat {
    Text,
    Json,
}

/// Overrides that shorten an experiment.
#[derive(Args)]
struct Shorter {
    /// Generations per run (default: the config's, 300 as in the paper).
    #[arg(long)]
    generations: Option<u32>,
    /// Population size (default: the config's, 20 as in the paper).
    #[arg(long)]
    population: Option<usize>,
    /// Seconds per evaluation after settling (default: the sim profile's, 60).
    #[arg(long)]
    duration: Option<f64>,
}

impl Shorter {
    fn apply(&self, experiment: &mut ExperimentConfig, profile: &mut protocol::SimProfile) {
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

/// Where the evaluations run.
#[derive(Args)]
struct ClusterArgs {
    /// Simulations this process runs itself, over the same Zenoh keys as remote workers
    /// (default: one per core; 0: remote workers only).
    #[arg(long)]
    local_workers: Option<usize>,
    /// Where remote workers connect, e.g. tcp/0.0.0.0:7447 (repeatable). Without it nothing
    /// listens and only the local workers evaluate.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// The cluster: keys live under dirloco/<cluster>/, so clusters on one network never mix.
    #[arg(long, default_value = protocol::keys::DEFAULT_CLUSTER)]
    cluster: String,
    /// A Zenoh config file (JSON5), e.g. deploy/coordinator-tls.json5; --listen overrides its
    /// endpoints.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// Seconds after which a job that has not come back goes to another worker.
    #[arg(long, default_value_t = 120.0)]
    eval_timeout: f64,
    /// Evaluate in this process's threads, without Zenoh (for comparison and debugging).
    #[arg(long, conflicts_with_all = ["listen", "zenoh_config"])]
    in_process: bool,
    /// The share of remote workers' results that this process evaluates again and compares
    /// bit for bit, chosen by a hash of run, generation and individual; every result that
    /// would be a run's new best is checked too. A worker with a wrong result gets no more
    /// work, and its other results of the generation are redone here. 0: new bests only.
    #[arg(long, default_value_t = coordinator::cluster::DEFAULT_VERIFY_SHARE, value_name = "SHARE")]
    verify_share: f64,
    /// Give work to workers of another build (their fingerprint: worker and rapier versions,
    /// profile version, architecture, source digest), which are refused by default because
    /// their results may differ. The checks above still apply.
    #[arg(long)]
    allow_mixed_builds: bool,
}

impl ClusterArgs {
    fn backend(&self, experiment: &str) -> anyhow::Result<Backend> {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let local_workers = self.local_workers.unwrap_or(cores);
        if self.in_process {
            if local_workers == 0 {
                bail!("--in-process needs at least one local worker");
            }
            return Ok(Backend::InProcess { threads: local_workers });
        }
        if !(self.eval_timeout.is_finite() && self.eval_timeout > 0.0) {
            bail!("--eval-timeout {}: expected a positive number of seconds", self.eval_timeout);
        }
        protocol::keys::check_chunk("cluster", &self.cluster).map_err(anyhow::Error::msg)?;
        if local_workers == 0 && self.listen.is_empty() && self.zenoh_config.is_none() {
            bail!("--local-workers 0 needs --listen ENDPOINT (or a --zenoh-config that listens): no worker could reach this coordinator");
        }
        if !(0.0..=1.0).contains(&self.verify_share) {
            bail!("--verify-share {}: expected a share from 0 to 1 (0.02 checks one result in 50)", self.verify_share);
        }
        Ok(Backend::Cluster(ClusterOptions {
            cluster: self.cluster.clone(),
            experiment: launch::key_safe(experiment),
            listen: self.listen.clone(),
            zenoh_config: self.zenoh_config.clone(),
            local_workers,
            job_timeout: Duration::from_secs_f64(self.eval_timeout),
            verify_share: self.verify_share,
            allow_mixed_builds: self.allow_mixed_builds,
            ..ClusterOptions::default()
        }))
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run learning runs and write their folders: config.toml, body.json, generations.csv,
    /// evaluations.csv, dispatch.csv, best/ (with viewer.html, the replay page of the best
    /// individual) and figures (PNG and SVG), and print where the figures and the page are.
    ///
    /// The evaluations go to Zenoh workers: the coordinator's own (--local-workers, one per
    /// core by default, so one machine needs no setup) and any `worker serve` that connects to
    /// --listen. Several targets (--target -40,-20,0,20,40) learn at once and share the
    /// workers. The same seed gives the same run, whatever the workers. Ctrl-C stops after the
    /// generation in flight and keeps what is done.
    Run {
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
        /// The learner (default: the config's `learner`, hyperneat). Every learner gets the
        /// same budget, population × generations evaluations, in batches of the population.
        #[arg(long, value_enum)]
        learner: Option<coordinator::config::LearnerName>,
        /// An experiment config TOML file (see experiments/default.toml).
        #[arg(long, value_name = "FILE.toml")]
        config: Option<PathBuf>,
        /// A sim profile TOML file (`worker profile` prints the default).
        #[arg(long, value_name = "FILE.toml")]
        profile: Option<PathBuf>,
        /// Change one setting, after --config, --learner and --profile: `experiment.SECTION.KEY=VALUE`
        /// (e.g. experiment.mutation.weight_sigma=0.2) or `profile.SECTION.KEY=VALUE` (e.g.
        /// profile.servo.p_gain=2). Repeatable; stored in config.toml like every setting.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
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
    },
    /// Run a suite: every robot × target × repeat (seed) of FILE.toml, all at once over the
    /// worker pool, each run in OUT/<robot>_t<target>_s<seed>/ (the folder `run` writes).
    ///
    /// experiments/paper.toml is the paper's grid (9 robots × 5 targets × 5 repeats). Every
    /// run writes a checkpoint after each generation; after a crash, the same command with
    /// --resume continues, and the results are the same as an uninterrupted suite's.
    Suite {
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
    },
    /// Write DIR/report/: the paper's Fig. 4 (mean δ per generation, per robot, one line per
    /// target), Fig. 5 (the best three trajectories per robot and target), a summary table
    /// (summary.md, summary.csv) and index.html showing it all. Works on a suite that is still
    /// running or was interrupted, and says what is missing.
    Report {
        /// A suite folder (or any folder of run folders).
        dir: PathBuf,
        /// Where a suite compares learners: the learner whose final best the others are
        /// measured against (the evaluations each needs to reach 50% and 90% of it).
        #[arg(long, value_enum, default_value = "hyperneat")]
        reference: coordinator::config::LearnerName,
    },
    /// Write a self-contained HTML viewer (no network) of a run's best individual: its robot
    /// from above, animated from the simulated poses, with a time slider, the core's path and
    /// the target direction.
    View {
        /// A run's best/ folder (or the run folder).
        best: PathBuf,
        /// Where to write it (default BEST/viewer.html).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Measure evaluations per second through the cluster: rounds of random controllers, as
    /// a generation is sent. With --noop the local workers (and `worker serve --noop`) answer
    /// without simulating, which measures the coordinator's and Zenoh's cost per evaluation.
    Bench {
        /// A built-in robot name or the path of a robot file.
        #[arg(default_value = "spider9")]
        robot: String,
        /// Evaluations per round.
        #[arg(long, default_value_t = 100)]
        jobs: usize,
        /// Rounds; the median round's rate is reported.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        /// Seconds per evaluation after settling (default: the sim profile's, 60).
        #[arg(long)]
        duration: Option<f64>,
        /// A sim profile TOML file (`worker profile` prints the default); --duration
        /// overrides its duration.
        #[arg(long, value_name = "FILE.toml")]
        profile: Option<PathBuf>,
        /// Local workers answer at once without simulating.
        #[arg(long)]
        noop: bool,
        /// Wait for this many worker slots before timing (default: the local workers', or 1).
        #[arg(long)]
        min_slots: Option<usize>,
        #[command(flatten)]
        cluster: ClusterArgs,
    },
    /// Compare runs over a window of generations, as a Markdown table: the share of movers
    /// (evaluations whose core ends at least the config's mover_displacement_m, 0.1 m, from
    /// its start), the population's mean δ and the movers' (means of the per-generation means),
    /// that mean δ over the same number of generations from generation 0, the best individual
    /// at the window's last generation, how many of the stored champion's hinges oscillate
    /// (see `worker cpg`), and, from evaluations.csv when it is there (gunzip a committed
    /// evaluations.csv.gz beside it): the share of bred children whose first parent was a
    /// mover, the share of those that move, of the children of a mover within 20° of the
    /// target the share that move within 30° ("direction kept") and the share that walk away
    /// from it, δ > 90° ("reversed"), and the median |δ child − δ parent| between movers. A
    /// second table splits those children by what made them (origin, and the mutation where
    /// evaluations.csv records it).
    Compare {
        /// Run folders written by `coordinator run` (or suites' run folders).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The window's first generation.
        #[arg(long, default_value_t = 80)]
        from: u32,
        /// The window's last generation (default: each run's last).
        #[arg(long)]
        to: Option<u32>,
        /// How many trailing components of a folder name its row.
        #[arg(long, default_value_t = 2)]
        name_depth: usize,
        /// Also draw FIGURE.png and FIGURE.svg: every run's mean δ per generation (the
        /// paper's Fig. 4) in one chart, with the share of movers below.
        #[arg(long, value_name = "FIGURE")]
        figure: Option<PathBuf>,
    },
    /// Re-evaluate a run's stored best controller and check it reproduces the stored fitness
    /// and trajectory exactly.
    Replay {
        /// A run folder written by `coordinator run`.
        dir: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // By default the coordinator's own decisions (workers joining and leaving, slots retired,
    // jobs re-queued, invalid evaluations) and everyone's warnings.
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn,coordinator=info".into());
    // Colours only on a terminal: a log file or journal gets plain text.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let logs = tracing_subscriber::fmt().with_writer(std::io::stderr).with_ansi(ansi).with_env_filter(filter);
    match cli.log_format {
        LogFormat::Text => logs.init(),
        LogFormat::Json => logs.json().init(),
    }
    match run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("coordinator: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// One progress bar per run (up to 16 runs), one for all runs together, and a line for the
/// cluster.
struct Bars {
    runs: Vec<Option<ProgressBar>>,
    total: ProgressBar,
    cluster: ProgressBar,
}

/// Above this many runs, only the whole and the cluster are shown.
const RUN_BARS: usize = 16;

impl Bars {
    fn new(runs: &[PlannedRun], generations: u32) -> Bars {
        let multi = MultiProgress::new();
        let style = ProgressStyle::with_template("{prefix:24} gen {pos:>3}/{len} [{bar:25}] {elapsed_precise} ETA {eta_precise}  {msg}")
            .expect("a valid template")
            .progress_chars("=> ");
        let runs_bars = runs
            .iter()
            .map(|r| {
                (runs.len() <= RUN_BARS).then(|| {
                    let bar = multi.add(ProgressBar::new(generations as u64));
                    bar.set_style(style.clone());
                    bar.set_prefix(r.name.clone());
                    bar
                })
            })
            .collect();
        // Generations already done by resumed runs count as done.
        let done: u64 = runs
            .iter()
            .filter(|r| r.resume)
            .filter_map(|r| coordinator::run::Checkpoint::read(&r.out.join(coordinator::run::CHECKPOINT)).ok().flatten())
            .map(|c| c.done as u64)
            .sum();
        let total = ProgressBar::new(runs.len() as u64 * generations as u64);
        total.set_position(done);
        total.reset_eta();
        if runs.len() > 1 {
            multi.add(total.clone());
        }
        total.set_style(
            ProgressStyle::with_template("{prefix:24} gen {pos:>6}/{len} [{bar:25}] {elapsed_precise} ETA {eta_precise}  {msg}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        total.set_prefix(format!("all {} runs", runs.len()));
        let cluster = multi.add(ProgressBar::new_spinner());
        cluster.set_style(ProgressStyle::with_template("{msg}").expect("a valid template"));
        Bars { runs: runs_bars, total, cluster }
    }

    fn finish(&self) {
        for b in self.runs.iter().flatten() {
            b.finish();
        }
        self.total.finish();
        self.cluster.finish();
    }
}

struct RunBar {
    run: Option<ProgressBar>,
    total: ProgressBar,
}

impl Progress for RunBar {
    fn generation(&mut self, s: &GenerationSummary, best_ever: f64) {
        self.total.inc(1);
        if let Some(bar) = &self.run {
            bar.set_position(s.generation as u64 + 1);
            // Evaluations served from the run's own results need no simulation.
            let cached = s.evaluations.saturating_sub(s.simulations);
            bar.set_message(format!(
                "best {:.4} (ever {best_ever:.4})  δ {:.1}°  distProjection {:.3} m  species {}  simulations {} (cached {cached})",
                s.best_fitness, s.best_delta_deg, s.best_dist_projection, s.species, s.simulations
            ));
        }
    }
}

impl Observer for Bars {
    fn run(&self, index: usize) -> Box<dyn Progress + '_> {
        Box::new(RunBar { run: self.runs[index].clone(), total: self.total.clone() })
    }

    fn cluster(&self, s: &ClusterStatus) {
        let waiting = if s.workers == 0 { "  (waiting for workers)" } else { "" };
        let checked = match (s.verified, s.mismatches) {
            (0, _) => String::new(),
            (v, 0) => format!("  checked {v}"),
            (v, m) => format!("  checked {v}, WRONG {m} (workers quarantined {}, results redone {})", s.quarantined, s.redone),
        };
        // A slot back after a missed deadline says a worker was paused (swapping, stopped).
        let resumed = if s.resumed == 0 { String::new() } else { format!("  slots back after a pause {}", s.resumed) };
        self.cluster.set_message(format!(
            "workers {} ({} slots)  busy {}  queued {}  {:.1} evaluations/s  done {}  re-queued {}  dropped {}{resumed}{checked}{waiting}",
            s.workers,
            s.slots,
            s.busy,
            s.queued,
            s.per_second,
            s.completed,
            s.requeued,
            s.duplicates + s.rejected
        ));
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run { robot, target, seed, shorter, learner, config, profile, set, out, resume, no_cache, cluster } => {
            let mut experiment = match &config {
                None => ExperimentConfig::default(),
                Some(p) => {
                    let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
                    toml::from_str(&text).with_context(|| format!("{}: not a valid experiment config", p.display()))?
                }
            };
            let mut sim = sim_profile(profile.as_deref())?;
            shorter.apply(&mut experiment, &mut sim);
            if let Some(l) = learner {
                experiment.learner = l;
            }
            for assignment in &set {
                match assignment.split_once('.') {
                    Some(("experiment", rest)) => experiment = protocol::settings::set(&experiment, rest).map_err(anyhow::Error::msg)?,
                    Some(("profile", rest)) => sim = protocol::settings::set(&sim, rest).map_err(anyhow::Error::msg)?,
                    _ => bail!("`--set {assignment}`: the key starts with experiment. or profile. (e.g. experiment.mutation.weight_sigma=0.2)"),
                }
            }
            experiment.validate().map_err(anyhow::Error::msg).context("the experiment config")?;
            sim.validate()?;
            if target.iter().any(|t| !(t.is_finite() && t.abs() <= 360.0)) {
                bail!("--target {target:?}: expected degrees in [-360, 360]");
            }
            let body = protocol::robot_file::load(&robot)?;
            protocol::Layout::for_profile(&body, &sim)?;
            let runs: Vec<PlannedRun> = target
                .iter()
                .map(|&t| {
                    let name = launch::run_name(&body.name, t, seed);
                    let folder = out.join(&name);
                    let config = RunConfig {
                        robot: body.name.clone(),
                        target_deg: t,
                        seed,
                        experiment: experiment.clone(),
                        profile: sim.clone(),
                        evaluation: EvaluationConfig { cache: !no_cache },
                    };
                    PlannedRun { name, config, body: body.clone(), out: folder, resume }
                })
                .collect();
            if out.join("config.toml").exists() {
                let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
                bail!(
                    "{} is itself a run folder: --out names the folder that holds the run folders (<robot>_t<target>_s<seed>/); for this run, pass --out {}",
                    out.display(),
                    parent.display()
                );
            }
            for r in &runs {
                if r.out.join("config.toml").exists() && !resume {
                    bail!("{} already holds a run; add --resume to continue it, or choose another --out", r.out.display());
                }
            }
            let experiment_name = out.file_name().map_or("experiment".into(), |n| n.to_string_lossy().into_owned());
            let backend = cluster.backend(&experiment_name)?;

            let code = launch_runs(&runs, &backend, &experiment, &out)?;
            // The replay page of each run's best individual, and where to look.
            for r in runs.iter().filter(|r| r.out.join("best/controller.json").is_file()) {
                let v = coordinator::report::viewer::write(&r.out.join("best"), None).with_context(|| format!("the replay page of {}", r.out.display()))?;
                let d = r.out.display();
                println!("  figures: {d}/fitness.png, {d}/delta.png (Fig. 4), {d}/trajectories.png (Fig. 5)");
                println!("  replay page (open it in a browser): {}", v.file.display());
            }
            Ok(code)
        }
        Command::Suite { file, out, resume, robots, targets, repeats, no_cache, shorter, cluster } => {
            let mut suite = SuiteConfig::load(&file)?;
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
            coordinator::suite::prepare(&suite, &out, resume)?;
            for r in &mut runs {
                r.resume = resume;
            }
            let experiment_name = out.file_name().map_or("suite".into(), |n| n.to_string_lossy().into_owned());
            let backend = cluster.backend(&experiment_name)?;
            launch_runs(&runs, &backend, &suite.experiment, &out)
        }
        Command::Report { dir, reference } => {
            let r = coordinator::report::write(&dir, &coordinator::report::ReportOptions { reference })?;
            println!("{} of {} runs complete -> {}", r.complete, r.runs, r.dir.join("index.html").display());
            for (name, done, of) in &r.partial {
                println!("  in progress or interrupted: {name} ({done}/{of} generations)");
            }
            for name in &r.missing {
                println!("  not started: {name}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::View { best, out } => {
            let v = coordinator::report::viewer::write(&best, out.as_deref())?;
            println!("{} frames of {} boxes -> {}", v.frames, v.parts, v.file.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench { robot, jobs, rounds, duration, profile, noop, min_slots, cluster } => {
            let Backend::Cluster(options) = cluster.backend("bench")? else {
                bail!("--in-process does not use the cluster: bench measures the cluster");
            };
            if jobs == 0 || rounds == 0 {
                bail!("--jobs and --rounds must be at least 1");
            }
            let body = protocol::robot_file::load(&robot)?;
            let mut profile = sim_profile(profile.as_deref())?;
            if let Some(d) = duration {
                profile.timing.duration_seconds = d;
            }
            profile.validate()?;
            let min_slots = min_slots.unwrap_or(options.local_workers.max(1));
            let (simulator, fingerprint) = worker::serve::simulation(noop);
            let setup = coordinator::cluster::bench::BenchSetup { options, simulator, fingerprint, body, profile: profile.clone(), jobs, rounds, min_slots };
            let told = std::cell::Cell::new(false);
            let report = coordinator::cluster::bench::run(setup, &|slots| {
                if !told.replace(true) {
                    eprintln!("coordinator: waiting for {min_slots} worker slots ({slots} so far)");
                }
            })?;
            let rates: Vec<String> = report.rates.iter().map(|r| format!("{r:.1}")).collect();
            println!(
                "{robot}, {} s evaluations{}, {} workers with {} slots: {rounds} rounds of {jobs}: {} evaluations/s; median {:.1} µs per evaluation",
                profile.timing.duration_seconds,
                if noop { " (no-op simulation)" } else { "" },
                report.workers,
                report.slots,
                rates.join(" "),
                report.seconds_per_evaluation * 1e6
            );
            println!("payloads per evaluation: job {} bytes, result {} bytes (postcard, before Zenoh's framing)", report.job_bytes, report.result_bytes);
            println!(
                "results delivered {} for {} jobs sent ({}); duplicates dropped {}, jobs re-queued {}, replies or tokens refused {}",
                report.accepted,
                report.sent,
                if report.accepted == report.sent && report.duplicates == 0 { "each exactly once" } else { "NOT each exactly once" },
                report.duplicates,
                report.requeued,
                report.rejected
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Compare { dirs, from, to, name_depth, figure } => {
            let windows = dirs.iter().map(|d| coordinator::report::compare::window(d, from, to)).collect::<anyhow::Result<Vec<_>>>()?;
            print!("{}", coordinator::report::compare::markdown(&windows, name_depth));
            if let Some(made_by) = coordinator::report::compare::made_by_markdown(&windows, name_depth) {
                print!("\n{made_by}");
            }
            if let Some(figure) = figure {
                let lines = windows
                    .iter()
                    .map(|w| coordinator::report::compare::delta_line(&w.dir, coordinator::report::compare::row_name(&w.dir, name_depth)))
                    .collect::<anyhow::Result<Vec<_>>>()?;
                let dir = figure.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
                let name = figure.file_name().context("--figure needs a file name")?.to_string_lossy();
                std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
                coordinator::report::plots::delta_by_target(dir, &name, &lines, "Mean δ of the population")?;
                println!("wrote {}.png and .svg", figure.display());
            }
            Ok(ExitCode::SUCCESS)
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

/// The sim profile of `--profile FILE`, or the default.
fn sim_profile(file: Option<&std::path::Path>) -> anyhow::Result<protocol::SimProfile> {
    file.map_or_else(|| Ok(protocol::SimProfile::default()), worker::profile_edit::load)
}

/// Runs every planned run at once with progress bars, prints a line per run, and says how it
/// ended: 0 all done, 130 stopped by Ctrl-C, 2 a run failed.
fn launch_runs(runs: &[PlannedRun], backend: &Backend, experiment: &ExperimentConfig, out: &std::path::Path) -> anyhow::Result<ExitCode> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ncoordinator: stopping after this generation (Ctrl-C again to quit at once)");
    })
    .context("installing the Ctrl-C handler")?;

    let generations = experiment.evolution.generations;
    let how = match backend {
        Backend::InProcess { threads } => format!("{threads} threads in this process"),
        Backend::Cluster(o) => format!(
            "{} local worker slots{}, cluster {:?}",
            o.local_workers,
            if o.listen.is_empty() { String::new() } else { format!(", remote workers on {}", o.listen.join(" ")) },
            o.cluster
        ),
    };
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.config.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let seeds = seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(",");
    eprintln!(
        "coordinator: {} run(s) of {} generations × {}, seed {seeds}, on {how} -> {}",
        runs.len(),
        generations,
        experiment.evolution.population,
        out.display()
    );
    let bars = Bars::new(runs, generations);
    let outcomes = launch::run_all(runs, backend, &bars, &stop)?;
    bars.finish();
    let mut failed = false;
    let mut interrupted = false;
    for (r, outcome) in runs.iter().zip(outcomes) {
        match outcome {
            Err(e) => {
                failed = true;
                eprintln!("coordinator: {e:#}");
            }
            Ok(outcome) => {
                interrupted |= outcome.interrupted;
                if let (Some(a), Some(b)) = (outcome.summaries.first(), outcome.summaries.last()) {
                    println!(
                        "{}: generation 0 best {:.4} (δ {:.1}°), generation {} best {:.4} (δ {:.1}°, distProjection {:.3} m); {} evaluations ({} simulated, the rest cached) in {:.0} s{} -> {}",
                        r.name,
                        a.best_fitness,
                        a.best_delta_deg,
                        b.generation,
                        b.best_fitness,
                        b.best_delta_deg,
                        b.best_dist_projection,
                        b.evaluations,
                        b.simulations,
                        b.wall_seconds,
                        if outcome.interrupted { " (stopped early)" } else { "" },
                        r.out.display()
                    );
                }
            }
        }
    }
    Ok(if failed {
        ExitCode::from(2)
    } else if interrupted {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}
