//! The `coordinator` command line: one module per group of subcommands, over the library.
//! `main.rs` only calls [`main`].

mod args;
mod bars;
mod evolve;
mod relearn;
mod runs;
mod tools;

use bars::Stop;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// dirloco's learner: HyperNEAT evolves CPPNs that set a modular robot's CPG so that it walks
/// in a commanded direction (Lan et al., PPSN 2018).
///
/// ROBOT is a built-in robot (spider9, spider13, spider17, gecko7, gecko12, gecko17, babyA,
/// babyB, babyC) or the path of a robot file (Revolve YAML, or this project's JSON).
#[derive(Parser)]
#[command(name = "coordinator", version, about, long_about)]
pub struct Cli {
    /// Log lines as text or as JSON objects (one per line), on stderr. RUST_LOG sets the
    /// level (default `warn,coordinator=info,runs=info,cluster=info`: warnings, and the
    /// coordinator's workers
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
    Run(runs::RunArgs),

    /// Run a suite: every robot × target × repeat (seed) of FILE.toml, all at once over the
    /// worker pool, each run in OUT/<robot>_t<target>_s<seed>/ (the folder `run` writes).
    ///
    /// experiments/paper.toml is the paper's grid (9 robots × 5 targets × 5 repeats). Every
    /// run writes a checkpoint after each generation; after a crash, the same command with
    /// --resume continues, and the results are the same as an uninterrupted suite's.
    Suite(runs::SuiteArgs),

    /// Write DIR/report/: the paper's Fig. 4 (mean δ per generation, per robot, one line per
    /// target), Fig. 5 (the best three trajectories per robot and target), a summary table
    /// (summary.md, summary.csv) and index.html showing it all. Works on a suite that is still
    /// running or was interrupted, and says what is missing.
    ///
    /// On an evolution folder (`coordinator evolve`'s): the learned fitness over generations,
    /// the body descriptors over generations, the best bodies from above and the lineage of
    /// the best.
    Report(tools::ReportArgs),

    /// Evolve bodies: each newborn (random bodies first, then children by mutation and
    /// subtree crossover) learns to walk towards the target(s) in its infancy, with any
    /// learner (BO by default), and its fitness is what it learned (one infancy or several,
    /// survivors re-measured: --infancies, --remeasure-cap); (μ + λ) selection keeps the
    /// fittest, or age-fitness Pareto selection protects newborns. All newborns of a generation
    /// learn at once over the workers, as a suite's
    /// runs do. A checkpoint after every generation, and every infancy's own after each of its
    /// batches: Ctrl-C stops after the batches in flight, and --resume continues exactly.
    Evolve(evolve::EvolveArgs),

    /// Write a random body (as generation 0 of `evolve` grows them: modules attached at random
    /// free slots of the core and its descendants, flat, one module per grid cell, at least
    /// one hinge) as a robot file, and print its descriptors.
    RandomBody(evolve::RandomBodyArgs),

    /// Learn bodies again from scratch, each with several fresh seeds and one infancy (BO, 50
    /// evaluations by default), so that neither a lucky infancy nor an inherited gait decides:
    /// an evolution's fittest distinct bodies (--evolution, --top), robot files (--robot),
    /// the nine hand-made robots (--handmade), random bodies (--random, the control). Runs
    /// over the cluster, resumable (--resume); ends with relearn.md: each body's mean and 95%
    /// interval, each group's, and a two-sided Mann-Whitney test between groups on per-body
    /// means (a body is the unit, its seeds repeated measurements), and relearn.png.
    Relearn(relearn::RelearnArgs),

    /// Write a self-contained HTML viewer (no network) of a run's best individual: its robot
    /// from above, animated from the simulated poses, with a time slider, the core's path and
    /// the target direction.
    View(tools::ViewArgs),

    /// Measure evaluations per second through the cluster: rounds of random controllers, as
    /// a generation is sent. With --noop the local workers (and `worker serve --noop`) answer
    /// without simulating, which measures the coordinator's and Zenoh's cost per evaluation.
    Bench(tools::BenchArgs),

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
    Compare(tools::CompareArgs),

    /// Re-evaluate a run's stored best controller and check it reproduces the stored fitness
    /// and trajectory exactly.
    Replay(tools::ReplayArgs),

    /// Serve the dashboard of a folder on disk: a web page of every run (for a suite, the
    /// robot × direction × seed grid with each run's state, generation, best fitness, δ and
    /// ETA), each run's curves, trajectories, Pareto front and replay, the learners of one case
    /// side by side, an evolution's bodies and lineage, and the workers as dispatch.csv tells
    /// them. It updates as the folder grows, without a reload. Read-only; everything it needs
    /// is served by this process (no network). `run`, `suite` and `evolve` serve the same page
    /// live with --dashboard ADDR. To reach it from another machine, prefer
    /// `ssh -L 8080:127.0.0.1:8080 HOST` to binding beyond loopback.
    Dashboard(tools::DashboardServeArgs),
}

/// Parses the command line, sets up the logs, runs the command and says how it ended.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    logs(cli.log_format);
    match dispatch(cli.command, &Stop) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("coordinator: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn logs(format: LogFormat) {
    // By default the coordinator's own decisions (workers joining and leaving, slots retired,
    // jobs re-queued, invalid evaluations) and everyone's warnings.
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "warn,coordinator=info,runs=info,cluster=info".into());
    // Colours only on a terminal: a log file or journal gets plain text.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let logs = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(ansi)
        .with_env_filter(filter);
    let set = match format {
        LogFormat::Text => logs.try_init(),
        LogFormat::Json => logs.json().try_init(),
    };
    if set.is_err() {
        eprintln!("coordinator: the logs were set up already");
    }
}

fn dispatch(command: Command, stop: &Stop) -> anyhow::Result<ExitCode> {
    match command {
        Command::Run(args) => runs::run(args, stop),
        Command::Suite(args) => runs::suite(args, stop),
        Command::Evolve(args) => evolve::evolve(args, stop),
        Command::RandomBody(args) => evolve::random_body(args),
        Command::Relearn(args) => relearn::relearn(args, stop),
        Command::Report(args) => tools::report(args),
        Command::View(args) => tools::view(args),
        Command::Bench(args) => tools::bench(args),
        Command::Compare(args) => tools::compare(args),
        Command::Replay(args) => tools::replay(args),
        Command::Dashboard(args) => tools::dashboard(args, stop),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn parse(args: &[&str]) -> Command {
        let mut argv = vec!["coordinator"];
        argv.extend(args);
        Cli::try_parse_from(argv).map_err(|e| e.to_string()).expect("the flags parse").command
    }

    /// The Python package builds each spec from keywords with serde's defaults; the command
    /// line from flags with clap's. Given the fewest arguments, both must be the same spec,
    /// or `dirloco.run` and `coordinator run` would learn differently.
    #[test]
    fn the_specs_defaults_are_the_flags_defaults() {
        let same = |a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| {
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        };
        let backend = cluster::backend::BackendSpec::default();
        let Command::Run(run) = parse(&["run", "gecko7", "--target", "20", "--out", "o"]) else {
            panic!("not run")
        };
        let keywords: ::runs::spec::RunSpec =
            serde_json::from_value(json!({"robot": "gecko7", "target": [20.0], "out": "o"}))
                .unwrap();
        same(&run.spec, &keywords);
        same(&run.cluster, &backend);
        let Command::Suite(suite) = parse(&["suite", "s.toml", "--out", "o"]) else {
            panic!("not suite")
        };
        let keywords: ::runs::spec::SuiteSpec =
            serde_json::from_value(json!({"file": "s.toml", "out": "o"})).unwrap();
        same(&suite.spec, &keywords);
        let Command::Evolve(evolve) = parse(&["evolve", "--target", "20", "--out", "o"]) else {
            panic!("not evolve")
        };
        let keywords: ::runs::spec::EvolveSpec =
            serde_json::from_value(json!({"target": [20.0], "out": "o"})).unwrap();
        same(&evolve.spec, &keywords);
        same(&evolve.cluster, &backend);
        let Command::Relearn(relearn) = parse(&["relearn", "--out", "o"]) else {
            panic!("not relearn")
        };
        let keywords: ::runs::spec::RelearnSpec =
            serde_json::from_value(json!({"out": "o"})).unwrap();
        same(&relearn.spec, &keywords);
        // And the check can fail: a keyword that is not the default is seen.
        let other: ::runs::spec::RelearnSpec =
            serde_json::from_value(json!({"out": "o", "top": 4})).unwrap();
        assert_ne!(format!("{:?}", relearn.spec), format!("{other:?}"));
        // Rungs as the command line writes them.
        let Command::Evolve(evolve) =
            parse(&["evolve", "--target", "20", "--out", "o", "--rung", "10x20"])
        else {
            panic!("not evolve")
        };
        let keywords: ::runs::spec::EvolveSpec =
            serde_json::from_value(json!({"target": [20.0], "out": "o", "rung": ["10x20"]}))
                .unwrap();
        same(&evolve.spec, &keywords);
    }
}
