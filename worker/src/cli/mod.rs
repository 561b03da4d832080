//! The `worker` command line: the subcommands' arguments and what each one runs. The
//! binary (`main.rs`) only calls [`main`].

mod measure;
mod serve;
mod simulate;

use clap::{Args, Parser, Subcommand};
use protocol::SimProfile;
use protocol::profile::JointModel;
use std::path::PathBuf;
use std::process::ExitCode;

/// dirloco's simulator: evaluates modular robots walking in a commanded direction.
///
/// ROBOT is a built-in robot (spider9, spider13, spider17, gecko7, gecko12, gecko17, babyA,
/// babyB, babyC) or the path of a robot file: Revolve YAML, or this project's JSON body format.
#[derive(Parser)]
#[command(name = "worker", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a robot's layout: module poses, joints, grid cells and coupled hinges.
    Body(simulate::BodyArgs),
    /// Simulate one evaluation and write DIR/trajectory.csv and DIR/result.json.
    Simulate(simulate::SimulateArgs),
    /// Time 60 s evaluations of random controllers on one core, per robot (default: all nine).
    Bench(measure::BenchArgs),
    /// Compare the distance random controllers walk at the profile's step and at half of it.
    Converge(measure::ConvergeArgs),
    /// Check a physics step rate on learned gaits: each run's best controller (RUN/best/
    /// controller.json, with the run's body, target and profile) evaluated at --step-hz and at
    /// --factor times that, its fitness compared. Prints each gait, the Spearman rank
    /// correlation of the fitness over all of them and the median relative error. Issue 13's
    /// test: Spearman at least 0.95 and median error at most 5%, on at least 40 gaits.
    StepCheck(measure::StepCheckArgs),
    /// Explain a controller: per hinge, whether its commanded angle oscillates, is pinned at
    /// a limit, drifts or stays still, with its amplitude and frequency; and the eigenvalues
    /// of the CPG's matrix.
    ///
    /// The CPG is open loop, so this is exactly what the servos are commanded in an
    /// evaluation. "Oscillating" (used by the learner's evaluations.csv): over the second half
    /// of the evaluation, an amplitude of at least 5°, at least one full swing, and not at one
    /// limit for 90% of the time.
    Cpg(simulate::CpgArgs),
    /// How sharp a controller's fitness peak is: evaluate it, then PROBES neighbours whose
    /// every parameter is multiplied by (1 + RELATIVE·N(0, 1)), and print each one's fitness,
    /// δ and distProjection.
    Perturb(simulate::PerturbArgs),
    /// Print the sim profile (the default, or the one the flags make) as TOML.
    Profile(simulate::PrintProfileArgs),
    /// Print a robot in this project's JSON body format (e.g. to convert a Revolve file).
    Convert(simulate::ConvertArgs),
    /// Serve evaluations to a coordinator over Zenoh until SIGTERM or Ctrl-C.
    ///
    /// The worker is stateless: every job carries its body, controller, target and sim
    /// profile. It keeps retrying while the coordinator is not up, reconnects when it
    /// restarts, and on SIGTERM finishes the jobs it is running before it exits.
    Serve(serve::ServeArgs),
}

/// Sim profile settings: a file, then individual overrides.
#[derive(Args)]
struct ProfileArgs {
    /// A sim profile TOML file (`worker profile` prints the default).
    #[arg(long, value_name = "FILE.toml")]
    profile: Option<PathBuf>,
    /// Evaluation time in seconds after settling.
    #[arg(long)]
    duration: Option<f64>,
    /// Physics steps per second.
    #[arg(long)]
    step_hz: Option<u32>,
    /// Solver substeps per physics step.
    #[arg(long)]
    substeps: Option<u32>,
    /// Joint model: multibody or impulse.
    #[arg(long, value_parser = parse_joints)]
    joints: Option<JointModel>,
    /// Let modules that are not attached to each other collide: true or false.
    #[arg(long)]
    self_collisions: Option<bool>,
    /// Set any profile setting, e.g. `--set servo.p_gain=2` or `--set physics.solver_iterations=2`
    /// (repeatable; names as `worker profile` prints them).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

fn parse_joints(s: &str) -> Result<JointModel, String> {
    match s {
        "multibody" => Ok(JointModel::Multibody),
        "impulse" => Ok(JointModel::Impulse),
        _ => Err(format!("`{s}` is not a joint model (multibody or impulse)")),
    }
}

impl ProfileArgs {
    pub(super) fn build(&self) -> anyhow::Result<SimProfile> {
        let mut p = match &self.profile {
            None => SimProfile::default(),
            Some(path) => crate::profile_edit::load(path)?,
        };
        if let Some(d) = self.duration {
            p.timing.duration_seconds = d;
        }
        if let Some(v) = self.step_hz {
            p.physics.step_hz = v;
        }
        if let Some(v) = self.substeps {
            p.physics.substeps = v;
        }
        if let Some(v) = self.joints {
            p.physics.joints = v;
        }
        if let Some(v) = self.self_collisions {
            p.physics.self_collisions = v;
        }
        for assignment in &self.set {
            p = crate::profile_edit::set(&p, assignment)?;
        }
        p.validate()?;
        Ok(p)
    }
}

/// The `worker` binary: logging to stderr, the command, and exit code 2 with the error.
pub fn main() -> ExitCode {
    // Colours only on a terminal: a log file or journal gets plain text.
    tracing_subscriber::fmt()
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "warn,worker=info,serve=info".into()),
        )
        .init();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("worker: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Body(args) => simulate::body(args),
        Command::Simulate(args) => simulate::simulate(args),
        Command::Bench(args) => measure::bench(args),
        Command::Converge(args) => measure::converge(args),
        Command::StepCheck(args) => measure::step_check(args),
        Command::Cpg(args) => simulate::cpg(args),
        Command::Perturb(args) => simulate::perturb(args),
        Command::Profile(args) => simulate::profile(args),
        Command::Convert(args) => simulate::convert(args),
        Command::Serve(args) => serve::serve(args),
    }
}
