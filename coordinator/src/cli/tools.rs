//! The commands that read run folders or measure: `report`, `view`, `bench`, `compare`,
//! `replay`.

use anyhow::{Context, bail};
use clap::Args;
use cluster::backend::{Backend, BackendSpec};
use runs::spec::sim_profile;
use std::path::PathBuf;
use std::process::ExitCode;

/// `coordinator report`: see its help.
#[derive(Args)]
pub(super) struct ReportArgs {
    /// A suite folder, any folder of run folders, a folder of suite folders (each with its
    /// suite.toml: the paper grid's hyperneat/ and bo/, reported together and compared per
    /// evaluation), an evolution folder, or a folder of evolution folders (compared: learned
    /// fitness against evaluations spent, and each one's first and last generations).
    dir: PathBuf,
    /// Where a suite compares learners: the learner whose final best the others are
    /// measured against (the evaluations each needs to reach 50% and 90% of it).
    #[arg(long, value_enum, default_value = "hyperneat")]
    reference: runs::config::LearnerName,
}

pub(super) fn report(args: ReportArgs) -> anyhow::Result<ExitCode> {
    let ReportArgs { dir, reference } = args;
    match report::write_folder(&dir, &report::ReportOptions { reference })? {
        report::Written::Relearning { done, planned, .. } => println!(
            "a relearning, {done} of {planned} runs finished -> {0}/relearn.md, relearn.csv, relearn.png (and .svg)",
            dir.display()
        ),
        report::Written::Evolution(out) => println!(
            "an evolution -> {}/{{fitness,descriptors,diversity,bodies,lineage}}.png (and .svg)",
            out.display()
        ),
        report::Written::Evolutions { dir: out, count } => println!(
            "{count} evolutions -> {0}/evolutions.png (and .svg), {0}/evolutions.md",
            out.display()
        ),
        report::Written::Runs(r) => {
            println!(
                "{} of {} runs complete -> {}",
                r.complete,
                r.runs,
                r.dir.join("index.html").display()
            );
            for (name, done, of) in &r.partial {
                println!("  in progress or interrupted: {name} ({done}/{of} generations)");
            }
            for name in &r.missing {
                println!("  not started: {name}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `coordinator view`: see its help.
#[derive(Args)]
pub(super) struct ViewArgs {
    /// A run's best/ folder (or the run folder).
    best: PathBuf,
    /// Where to write it (default BEST/viewer.html).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(super) fn view(args: ViewArgs) -> anyhow::Result<ExitCode> {
    let ViewArgs { best, out } = args;
    let v = report::viewer::write(&best, out.as_deref())?;
    println!("{} frames of {} boxes -> {}", v.frames, v.parts, v.file.display());
    Ok(ExitCode::SUCCESS)
}

/// `coordinator bench`: see its help.
#[derive(Args)]
pub(super) struct BenchArgs {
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
    cluster: BackendSpec,
}

pub(super) fn bench(args: BenchArgs) -> anyhow::Result<ExitCode> {
    let BenchArgs { robot, jobs, rounds, duration, profile, noop, min_slots, cluster } = args;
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
    let (simulator, fingerprint) = sim::simulation(noop);
    let setup = cluster::bench::BenchSetup {
        options,
        simulator,
        fingerprint,
        body,
        profile: profile.clone(),
        jobs,
        rounds,
        min_slots,
    };
    let told = std::cell::Cell::new(false);
    let report = cluster::bench::run(setup, &|slots| {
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
    println!(
        "payloads per evaluation: job {} bytes, result {} bytes (postcard, before Zenoh's framing)",
        report.job_bytes, report.result_bytes
    );
    println!(
        "results delivered {} for {} jobs sent ({}); duplicates dropped {}, jobs re-queued {}, replies or tokens refused {}",
        report.accepted,
        report.sent,
        if report.accepted == report.sent && report.duplicates == 0 {
            "each exactly once"
        } else {
            "NOT each exactly once"
        },
        report.duplicates,
        report.requeued,
        report.rejected
    );
    Ok(ExitCode::SUCCESS)
}

/// `coordinator compare`: see its help.
#[derive(Args)]
pub(super) struct CompareArgs {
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
}

pub(super) fn compare(args: CompareArgs) -> anyhow::Result<ExitCode> {
    let CompareArgs { dirs, from, to, name_depth, figure } = args;
    let windows = dirs
        .iter()
        .map(|d| report::compare::window(d, from, to))
        .collect::<anyhow::Result<Vec<_>>>()?;
    print!("{}", report::compare::markdown(&windows, name_depth));
    if let Some(made_by) = report::compare::made_by_markdown(&windows, name_depth) {
        print!("\n{made_by}");
    }
    if let Some(figure) = figure {
        let lines = windows
            .iter()
            .map(|w| {
                report::compare::delta_line(&w.dir, report::compare::row_name(&w.dir, name_depth))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let dir = figure
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        let name = figure.file_name().context("--figure needs a file name")?.to_string_lossy();
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        report::plots::delta_by_target(
            dir,
            &name,
            &lines,
            report::plots::XAxis::Generation,
            "Mean δ of the population",
        )?;
        println!("wrote {}.png and .svg", figure.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `coordinator replay`: see its help.
#[derive(Args)]
pub(super) struct ReplayArgs {
    /// A run folder written by `coordinator run`.
    dir: PathBuf,
}

pub(super) fn replay(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    let ReplayArgs { dir } = args;
    let r = runs::run::replay(&dir)?;
    if r.exact() {
        println!(
            "{}: the best controller reproduces fitness {} exactly, trajectory identical",
            dir.display(),
            r.stored_fitness
        );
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

/// `coordinator dashboard`: see its help.
#[derive(Args)]
pub(super) struct DashboardServeArgs {
    /// A run, suite or evolution folder, or a folder of them (finished or still growing).
    dir: PathBuf,
    /// Where to listen (127.0.0.1:0 picks a free port). Beyond loopback a token is needed:
    /// DIRLOCO_DASHBOARD_TOKEN or --token-file.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "ADDR")]
    bind: std::net::SocketAddr,
    /// A file holding the token (not the command line, where `ps` shows it).
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
}

pub(super) fn dashboard(
    args: DashboardServeArgs,
    stop: &super::bars::Stop,
) -> anyhow::Result<ExitCode> {
    if !args.dir.is_dir() {
        anyhow::bail!("{} is not a folder", args.dir.display());
    }
    let options = dashboard::DashboardOptions::new(args.bind, args.token_file.as_deref())?;
    let stop = stop.flag()?;
    let page = dashboard::Dashboard::start(&args.dir, options, None)?;
    eprintln!(
        "coordinator: dashboard on {} (of {}; Ctrl-C stops it)",
        page.url(),
        args.dir.display()
    );
    while !stop.load(std::sync::atomic::Ordering::SeqCst) {
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    Ok(ExitCode::SUCCESS)
}
