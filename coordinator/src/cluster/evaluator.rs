//! One run's evaluator on the cluster: its batch queued, the results gathered in batch
//! order, and every attempt logged to `dispatch.csv`.

use super::queue::{Delivery, PendingJob, Shared};
use crate::evaluator::Evaluator;
use anyhow::{anyhow, bail};
use protocol::{EvaluationRequest, EvaluationResult};
use std::io::Write;
use std::sync::{Arc, mpsc};

/// The evaluator of one run on the cluster.
pub struct ClusterEvaluator {
    pub(super) shared: Arc<Shared>,
    pub(super) run: usize,
    pub(super) log: Option<std::io::BufWriter<std::fs::File>>,
}

impl Evaluator for ClusterEvaluator {
    fn evaluate(&mut self, generation: u32, batch: &[EvaluationRequest]) -> anyhow::Result<Vec<EvaluationResult>> {
        let (tx, rx) = mpsc::channel();
        {
            let mut state = self.shared.state.lock().expect("cluster state");
            for (i, request) in batch.iter().enumerate() {
                state.runs[self.run].queue.push_back(PendingJob {
                    run: self.run,
                    generation,
                    individual: i as u32,
                    attempt: 0,
                    request: Arc::new(request.clone()),
                    deliver: tx.clone(),
                });
            }
        }
        drop(tx);
        self.shared.wake.notify_waiters();
        let mut results: Vec<Option<EvaluationResult>> = vec![None; batch.len()];
        let mut missing = batch.len();
        while missing > 0 {
            let delivery = rx.recv().map_err(|_| anyhow!("the cluster closed with {missing} evaluations of generation {generation} outstanding"))?;
            match delivery {
                Delivery::Result { individual, attempt, result } => {
                    let slot = &mut results[individual as usize];
                    if slot.is_some() {
                        self.shared.state.lock().expect("cluster state").stats.duplicates += 1;
                        continue;
                    }
                    self.log_row(generation, individual, attempt, &result.worker, "accepted", result.wall_seconds, result.cpu_seconds)?;
                    *slot = Some(result.result);
                    missing -= 1;
                }
                Delivery::Retry { individual, attempt, worker, reason } => {
                    tracing::warn!(generation, individual, attempt, %worker, "re-queued: {reason}");
                    self.log_row(generation, individual, attempt, &worker, &format!("requeued: {reason}"), f64::NAN, f64::NAN)?;
                }
                Delivery::Failed { individual, reason } => {
                    bail!("the evaluation of generation {generation}, individual {individual} failed: {reason}");
                }
            }
        }
        if let Some(log) = &mut self.log {
            log.flush()?;
        }
        Ok(results.into_iter().map(|r| r.expect("every result arrived")).collect())
    }
}

impl ClusterEvaluator {
    #[allow(clippy::too_many_arguments)]
    fn log_row(&mut self, generation: u32, individual: u32, attempt: u32, worker: &str, outcome: &str, wall: f64, cpu: f64) -> anyhow::Result<()> {
        if let Some(log) = &mut self.log {
            let outcome = outcome.replace('"', "'");
            let (wall, cpu) = if wall.is_nan() { (String::new(), String::new()) } else { (format!("{wall:.4}"), format!("{cpu:.4}")) };
            writeln!(log, "{generation},{individual},{attempt},{worker},\"{outcome}\",{wall},{cpu}")?;
        }
        Ok(())
    }
}
