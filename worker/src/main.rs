//! The `worker` binary: parses arguments and calls the library.

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};
use protocol::profile::JointModel;
use protocol::{EvaluationRequest, Layout, SimProfile, Validity};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use sim::{controller, evaluate, oscillation};
use worker::{bench, body_view, output, serve};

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
    Body {
        /// A built-in robot name or the path of a robot file.
        robot: String,
        /// Print JSON: {"robot", "modules": [{"id", "type", "parent", "slot", "position",
        /// "rotation", "grid", "joint"}], "coupling_rule", "couplings"}, positions in metres,
        /// robot frame.
        #[arg(long)]
        json: bool,
        /// Which hinges to couple: common-module (the paper's: both are tree neighbours of one
        /// module) or grid-distance-2 (cells two apart on the top-down grid; sim profiles of
        /// version 1). docs/couplings.md.
        #[arg(long, default_value = "common-module")]
        couplings: protocol::CouplingRule,
    },
    /// Simulate one evaluation and write DIR/trajectory.csv and DIR/result.json.
    Simulate {
        /// A built-in robot name or the path of a robot file.
        robot: String,
        /// Target direction in degrees relative to the robot's heading at T0; + is to its left.
        #[arg(long, allow_hyphen_values = true)]
        target: f64,
        /// `random` (drawn from --seed) or a controller JSON file (see protocol::controller).
        #[arg(long, default_value = "random")]
        controller: String,
        /// Seed of the random controller.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The folder to write into (created if missing).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// Time 60 s evaluations of random controllers on one core, per robot (default: all nine).
    Bench {
        /// Built-in robot names or robot files (default: the nine test robots).
        robots: Vec<String>,
        /// Evaluations per robot.
        #[arg(long, default_value_t = 5)]
        evaluations: usize,
        /// A Python that can import mujoco (4.0.1) and numpy: each robot is then also timed in
        /// MuJoCo (bench/mujoco/mujoco_time.py, median of --evaluations rollouts of 60 s), right
        /// after its own timing, and the ratio MuJoCo / dirloco is printed with its geometric mean.
        #[arg(long, value_name = "PYTHON")]
        mujoco_python: Option<PathBuf>,
        /// The folder of mujoco_time.py and the MJCF models (default: bench/mujoco here, or
        /// in the repository this worker was built from).
        #[arg(long, value_name = "DIR")]
        mujoco_dir: Option<PathBuf>,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// Compare the distance random controllers walk at the profile's step and at half of it.
    Converge {
        /// Built-in robot names or robot files (default: the nine test robots).
        robots: Vec<String>,
        /// Random controllers per robot.
        #[arg(long, default_value_t = 20)]
        controllers: usize,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// Check a physics step rate on learned gaits: each run's best controller (RUN/best/
    /// controller.json, with the run's body, target and profile) evaluated at --step-hz and at
    /// --factor times that, its fitness compared. Prints each gait, the Spearman rank
    /// correlation of the fitness over all of them and the median relative error. Issue 13's
    /// test: Spearman at least 0.95 and median error at most 5%, on at least 40 gaits.
    StepCheck {
        /// Run folders (each with body.json, config.toml and best/controller.json).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// The step rate to check, in Hz.
        #[arg(long)]
        step_hz: u32,
        /// The reference runs at this many times the rate.
        #[arg(long, default_value_t = 4)]
        factor: u32,
    },
    /// Explain a controller: per hinge, whether its commanded angle oscillates, is pinned at
    /// a limit, drifts or stays still, with its amplitude and frequency; and the eigenvalues
    /// of the CPG's matrix.
    ///
    /// The CPG is open loop, so this is exactly what the servos are commanded in an
    /// evaluation. "Oscillating" (used by the learner's evaluations.csv): over the second half
    /// of the evaluation, an amplitude of at least 5°, at least one full swing, and not at one
    /// limit for 90% of the time.
    Cpg {
        /// A built-in robot name or the path of a robot file.
        robot: String,
        /// `random` (drawn from --seed) or a controller JSON file, e.g. a run's
        /// best/controller.json.
        #[arg(long)]
        controller: String,
        /// Seed of the random controller.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// How sharp a controller's fitness peak is: evaluate it, then PROBES neighbours whose
    /// every parameter is multiplied by (1 + RELATIVE·N(0, 1)), and print each one's fitness,
    /// δ and distProjection.
    Perturb {
        /// A built-in robot name or the path of a robot file.
        robot: String,
        /// A controller JSON file, e.g. a run's best/controller.json.
        #[arg(long)]
        controller: PathBuf,
        /// Target direction in degrees relative to the robot's heading at T0; + is to its left.
        #[arg(long, allow_hyphen_values = true)]
        target: f64,
        /// The relative size of the perturbations (0.01 = 1%).
        #[arg(long, default_value_t = 0.01)]
        relative: f64,
        /// Neighbours to evaluate.
        #[arg(long, default_value_t = 10)]
        probes: u64,
        /// The first neighbour's seed (the others follow).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// Print the sim profile (the default, or the one the flags make) as TOML.
    Profile {
        #[command(flatten)]
        profile: ProfileArgs,
    },
    /// Print a robot in this project's JSON body format (e.g. to convert a Revolve file).
    Convert {
        /// A built-in robot name or the path of a robot file.
        robot: String,
    },
    /// Serve evaluations to a coordinator over Zenoh until SIGTERM or Ctrl-C.
    ///
    /// The worker is stateless: every job carries its body, controller, target and sim
    /// profile. It keeps retrying while the coordinator is not up, reconnects when it
    /// restarts, and on SIGTERM finishes the jobs it is running before it exits.
    Serve {
        /// The coordinator's endpoint, e.g. tcp/10.0.0.5:7447 (repeatable; overrides the
        /// endpoints of --zenoh-config).
        #[arg(long, value_name = "ENDPOINT")]
        connect: Vec<String>,
        /// Simulations at once; default one per core.
        #[arg(long)]
        slots: Option<usize>,
        /// The cluster to serve: keys live under dirloco/<cluster>/.
        #[arg(long, default_value = protocol::keys::DEFAULT_CLUSTER)]
        cluster: String,
        /// A Zenoh config file (JSON5), e.g. deploy/worker-tls.json5 for TLS and a password.
        #[arg(long, value_name = "FILE")]
        zenoh_config: Option<PathBuf>,
        /// The name this worker gives in logs and results; default host-pid.
        #[arg(long)]
        name: Option<String>,
        /// Answer every job at once with an empty result of the right size, without
        /// simulating: for measuring the dispatch path (`coordinator bench --noop`).
        #[arg(long)]
        noop: bool,
        /// For tests only: answer no job before SIGTERM, so a test can stop a worker that
        /// certainly has jobs in progress.
        #[arg(long, hide = true)]
        hold_until_stop: bool,
        /// For tests only: alter every N-th result by one ulp, to test that a coordinator
        /// catches a worker whose results are wrong.
        #[arg(long, hide = true, value_name = "N")]
        lie_every: Option<u64>,
    },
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
    fn build(&self) -> anyhow::Result<SimProfile> {
        let mut p = match &self.profile {
            None => SimProfile::default(),
            Some(path) => worker::profile_edit::load(path)?,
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
            p = worker::profile_edit::set(&p, assignment)?;
        }
        p.validate()?;
        Ok(p)
    }
}

fn main() -> ExitCode {
    // Colours only on a terminal: a log file or journal gets plain text.
    tracing_subscriber::fmt()
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn,worker=info".into()),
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

/// Resolves on SIGTERM (systemd, kill) or Ctrl-C.
async fn stop_signal() {
    use tokio::signal::unix::{SignalKind, signal};
    match signal(SignalKind::terminate()) {
        Ok(mut term) => {
            tokio::select! {
                _ = term.recv() => {}
                _ = tokio::signal::ctrl_c() => {}
            }
        }
        Err(_) => {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

fn robots_or_all(robots: Vec<String>) -> Vec<String> {
    if robots.is_empty() { protocol::robot_file::builtin_names().into_iter().map(String::from).collect() } else { robots }
}

/// The controller a `--controller` flag names: `random` (drawn from `seed`, which is returned)
/// or a controller file.
fn controller_from(source: &str, seed: u64, body: &protocol::Body, layout: &Layout) -> anyhow::Result<(protocol::CpgParams, Option<u64>)> {
    if source == "random" { Ok((controller::random(body, layout, seed), Some(seed))) } else { Ok((controller::load(source.as_ref(), body, layout)?, None)) }
}

/// `worker cpg`'s table.
fn oscillation_table(robot: &str, report: &oscillation::CpgReport, profile: &SimProfile) -> String {
    let seconds = profile.timing.duration_seconds;
    let mut t = format!(
        "{robot}: {} of {} hinges oscillate over the second half of a {seconds} s evaluation (amplitude >= {}°, a full swing, < {:.0}% at one limit)\n",
        report.oscillating(),
        report.hinges.len(),
        oscillation::MIN_AMPLITUDE_DEG,
        100.0 * oscillation::PINNED_SHARE
    );
    t += &format!("{:<14} {:<12} {:>9} {:>8} {:>9} {:>9}\n", "hinge", "motion", "amp (deg)", "mean", "freq (Hz)", "at limit");
    for h in &report.hinges {
        t += &format!("{:<14} {:<12} {:>9.1} {:>8.1} {:>9.3} {:>8.0}%\n", h.hinge, h.motion.name(), h.amplitude_deg, h.mean_deg, h.frequency_hz, 100.0 * h.at_limit_share);
    }
    let growing = report.eigenvalues.iter().filter(|e| e.0 > 1e-9).count();
    t += &format!(
        "CPG matrix: {} eigenvalues, {growing} with a positive real part (growing modes); largest |state| at the end {:.3e} (saturation {:.0e})\n",
        report.eigenvalues.len(),
        report.final_max_state,
        report.saturation
    );
    for (re, im) in &report.eigenvalues {
        t += &format!("  {re:+.4} {im:+.4}i\n");
    }
    t
}

fn profile_summary(p: &SimProfile) -> String {
    format!(
        "sim profile v{}: {:?} joints, {} Hz x {} substeps, length_unit {}, self-collisions {}, controller {} Hz, settle {} s, {} s evaluations",
        p.version,
        p.physics.joints,
        p.physics.step_hz,
        p.physics.substeps,
        p.physics.length_unit,
        p.physics.self_collisions,
        p.cpg.controller_hz,
        p.timing.settle_seconds,
        p.timing.duration_seconds
    )
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Body { robot, json, couplings } => {
            let body = protocol::robot_file::load(&robot)?;
            let layout = Layout::new(&body, &protocol::Geometry::default(), couplings)?;
            let text = if json { body_view::to_json(&body, &layout) } else { body_view::top_view(&body, &layout) };
            print!("{text}");
        }
        Command::Simulate { robot, target, controller: source, seed, out, profile } => {
            let profile = profile.build()?;
            let body = protocol::robot_file::load(&robot)?;
            let layout = Layout::for_profile(&body, &profile)?;
            let (controller, seed) = controller_from(&source, seed, &body, &layout)?;
            let request = EvaluationRequest { body, controller, target_deg: target, profile };
            let started = Instant::now();
            let result = evaluate::evaluate(&request)?;
            let wall = started.elapsed().as_secs_f64();
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            output::write_atomic(&out.join("trajectory.csv"), &output::trajectory_csv(&result.trajectory))
                .with_context(|| format!("writing {}", out.join("trajectory.csv").display()))?;
            let summary = output::ResultJson::new(&request.body.name, target, &result, wall, seed);
            output::write_atomic(&out.join("result.json"), &(serde_json::to_string_pretty(&summary)? + "\n"))
                .with_context(|| format!("writing {}", out.join("result.json").display()))?;
            match (&result.validity, result.fitness) {
                (Validity::Valid, Some(f)) => println!(
                    "{} target {target:+}°: fitness {:.5}, δ {:.1}°, distProjection {:.4} m, lengthTra {:.4} m, penalty {:.5}; {:.0} s simulated in {wall:.2} s -> {}",
                    request.body.name,
                    f.fitness,
                    f.delta.to_degrees(),
                    f.dist_projection,
                    f.length_tra,
                    f.penalty,
                    result.sim_seconds,
                    out.display()
                ),
                (Validity::Invalid(reason), _) => println!(
                    "{} target {target:+}°: INVALID: {reason}; {wall:.2} s -> {}",
                    request.body.name,
                    out.display()
                ),
                (Validity::Valid, None) => bail!("a valid result without a fitness"),
            }
        }
        Command::Bench { robots, evaluations, mujoco_python, mujoco_dir, profile } => {
            let profile = profile.build()?;
            let mujoco_dir = mujoco_dir.unwrap_or_else(|| {
                let here = PathBuf::from("bench/mujoco");
                if here.is_dir() { here } else { PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../bench/mujoco")) }
            });
            let mujoco = mujoco_python.map(|python| bench::Mujoco { python, dir: mujoco_dir });
            if let Some(m) = &mujoco {
                m.check().map_err(anyhow::Error::msg).context("--mujoco-python")?;
            }
            println!("{}", profile_summary(&profile));
            println!("one core, {evaluations} random controllers per robot; CPU and wall are medians per evaluation");
            let mujoco_head = if mujoco.is_some() { format!(" {:>10} {:>8}", "MuJoCo s", "ratio") } else { String::new() };
            println!(
                "{:<9} {:>6} {:>8} {:>8} {:>9} {:>8} {:>10} {:>8} {:>9} {:>10}{mujoco_head}",
                "robot", "hinges", "cpu s", "wall s", "RT factor", "invalid", "joint gap", "min up", "max v m/s", "hold drift"
            );
            let mut ratios = Vec::new();
            for name in robots_or_all(robots) {
                let body = protocol::robot_file::load(&name)?;
                let r = bench::bench(&body, &profile, evaluations)?;
                let mujoco_cells = match &mujoco {
                    Some(m) => {
                        let seconds = m.seconds(&r.robot, evaluations).map_err(anyhow::Error::msg)?;
                        ratios.push(seconds / r.wall_median);
                        format!(" {:>10.3} {:>8.2}", seconds, seconds / r.wall_median)
                    }
                    None => String::new(),
                };
                println!(
                    "{:<9} {:>6} {:>8.3} {:>8.3} {:>9.0} {:>8} {:>10.1e} {:>8.3} {:>9.3} {:>8.1e} m{mujoco_cells}",
                    r.robot, r.hinges, r.cpu_median, r.wall_median, r.real_time_factor, r.invalid,
                    r.worst.max_joint_gap, r.worst.min_up_z, r.worst.max_speed, r.hold_drift
                );
            }
            match mujoco {
                Some(_) => println!(
                    "ratio: MuJoCo's wall seconds for 60 s over dirloco's for one evaluation (settling included), one run after the other; geometric mean {:.2}, lowest {:.2}",
                    bench::geometric_mean(&ratios),
                    ratios.iter().copied().fold(f64::INFINITY, f64::min)
                ),
                None => println!("(--mujoco-python PYTHON adds MuJoCo's time for each robot and the ratio)"),
            }
        }
        Command::StepCheck { runs, step_hz, factor } => {
            if factor < 2 {
                bail!("--factor {factor}: the reference must be finer, at least 2");
            }
            println!("each run's best controller at {step_hz} Hz and at {} Hz (its own profile otherwise); fitness (Eq. 5)", step_hz * factor);
            println!("{:<48} {:>10} {:>10} {:>9}", "run", "coarse", "fine", "error");
            let (mut coarse, mut fine, mut errors) = (Vec::new(), Vec::new(), Vec::new());
            for run in &runs {
                let gait = bench::learned_gait(run)?;
                let r = bench::gait_step(&gait, step_hz, factor).with_context(|| format!("{}", run.display()))?;
                let error = (r.coarse - r.fine).abs() / r.fine.abs().max(0.05);
                println!("{:<48} {:>10.4} {:>10.4} {:>8.1}%", r.name, r.coarse, r.fine, 100.0 * error);
                coarse.push(r.coarse);
                fine.push(r.fine);
                errors.push(error);
            }
            let rho = bench::spearman(&coarse, &fine);
            let median = bench::median(errors);
            println!(
                "{} gaits: Spearman {rho:.3} (at least 0.95 asked), median error {:.1}% (at most 5%; relative to the fine fitness, floor 0.05): {}",
                runs.len(),
                100.0 * median,
                if rho >= 0.95 && median <= 0.05 && runs.len() >= 40 { "passes" } else { "does not pass" }
            );
        }
        Command::Converge { robots, controllers, profile } => {
            let profile = profile.build()?;
            println!("{}", profile_summary(&profile));
            println!(
                "{controllers} random controllers per robot, each at {} Hz and at {} Hz; errors relative to the finer step (floor {} m)",
                profile.physics.step_hz,
                profile.physics.step_hz * 2,
                bench::DISTANCE_FLOOR
            );
            println!("{:<9} {:>14} {:>14} {:>12} {:>8}", "robot", "distance err", "vector err", "distance m", "invalid");
            let mut all = Vec::new();
            for name in robots_or_all(robots) {
                let body = protocol::robot_file::load(&name)?;
                let r = bench::converge(&body, &profile, controllers)?;
                println!(
                    "{:<9} {:>13.1}% {:>13.1}% {:>12.3} {:>8}",
                    r.robot,
                    100.0 * r.median_distance_error,
                    100.0 * r.median_vector_error,
                    r.median_distance,
                    r.invalid
                );
                all.push(r.median_distance_error);
            }
            let worst = all.iter().copied().fold(0.0, f64::max);
            println!("worst robot's median distance error: {:.1}%", 100.0 * worst);
        }
        Command::Cpg { robot, controller: source, seed, json, profile } => {
            let profile = profile.build()?;
            let body = protocol::robot_file::load(&robot)?;
            let layout = Layout::for_profile(&body, &profile)?;
            let (params, _) = controller_from(&source, seed, &body, &layout)?;
            let report = oscillation::analyse(&body, &layout, &params, &profile);
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", oscillation_table(&body.name, &report, &profile));
            }
        }
        Command::Perturb { robot, controller: file, target, relative, probes, seed, profile } => {
            if !(relative.is_finite() && relative >= 0.0) {
                bail!("--relative {relative}: expected a number >= 0");
            }
            let profile = profile.build()?;
            let body = protocol::robot_file::load(&robot)?;
            let layout = Layout::for_profile(&body, &profile)?;
            let original = controller::load(&file, &body, &layout)?;
            let mut deltas = Vec::new();
            println!("probe,seed,fitness,delta_deg,dist_projection_m");
            for k in 0..=probes {
                let params = if k == 0 { original.clone() } else { controller::perturbed(&original, relative, seed + k - 1) };
                let request = EvaluationRequest { body: body.clone(), controller: params, target_deg: target, profile: profile.clone() };
                let result = evaluate::evaluate(&request)?;
                let name = if k == 0 { "original".to_string() } else { (seed + k - 1).to_string() };
                match result.fitness {
                    Some(f) => {
                        println!("{k},{name},{},{},{}", f.fitness, f.delta.to_degrees(), f.dist_projection);
                        if k > 0 {
                            deltas.push(f.delta.to_degrees());
                        }
                    }
                    None => println!("{k},{name},,,"),
                }
            }
            if !deltas.is_empty() {
                deltas.sort_by(f64::total_cmp);
                eprintln!(
                    "{probes} neighbours at {:.1}%: delta median {:.1}°, range {:.1}-{:.1}°",
                    100.0 * relative,
                    bench::median(deltas.clone()),
                    deltas[0],
                    deltas[deltas.len() - 1]
                );
            }
        }
        Command::Profile { profile } => {
            print!("{}", toml::to_string(&profile.build()?)?);
        }
        Command::Serve { connect, slots, cluster, zenoh_config, name, noop, hold_until_stop, lie_every } => {
            protocol::keys::check_chunk("cluster", &cluster).map_err(anyhow::Error::msg)?;
            let slots = slots.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            if slots == 0 {
                bail!("--slots must be at least 1");
            }
            let config = serve::client_config(&connect, zenoh_config.as_deref())?;
            let (simulator, fingerprint) = sim::simulation(noop);
            let options = serve::ServeOptions {
                cluster,
                slots,
                name: name.unwrap_or_else(serve::default_name),
                simulator: match (noop, lie_every) {
                    (false, Some(0)) => bail!("--lie-every must be at least 1"),
                    (false, Some(n)) => serve::lying(simulator, n),
                    (true, _) | (false, None) => simulator,
                },
                fingerprint,
                linger: serve::LINGER,
                hold_until_stop,
            };
            // Zenoh needs the multi-thread runtime; two threads drive the network side, the
            // simulations run on blocking threads.
            let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
            let endpoints = config.get_json("connect/endpoints").unwrap_or_default();
            runtime.block_on(async move {
                // open() returns once connected: it retries while the coordinator is down.
                tracing::info!("connecting to {endpoints} (retrying until the coordinator is up)");
                let session = zenoh::open(config).await.map_err(|e| anyhow::anyhow!("opening the Zenoh session: {e}"))?;
                serve::serve(session.clone(), options, stop_signal()).await?;
                let _ = session.close().await;
                anyhow::Ok(())
            })?;
        }
        Command::Convert { robot } => {
            let body = protocol::robot_file::load(&robot).context("reading the robot")?;
            print!("{}", protocol::robot_file::to_json(&body));
        }
    }
    Ok(())
}
