//! The parameters of a robot's CPG controller (paper §3.2, MODEL.md §4): one differential
//! oscillator and output per hinge, and couplings between neighbouring oscillators.
//!
//! This is also the JSON form of a controller file (`worker simulate --controller FILE.json`):
//!
//! ```json
//! {"oscillators": [{"hinge": "Leg00Joint", "w_xy": 1.2, "w_yx": -1.2, "w_xo": 1.0,
//!                   "bias_x": 0.0, "bias_y": 0.0, "bias_o": 0.0, "gain": 1.0}, ...],
//!  "couplings":   [{"from": "Leg00Joint", "to": "Leg10Joint", "weight": 0.3}, ...]}
//! ```
//!
//! Oscillators are listed in the body's hinge order, one per hinge. A coupling is the weight of
//! `x_from → x_to` between two coupled hinges; an absent coupling has weight 0.

use crate::body::Body;
use crate::layout::Layout;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// The largest magnitude a CPG parameter may have. It bounds the cost of integrating the
/// network (the integrator substeps stiff networks) and catches garbage early.
pub const MAX_PARAMETER: f64 = 1e4;

/// One hinge's oscillator and output neuron.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Oscillator {
    /// The id of the hinge this oscillator drives.
    pub hinge: String,
    /// Weight x → y.
    pub w_xy: f64,
    /// Weight y → x.
    pub w_yx: f64,
    /// Weight x → output.
    pub w_xo: f64,
    /// Bias of the x neuron.
    pub bias_x: f64,
    /// Bias of the y neuron.
    pub bias_y: f64,
    /// Bias of the output neuron.
    pub bias_o: f64,
    /// Gain of the output neuron.
    pub gain: f64,
}

/// The weight of `x_from → x_to` between two coupled hinges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    /// The source hinge's id.
    pub from: String,
    /// The destination hinge's id.
    pub to: String,
    /// The weight.
    pub weight: f64,
}

/// All parameters of a CPG network for one body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CpgParams {
    /// One per hinge, in the body's hinge order.
    pub oscillators: Vec<Oscillator>,
    /// Couplings between coupled hinges, at most one per direction.
    #[serde(default)]
    pub couplings: Vec<Coupling>,
}

/// What is wrong with a set of CPG parameters for a given body.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControllerError {
    #[error("the controller has {found} oscillators but robot `{robot}` has {expected} hinges")]
    OscillatorCount { robot: String, expected: usize, found: usize },
    #[error(
        "oscillator {index} is for hinge `{found}`, but hinge {index} of the robot is `{expected}`"
    )]
    WrongHinge { index: usize, expected: String, found: String },
    #[error(
        "{what}: `{field}` is {value}, not a finite number of magnitude at most {MAX_PARAMETER:e}"
    )]
    BadValue { what: String, field: &'static str, value: f64 },
    #[error("coupling {from} → {to}: {why}")]
    BadCoupling { from: String, to: String, why: &'static str },
}

impl CpgParams {
    /// Checks the parameters fit `body` (laid out as `layout`) and are all usable numbers.
    pub fn validate(&self, body: &Body, layout: &Layout) -> Result<(), ControllerError> {
        let hinges = body.hinges();
        if hinges.len() != self.oscillators.len() {
            return Err(ControllerError::OscillatorCount {
                robot: body.name.clone(),
                expected: hinges.len(),
                found: self.oscillators.len(),
            });
        }
        let check = |what: &dyn Fn() -> String, field: &'static str, value: f64| {
            if value.is_finite() && value.abs() <= MAX_PARAMETER {
                Ok(())
            } else {
                Err(ControllerError::BadValue { what: what(), field, value })
            }
        };
        for (index, (o, &h)) in self.oscillators.iter().zip(&hinges).enumerate() {
            let expected = &body.modules[h].id;
            if &o.hinge != expected {
                return Err(ControllerError::WrongHinge {
                    index,
                    expected: expected.clone(),
                    found: o.hinge.clone(),
                });
            }
            let what = || format!("oscillator {index} ({})", o.hinge);
            for (field, value) in [
                ("w_xy", o.w_xy),
                ("w_yx", o.w_yx),
                ("w_xo", o.w_xo),
                ("bias_x", o.bias_x),
                ("bias_y", o.bias_y),
                ("bias_o", o.bias_o),
                ("gain", o.gain),
            ] {
                check(&what, field, value)?;
            }
        }
        let index_of =
            |id: &str| hinges.iter().position(|&h| body.modules[h].id == id).map(|k| hinges[k]);
        let mut seen = HashSet::new();
        for c in &self.couplings {
            let bad =
                |why| ControllerError::BadCoupling { from: c.from.clone(), to: c.to.clone(), why };
            let (Some(a), Some(b)) = (index_of(&c.from), index_of(&c.to)) else {
                return Err(bad("both ends must be hinges of the robot"));
            };
            if !layout.couplings.contains(&(a.min(b), a.max(b))) {
                return Err(bad(
                    "these hinges are not coupled by the profile's coupling rule (docs/couplings.md)",
                ));
            }
            if !seen.insert((a, b)) {
                return Err(bad("listed twice"));
            }
            check(&|| format!("coupling {} → {}", c.from, c.to), "weight", c.weight)?;
        }
        Ok(())
    }
}
