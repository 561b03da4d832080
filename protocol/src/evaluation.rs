//! What an evaluation is asked and what it answers: the unit of work of a worker.
//!
//! A request carries everything the worker needs (the worker is stateless), so the same
//! request gives the same result on the same build.

use crate::body::Body;
use crate::controller::CpgParams;
use crate::fitness::Fitness;
use crate::profile::SimProfile;
use serde::{Deserialize, Serialize};

/// One evaluation to run: a body under a controller, walking towards a target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationRequest {
    /// The robot.
    pub body: Body,
    /// Its CPG's parameters.
    pub controller: CpgParams,
    /// The target angle relative to the robot's heading at T0, degrees, + counter-clockwise.
    pub target_deg: f64,
    /// Every simulation setting.
    pub profile: SimProfile,
}

/// One sample of the core's trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Seconds since T0.
    pub t: f64,
    /// The core's centre in the world frame (m).
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// The direction the core's slot-0 face points, projected on the ground (rad, CCW from +x).
    pub heading: f64,
}

/// Whether an evaluation could be scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Validity {
    /// The simulation ran cleanly.
    Valid,
    /// It did not (NaN, explosion, the robot left the ground); the reason says what happened.
    Invalid(String),
}

/// What an evaluation produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationResult {
    /// The core's trajectory from T0, at the sample rate and at every path-sampling instant.
    /// An invalid evaluation keeps the samples taken before it failed.
    pub trajectory: Vec<Sample>,
    /// Every fitness component; `None` when the evaluation is invalid.
    pub fitness: Option<Fitness>,
    /// Valid, or invalid with the reason.
    pub validity: Validity,
    /// Simulated seconds after T0.
    pub sim_seconds: f64,
}

impl EvaluationResult {
    /// The fitness value used for selection: Eq. 5, or −∞ for an invalid evaluation.
    pub fn score(&self) -> f64 {
        self.fitness.map_or(f64::NEG_INFINITY, |f| f.fitness)
    }

    /// Whether two results are the same bit for bit (a NaN equals the same NaN; `==` on the
    /// floats would say neither), as two honest evaluations of one request are.
    pub fn same_bits(&self, other: &EvaluationResult) -> bool {
        match (postcard::to_stdvec(self), postcard::to_stdvec(other)) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_bits_tells_one_ulp_apart_and_a_nan_from_itself_not() {
        let sample = Sample { t: 0.0, x: 1.0, y: f64::NAN, z: 0.1, heading: 0.0 };
        let a = EvaluationResult {
            trajectory: vec![sample; 3],
            fitness: None,
            validity: Validity::Invalid("NaN".into()),
            sim_seconds: 2.0,
        };
        assert!(a.same_bits(&a.clone()) && a != a.clone());
        let mut b = a.clone();
        b.trajectory[2].x = b.trajectory[2].x.next_up();
        assert!(!a.same_bits(&b));
    }
}
