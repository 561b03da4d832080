//! `dirloco.Learner`: each of dirloco's learners (HyperNEAT, random search, CMA-ES, NSGA-II,
//! BO) behind ask and tell, so that a researcher can drive it with an evaluation of their own
//! (another simulator, another fitness, a real robot).
//!
//! Told the same evaluations, a learner asks what `coordinator run` asks, bit for bit
//! (python/tests/test_learner.py): `tell` applies the run's fitness to an Evaluation as the
//! run loop does, and hands the learner each batch in its order, whatever order it was told in.

use crate::bodies::Body;
use crate::controllers::Controller;
use crate::evaluation::Evaluation;
use learn::config::{ExperimentConfig, LearnerName};
use learn::{CandidateId, Evaluated, LearnerState};
use protocol::{EvaluationResult, Fitness, Validity};
use pyo3::exceptions::{PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use serde::{Deserialize, Serialize};

/// One candidate a learner asks to have evaluated.
#[pyclass(module = "dirloco", frozen)]
pub struct Candidate {
    /// Its id, unique over the learner's life: `tell` takes it back.
    #[pyo3(get)]
    id: u64,
    #[pyo3(get)]
    controller: Py<Controller>,
}

/// A learner of one body's CPG for one target, asked and told.
#[pyclass(module = "dirloco")]
pub struct Learner {
    // A Mutex makes the class Sync, as PyO3 asks; Python calls it from one thread at a time.
    learner: std::sync::Mutex<Box<dyn learn::Learner>>,
    experiment: ExperimentConfig,
    body: Body,
    target_deg: f64,
    /// The batch asked and not yet told in full: each candidate's result once told.
    told: Vec<Option<EvaluationResult>>,
    /// The id of the batch's first candidate: ids count up over the learner's life.
    first_id: u64,
    evaluations: usize,
}

/// What `to_bytes` keeps: enough to continue exactly.
#[derive(Serialize, Deserialize)]
struct Saved {
    version: u32,
    experiment: String,
    state: LearnerState,
    target_deg: f64,
    first_id: u64,
    evaluations: usize,
}

/// A Python value as TOML text, for `protocol::settings::set`.
pub(crate) fn toml_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = value.extract::<bool>() {
        return Ok(b.to_string());
    }
    if let Ok(i) = value.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(f) = value.extract::<f64>() {
        return Ok(format!("{f:?}"));
    }
    if let Ok(s) = value.extract::<String>() {
        return Ok(format!("{s:?}"));
    }
    if let Ok(items) = value.extract::<Vec<Bound<'_, PyAny>>>() {
        let parts: PyResult<Vec<String>> = items.iter().map(toml_text).collect();
        return Ok(format!("[{}]", parts?.join(", ")));
    }
    Err(PyTypeError::new_err(format!("a setting cannot be {}", value.get_type().name()?)))
}

/// The experiment of `name` with `settings` laid over the defaults: `population` and
/// `generations`, or any top-level key of the experiment config (experiments/default.toml), a
/// dict for a section (`bo={"batch": 5}`).
fn experiment(name: &str, settings: Option<&Bound<'_, PyDict>>) -> PyResult<ExperimentConfig> {
    let learner = LearnerName::ALL
        .iter()
        .copied()
        .find(|l| l.name() == name)
        .ok_or_else(|| PyValueError::new_err(format!("no learner named {name:?}")))?;
    let mut experiment = ExperimentConfig { learner, ..ExperimentConfig::default() };
    let keys: Vec<String> = serde_json::to_value(&experiment)
        .ok()
        .and_then(|v| v.as_object().map(|o| o.keys().cloned().collect()))
        .unwrap_or_default();
    for (key, value) in settings.into_iter().flatten() {
        let key: String = key.extract()?;
        // `population` and `generations` as `coordinator run`'s flags name them.
        if key == "population" || key == "generations" {
            let a = format!("evolution.{key}={}", toml_text(&value)?);
            experiment = protocol::settings::set(&experiment, &a).map_err(PyValueError::new_err)?;
            continue;
        }
        if key == "learner" || !keys.contains(&key) {
            return Err(PyTypeError::new_err(format!(
                "Learner() got an unexpected keyword argument '{key}'"
            )));
        }
        let assignments: Vec<String> = match value.cast::<PyDict>() {
            Ok(section) => section
                .iter()
                .map(|(k, v)| Ok(format!("{key}.{}={}", k.extract::<String>()?, toml_text(&v)?)))
                .collect::<PyResult<_>>()?,
            Err(_) => vec![format!("{key}={}", toml_text(&value)?)],
        };
        for a in assignments {
            experiment = protocol::settings::set(&experiment, &a).map_err(PyValueError::new_err)?;
        }
    }
    experiment.validate().map_err(PyValueError::new_err)?;
    Ok(experiment)
}

/// What a learner is told for a result of the user's own: `fitness` (also its distance, which
/// NSGA-II's first objective reads) and `delta` (radians, its second); nothing simulated.
fn own_result(fitness: f64, delta: f64) -> EvaluationResult {
    let f = Fitness { fitness, delta, dist_projection: fitness, penalty: 0.0, length_tra: 0.0 };
    EvaluationResult {
        trajectory: Vec::new(),
        fitness: Some(f),
        validity: Validity::Valid,
        sim_seconds: 0.0,
    }
}

#[pymethods]
impl Learner {
    #[new]
    #[pyo3(signature = (name, body, target_deg, *, seed = 0, **settings))]
    fn new(
        name: &str,
        body: &Body,
        target_deg: f64,
        seed: u64,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Learner> {
        if !(target_deg.is_finite() && target_deg.abs() <= 360.0) {
            return Err(PyValueError::new_err(format!(
                "target_deg {target_deg}: expected degrees in [-360, 360]"
            )));
        }
        let experiment = experiment(name, settings)?;
        let learner = learn::start(&experiment, &body.body, &body.layout, seed);
        Ok(Learner {
            learner: std::sync::Mutex::new(learner),
            experiment,
            body: body.clone(),
            target_deg,
            told: Vec::new(),
            first_id: 0,
            evaluations: 0,
        })
    }

    /// The next batch (empty once the budget is spent or the learner has stopped); every
    /// candidate of the last batch must have been told first.
    fn ask(&mut self, py: Python<'_>) -> PyResult<Vec<Candidate>> {
        if self.told.iter().any(Option::is_none) {
            return Err(PyValueError::new_err(format!(
                "{} candidates of the last batch are not told yet: tell them before asking again",
                self.told.iter().filter(|t| t.is_none()).count()
            )));
        }
        let left = self.experiment.budget().saturating_sub(self.evaluations);
        if left == 0 || self.learner.lock().expect("learner").stopped().is_some() {
            return Ok(Vec::new());
        }
        self.first_id += self.told.len() as u64;
        let batch = self.learner.lock().expect("learner").ask(left);
        self.told = vec![None; batch.len()];
        batch
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                let controller =
                    Controller { params: c.controller, robot: self.body.body.name.clone() };
                Ok(Candidate { id: self.first_id + i as u64, controller: Py::new(py, controller)? })
            })
            .collect()
    }

    /// Tells candidate `id`'s result: an Evaluation, the fitness of the user's own (one number,
    /// higher is better), or for NSGA-II its two objectives (to be minimised).
    fn tell(&mut self, id: u64, result: &Bound<'_, PyAny>) -> PyResult<()> {
        let slot = id
            .checked_sub(self.first_id)
            .and_then(|k| self.told.get_mut(k as usize))
            .ok_or_else(|| PyKeyError::new_err(format!("no candidate {id} in the last batch")))?;
        if slot.is_some() {
            return Err(PyValueError::new_err(format!("candidate {id} was told already")));
        }
        let told = if let Ok(e) = result.cast::<Evaluation>() {
            self.experiment.fitness.apply(e.get().result.clone())
        } else if let Ok(pair) = result.cast::<PyTuple>() {
            let (a, b): (f64, f64) = pair.extract()?;
            if !(a.is_finite() && b.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "candidate {id}: objectives ({a}, {b}) must be finite"
                )));
            }
            own_result(-a, b.to_radians())
        } else {
            let x: f64 = result.extract()?;
            if x.is_nan() {
                return Err(PyValueError::new_err(format!("candidate {id}: the fitness is NaN")));
            }
            own_result(x, 0.0)
        };
        *slot = Some(told);
        if self.told.iter().all(Option::is_some) {
            let results: Vec<EvaluationResult> = self.told.iter().flatten().cloned().collect();
            let evaluated: Vec<Evaluated<'_>> = results
                .iter()
                .enumerate()
                .map(|(i, r)| Evaluated { id: CandidateId(i as u32), result: r })
                .collect();
            self.learner
                .lock()
                .expect("learner")
                .tell(&evaluated)
                .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
            self.evaluations += results.len();
        }
        Ok(())
    }

    /// A learner saved by `to_bytes`, for `body` (the body it learned on).
    #[staticmethod]
    fn from_bytes(data: &[u8], body: &Body) -> PyResult<Learner> {
        let saved: Saved = postcard::from_bytes(data)
            .map_err(|e| PyValueError::new_err(format!("not a saved learner: {e}")))?;
        if saved.version != 1 {
            return Err(PyValueError::new_err(format!(
                "a saved learner of version {}, not 1",
                saved.version
            )));
        }
        let experiment: ExperimentConfig = toml::from_str(&saved.experiment)
            .map_err(|e| PyValueError::new_err(format!("the saved experiment: {e}")))?;
        let learner = learn::restore(saved.state, &experiment, &body.body, &body.layout)
            .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
        Ok(Learner {
            learner: std::sync::Mutex::new(learner),
            experiment,
            body: body.clone(),
            target_deg: saved.target_deg,
            told: Vec::new(),
            first_id: saved.first_id,
            evaluations: saved.evaluations,
        })
    }

    /// The learner's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.experiment.learner.name()
    }

    /// The target, degrees relative to the heading at T0.
    #[getter]
    fn target_deg(&self) -> f64 {
        self.target_deg
    }

    /// The evaluations the learner may ask for in all (population × generations).
    #[getter]
    fn budget(&self) -> usize {
        self.experiment.budget()
    }

    /// Evaluations told so far (whole batches).
    #[getter]
    fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The learner's state, to continue exactly with `Learner.from_bytes`; between batches only.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        if self.told.iter().any(Option::is_none) {
            return Err(PyValueError::new_err("a batch is out: tell it first"));
        }
        let saved = Saved {
            version: 1,
            experiment: toml::to_string(&self.experiment)
                .map_err(|e| PyValueError::new_err(e.to_string()))?,
            state: self.learner.lock().expect("learner").state(),
            target_deg: self.target_deg,
            first_id: self.first_id + self.told.len() as u64,
            evaluations: self.evaluations,
        };
        let bytes =
            postcard::to_stdvec(&saved).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyBytes::new(py, &bytes))
    }
}
