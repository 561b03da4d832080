//! `dirloco.simulate`: one evaluation, `worker simulate`'s, and `dirloco.Evaluation`, what it
//! answers.

use crate::bodies::Body;
use crate::controllers::Controller;
use crate::errors;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use protocol::{EvaluationRequest, EvaluationResult, SimProfile, Validity};
use pyo3::prelude::*;

/// The sim profile of an evaluation: the default, or the TOML file `profile` (as `worker
/// --profile` reads it), with `duration` seconds after settling if given.
pub(crate) fn profile(
    duration: Option<f64>,
    profile: Option<std::path::PathBuf>,
) -> PyResult<SimProfile> {
    let mut p = match profile {
        None => SimProfile::default(),
        Some(path) => protocol::files::load_profile(&path).map_err(errors::evaluation)?,
    };
    if let Some(d) = duration {
        p.timing.duration_seconds = d;
    }
    p.validate().map_err(|e| errors::EvaluationError::new_err(format!("the sim profile: {e}")))?;
    Ok(p)
}

/// The request of one evaluation, its body, controller and target checked.
pub(crate) fn request(
    body: &Body,
    controller: &Controller,
    target_deg: f64,
    profile: &SimProfile,
) -> PyResult<EvaluationRequest> {
    if !(target_deg.is_finite() && target_deg.abs() <= 360.0) {
        return Err(errors::EvaluationError::new_err(format!(
            "target_deg {target_deg}: expected degrees in [-360, 360]"
        )));
    }
    let layout = protocol::Layout::for_profile(&body.body, profile).map_err(errors::body)?;
    controller.params.validate(&body.body, &layout).map_err(|e| {
        errors::ControllerError::new_err(format!(
            "a controller made for {} does not fit robot {}: {e}",
            controller.robot, body.body.name
        ))
    })?;
    Ok(EvaluationRequest {
        body: body.body.clone(),
        controller: controller.params.clone(),
        target_deg,
        profile: profile.clone(),
    })
}

/// What one evaluation gave: the fitness of Eq. 1-5 and its parts, validity, and the core's
/// trajectory.
#[pyclass(module = "dirloco", frozen)]
pub struct Evaluation {
    pub(crate) result: EvaluationResult,
    /// The target, degrees relative to the heading at T0.
    #[pyo3(get)]
    target_deg: f64,
    /// The CPU seconds the simulation itself took on its thread (`simulate` only; None for
    /// a cluster's result): what the Python side adds is the call's CPU time beyond it.
    #[pyo3(get)]
    cpu_seconds: Option<f64>,
}

impl Evaluation {
    pub(crate) fn new(result: EvaluationResult, target_deg: f64) -> Evaluation {
        Evaluation { result, target_deg, cpu_seconds: None }
    }
}

#[pymethods]
impl Evaluation {
    /// Whether the simulation ran cleanly (no NaN, explosion, or leaving the ground).
    #[getter]
    fn valid(&self) -> bool {
        self.result.validity == Validity::Valid
    }

    /// Why an invalid evaluation is invalid; None when valid.
    #[getter]
    fn reason(&self) -> Option<String> {
        match &self.result.validity {
            Validity::Valid => None,
            Validity::Invalid(why) => Some(why.clone()),
        }
    }

    /// The fitness of Eq. 5 (paper); None when invalid.
    #[getter]
    fn fitness(&self) -> Option<f64> {
        self.result.fitness.map(|f| f.fitness)
    }

    /// δ, the angle between the target and the direction walked, degrees; None when invalid.
    #[getter]
    fn delta_deg(&self) -> Option<f64> {
        self.result.fitness.map(|f| f.delta.to_degrees())
    }

    /// distProjection, the distance walked along the target (m); None when invalid.
    #[getter]
    fn dist_projection_m(&self) -> Option<f64> {
        self.result.fitness.map(|f| f.dist_projection)
    }

    /// lengthTra, the length of the path sampled every tenth of the duration (m).
    #[getter]
    fn length_tra_m(&self) -> Option<f64> {
        self.result.fitness.map(|f| f.length_tra)
    }

    /// The penalty term of Eq. 4.
    #[getter]
    fn penalty(&self) -> Option<f64> {
        self.result.fitness.map(|f| f.penalty)
    }

    /// Simulated seconds after T0 (less than the duration when invalid).
    #[getter]
    fn sim_seconds(&self) -> f64 {
        self.result.sim_seconds
    }

    /// The core's trajectory from T0 as an (n, 5) float64 array, columns t (s), x, y, z (m,
    /// world frame) and heading (rad, CCW from +x): `worker simulate`'s trajectory.csv.
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let flat: Vec<f64> =
            self.result.trajectory.iter().flat_map(|s| [s.t, s.x, s.y, s.z, s.heading]).collect();
        Array2::from_shape_vec((self.result.trajectory.len(), 5), flat)
            .expect("five columns a sample")
            .into_pyarray(py)
    }

    /// Whether two evaluations are the same bit for bit (trajectory, fitness, validity).
    fn same_bits(&self, other: &Evaluation) -> bool {
        self.result.same_bits(&other.result)
    }

    /// `==`: the same target and the same bits (`same_bits`); an Evaluation is not hashable.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<Evaluation>().is_ok_and(|o| {
            let o = o.get();
            self.target_deg.to_bits() == o.target_deg.to_bits() && self.result.same_bits(&o.result)
        })
    }

    fn __repr__(&self) -> String {
        match (&self.result.validity, self.result.fitness) {
            (Validity::Valid, Some(f)) => format!(
                "<dirloco.Evaluation target {:+}°: fitness {:.5}, δ {:.1}°, distProjection {:.4} m>",
                self.target_deg,
                f.fitness,
                f.delta.to_degrees(),
                f.dist_projection
            ),
            (Validity::Invalid(why), _) => {
                format!("<dirloco.Evaluation target {:+}°: invalid: {why}>", self.target_deg)
            }
            (Validity::Valid, None) => "<dirloco.Evaluation without a fitness>".to_string(),
        }
    }
}

/// One evaluation of `body` under `controller`, walking towards `target_deg` (degrees from
/// its heading at T0, + to its left) for `duration` seconds after settling: what `worker
/// simulate` computes, bit for bit. `profile` is a sim profile TOML file (`worker profile`
/// prints the default). The GIL is released while it simulates.
#[pyfunction]
#[pyo3(signature = (body, controller, target_deg = 20.0, duration = 60.0, profile = None))]
pub fn simulate(
    py: Python<'_>,
    body: &Body,
    controller: &Controller,
    target_deg: f64,
    duration: Option<f64>,
    profile: Option<std::path::PathBuf>,
) -> PyResult<Evaluation> {
    let profile = self::profile(duration, profile)?;
    let request = request(body, controller, target_deg, &profile)?;
    let (result, cpu) = py.detach(|| {
        let start = sim::cpu::thread_seconds();
        let result = sim::evaluate::evaluate(&request);
        (result, start.and_then(|s| sim::cpu::thread_seconds().map(|e| e - s)))
    });
    Ok(Evaluation {
        cpu_seconds: cpu,
        ..Evaluation::new(result.map_err(errors::evaluation)?, target_deg)
    })
}
