//! The evaluation seam: the learner hands over a batch of requests and gets one result per
//! request back, in the batch's order, whoever computed them and in whatever order they ended.
//! [`LocalEvaluator`] is a thread pool in this process; [`crate::cluster`] sends the batch to
//! Zenoh workers.

use protocol::{EvaluationRequest, EvaluationResult};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Evaluates batches of requests.
pub trait Evaluator {
    /// One result per request, in the order of `batch` (generation `generation`'s individuals).
    /// An error means the batch could not be evaluated at all (no result is made up).
    fn evaluate(&mut self, generation: u32, batch: &[EvaluationRequest]) -> anyhow::Result<Vec<EvaluationResult>>;
}

/// Runs evaluations on this machine, one simulation per thread.
pub struct LocalEvaluator {
    threads: usize,
}

impl LocalEvaluator {
    /// `threads` simulations at once; 0 means one per core.
    pub fn new(threads: usize) -> Self {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        LocalEvaluator { threads: if threads == 0 { cores } else { threads } }
    }

    pub fn threads(&self) -> usize {
        self.threads
    }
}

/// One evaluation, with a bad request turned into an invalid result rather than an abort
/// (the same function the Zenoh workers run).
pub fn evaluate_one(request: &EvaluationRequest) -> EvaluationResult {
    worker::serve::simulate(request)
}

impl Evaluator for LocalEvaluator {
    fn evaluate(&mut self, _generation: u32, batch: &[EvaluationRequest]) -> anyhow::Result<Vec<EvaluationResult>> {
        let next = AtomicUsize::new(0);
        let results: Vec<Mutex<Option<EvaluationResult>>> = batch.iter().map(|_| Mutex::new(None)).collect();
        std::thread::scope(|s| {
            for _ in 0..self.threads.min(batch.len()) {
                s.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(request) = batch.get(i) else { break };
                        *results[i].lock().expect("no panics while holding") = Some(evaluate_one(request));
                    }
                });
            }
        });
        Ok(results.into_iter().map(|m| m.into_inner().expect("unpoisoned").expect("every job ran")).collect())
    }
}
