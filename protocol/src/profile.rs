//! The sim profile: every setting of an evaluation in one versioned, serialisable place.
//!
//! The defaults are MODEL.md's (the paper and its original simulator) plus this project's
//! measured choice of rapier settings (BENCHMARKS.md, "Physics settings"). A profile travels
//! with every evaluation request and is written into every run folder.

use crate::body::{Body, BodyError};
use crate::fitness::FitnessSettings;
use crate::layout::{CouplingRule, Geometry, Layout};
use serde::{Deserialize, Serialize};

/// The version of the profile's meaning. Bump it whenever a field is added or its meaning or
/// default changes, so that results made under different physics are never mixed silently.
///
/// - 1: the first. Hinges were coupled by grid distance ([`CouplingRule::GridDistance2`]).
/// - 2: `cpg.couplings` names the coupling rule; the default is the paper's,
///   [`CouplingRule::CommonModule`]. A version-1 profile is still read and run as it was:
///   without the setting, and with the grid rule.
pub const PROFILE_VERSION: u32 = 2;

/// How hinges are simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointModel {
    /// Reduced coordinates: joints cannot drift apart (rapier's multibody joints).
    Multibody,
    /// Constraint (impulse) joints between free bodies.
    Impulse,
}

/// Physics engine settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Physics steps per second. Must be a multiple of the controller rate and the sample rate.
    pub step_hz: u32,
    /// Solver substeps per step (rapier's `num_solver_iterations`).
    pub substeps: u32,
    /// Projected Gauss-Seidel sweeps per substep (rapier's `num_internal_pgs_iterations`).
    pub solver_iterations: u32,
    /// Joint model.
    pub joints: JointModel,
    /// rapier's `length_unit` (m): scales its contact tolerances to the robot's size.
    pub length_unit: f64,
    /// Friction coefficient of every surface. Default 1.0 (MODEL.md §3).
    pub friction: f64,
    /// Gravity (m/s²). Default 9.81.
    pub gravity: f64,
    /// Whether modules that are not attached to each other can collide. Attached modules never do.
    pub self_collisions: bool,
    /// Viscous damping on each hinge (N·m·s/rad): gear and bearing losses.
    pub hinge_damping: f64,
    /// The servo's reflected rotor inertia on each hinge (kg·m², rapier's multibody armature).
    pub hinge_armature: f64,
}

/// The servo of an active hinge (MODEL.md §3): a velocity servo, ω = P·(θ_target − θ).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSettings {
    /// P (1/s). Default 0.9, the original's.
    pub p_gain: f64,
    /// Torque limit (N·m). Default 0.17658.
    pub max_torque: f64,
    /// Speed limit (rad/s). Default 5.235988.
    pub max_speed: f64,
    /// Hinge range, ± this many degrees. Default 45.
    pub range_deg: f64,
    /// How hard the motor drives the commanded speed (N·m·s/rad): torque = k·(ω_cmd − ω),
    /// capped at the torque limit. Large k makes an ideal velocity servo.
    pub velocity_stiffness: f64,
}

/// The CPG controller's integration (MODEL.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CpgSettings {
    /// Controller updates per second: the CPG is advanced and servo commands refreshed at this
    /// rate. Default 8, the original's.
    pub controller_hz: u32,
    /// Initial x of every oscillator. Default +√2/2.
    pub initial_x: f64,
    /// Initial y of every oscillator. Default −√2/2.
    pub initial_y: f64,
    /// Neuron states are clipped to ± this. Default 1e4, the original's.
    pub saturation: f64,
    /// Which hinge pairs have coupled oscillators (docs/couplings.md). Default
    /// `common-module`, the paper's. Absent in version-1 profiles, which used
    /// `grid-distance-2`; required from version 2.
    #[serde(default)]
    pub couplings: Option<CouplingRule>,
}

impl CpgSettings {
    /// The coupling rule in force: the stated one, or a version-1 profile's grid rule.
    pub fn coupling_rule(&self) -> CouplingRule {
        self.couplings.unwrap_or(CouplingRule::GridDistance2)
    }
}

/// When things happen in an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingSettings {
    /// Seconds of settling, with every servo holding 0, before the clock starts (T0).
    pub settle_seconds: f64,
    /// Seconds from T0 to T1. Default 60 (paper Table 1).
    pub duration_seconds: f64,
    /// Trajectory samples per second (at least 10).
    pub sample_hz: u32,
    /// The path length of the fitness is measured on samples taken every this fraction of the
    /// duration. Default 0.1 (every 6 s of 60 s, the original's).
    pub path_interval_fraction: f64,
}

/// When an evaluation is declared invalid rather than scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValiditySettings {
    /// Any part faster than this (m/s) means the simulation exploded.
    pub max_speed: f64,
    /// The core higher than this above the ground (m) means the robot left the ground.
    pub max_core_height: f64,
}

/// Every setting of an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimProfile {
    /// Must equal [`PROFILE_VERSION`].
    pub version: u32,
    pub physics: PhysicsSettings,
    pub servo: ServoSettings,
    pub cpg: CpgSettings,
    pub timing: TimingSettings,
    pub fitness: FitnessSettings,
    pub validity: ValiditySettings,
    pub geometry: Geometry,
}

impl Default for SimProfile {
    fn default() -> Self {
        SimProfile {
            version: PROFILE_VERSION,
            physics: PhysicsSettings {
                step_hz: 120,
                substeps: 1,
                solver_iterations: 8,
                joints: JointModel::Multibody,
                length_unit: 0.1,
                friction: 1.0,
                gravity: 9.81,
                self_collisions: true,
                hinge_damping: 0.0,
                hinge_armature: 1e-3,
            },
            servo: ServoSettings {
                p_gain: 0.9,
                max_torque: 0.17658,
                max_speed: 5.235988,
                range_deg: 45.0,
                velocity_stiffness: 10.0,
            },
            cpg: CpgSettings {
                controller_hz: 8,
                initial_x: std::f64::consts::FRAC_1_SQRT_2,
                initial_y: -std::f64::consts::FRAC_1_SQRT_2,
                saturation: 1e4,
                couplings: Some(CouplingRule::CommonModule),
            },
            timing: TimingSettings {
                settle_seconds: 1.0,
                duration_seconds: 60.0,
                sample_hz: 10,
                path_interval_fraction: 0.1,
            },
            fitness: FitnessSettings::default(),
            validity: ValiditySettings { max_speed: 5.0, max_core_height: 0.3 },
            geometry: Geometry::default(),
        }
    }
}

/// A profile that cannot be simulated, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("sim profile: {0}")]
pub struct ProfileError(pub String);

impl SimProfile {
    /// Physics steps per controller update.
    pub fn steps_per_control(&self) -> u32 {
        self.physics.step_hz / self.cpg.controller_hz
    }

    /// Physics steps per trajectory sample.
    pub fn steps_per_sample(&self) -> u32 {
        self.physics.step_hz / self.timing.sample_hz
    }

    /// The number of physics steps from T0 to T1.
    pub fn duration_steps(&self) -> u64 {
        (self.timing.duration_seconds * self.physics.step_hz as f64).round() as u64
    }

    /// The number of settling steps before T0, rounded up to whole controller periods.
    pub fn settle_steps(&self) -> u64 {
        let per = self.steps_per_control() as u64;
        let raw = (self.timing.settle_seconds * self.physics.step_hz as f64).ceil() as u64;
        raw.div_ceil(per) * per
    }

    /// The physics steps after T0 at which the fitness's path is sampled: every
    /// `path_interval_fraction` of the duration, T0 and T1 included.
    pub fn path_steps(&self) -> Vec<u64> {
        let total = self.duration_steps();
        let interval = ((self.timing.path_interval_fraction * total as f64).round() as u64).max(1);
        let mut steps: Vec<u64> = (0..=total).step_by(interval as usize).collect();
        if steps.last() != Some(&total) {
            steps.push(total);
        }
        steps
    }

    /// Checks every setting is usable, with a message naming the first one that is not.
    pub fn validate(&self) -> Result<(), ProfileError> {
        let fail = |s: String| Err(ProfileError(s));
        self.validate_version()?;
        self.validate_rates()?;
        self.validate_values()?;
        let g = &self.geometry;
        let dims = [g.core_size, g.brick_size, g.hinge_frame_size, g.hinge_servo_size].concat();
        let lengths = [
            g.core_mass,
            g.core_slot_offset,
            g.brick_mass,
            g.brick_slot_offset,
            g.hinge_frame_mass,
            g.hinge_frame_center,
            g.hinge_servo_mass,
            g.hinge_servo_center,
            g.hinge_joint,
            g.hinge_length,
        ];
        if dims.iter().chain(&lengths).any(|v| !(v.is_finite() && *v > 0.0)) {
            return fail("every geometry size, mass and offset must be a positive number".into());
        }
        Ok(())
    }

    /// The version and the coupling rule it names.
    fn validate_version(&self) -> Result<(), ProfileError> {
        let fail = |s: String| Err(ProfileError(s));
        match (self.version, self.cpg.couplings) {
            (PROFILE_VERSION, Some(_)) | (1, None) => {}
            (PROFILE_VERSION, None) => {
                return fail(format!(
                    "cpg.couplings is missing: version {PROFILE_VERSION} names the coupling rule (\"common-module\" or \"grid-distance-2\")"
                ));
            }
            (1, Some(_)) => {
                return fail(format!(
                    "cpg.couplings is a setting of version {PROFILE_VERSION}, not of version 1 (which couples by grid distance)"
                ));
            }
            (v, _) => {
                return fail(format!(
                    "version {v} is not a supported version (1 or {PROFILE_VERSION})"
                ));
            }
        }
        Ok(())
    }

    /// The physics, controller and sampling rates, which must divide one another.
    fn validate_rates(&self) -> Result<(), ProfileError> {
        let fail = |s: String| Err(ProfileError(s));
        let p = &self.physics;
        if p.step_hz == 0
            || p.substeps == 0
            || p.substeps > 64
            || p.solver_iterations == 0
            || p.solver_iterations > 64
        {
            return fail(format!(
                "physics.step_hz ({}), physics.substeps ({}) and physics.solver_iterations ({}) must be positive, the last two at most 64",
                p.step_hz, p.substeps, p.solver_iterations
            ));
        }
        if self.cpg.controller_hz == 0 || !p.step_hz.is_multiple_of(self.cpg.controller_hz) {
            return fail(format!(
                "physics.step_hz ({}) must be a multiple of cpg.controller_hz ({})",
                p.step_hz, self.cpg.controller_hz
            ));
        }
        if self.timing.sample_hz < 10 || !p.step_hz.is_multiple_of(self.timing.sample_hz) {
            return fail(format!(
                "timing.sample_hz ({}) must be at least 10 and divide physics.step_hz ({})",
                self.timing.sample_hz, p.step_hz
            ));
        }
        Ok(())
    }

    /// The servo, CPG, timing, validity and fitness values and their ranges.
    fn validate_values(&self) -> Result<(), ProfileError> {
        let fail = |s: String| Err(ProfileError(s));
        let p = &self.physics;
        let positive = [
            ("physics.length_unit", p.length_unit),
            ("physics.gravity", p.gravity),
            ("servo.p_gain", self.servo.p_gain),
            ("servo.max_torque", self.servo.max_torque),
            ("servo.max_speed", self.servo.max_speed),
            ("servo.range_deg", self.servo.range_deg),
            ("servo.velocity_stiffness", self.servo.velocity_stiffness),
            ("cpg.saturation", self.cpg.saturation),
            ("timing.duration_seconds", self.timing.duration_seconds),
            ("timing.path_interval_fraction", self.timing.path_interval_fraction),
            ("validity.max_speed", self.validity.max_speed),
            ("validity.max_core_height", self.validity.max_core_height),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return fail(format!("{name} must be a positive number, not {v}"));
            }
        }
        let non_negative = [
            ("physics.friction", p.friction),
            ("physics.hinge_damping", p.hinge_damping),
            ("physics.hinge_armature", p.hinge_armature),
            ("timing.settle_seconds", self.timing.settle_seconds),
            ("fitness.penalty_factor", self.fitness.penalty_factor),
            ("fitness.epsilon", self.fitness.epsilon),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return fail(format!("{name} must be a number ≥ 0, not {v}"));
            }
        }
        if self.servo.range_deg >= 180.0 || self.timing.path_interval_fraction > 1.0 {
            return fail(
                "servo.range_deg must be below 180 and timing.path_interval_fraction at most 1"
                    .into(),
            );
        }
        if self.timing.duration_seconds > 24.0 * 3600.0 || self.timing.settle_seconds > 3600.0 {
            return fail(
                "timing.duration_seconds is limited to a day and settle_seconds to an hour".into(),
            );
        }
        if !(self.cpg.initial_x.is_finite() && self.cpg.initial_y.is_finite()) {
            return fail("cpg.initial_x and cpg.initial_y must be finite".into());
        }
        Ok(())
    }
}

// Here rather than in layout.rs: a layout knows geometry and a coupling rule, and the profile
// is what chooses them (so layout.rs does not depend on the profile).
impl Layout {
    /// Lays out `body` as `profile` says: its geometry and its coupling rule (the grid rule for
    /// a version-1 profile, which names none).
    pub fn for_profile(body: &Body, profile: &SimProfile) -> Result<Layout, BodyError> {
        Layout::new(body, &profile.geometry, profile.cpg.coupling_rule())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_profile_is_valid_and_samples_every_six_seconds() {
        let p = SimProfile::default();
        p.validate().unwrap();
        let steps = p.path_steps();
        assert_eq!(steps.len(), 11);
        assert_eq!(steps[1], 6 * p.physics.step_hz as u64);
        assert_eq!(*steps.last().unwrap(), p.duration_steps());
    }

    #[test]
    fn the_profile_round_trips_through_json() {
        let p = SimProfile::default();
        let text = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<SimProfile>(&text).unwrap(), p);
    }

    #[test]
    fn bad_profiles_are_refused_with_the_setting_named() {
        let mut p = SimProfile::default();
        p.physics.step_hz = 100;
        assert!(p.validate().unwrap_err().to_string().contains("cpg.controller_hz"));
        let mut p = SimProfile::default();
        p.servo.max_torque = f64::NAN;
        assert!(p.validate().unwrap_err().to_string().contains("servo.max_torque"));
        let p = SimProfile { version: 99, ..SimProfile::default() };
        assert!(p.validate().is_err());
        let mut p = SimProfile::default();
        p.cpg.couplings = None;
        assert!(p.validate().unwrap_err().to_string().contains("cpg.couplings is missing"));
    }

    #[test]
    fn a_version_1_profile_runs_as_it_did_with_the_grid_rule() {
        let mut v1 = SimProfile { version: 1, ..SimProfile::default() };
        v1.cpg.couplings = None;
        v1.validate().unwrap();
        assert_eq!(v1.cpg.coupling_rule(), CouplingRule::GridDistance2);
        assert_eq!(SimProfile::default().cpg.coupling_rule(), CouplingRule::CommonModule);
        v1.cpg.couplings = Some(CouplingRule::CommonModule);
        assert!(v1.validate().unwrap_err().to_string().contains("not of version 1"));
        // Through the wire format and back: the absent rule stays absent.
        let mut v1 = SimProfile { version: 1, ..SimProfile::default() };
        v1.cpg.couplings = None;
        let bytes = postcard::to_stdvec(&v1).unwrap();
        assert_eq!(postcard::from_bytes::<SimProfile>(&bytes).unwrap(), v1);
    }
}
