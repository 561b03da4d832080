//! `worker bench`, `converge` and `step-check`: what the simulator costs and how its step
//! size changes results.

use super::ProfileArgs;
use crate::bench;
use anyhow::{Context, bail};
use clap::Args;
use protocol::SimProfile;
use std::path::PathBuf;

// `worker bench`: see its help.
#[derive(Args)]
pub(super) struct BenchArgs {
    /// Built-in robot names or robot files (default: the nine test robots).
    pub(super) robots: Vec<String>,
    /// Evaluations per robot.
    #[arg(long, default_value_t = 5)]
    pub(super) evaluations: usize,
    /// A Python that can import mujoco (4.0.1) and numpy: each robot is then also timed in
    /// MuJoCo (bench/mujoco/mujoco_time.py, median of --evaluations rollouts of 60 s), right
    /// after its own timing, and the ratio MuJoCo / dirloco is printed with its geometric mean.
    #[arg(long, value_name = "PYTHON")]
    pub(super) mujoco_python: Option<PathBuf>,
    /// The folder of mujoco_time.py and the MJCF models (default: bench/mujoco here, or
    /// in the repository this worker was built from).
    #[arg(long, value_name = "DIR")]
    pub(super) mujoco_dir: Option<PathBuf>,
    #[command(flatten)]
    pub(super) profile: ProfileArgs,
}

pub(super) fn bench(args: BenchArgs) -> anyhow::Result<()> {
    let BenchArgs { robots, evaluations, mujoco_python, mujoco_dir, profile } = args;
    let profile = profile.build()?;
    let mujoco_dir = mujoco_dir.unwrap_or_else(|| {
        let here = PathBuf::from("bench/mujoco");
        if here.is_dir() {
            here
        } else {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../bench/mujoco"))
        }
    });
    let mujoco = mujoco_python.map(|python| bench::Mujoco { python, dir: mujoco_dir });
    if let Some(m) = &mujoco {
        m.check().map_err(anyhow::Error::msg).context("--mujoco-python")?;
    }
    println!("{}", profile_summary(&profile));
    println!(
        "one core, {evaluations} random controllers per robot; CPU and wall are medians per evaluation"
    );
    let mujoco_head = if mujoco.is_some() {
        format!(" {:>10} {:>8}", "MuJoCo s", "ratio")
    } else {
        String::new()
    };
    println!(
        "{:<9} {:>6} {:>8} {:>8} {:>9} {:>8} {:>10} {:>8} {:>9} {:>10}{mujoco_head}",
        "robot",
        "hinges",
        "cpu s",
        "wall s",
        "RT factor",
        "invalid",
        "joint gap",
        "min up",
        "max v m/s",
        "hold drift"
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
            r.robot,
            r.hinges,
            r.cpu_median,
            r.wall_median,
            r.real_time_factor,
            r.invalid,
            r.worst.max_joint_gap,
            r.worst.min_up_z,
            r.worst.max_speed,
            r.hold_drift
        );
    }
    match mujoco {
        Some(_) => println!(
            "ratio: MuJoCo's wall seconds for 60 s over dirloco's for one evaluation (settling included), one run after the other; geometric mean {:.2}, lowest {:.2}",
            bench::geometric_mean(&ratios),
            ratios.iter().copied().fold(f64::INFINITY, f64::min)
        ),
        None => {
            println!("(--mujoco-python PYTHON adds MuJoCo's time for each robot and the ratio)")
        }
    }
    Ok(())
}

// `worker converge`: see its help.
#[derive(Args)]
pub(super) struct ConvergeArgs {
    /// Built-in robot names or robot files (default: the nine test robots).
    pub(super) robots: Vec<String>,
    /// Random controllers per robot.
    #[arg(long, default_value_t = 20)]
    pub(super) controllers: usize,
    #[command(flatten)]
    pub(super) profile: ProfileArgs,
}

pub(super) fn converge(args: ConvergeArgs) -> anyhow::Result<()> {
    let ConvergeArgs { robots, controllers, profile } = args;
    let profile = profile.build()?;
    println!("{}", profile_summary(&profile));
    println!(
        "{controllers} random controllers per robot, each at {} Hz and at {} Hz; errors relative to the finer step (floor {} m)",
        profile.physics.step_hz,
        profile.physics.step_hz * 2,
        bench::DISTANCE_FLOOR
    );
    println!(
        "{:<9} {:>14} {:>14} {:>12} {:>8}",
        "robot", "distance err", "vector err", "distance m", "invalid"
    );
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
    Ok(())
}

// `worker step-check`: see its help.
#[derive(Args)]
pub(super) struct StepCheckArgs {
    /// Run folders (each with body.json, config.toml and best/controller.json).
    #[arg(required = true)]
    pub(super) runs: Vec<PathBuf>,
    /// The step rate to check, in Hz.
    #[arg(long)]
    pub(super) step_hz: u32,
    /// The reference runs at this many times the rate.
    #[arg(long, default_value_t = 4)]
    pub(super) factor: u32,
}

pub(super) fn step_check(args: StepCheckArgs) -> anyhow::Result<()> {
    let StepCheckArgs { runs, step_hz, factor } = args;
    if factor < 2 {
        bail!("--factor {factor}: the reference must be finer, at least 2");
    }
    println!(
        "each run's best controller at {step_hz} Hz and at {} Hz (its own profile otherwise); fitness (Eq. 5)",
        step_hz * factor
    );
    println!("{:<48} {:>10} {:>10} {:>9}", "run", "coarse", "fine", "error");
    let (mut coarse, mut fine, mut errors) = (Vec::new(), Vec::new(), Vec::new());
    for run in &runs {
        let gait = bench::learned_gait(run)?;
        let r = bench::gait_step(&gait, step_hz, factor)
            .with_context(|| format!("{}", run.display()))?;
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
    Ok(())
}

fn robots_or_all(robots: Vec<String>) -> Vec<String> {
    if robots.is_empty() {
        protocol::robot_file::builtin_names().into_iter().map(String::from).collect()
    } else {
        robots
    }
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
