//! `dirloco.Cluster`: batches of evaluations over the coordinator's Zenoh cluster, its local
//! workers and any `worker serve --connect` on other hosts, with the results checked as the
//! coordinator checks a run's (every new best of a batch and a hashed share of the rest
//! evaluated again here, a worker that differs in a bit quarantined).

use crate::bodies::Body;
use crate::controllers::Controller;
use crate::errors;
use crate::evaluation::{self, Evaluation};
use cluster::{Cancel, ClusterEvaluator, ClusterOptions};
use protocol::{EvaluationRequest, EvaluationResult};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString};
use runs::evaluator::{Evaluator, Indexed};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

/// A coordinator's side of a Zenoh cluster in this process: local worker slots, and an
/// endpoint remote workers connect to if `listen` is given.
///
/// `Cluster(local_workers=2)` evaluates on this machine; `Cluster(listen="tcp/0.0.0.0:7447",
/// cluster="lab")` waits for `worker serve --connect tcp/HEAD:7447 --cluster lab` on other
/// hosts (without local workers unless `local_workers` says so). Results come back in the
/// batch's order and equal `simulate`'s bit for bit, whichever worker computed them. Use it
/// as a context manager, or call `close()`.
#[pyclass(module = "dirloco")]
pub struct Cluster {
    inner: Arc<Inner>,
}

struct Inner {
    /// None once closed.
    cluster: Mutex<Option<cluster::Cluster>>,
    /// Evaluators not in use, each with the batch number it gives next (what the checked
    /// share is drawn by). One per batch in flight: batches may overlap (`evaluate_async`).
    free: Mutex<Vec<(ClusterEvaluator, u32)>>,
    made: AtomicUsize,
    /// The batches in flight, by a number of their own, so that `close` can call them off.
    running: Mutex<std::collections::HashMap<usize, Cancel>>,
    started: AtomicUsize,
}

impl Inner {
    fn status(&self) -> PyResult<cluster::ClusterStatus> {
        match &*self.cluster.lock().expect("the cluster") {
            Some(c) => Ok(c.status()),
            None => Err(closed()),
        }
    }

    /// An evaluator of its own for one batch.
    fn evaluator(&self) -> PyResult<(ClusterEvaluator, u32)> {
        if let Some(e) = self.free.lock().expect("the evaluators").pop() {
            return Ok(e);
        }
        let guard = self.cluster.lock().expect("the cluster");
        let cluster = guard.as_ref().ok_or_else(closed)?;
        let name = format!("python-{}", self.made.fetch_add(1, Ordering::SeqCst));
        Ok((cluster.evaluator(&name, None, false).map_err(errors::evaluation)?, 0))
    }

    /// Starts `requests` on a thread of their own: the receiver gets the results, the
    /// `Cancel` calls them off.
    fn start(
        self: &Arc<Self>,
        requests: Vec<EvaluationRequest>,
    ) -> PyResult<(mpsc::Receiver<anyhow::Result<Vec<EvaluationResult>>>, Cancel)> {
        let (mut evaluator, batch) = self.evaluator()?;
        let cancel = evaluator.canceller();
        let number = self.started.fetch_add(1, Ordering::SeqCst);
        self.running.lock().expect("the batches").insert(number, cancel.clone());
        let (tx, rx) = mpsc::channel();
        let inner = self.clone();
        std::thread::Builder::new()
            .name("dirloco-batch".into())
            .spawn(move || {
                let result = evaluator.evaluate(batch, &Indexed::all(&requests));
                inner.running.lock().expect("the batches").remove(&number);
                inner.free.lock().expect("the evaluators").push((evaluator, batch + 1));
                let _ = tx.send(result);
            })
            .map_err(|e| {
                errors::EvaluationError::new_err(format!("starting the batch's thread: {e}"))
            })?;
        Ok((rx, cancel))
    }
}

impl Inner {
    fn close(&self) {
        for cancel in self.running.lock().expect("the batches").values() {
            cancel.cancel();
        }
        let cluster = self.cluster.lock().expect("the cluster").take();
        if let Some(cluster) = cluster {
            cluster.shutdown();
        }
    }
}

fn closed() -> PyErr {
    errors::EvaluationError::new_err("the cluster is closed")
}

/// The requests of a batch of (body, controller, target_deg) triples, each checked; an error
/// names the triple.
fn requests(
    batch: &Bound<'_, PyAny>,
    duration: Option<f64>,
    profile: Option<std::path::PathBuf>,
) -> PyResult<(Vec<EvaluationRequest>, Vec<f64>)> {
    let profile = evaluation::profile(duration, profile)?;
    let mut requests = Vec::new();
    let mut targets = Vec::new();
    for (i, item) in batch.try_iter()?.enumerate() {
        let item = item?;
        let (body, controller, target): (PyRef<'_, Body>, PyRef<'_, Controller>, f64) =
            item.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "batch[{i}] is {}: expected a (Body, Controller, target_deg) triple",
                    item.repr().map_or("?".into(), |r| r.to_string())
                ))
            })?;
        let request = evaluation::request(&body, &controller, target, &profile).map_err(|e| {
            let py = item.py();
            PyErr::from_type(e.get_type(py), format!("batch[{i}]: {}", e.value(py)))
        })?;
        requests.push(request);
        targets.push(target);
    }
    Ok((requests, targets))
}

fn evaluations(results: Vec<EvaluationResult>, targets: &[f64]) -> Vec<Evaluation> {
    results.into_iter().zip(targets).map(|(r, &t)| Evaluation::new(r, t)).collect()
}

#[pymethods]
impl Cluster {
    /// Opens the cluster. `local_workers`: simulations this process runs at once (default:
    /// one per core without `listen`, none with it). `listen`: endpoint(s) remote workers
    /// connect to, e.g. "tcp/0.0.0.0:7447". `cluster`: the key space `dirloco/<cluster>/`,
    /// which the workers' `--cluster` must match (both default to "default").
    /// `zenoh_config`: a JSON5 file for TLS and passwords (deploy/coordinator-tls.json5).
    /// `job_timeout`: seconds before a job goes to another worker. `verify_share`: the share
    /// of remote results evaluated again here (besides every batch's best).
    /// `allow_mixed_builds`: give work to workers of another build, refused by default
    /// because their results may differ.
    #[new]
    #[pyo3(signature = (local_workers = None, listen = None, cluster = "default", zenoh_config = None, job_timeout = 120.0, verify_share = 0.02, allow_mixed_builds = false, max_attempts = 5))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        local_workers: Option<usize>,
        listen: Option<Bound<'_, PyAny>>,
        cluster: &str,
        zenoh_config: Option<std::path::PathBuf>,
        job_timeout: f64,
        verify_share: f64,
        allow_mixed_builds: bool,
        max_attempts: u32,
    ) -> PyResult<Cluster> {
        let listen: Vec<String> = match listen {
            None => Vec::new(),
            Some(one) if one.is_instance_of::<PyString>() => vec![one.extract()?],
            Some(many) => many.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(
                    "listen: expected an endpoint such as \"tcp/0.0.0.0:7447\", or a list of them",
                )
            })?,
        };
        if !(job_timeout.is_finite() && job_timeout > 0.0) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "job_timeout {job_timeout}: expected seconds above 0"
            )));
        }
        let local_workers = local_workers.unwrap_or(if listen.is_empty() {
            runs::evaluator::LocalEvaluator::resolve(0)
        } else {
            0
        });
        let options = ClusterOptions {
            cluster: cluster.to_string(),
            experiment: "python".to_string(),
            listen,
            zenoh_config,
            local_workers,
            job_timeout: Duration::from_secs_f64(job_timeout),
            max_attempts,
            allow_mixed_builds,
            verify_share,
        };
        let started = py.detach(|| cluster::Cluster::start(options)).map_err(errors::evaluation)?;
        Ok(Cluster {
            inner: Arc::new(Inner {
                cluster: Mutex::new(Some(started)),
                free: Mutex::new(Vec::new()),
                made: AtomicUsize::new(0),
                running: Default::default(),
                started: AtomicUsize::new(0),
            }),
        })
    }

    /// The endpoints remote workers connect to, each with the port it is bound to: a
    /// `listen="tcp/0.0.0.0:0"` asks for any free port, and this says which (a job script
    /// starts its workers with it). Empty without `listen`.
    #[getter]
    fn listening(&self) -> PyResult<Vec<String>> {
        match &*self.inner.cluster.lock().expect("the cluster") {
            Some(c) => Ok(c.listening().to_vec()),
            None => Err(closed()),
        }
    }

    /// The cluster now, as a dict: workers, slots, busy, queued, completed, per_second,
    /// requeued, verified, mismatches, quarantined, ...
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = serde_json::to_string(&self.inner.status()?).map_err(errors::evaluation)?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// Waits until the workers connected offer at least `slots` slots; raises TimeoutError
    /// after `timeout` seconds. Ctrl-C stops the wait.
    #[pyo3(signature = (slots = 1, timeout = 60.0))]
    fn wait_for_workers(&self, py: Python<'_>, slots: usize, timeout: f64) -> PyResult<usize> {
        let start = Instant::now();
        loop {
            let now = self.inner.status()?.slots;
            if now >= slots {
                return Ok(now);
            }
            if start.elapsed().as_secs_f64() > timeout {
                return Err(pyo3::exceptions::PyTimeoutError::new_err(format!(
                    "{now} worker slots after {timeout} s, waiting for {slots}"
                )));
            }
            py.detach(|| std::thread::sleep(Duration::from_millis(50)));
            py.check_signals()?;
        }
    }

    /// Evaluates `batch`, an iterable of (Body, Controller, target_deg) triples, over the
    /// cluster; returns one Evaluation per triple, in order. `duration` and `profile` as in
    /// `simulate`. `progress(done, total)` is called about ten times a second (done counts
    /// this batch's results, whatever else the cluster runs at once). Ctrl-C drops the jobs
    /// not yet on a worker, waits for those that are, and raises KeyboardInterrupt; the
    /// cluster stays usable.
    #[pyo3(signature = (batch, duration = 60.0, profile = None, progress = None))]
    fn evaluate(
        &self,
        py: Python<'_>,
        batch: &Bound<'_, PyAny>,
        duration: Option<f64>,
        profile: Option<std::path::PathBuf>,
        progress: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Vec<Evaluation>> {
        let (requests, targets) = requests(batch, duration, profile)?;
        if requests.is_empty() {
            return Ok(Vec::new());
        }
        let total = requests.len();
        let (rx, cancel) = self.inner.start(requests)?;
        let results = crate::interrupt::wait(
            py,
            rx,
            || {
                cancel.cancel();
            },
            |_| match &progress {
                Some(callback) => callback.call1((cancel.done(), total)).map(drop),
                None => Ok(()),
            },
        )?;
        let results = results.map_err(errors::evaluation)?;
        if let Some(callback) = &progress {
            callback.call1((total, total))?;
        }
        Ok(evaluations(results, &targets))
    }

    /// As `evaluate`, without waiting: returns a `concurrent.futures.Future` whose result is
    /// the list of Evaluations (`asyncio.wrap_future` makes it awaitable). Batches in flight
    /// at once share the workers. Cancelling the future before it finishes calls its batch
    /// off.
    #[pyo3(signature = (batch, duration = 60.0, profile = None))]
    fn evaluate_async<'py>(
        &self,
        py: Python<'py>,
        batch: &Bound<'py, PyAny>,
        duration: Option<f64>,
        profile: Option<std::path::PathBuf>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (requests, targets) = requests(batch, duration, profile)?;
        // The Future stays pending while the batch runs, so that `cancel()` works (a running
        // Future cannot be cancelled); it is marked running only when its results are set.
        let future = py.import("concurrent.futures")?.getattr("Future")?.call0()?;
        let (rx, cancel) = self.inner.start(requests)?;
        let pending: Py<PyAny> = future.clone().unbind();
        // A cancelled Future runs its callbacks: this one calls the batch off.
        let on_done = pyo3::types::PyCFunction::new_closure(
            py,
            None,
            None,
            move |args, _| -> PyResult<()> {
                let f = args.get_item(0)?;
                if f.call_method0("cancelled")?.is_truthy()? {
                    cancel.cancel();
                }
                Ok(())
            },
        )?;
        future.call_method1("add_done_callback", (on_done,))?;
        std::thread::Builder::new()
            .name("dirloco-future".into())
            .spawn(move || {
                let outcome = rx.recv();
                Python::attach(|py| {
                    let future = pending.bind(py);
                    // False if it was cancelled meanwhile: nobody waits for it. Atomic with
                    // `cancel()` under the Future's own lock.
                    if !future
                        .call_method0("set_running_or_notify_cancel")
                        .and_then(|r| r.is_truthy())
                        .unwrap_or(false)
                    {
                        return;
                    }
                    let set = match outcome {
                        Ok(Ok(results)) => PyList::new(py, evaluations(results, &targets))
                            .and_then(|list| future.call_method1("set_result", (list,))),
                        Ok(Err(e)) => future
                            .call_method1("set_exception", (errors::evaluation(e).into_value(py),)),
                        Err(_) => future.call_method1(
                            "set_exception",
                            (errors::EvaluationError::new_err("the batch ended without an answer")
                                .into_value(py),),
                        ),
                    };
                    drop(set);
                });
            })
            .map_err(|e| {
                errors::EvaluationError::new_err(format!("starting the batch's thread: {e}"))
            })?;
        Ok(future)
    }

    /// Calls off the batches in flight (they end with an error), stops the local workers
    /// and closes the Zenoh session (at most about 10 s).
    fn close(&self, py: Python<'_>) {
        let inner = self.inner.clone();
        py.detach(move || inner.close());
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&self, py: Python<'_>, _args: &Bound<'_, pyo3::types::PyTuple>) -> bool {
        self.close(py);
        false
    }

    fn __repr__(&self) -> String {
        match self.inner.status() {
            Ok(s) => format!(
                "<dirloco.Cluster: {} workers, {} slots, {} busy, {} queued, {} done>",
                s.workers, s.slots, s.busy, s.queued, s.completed
            ),
            Err(_) => "<dirloco.Cluster: closed>".to_string(),
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        self.inner.close();
    }
}
