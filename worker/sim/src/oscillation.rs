//! What a controller's CPG commands each hinge to do, read off the CPG run on its own.
//!
//! The CPG is open loop (no sensor feeds back into it), so the hinge targets of an
//! evaluation are exactly the ones computed here: the same network, initial state, controller
//! rate and duration as [`crate::evaluate`], without the physics.
//!
//! A hinge *oscillates* when, over the second half of the evaluation, its commanded angle
//! - swings with an amplitude ((max − min) / 2) of at least [`MIN_AMPLITUDE_DEG`],
//! - crosses the middle of its swing at least twice (one period; a drift is not a gait), and
//! - is not *pinned*: at one limit (±range) for at least [`PINNED_SHARE`] of the time.
//!
//! The second half is used because the first holds the transient from the initial state.

use crate::cpg::{self, Cpg};
use crate::servo;
use protocol::layout::Layout;
use protocol::{Body, CpgParams, SimProfile};
use serde::Serialize;

/// The smallest commanded amplitude that counts as an oscillation (degrees).
pub const MIN_AMPLITUDE_DEG: f64 = 5.0;

/// A hinge whose command sits at one limit for this share of the time is pinned.
pub const PINNED_SHARE: f64 = 0.9;

/// What one hinge is commanded to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HingeMotion {
    /// A periodic swing of at least the minimal amplitude.
    Oscillating,
    /// Held at one limit most of the time.
    Pinned,
    /// It moves, but does not swing back and forth (a drift or a single transition).
    Drifting,
    /// It barely moves.
    Still,
}

impl HingeMotion {
    pub fn name(self) -> &'static str {
        match self {
            HingeMotion::Oscillating => "oscillating",
            HingeMotion::Pinned => "pinned",
            HingeMotion::Drifting => "drifting",
            HingeMotion::Still => "still",
        }
    }
}

/// One hinge's commanded angle over the second half of the evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HingeCommand {
    pub hinge: String,
    pub motion: HingeMotion,
    /// (max − min) / 2 of the commanded angle (degrees).
    pub amplitude_deg: f64,
    /// The mean commanded angle (degrees).
    pub mean_deg: f64,
    /// Swings per second: crossings of the middle of the swing / 2 / seconds.
    pub frequency_hz: f64,
    /// The share of the time at +range or −range, whichever is larger.
    pub at_limit_share: f64,
}

/// A controller's CPG, analysed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CpgReport {
    pub hinges: Vec<HingeCommand>,
    /// [`cpg::eigenvalues`]: of the CPG's linear system matrix, largest real part first.
    pub eigenvalues: Vec<(f64, f64)>,
    /// The neuron states' largest magnitude at the end, and the saturation bound.
    pub final_max_state: f64,
    pub saturation: f64,
}

impl CpgReport {
    /// How many hinges oscillate.
    pub fn oscillating(&self) -> usize {
        self.hinges.iter().filter(|h| h.motion == HingeMotion::Oscillating).count()
    }
}

/// Runs the CPG of `params` (validated against `body`) for the profile's evaluation time and
/// classifies every hinge's commanded motion.
pub fn analyse(
    body: &Body,
    layout: &Layout,
    params: &CpgParams,
    profile: &SimProfile,
) -> CpgReport {
    let (hinges, final_max_state) = hinge_commands(body, layout, params, profile);
    CpgReport {
        hinges,
        eigenvalues: cpg::eigenvalues(body, params),
        final_max_state,
        saturation: profile.cpg.saturation,
    }
}

/// How many hinges of `params` oscillate: [`analyse`]'s count, without the eigenvalues (the run
/// loop asks this of every evaluation).
pub fn oscillating_hinges(
    body: &Body,
    layout: &Layout,
    params: &CpgParams,
    profile: &SimProfile,
) -> usize {
    hinge_commands(body, layout, params, profile)
        .0
        .iter()
        .filter(|h| h.motion == HingeMotion::Oscillating)
        .count()
}

/// Every hinge's commanded motion, and the states' largest magnitude at the end.
fn hinge_commands(
    body: &Body,
    layout: &Layout,
    params: &CpgParams,
    profile: &SimProfile,
) -> (Vec<HingeCommand>, f64) {
    let dt = 1.0 / profile.cpg.controller_hz as f64;
    let mut cpg = Cpg::new(body, layout, params, &profile.cpg, dt);
    let updates =
        (profile.timing.duration_seconds * profile.cpg.controller_hz as f64).round() as usize;
    let n = cpg.len();
    let mut commands: Vec<Vec<f64>> = vec![Vec::with_capacity(updates / 2 + 1); n];
    // As in an evaluation: the targets of update u are read before the CPG advances.
    for u in 0..updates {
        if 2 * u >= updates {
            for (i, c) in commands.iter_mut().enumerate() {
                c.push(servo::target_angle(cpg.output(i), &profile.servo).to_degrees());
            }
        }
        cpg.step();
    }
    let range = profile.servo.range_deg;
    let seconds = commands.first().map_or(0.0, |c| c.len() as f64 * dt);
    let hinges = params
        .oscillators
        .iter()
        .zip(&commands)
        .map(|(o, c)| classify(&o.hinge, c, range, seconds))
        .collect();
    let final_max_state =
        (0..n).map(|i| cpg.oscillator(i)).fold(0.0_f64, |m, (x, y)| m.max(x.abs()).max(y.abs()));
    (hinges, final_max_state)
}

/// Classifies one hinge's commanded angles (degrees), sampled over `seconds`.
fn classify(hinge: &str, angles: &[f64], range: f64, seconds: f64) -> HingeCommand {
    if angles.is_empty() {
        return HingeCommand {
            hinge: hinge.to_string(),
            motion: HingeMotion::Still,
            amplitude_deg: 0.0,
            mean_deg: 0.0,
            frequency_hz: 0.0,
            at_limit_share: 0.0,
        };
    }
    let (lo, hi) = angles
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &a| (lo.min(a), hi.max(a)));
    let amplitude = (hi - lo) / 2.0;
    let middle = (hi + lo) / 2.0;
    let mut crossings = 0;
    let mut side = 0.0_f64;
    for &a in angles {
        let s = (a - middle).signum();
        if a != middle {
            if side != 0.0 && s != side {
                crossings += 1;
            }
            side = s;
        }
    }
    let near = |limit: f64| {
        angles.iter().filter(|&&a| (a - limit).abs() < 1e-9).count() as f64 / angles.len() as f64
    };
    let at_limit_share = near(range).max(near(-range));
    let motion = if at_limit_share >= PINNED_SHARE {
        HingeMotion::Pinned
    } else if amplitude < MIN_AMPLITUDE_DEG {
        HingeMotion::Still
    } else if crossings < 2 {
        HingeMotion::Drifting
    } else {
        HingeMotion::Oscillating
    };
    HingeCommand {
        hinge: hinge.to_string(),
        motion,
        amplitude_deg: amplitude,
        mean_deg: angles.iter().sum::<f64>() / angles.len() as f64,
        frequency_hz: if seconds > 0.0 { crossings as f64 / 2.0 / seconds } else { 0.0 },
        at_limit_share,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::Oscillator;

    fn one_hinge(w_xy: f64, w_yx: f64, gain: f64, bias_o: f64) -> (Body, Layout, CpgParams) {
        let body = protocol::revolve::parse(
            "body: {id: Core, type: Core, children: {0: {id: H, type: ActiveHinge}}}",
            "t.yaml",
            "t",
        )
        .unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let params = CpgParams {
            oscillators: vec![Oscillator {
                hinge: "H".into(),
                w_xy,
                w_yx,
                w_xo: 1.0,
                bias_x: 0.0,
                bias_y: 0.0,
                bias_o,
                gain,
            }],
            couplings: vec![],
        };
        (body, layout, params)
    }

    fn motion(w_xy: f64, w_yx: f64, gain: f64, bias_o: f64) -> HingeCommand {
        let (body, layout, params) = one_hinge(w_xy, w_yx, gain, bias_o);
        analyse(&body, &layout, &params, &SimProfile::default()).hinges[0].clone()
    }

    #[test]
    fn opposite_signs_oscillate_at_the_expected_frequency() {
        // ω = √(w_xy·|w_yx|) = 2π·0.5 rad/s: half a swing per second.
        let w = std::f64::consts::PI;
        let h = motion(w, -w, 1.0, 0.0);
        assert_eq!(h.motion, HingeMotion::Oscillating, "{h:?}");
        assert!((h.frequency_hz - 0.5).abs() < 0.05, "{h:?}");
        // Amplitude √(x0² + y0²) = 1 → the full ±45°.
        assert!((h.amplitude_deg - 45.0).abs() < 1.0, "{h:?}");
    }

    #[test]
    fn same_signs_diverge_into_a_pinned_hinge() {
        // (With w_xy = w_yx the initial state (+√2/2, −√2/2) would be the decaying mode.)
        let h = motion(1.0, 2.0, 1.0, 0.0);
        assert_eq!(h.motion, HingeMotion::Pinned, "{h:?}");
        assert_eq!(h.frequency_hz, 0.0);
        let (body, layout, params) = one_hinge(1.0, 2.0, 1.0, 0.0);
        let report = analyse(&body, &layout, &params, &SimProfile::default());
        assert!(report.eigenvalues[0].0 > 0.9, "a growing mode: {:?}", report.eigenvalues);
        assert_eq!(report.final_max_state, report.saturation, "the state ends at the clamp");
    }

    #[test]
    fn a_small_or_offset_command_is_not_an_oscillation() {
        assert_eq!(motion(1.0, -1.0, 0.05, 0.0).motion, HingeMotion::Still, "±2.25°");
        assert_eq!(
            motion(1.0, -1.0, 1.0, 5.0).motion,
            HingeMotion::Pinned,
            "the bias holds it at +45°"
        );
        assert_eq!(motion(0.0, 0.0, 1.0, 0.0).motion, HingeMotion::Still, "a constant command");
    }

    #[test]
    fn a_bang_bang_square_wave_still_oscillates() {
        // A huge gain turns the sine into ±45° steps: at a limit most of the time, but
        // switching between the two, so not pinned.
        let h = motion(1.0, -1.0, 200.0, 0.0);
        assert_eq!(h.motion, HingeMotion::Oscillating, "{h:?}");
        assert!(h.at_limit_share < PINNED_SHARE);
    }
}
