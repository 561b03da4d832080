//! The files `worker simulate` writes: `trajectory.csv` and `result.json`.

use protocol::{EvaluationResult, Validity};
use serde::Serialize;

pub use protocol::files::trajectory_csv;

/// The summary of one evaluation, as `result.json` holds it.
#[derive(Serialize)]
pub struct ResultJson<'a> {
    pub robot: &'a str,
    pub fitness: Option<f64>,
    /// Radians (the fitness's own unit, Eq. 3).
    pub delta: Option<f64>,
    /// The same in degrees, the unit of every CSV and figure.
    pub delta_deg: Option<f64>,
    pub dist_projection: Option<f64>,
    pub penalty: Option<f64>,
    pub length_tra: Option<f64>,
    pub target_deg: f64,
    pub valid: bool,
    pub reason: Option<&'a str>,
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    /// The seed of a random controller; null for a controller file.
    pub seed: Option<u64>,
}

impl<'a> ResultJson<'a> {
    pub fn new(
        robot: &'a str,
        target_deg: f64,
        result: &'a EvaluationResult,
        wall_seconds: f64,
        seed: Option<u64>,
    ) -> Self {
        let f = result.fitness;
        ResultJson {
            robot,
            fitness: f.map(|f| f.fitness),
            delta: f.map(|f| f.delta),
            delta_deg: f.map(|f| f.delta.to_degrees()),
            dist_projection: f.map(|f| f.dist_projection),
            penalty: f.map(|f| f.penalty),
            length_tra: f.map(|f| f.length_tra),
            target_deg,
            valid: result.validity == Validity::Valid,
            reason: match &result.validity {
                Validity::Valid => None,
                Validity::Invalid(r) => Some(r),
            },
            sim_seconds: result.sim_seconds,
            wall_seconds,
            seed,
        }
    }
}

pub use protocol::files::{write_atomic, write_atomic_bytes};
