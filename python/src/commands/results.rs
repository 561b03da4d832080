//! What the work gave, as Python dicts: folders as paths, the best as dirloco objects, and
//! each history as a dict of its CSV's columns (lists, which `dirloco/_commands.py` makes
//! NumPy arrays; `pandas.DataFrame(history)` takes either).

use crate::bodies::Body;
use crate::controllers::Controller;
use crate::errors;
use crate::evaluation::Evaluation;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use runs::evolve::EvolveOutcome;
use runs::spec::RunResult;
use std::path::Path;

/// A run: its name, folder, target, best (fitness, controller, evaluation, where it was
/// found) and its generations' summaries.
pub(super) fn run(py: Python<'_>, r: &RunResult) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &r.name)?;
    d.set_item("folder", &r.folder)?;
    d.set_item("target_deg", r.target_deg)?;
    let body = Body::new(r.body.clone())?;
    d.set_item("body", Py::new(py, body)?)?;
    d.set_item("interrupted", r.interrupted)?;
    d.set_item("learner_stopped", &r.learner_stopped)?;
    if let Some(best) = r.champions.first() {
        d.set_item("best_fitness", best.fitness())?;
        d.set_item("best_generation", best.generation)?;
        d.set_item("best_individual", best.individual)?;
        let controller = Controller { params: best.controller.clone(), robot: r.body.name.clone() };
        d.set_item("best_controller", Py::new(py, controller)?)?;
        let evaluation = Evaluation::new(best.result.clone(), r.target_deg);
        d.set_item("best_evaluation", Py::new(py, evaluation)?)?;
    }
    // generations.csv's columns, in its order and with its names: the whole run's, resumed
    // or not.
    d.set_item("history", csv_columns(py, &r.folder.join("generations.csv"))?)?;
    Ok(d.unbind())
}

/// An evolution: its folder, its end, its best body and that body's infancy's controller,
/// and generations.csv and bodies.csv as columns.
pub(super) fn evolution(
    py: Python<'_>,
    out: &Path,
    outcome: &EvolveOutcome,
    infancy_best: Option<&Path>,
) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    d.set_item("folder", out)?;
    d.set_item("generations", outcome.generations)?;
    d.set_item("evaluations", outcome.evaluations)?;
    d.set_item("interrupted", outcome.interrupted)?;
    if let Some((id, fitness)) = outcome.best {
        d.set_item("best_body_id", id)?;
        d.set_item("best_fitness", fitness)?;
        let file = out.join("best/body.json");
        let body = protocol::robot_file::load(&file.to_string_lossy()).map_err(errors::body)?;
        let body = Body::new(body)?;
        if let Some(controller) = infancy_best.map(|b| b.join("controller.json")) {
            let params = sim::controller::load(&controller, &body.body, &body.layout)
                .map_err(errors::controller)?;
            let controller = Controller { params, robot: body.body.name.clone() };
            d.set_item("best_controller", Py::new(py, controller)?)?;
        }
        d.set_item("best_body", Py::new(py, body)?)?;
    }
    d.set_item("history", csv_columns(py, &out.join("generations.csv"))?)?;
    d.set_item("bodies", csv_columns(py, &out.join("bodies.csv"))?)?;
    Ok(d.unbind())
}

/// A relearning: its folder, relearn.csv as columns, and every run.
pub(super) fn relearning(
    py: Python<'_>,
    out: &Path,
    finished: &[RunResult],
) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    d.set_item("folder", out)?;
    d.set_item("table", csv_columns(py, &out.join("relearn.csv"))?)?;
    let runs = PyList::empty(py);
    for r in finished {
        runs.append(run(py, r)?)?;
    }
    d.set_item("runs", runs)?;
    Ok(d.unbind())
}

/// A CSV file as a dict of columns, by its header: a column of numbers (an empty field NaN)
/// as floats, any other as text. An absent file is no columns.
fn csv_columns<'py>(py: Python<'py>, file: &Path) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    if !file.is_file() {
        return Ok(d);
    }
    let read = |e: csv::Error| errors::command(anyhow::anyhow!("reading {}: {e}", file.display()));
    let mut reader = csv::Reader::from_path(file).map_err(read)?;
    let header: Vec<String> = reader.headers().map_err(read)?.iter().map(String::from).collect();
    let mut columns: Vec<Vec<String>> = vec![Vec::new(); header.len()];
    for record in reader.records() {
        let record = record.map_err(read)?;
        for (column, field) in columns.iter_mut().zip(record.iter()) {
            column.push(field.to_string());
        }
    }
    for (name, column) in header.iter().zip(columns) {
        let numbers: Option<Vec<f64>> = column
            .iter()
            .map(|f| if f.is_empty() { Some(f64::NAN) } else { f.parse().ok() })
            .collect();
        match numbers {
            Some(n) => d.set_item(name, n)?,
            None => d.set_item(name, column)?,
        }
    }
    Ok(d)
}
