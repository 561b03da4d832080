//! dirloco's own work from Python: `run`, `suite`, `evolve`, `relearn` and `report`, over the
//! same typed specs as the command line (`runs::spec`, `cluster::backend::BackendSpec`).
//! Keyword arguments become the spec's fields (the command's flags with `_` for `-`); a
//! keyword that no field has raises TypeError naming it, as Python does. Each writes the
//! folders, figures and replay pages the command line writes, and returns what it gave: the
//! folders, the best, and the history as columns (`dirloco/_commands.py` makes them NumPy
//! arrays and result objects).
//!
//! * [`options`]: keyword arguments into specs.
//! * [`launch`]: the work on its own thread, progress on stderr, Ctrl-C.
//! * [`results`]: what the work gave, as Python dicts.

mod launch;
mod options;
mod results;

use crate::errors;
use cluster::backend::BackendSpec;
use options::Options;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runs::spec::{EvolveSpec, RelearnSpec, RunSpec, SuiteSpec, experiment_name};
use std::path::PathBuf;

/// `coordinator run`: returns one dict per target (see `dirloco.run`).
#[pyfunction(signature = (**options))]
pub fn run(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Py<PyDict>>> {
    let mut o = Options::new("run", options, &["target", "listen"])?;
    let mut spec: RunSpec = o.take()?;
    spec.shorter = o.take()?;
    spec.settings = o.take()?;
    let backend: BackendSpec = o.take()?;
    o.done()?;
    let runs = spec.plan().map_err(errors::command)?;
    let backend =
        backend.backend(&experiment_name(&spec.out, "experiment")).map_err(errors::command)?;
    let finished = launch::runs(py, runs, &spec.out, backend)?;
    launch::replay_pages(&finished)?;
    finished.iter().map(|r| results::run(py, r)).collect()
}

/// `coordinator suite`: returns one dict per run.
#[pyfunction(signature = (**options))]
pub fn suite(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Py<PyDict>>> {
    let mut o = Options::new("suite", options, &["robots", "targets", "listen"])?;
    let mut spec: SuiteSpec = o.take()?;
    spec.shorter = o.take()?;
    let backend: BackendSpec = o.take()?;
    o.done()?;
    let runs = spec.plan().map_err(errors::command)?;
    let backend = backend.backend(&experiment_name(&spec.out, "suite")).map_err(errors::command)?;
    let finished = launch::runs(py, runs, &spec.out, backend)?;
    finished.iter().map(|r| results::run(py, r)).collect()
}

/// `coordinator evolve`: returns the evolution's dict.
#[pyfunction(signature = (**options))]
pub fn evolve(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Py<PyDict>> {
    let mut o = Options::new("evolve", options, &["target", "rung", "listen"])?;
    let mut spec: EvolveSpec = o.take()?;
    spec.settings = o.take()?;
    let backend: BackendSpec = o.take()?;
    o.done()?;
    let config = spec.config().map_err(errors::command)?;
    let backend =
        backend.backend(&experiment_name(&spec.out, "evolve")).map_err(errors::command)?;
    let (outcome, infancy_best) = launch::evolution(py, config, &spec.out, spec.resume, backend)?;
    results::evolution(py, &spec.out, &outcome, infancy_best.as_deref())
}

/// `coordinator relearn`: returns the relearning's dict.
#[pyfunction(signature = (**options))]
pub fn relearn(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Py<PyDict>> {
    let mut o = Options::new("relearn", options, &["evolution", "robot", "listen"])?;
    let mut spec: RelearnSpec = o.take()?;
    spec.settings = o.take()?;
    let backend: BackendSpec = o.take()?;
    o.done()?;
    let runs = spec.plan().map_err(errors::command)?;
    let backend =
        backend.backend(&experiment_name(&spec.out, "relearn")).map_err(errors::command)?;
    let finished = launch::runs(py, runs, &spec.out, backend)?;
    ::report::relearn::write(&spec.out)
        .map_err(|e| errors::command(e.context("the relearning's table")))?;
    results::relearning(py, &spec.out, &finished)
}

/// `coordinator report FOLDER`: returns the folder the report went into.
#[pyfunction(signature = (folder, *, reference = "hyperneat"))]
pub fn report(folder: PathBuf, reference: &str) -> PyResult<PathBuf> {
    let reference = learn::body::by_name::<runs::config::LearnerName>(reference)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("reference: {e}")))?;
    let written = ::report::write_folder(&folder, &::report::ReportOptions { reference })
        .map_err(errors::command)?;
    Ok(written.folder().to_path_buf())
}
