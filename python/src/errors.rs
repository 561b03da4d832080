//! The package's exceptions. Every Rust error becomes one of them with the text the command
//! line prints for it (anyhow's chain, `{:#}`), and nothing panics across into Python: the
//! crates return errors for bad input, and PyO3 turns a panic that slipped through into
//! `pyo3_runtime.PanicException` rather than an abort.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    dirloco,
    BodyError,
    PyValueError,
    "A robot that is not a valid body: the message names the file, the module and its path from the core."
);
create_exception!(
    dirloco,
    ControllerError,
    PyValueError,
    "A controller that does not fit its body, or a vector or file that is not a controller."
);
create_exception!(
    dirloco,
    EvaluationError,
    PyRuntimeError,
    "An evaluation the simulator refused, or a batch the cluster could not evaluate."
);
create_exception!(
    dirloco,
    CommandError,
    PyRuntimeError,
    "A coordinator command (run, suite, evolve, ...) that was refused or failed: the command line's message."
);

pub(crate) fn register(py: Python<'_>, m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BodyError", py.get_type::<BodyError>())?;
    m.add("ControllerError", py.get_type::<ControllerError>())?;
    m.add("EvaluationError", py.get_type::<EvaluationError>())?;
    m.add("CommandError", py.get_type::<CommandError>())?;
    Ok(())
}

/// `error` as a Python `BodyError`, with its whole chain.
pub(crate) fn body(error: impl Into<anyhow::Error>) -> PyErr {
    BodyError::new_err(format!("{:#}", error.into()))
}

pub(crate) fn controller(error: impl Into<anyhow::Error>) -> PyErr {
    ControllerError::new_err(format!("{:#}", error.into()))
}

pub(crate) fn evaluation(error: impl Into<anyhow::Error>) -> PyErr {
    EvaluationError::new_err(format!("{:#}", error.into()))
}

pub(crate) fn command(error: impl Into<anyhow::Error>) -> PyErr {
    CommandError::new_err(format!("{:#}", error.into()))
}
