//! `import dirloco`: the Python package's native module (`dirloco._dirloco`), over the
//! workspace's crates: bodies and their genotype (`protocol`, `learn::body`), the direct CPG
//! encoding (`learn::direct`), one evaluation (`sim`), the Zenoh cluster (`cluster`), and
//! runs, suites, evolutions and relearnings over the command line's typed specs (`runs`). It adds no science of its own: every number comes from the same code the
//! binaries run, so a result from Python is the command line's, bit for bit.
//!
//! # Layout
//!
//! * [`errors`]: the Python exceptions, and how a Rust error becomes one (never a panic).
//! * [`bodies`]: `Body`, `BodyLimits`, the nine robots, robot files, random bodies, mutation
//!   and crossover.
//! * [`controllers`]: `Controller`, the direct encoding's vector, controller files.
//! * [`evaluation`]: `simulate` and its `Evaluation`.
//! * [`cluster`]: `Cluster`, batches over the coordinator's Zenoh cluster.
//! * [`learners`]: `Learner`, dirloco's learners by ask and tell, and its `Candidate`.
//! * [`commands`]: runs, suites, evolutions, relearnings and reports from keyword arguments,
//!   over `runs::spec`; `dirloco/_commands.py` wraps what they return in result objects.
//! * [`interrupt`]: waiting without the GIL while Ctrl-C can still stop the wait.

mod bodies;
mod cluster;
mod commands;
mod controllers;
mod errors;
mod evaluation;
mod interrupt;
mod learners;

use pyo3::prelude::*;

#[pymodule]
fn _dirloco(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // The cluster's warnings (a worker of another build refused, a job re-queued) on stderr,
    // as the coordinator prints them; RUST_LOG sets the level.
    logs();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BUILD_FINGERPRINT", sim::fingerprint::of_build().to_chunk())?;
    errors::register(py, m)?;
    m.add_class::<bodies::Body>()?;
    m.add_class::<bodies::BodyLimits>()?;
    m.add_function(wrap_pyfunction!(bodies::robot, m)?)?;
    m.add_function(wrap_pyfunction!(bodies::robots, m)?)?;
    m.add_function(wrap_pyfunction!(bodies::load_robot, m)?)?;
    m.add_function(wrap_pyfunction!(bodies::body_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(bodies::random_body, m)?)?;
    m.add_function(wrap_pyfunction!(bodies::crossover, m)?)?;
    m.add_class::<controllers::Controller>()?;
    m.add_class::<evaluation::Evaluation>()?;
    m.add_function(wrap_pyfunction!(evaluation::simulate, m)?)?;
    m.add_class::<cluster::Cluster>()?;
    m.add_class::<learners::Learner>()?;
    m.add_class::<learners::Candidate>()?;
    m.add_function(wrap_pyfunction!(commands::run, m)?)?;
    m.add_function(wrap_pyfunction!(commands::suite, m)?)?;
    m.add_function(wrap_pyfunction!(commands::evolve, m)?)?;
    m.add_function(wrap_pyfunction!(commands::relearn, m)?)?;
    m.add_function(wrap_pyfunction!(commands::report, m)?)?;
    Ok(())
}

/// The coordinator's decisions (workers joining and leaving, jobs re-queued) and everyone's
/// warnings on stderr, as the command line prints them; RUST_LOG sets the level. A program
/// that set up its own logs keeps them.
fn logs() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "warn,runs=info,cluster=info".into());
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(ansi)
        .with_env_filter(filter)
        .try_init();
}
