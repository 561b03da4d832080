//! The evaluation seam: the learner hands over a batch of requests and gets one result per
//! request back, in the batch's order, whoever computed them and in whatever order they ended.

use protocol::{EvaluationRequest, EvaluationResult, Validity};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Evaluates batches of requests.
pub trait Evaluator {
    /// One result per request, in the order of `batch`.
    fn evaluate(&mut self, batch: &[EvaluationRequest]) -> Vec<EvaluationResult>;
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

/// One evaluation, with a bad request turned into an invalid result rather than an abort.
pub fn evaluate_one(request: &EvaluationRequest) -> EvaluationResult {
    match worker::evaluate::evaluate(request) {
        Ok(result) => result,
        Err(e) => EvaluationResult {
            trajectory: Vec::new(),
            fitness: None,
            validity: Validity::Invalid(format!("the request was refused: {e}")),
            sim_seconds: 0.0,
        },
    }
}

impl Evaluator for LocalEvaluator {
    fn evaluate(&mut self, batch: &[EvaluationRequest]) -> Vec<EvaluationResult> {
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
        results.into_iter().map(|m| m.into_inner().expect("unpoisoned").expect("every job ran")).collect()
    }
}
