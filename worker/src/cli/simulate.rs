//! `worker body`, `simulate`, `cpg`, `perturb`, `profile` and `convert`: one robot, one
//! controller at a time.

use super::ProfileArgs;
use crate::{body_view, output};
use anyhow::{Context, bail};
use clap::Args;
use protocol::{EvaluationRequest, Layout, SimProfile, Validity};
use sim::{controller, evaluate, oscillation};
use std::path::PathBuf;
use std::time::Instant;

// `worker body`: see its help.
#[derive(Args)]
pub(super) struct BodyArgs {
    /// A built-in robot name or the path of a robot file.
    pub(super) robot: String,
    /// Print JSON: {"robot", "modules": [{"id", "type", "parent", "slot", "position",
    /// "rotation", "grid", "joint"}], "coupling_rule", "couplings"}, positions in metres,
    /// robot frame.
    #[arg(long)]
    pub(super) json: bool,
    /// Which hinges to couple: common-module (the paper's: both are tree neighbours of one
    /// module) or grid-distance-2 (cells two apart on the top-down grid; sim profiles of
    /// version 1). docs/couplings.md.
    #[arg(long, default_value = "common-module")]
    pub(super) couplings: protocol::CouplingRule,
}

pub(super) fn body(args: BodyArgs) -> anyhow::Result<()> {
    let BodyArgs { robot, json, couplings } = args;
    let body = protocol::robot_file::load(&robot)?;
    let layout = Layout::new(&body, &protocol::Geometry::default(), couplings)?;
    let text =
        if json { body_view::to_json(&body, &layout) } else { body_view::top_view(&body, &layout) };
    print!("{text}");
    Ok(())
}

// `worker simulate`: see its help.
#[derive(Args)]
pub(super) struct SimulateArgs {
    /// A built-in robot name or the path of a robot file.
    pub(super) robot: String,
    /// Target direction in degrees relative to the robot's heading at T0; + is to its left.
    #[arg(long, allow_hyphen_values = true)]
    pub(super) target: f64,
    /// `random` (drawn from --seed) or a controller JSON file (see protocol::controller).
    #[arg(long, default_value = "random")]
    pub(super) controller: String,
    /// Seed of the random controller.
    #[arg(long, default_value_t = 1)]
    pub(super) seed: u64,
    /// The folder to write into (created if missing).
    #[arg(long)]
    pub(super) out: PathBuf,
    #[command(flatten)]
    pub(super) profile: ProfileArgs,
}

pub(super) fn simulate(args: SimulateArgs) -> anyhow::Result<()> {
    let SimulateArgs { robot, target, controller: source, seed, out, profile } = args;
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
    output::write_atomic(
        &out.join("result.json"),
        &(serde_json::to_string_pretty(&summary)? + "\n"),
    )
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
    Ok(())
}

// `worker cpg`: see its help.
#[derive(Args)]
pub(super) struct CpgArgs {
    /// A built-in robot name or the path of a robot file.
    pub(super) robot: String,
    /// `random` (drawn from --seed) or a controller JSON file, e.g. a run's
    /// best/controller.json.
    #[arg(long)]
    pub(super) controller: String,
    /// Seed of the random controller.
    #[arg(long, default_value_t = 1)]
    pub(super) seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub(super) json: bool,
    #[command(flatten)]
    pub(super) profile: ProfileArgs,
}

pub(super) fn cpg(args: CpgArgs) -> anyhow::Result<()> {
    let CpgArgs { robot, controller: source, seed, json, profile } = args;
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
    Ok(())
}

// `worker perturb`: see its help.
#[derive(Args)]
pub(super) struct PerturbArgs {
    /// A built-in robot name or the path of a robot file.
    pub(super) robot: String,
    /// A controller JSON file, e.g. a run's best/controller.json.
    #[arg(long)]
    pub(super) controller: PathBuf,
    /// Target direction in degrees relative to the robot's heading at T0; + is to its left.
    #[arg(long, allow_hyphen_values = true)]
    pub(super) target: f64,
    /// The relative size of the perturbations (0.01 = 1%).
    #[arg(long, default_value_t = 0.01)]
    pub(super) relative: f64,
    /// Neighbours to evaluate.
    #[arg(long, default_value_t = 10)]
    pub(super) probes: u64,
    /// The first neighbour's seed (the others follow).
    #[arg(long, default_value_t = 1)]
    pub(super) seed: u64,
    #[command(flatten)]
    pub(super) profile: ProfileArgs,
}

pub(super) fn perturb(args: PerturbArgs) -> anyhow::Result<()> {
    let PerturbArgs { robot, controller: file, target, relative, probes, seed, profile } = args;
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
        let params = if k == 0 {
            original.clone()
        } else {
            controller::perturbed(&original, relative, seed + k - 1)
        };
        let request = EvaluationRequest {
            body: body.clone(),
            controller: params,
            target_deg: target,
            profile: profile.clone(),
        };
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
            crate::bench::median(deltas.clone()),
            deltas[0],
            deltas[deltas.len() - 1]
        );
    }
    Ok(())
}

// `worker profile`: see its help.
#[derive(Args)]
pub(super) struct PrintProfileArgs {
    #[command(flatten)]
    pub(super) profile: ProfileArgs,
}

pub(super) fn profile(args: PrintProfileArgs) -> anyhow::Result<()> {
    let PrintProfileArgs { profile } = args;
    print!("{}", toml::to_string(&profile.build()?)?);
    Ok(())
}

// `worker convert`: see its help.
#[derive(Args)]
pub(super) struct ConvertArgs {
    /// A built-in robot name or the path of a robot file.
    pub(super) robot: String,
}

pub(super) fn convert(args: ConvertArgs) -> anyhow::Result<()> {
    let ConvertArgs { robot } = args;
    let body = protocol::robot_file::load(&robot).context("reading the robot")?;
    print!("{}", protocol::robot_file::to_json(&body));
    Ok(())
}

/// The controller a `--controller` flag names: `random` (drawn from `seed`, which is returned)
/// or a controller file.
fn controller_from(
    source: &str,
    seed: u64,
    body: &protocol::Body,
    layout: &Layout,
) -> anyhow::Result<(protocol::CpgParams, Option<u64>)> {
    if source == "random" {
        Ok((controller::random(body, layout, seed), Some(seed)))
    } else {
        Ok((controller::load(source.as_ref(), body, layout)?, None))
    }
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
    t += &format!(
        "{:<14} {:<12} {:>9} {:>8} {:>9} {:>9}\n",
        "hinge", "motion", "amp (deg)", "mean", "freq (Hz)", "at limit"
    );
    for h in &report.hinges {
        t += &format!(
            "{:<14} {:<12} {:>9.1} {:>8.1} {:>9.3} {:>8.0}%\n",
            h.hinge,
            h.motion.name(),
            h.amplitude_deg,
            h.mean_deg,
            h.frequency_hz,
            100.0 * h.at_limit_share
        );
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
