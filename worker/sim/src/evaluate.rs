//! One evaluation: a robot settles, then walks under its CPG for the evaluation time, and its
//! core's trajectory is scored by the directed-locomotion fitness.
//!
//! Bad input (a body, controller or profile that does not make sense) is an error. A
//! simulation that goes wrong (NaN, an explosion, the robot leaving the ground) is not: it is
//! a result marked invalid with the reason, so a learner can carry on.

use crate::cpg::Cpg;
use crate::physics::{Part, RobotWorld};
use crate::servo;
use protocol::layout::Layout;
use protocol::{EvaluationRequest, EvaluationResult, Sample, Validity, fitness};

/// Why an evaluation could not even start.
#[derive(Debug, thiserror::Error)]
pub enum EvaluationError {
    #[error(transparent)]
    Body(#[from] protocol::BodyError),
    #[error(transparent)]
    Controller(#[from] protocol::ControllerError),
    #[error(transparent)]
    Profile(#[from] protocol::profile::ProfileError),
    #[error("target angle {0}° is not a finite number of degrees in [-360, 360]")]
    Target(f64),
}

/// Measurements of the physics' health over an evaluation, for tests and benchmarks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// The largest distance between a joint's two anchors seen at any sample (m).
    pub max_joint_gap: f64,
    /// The largest |hinge angle| seen at any controller update (rad).
    pub max_hinge_angle: f64,
    /// The smallest z component of the core's up axis seen at any sample.
    pub min_up_z: f64,
    /// The largest part speed seen at any controller update (m/s).
    pub max_speed: f64,
    /// Every hinge's angle at every controller update after T0 (rad), when asked for.
    pub hinge_angles: Vec<Vec<f64>>,
}

/// A result with its diagnostics.
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub result: EvaluationResult,
    pub diagnostics: Diagnostics,
}

/// Every box of the robot at every trajectory sample instant after T0: what a viewer draws.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Recording {
    pub parts: Vec<Part>,
    pub frames: Vec<Frame>,
}

/// The boxes' world poses at one instant: centre (m) and quaternion (x, y, z, w), in the
/// order of [`Recording::parts`].
#[derive(Clone, Debug, serde::Serialize)]
pub struct Frame {
    pub t: f64,
    pub poses: Vec<[f64; 7]>,
}

/// Runs one evaluation.
pub fn evaluate(request: &EvaluationRequest) -> Result<EvaluationResult, EvaluationError> {
    run(request, None, false, None).map(|e| e.result)
}

/// Runs one evaluation and records every box's pose at each sample; the result is the same
/// as [`evaluate`]'s.
pub fn evaluate_recording(
    request: &EvaluationRequest,
) -> Result<(EvaluationResult, Recording), EvaluationError> {
    let mut recording = Recording { parts: Vec::new(), frames: Vec::new() };
    let e = run(request, None, false, Some(&mut recording))?;
    Ok((e.result, recording))
}

/// Runs one evaluation and reports its diagnostics; `record_angles` keeps every hinge angle.
pub fn evaluate_with_diagnostics(
    request: &EvaluationRequest,
    record_angles: bool,
) -> Result<Evaluation, EvaluationError> {
    run(request, None, record_angles, None)
}

/// Runs an evaluation in which every hinge is commanded to a fixed target (rad) instead of
/// following the CPG: the servo's step response, for tests.
pub fn evaluate_fixed_targets(
    request: &EvaluationRequest,
    targets: &[f64],
) -> Result<Evaluation, EvaluationError> {
    run(request, Some(targets), true, None)
}

fn run(
    request: &EvaluationRequest,
    fixed: Option<&[f64]>,
    record_angles: bool,
    mut recording: Option<&mut Recording>,
) -> Result<Evaluation, EvaluationError> {
    let profile = &request.profile;
    profile.validate()?;
    request.body.validate()?;
    let layout = Layout::for_profile(&request.body, profile)?;
    request.controller.validate(&request.body, &layout)?;
    if !(request.target_deg.is_finite() && request.target_deg.abs() <= 360.0) {
        return Err(EvaluationError::Target(request.target_deg));
    }

    let mut world = RobotWorld::new(&request.body, &layout, profile);
    let control_dt = 1.0 / profile.cpg.controller_hz as f64;
    let mut cpg = Cpg::new(&request.body, &layout, &request.controller, &profile.cpg, control_dt);
    let per_control = profile.steps_per_control() as u64;
    let per_sample = profile.steps_per_sample() as u64;
    let step_dt = 1.0 / profile.physics.step_hz as f64;
    let hinges = world.hinge_count();
    let mut diagnostics =
        Diagnostics { min_up_z: 1.0, hinge_angles: vec![Vec::new(); hinges], ..Default::default() };

    if let Some(reason) = settle(&mut world, profile, &mut diagnostics) {
        return Ok(invalid(Vec::new(), reason, 0.0, diagnostics));
    }

    if let Some(r) = recording.as_deref_mut() {
        r.parts = world.parts();
    }
    let path_steps = profile.path_steps();
    let mut next_path = 0;
    let mut path = Vec::with_capacity(path_steps.len());
    let mut trajectory =
        Vec::with_capacity((profile.duration_steps() / per_sample) as usize + path_steps.len() + 1);
    let start = world.core_pose();
    let total = profile.duration_steps();
    for k in 0..=total {
        // Sample the state at step k (time k·dt after T0).
        let on_path = path_steps.get(next_path) == Some(&k);
        if k % per_sample == 0 || on_path {
            let pose = world.core_pose();
            let t = k as f64 * step_dt;
            trajectory.push(Sample {
                t,
                x: pose.position[0],
                y: pose.position[1],
                z: pose.position[2],
                heading: pose.heading,
            });
            if let Some(r) = recording.as_deref_mut().filter(|_| k % per_sample == 0) {
                r.frames.push(Frame { t, poses: world.part_poses() });
            }
            diagnostics.min_up_z = diagnostics.min_up_z.min(pose.up_z);
            diagnostics.max_joint_gap = diagnostics.max_joint_gap.max(world.max_joint_gap());
            if on_path {
                path.push([pose.position[0], pose.position[1]]);
                next_path += 1;
            }
        }
        if k == total {
            break;
        }
        if k % per_control == 0 {
            command(&mut world, &cpg, fixed, record_angles, &mut diagnostics, profile);
            cpg.step();
        }
        world.step();
        if let Some(reason) = failure(&world, profile, (k + 1) as f64 * step_dt, &mut diagnostics) {
            return Ok(invalid(trajectory, reason, (k + 1) as f64 * step_dt, diagnostics));
        }
    }

    let score = fitness::directed_locomotion(
        &path,
        start.heading,
        request.target_deg.to_radians(),
        &profile.fitness,
    );
    let result = EvaluationResult {
        trajectory,
        fitness: Some(score),
        validity: Validity::Valid,
        sim_seconds: total as f64 * step_dt,
    };
    Ok(Evaluation { result, diagnostics })
}

/// Settling: every servo holds 0, so the robot comes to rest on the ground before T0. Why it
/// went wrong, if it did.
fn settle(
    world: &mut RobotWorld,
    profile: &protocol::SimProfile,
    diagnostics: &mut Diagnostics,
) -> Option<String> {
    let per_control = profile.steps_per_control() as u64;
    let step_dt = 1.0 / profile.physics.step_hz as f64;
    let settle = profile.settle_steps();
    for k in 0..settle {
        if k % per_control == 0 {
            for i in 0..world.hinge_count() {
                let angle = world.hinge_angle(i);
                world.set_hinge_speed(i, servo::commanded_speed(0.0, angle, &profile.servo));
            }
        }
        world.step();
        if let Some(reason) =
            failure(world, profile, -((settle - k - 1) as f64) * step_dt, diagnostics)
        {
            return Some(reason);
        }
    }
    None
}

/// A control step: every servo's speed toward its target (the CPG's output, or a fixed one),
/// the hinge angles noted.
fn command(
    world: &mut RobotWorld,
    cpg: &Cpg,
    fixed: Option<&[f64]>,
    record_angles: bool,
    diagnostics: &mut Diagnostics,
    profile: &protocol::SimProfile,
) {
    for i in 0..world.hinge_count() {
        let angle = world.hinge_angle(i);
        diagnostics.max_hinge_angle = diagnostics.max_hinge_angle.max(angle.abs());
        if record_angles {
            diagnostics.hinge_angles[i].push(angle);
        }
        let target = match fixed {
            Some(targets) => targets[i],
            None => servo::target_angle(cpg.output(i), &profile.servo),
        };
        world.set_hinge_speed(i, servo::commanded_speed(target, angle, &profile.servo));
    }
}

/// Why the simulation has gone wrong after the step that ended at `t`, if it has.
fn failure(
    world: &RobotWorld,
    profile: &protocol::SimProfile,
    t: f64,
    diagnostics: &mut Diagnostics,
) -> Option<String> {
    if world.quarantined() {
        return Some(format!("the physics produced a non-finite state (NaN) at t = {t:.3} s"));
    }
    let speed = world.max_speed();
    if speed.is_nan() {
        return Some(format!("the physics produced a non-finite state (NaN) at t = {t:.3} s"));
    }
    diagnostics.max_speed = diagnostics.max_speed.max(speed);
    if speed > profile.validity.max_speed {
        return Some(format!(
            "the simulation exploded: a part moved at {speed:.2} m/s (limit {}) at t = {t:.3} s",
            profile.validity.max_speed
        ));
    }
    let z = world.core_height();
    if z > profile.validity.max_core_height {
        return Some(format!(
            "the robot left the ground: the core reached z = {z:.3} m (limit {}) at t = {t:.3} s",
            profile.validity.max_core_height
        ));
    }
    None
}

fn invalid(
    trajectory: Vec<Sample>,
    reason: String,
    sim_seconds: f64,
    diagnostics: Diagnostics,
) -> Evaluation {
    tracing::warn!(%reason, "invalid evaluation");
    Evaluation {
        result: EvaluationResult {
            trajectory,
            fitness: None,
            validity: Validity::Invalid(reason),
            sim_seconds,
        },
        diagnostics,
    }
}
