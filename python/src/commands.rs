//! The `coordinator` command line, run in this process: `dirloco.run`, `suite`, `evolve`,
//! `relearn` and `report` (in `dirloco/_commands.py`) build its arguments and call
//! [`coordinator`], so a notebook's run writes the folder the command line writes, with the
//! same figures, replay page and progress on stderr.

use crate::errors;
use ::coordinator::cli::Ended;
use pyo3::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Runs `coordinator ARGS...` (without the program name) in this process and returns its
/// exit status (0). The command prints what the binary prints; `--help` prints its help.
/// A refused argument or a failed command raises CommandError with the binary's message; a
/// run that failed among several raises CommandError after the others finished. Ctrl-C
/// stops after the batch in flight, as the binary's first Ctrl-C does (`--resume`
/// continues), and raises KeyboardInterrupt.
#[pyfunction]
pub fn coordinator(py: Python<'_>, args: Vec<String>) -> PyResult<i32> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let mut argv = vec!["coordinator".to_string()];
    argv.extend(args);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("dirloco-command".into())
        .spawn(move || {
            let _ = tx.send(::coordinator::cli::execute(argv, flag));
        })
        .map_err(|e| {
            errors::CommandError::new_err(format!("starting the command's thread: {e}"))
        })?;
    let ended = crate::interrupt::wait(py, rx, || stop.store(true, Ordering::SeqCst), |_| Ok(()))?;
    match ended.map_err(errors::command)? {
        Ended::Help(text) => {
            py.import("sys")?.getattr("stdout")?.call_method1("write", (text,))?;
            Ok(0)
        }
        Ended::Status(0) => Ok(0),
        Ended::Status(130) => Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "the command stopped after the batch in flight; --resume (resume=True) continues",
        )),
        Ended::Status(code) => Err(errors::CommandError::new_err(format!(
            "the command ended with status {code}: a run failed (its error is printed above on stderr)"
        ))),
    }
}
