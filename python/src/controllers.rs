//! `dirloco.Controller`: a body's CPG parameters, made from a vector of the direct encoding
//! (the learners' search space, `learn::direct`), read from a controller file, or drawn at
//! random as `worker simulate --controller random --seed` draws them.

use crate::bodies::Body;
use crate::errors;
use numpy::{AllowTypeChange, PyArrayLike1};
use protocol::CpgParams;
use pyo3::prelude::*;

/// A CPG controller for one body: an oscillator per hinge (w_xy, w_yx, w_xo, the biases, the
/// gain) and a weight per direction of each coupled pair. Made for a body, it is refused by
/// another (`simulate` checks that the hinges match).
#[pyclass(module = "dirloco", frozen)]
#[derive(Clone)]
pub struct Controller {
    pub(crate) params: CpgParams,
    /// The body it was made for, for errors.
    pub(crate) robot: String,
}

#[pymethods]
impl Controller {
    /// The controller a vector of the direct encoding stands for: `body.controller_size`
    /// numbers in [-1, 1], one per parameter, each scaled by its limit (per hinge w_xy,
    /// w_xo, bias_x, bias_y, bias_o, with w_yx = -w_xy; per coupled pair both directions;
    /// see `Controller.parameter_names(body)`). A vector of the wrong length, or with a
    /// number outside [-1, 1] (a NaN and an infinity among them), is refused, naming the
    /// index and the parameter.
    #[staticmethod]
    fn from_vector(body: &Body, x: PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<Controller> {
        // Any strides (a view, a column of a matrix), copied once.
        let x: Vec<f64> = x.as_array().iter().copied().collect();
        let encoding = body.encoding();
        if x.len() != encoding.dimension() {
            return Err(errors::ControllerError::new_err(format!(
                "the vector has {} numbers, but robot {}'s controller has {} (body.controller_size)",
                x.len(),
                body.body.name,
                encoding.dimension()
            )));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(errors::ControllerError::new_err(format!(
                "x[{i}] ({}) is {}: every number must be finite",
                encoding.names()[i],
                x[i]
            )));
        }
        if let Some(i) = x.iter().position(|v| !(-1.0..=1.0).contains(v)) {
            return Err(errors::ControllerError::new_err(format!(
                "x[{i}] ({}) is {}: every number must be in [-1, 1] (it is scaled by its parameter's limit)",
                encoding.names()[i],
                x[i]
            )));
        }
        let params = encoding.decode(&encoding.from_unit(&x));
        Ok(Controller { params, robot: body.body.name.clone() })
    }

    /// The name of each number of `from_vector`'s vector, in order: `HINGE.w_xy` or
    /// `FROM->TO`.
    #[staticmethod]
    fn parameter_names(body: &Body) -> Vec<String> {
        body.encoding().names()
    }

    /// A random controller from `seed`: the one `worker simulate ROBOT --controller random
    /// --seed SEED` evaluates.
    #[staticmethod]
    fn random(body: &Body, seed: u64) -> Controller {
        Controller {
            params: sim::controller::random(&body.body, &body.layout, seed),
            robot: body.body.name.clone(),
        }
    }

    /// A controller file (the JSON that `worker simulate --controller FILE` reads and a run
    /// writes as best/controller.json), checked against `body`.
    #[staticmethod]
    fn load(path: std::path::PathBuf, body: &Body) -> PyResult<Controller> {
        let params =
            sim::controller::load(&path, &body.body, &body.layout).map_err(errors::controller)?;
        Ok(Controller { params, robot: body.body.name.clone() })
    }

    /// Unpickling: the controller of `to_json()`'s text, made for robot `robot` (a pickle
    /// carries no body to check it against; `simulate` checks it).
    #[staticmethod]
    fn _from_json(text: &str, robot: String) -> PyResult<Controller> {
        let params = serde_json::from_str(text).map_err(|e| {
            errors::ControllerError::new_err(format!("a pickled controller for {robot}: {e}"))
        })?;
        Ok(Controller { params, robot })
    }

    /// Pickling (multiprocessing, joblib, Ray): a controller travels as its JSON.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let rebuild =
            py.import("dirloco._dirloco")?.getattr("Controller")?.getattr("_from_json")?;
        Ok((rebuild, (self.to_json(), self.robot.clone())))
    }

    /// The controller file's text.
    fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.params).expect("a controller always serialises") + "\n"
    }

    /// Writes the controller file (atomically) that `worker simulate --controller` reads.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        protocol::files::write_atomic(&path, &self.to_json()).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("writing {}: {e}", path.display()))
        })
    }

    /// The hinges it drives, in oscillator order.
    #[getter]
    fn hinges(&self) -> Vec<String> {
        self.params.oscillators.iter().map(|o| o.hinge.clone()).collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "<dirloco.Controller for {} ({} oscillators, {} couplings)>",
            self.robot,
            self.params.oscillators.len(),
            self.params.couplings.len()
        )
    }
}
