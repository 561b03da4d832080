//! Waiting for work done on another thread without holding the GIL, while Python's Ctrl-C
//! still reaches the caller: Python runs signal handlers only on its main thread between
//! bytecodes, so a long call that simply blocked would make Ctrl-C wait for it.

use pyo3::prelude::*;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::Duration;

/// How often the wait looks at Python's signals (and calls `tick`).
const TICK: Duration = Duration::from_millis(100);

/// The value `rx` delivers. On Ctrl-C (or any exception a signal handler raises) it calls
/// `stop`, which must make the work end soon, waits for the work to end, and raises the
/// exception; a second Ctrl-C meanwhile raises at once and leaves the work to finish alone.
/// `tick` runs every [`TICK`] with the GIL held (progress).
pub(crate) fn wait<T: Send>(
    py: Python<'_>,
    rx: Receiver<T>,
    stop: impl FnOnce(),
    mut tick: impl FnMut(Python<'_>) -> PyResult<()>,
) -> PyResult<T> {
    // A Receiver may not be shared with the code that runs without the GIL; a Mutex of it may.
    let rx = std::sync::Mutex::new(rx);
    let rx = || rx.lock().expect("one waiter");
    loop {
        match py.detach(|| rx().recv_timeout(TICK)) {
            Ok(value) => return Ok(value),
            Err(RecvTimeoutError::Disconnected) => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "the work ended without an answer (a bug: its thread panicked)",
                ));
            }
            Err(RecvTimeoutError::Timeout) => {}
        }
        if let Err(interrupted) = py.check_signals() {
            stop();
            loop {
                match py.detach(|| rx().recv_timeout(TICK)) {
                    Ok(_) | Err(RecvTimeoutError::Disconnected) => return Err(interrupted),
                    Err(RecvTimeoutError::Timeout) => py.check_signals()?,
                }
            }
        }
        tick(py)?;
    }
}
