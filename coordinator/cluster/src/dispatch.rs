//! One run's evaluator on the cluster: its batch queued, the results gathered in batch
//! order, checked, and every attempt logged to `dispatch.csv`.
//!
//! Checking: evaluations are deterministic, so a remote worker's result can be checked
//! exactly by evaluating the same request here, with this build (the reference: its own
//! local worker's results are never checked). Checked are every result that would be the
//! run's new best, and a share of the others chosen by a hash of (run, generation,
//! individual), so the same ones whichever worker answered. A result that differs in any bit
//! is replaced by this build's, its worker is quarantined, and that worker's other unchecked
//! results of the batch are redone here: the run keeps only what an honest cluster gives.

use super::queue::{Delivery, PendingJob, Shared};
use anyhow::{anyhow, bail};
use protocol::EvaluationResult;
use protocol::fnv::{FNV_OFFSET, fnv1a};
use runs::evaluator::{Evaluator, Indexed};
use runs::rows::DispatchRow;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::Instant;

/// The evaluator of one run on the cluster.
pub struct ClusterEvaluator {
    pub(super) shared: Arc<Shared>,
    pub(super) run: usize,
    pub(super) log: Option<csv::Writer<std::fs::File>>,
    /// Where `log` writes, for errors.
    pub(super) log_path: Option<std::path::PathBuf>,
    /// The best score among the run's results so far: a result above it is checked before
    /// the run may keep it.
    pub(super) best: f64,
    /// Set by [`Cancel::cancel`]: the batch in flight, or the next one, was called off.
    /// Each [`ClusterEvaluator::canceller`] arms a fresh flag; `evaluate` never clears it,
    /// so a cancel that comes before the batch is queued still counts.
    pub(super) cancelled: Arc<AtomicBool>,
    /// Results of the batch armed with the last [`ClusterEvaluator::canceller`] accepted so
    /// far, for [`Cancel::done`].
    pub(super) accepted: Arc<AtomicUsize>,
}

/// Calls off a run's batch in flight from another thread: how a program that embeds the
/// cluster (the Python package) stops on Ctrl-C without waiting for the whole batch. It also
/// counts the batch's results as they arrive, for that program's progress display.
#[derive(Clone)]
pub struct Cancel {
    shared: Arc<Shared>,
    run: usize,
    cancelled: Arc<AtomicBool>,
    accepted: Arc<AtomicUsize>,
}

impl Cancel {
    /// Drops the run's jobs that no worker has taken yet. The `evaluate` waiting for them
    /// returns an error once the jobs already on a worker are back (a job that fails on its
    /// worker meanwhile is queued again and runs). Returns how many were dropped.
    pub fn cancel(&self) -> usize {
        self.cancelled.store(true, Ordering::SeqCst);
        let mut state = self.shared.state.lock().expect("cluster state");
        let queue = &mut state.runs[self.run].queue;
        let dropped = queue.len();
        // Dropping a job drops its way back, so the waiting batch sees the channel close.
        queue.clear();
        dropped
    }

    /// The batch's results accepted so far (those of other batches and runs not counted).
    pub fn done(&self) -> usize {
        self.accepted.load(Ordering::SeqCst)
    }
}

/// A result as it arrived, and from where.
struct Arrival {
    result: EvaluationResult,
    /// The worker the job was sent to, and its name as it gave it.
    zid: String,
    worker: String,
    attempt: u32,
}

/// A batch's results under check: where each came from (worker zid, its name, the attempt),
/// and which are trusted (this build's own, or checked).
struct Arrived {
    results: Vec<EvaluationResult>,
    from: Vec<(String, String, u32)>,
    trusted: Vec<bool>,
}

impl Evaluator for ClusterEvaluator {
    fn evaluate(
        &mut self,
        generation: u32,
        batch: &[Indexed<'_>],
    ) -> anyhow::Result<Vec<EvaluationResult>> {
        let (tx, rx) = mpsc::channel();
        {
            let mut state = self.shared.state.lock().expect("cluster state");
            let queue = &mut state.runs[self.run].queue;
            for job in batch {
                queue.push_back(PendingJob {
                    run: self.run,
                    generation,
                    individual: job.individual,
                    attempt: 0,
                    request: Arc::new(job.request.clone()),
                    deliver: tx.clone(),
                });
            }
            // A cancel that came before the jobs were queued found nothing to drop: drop
            // them now. One that comes later takes this lock after us and drops them itself.
            if self.cancelled.load(Ordering::SeqCst) {
                queue.clear();
            }
        }
        drop(tx);
        self.shared.wake.notify_waiters();
        // Deliveries name the individual; its result goes to its place in `batch`.
        let place: HashMap<u32, usize> =
            batch.iter().enumerate().map(|(i, job)| (job.individual, i)).collect();
        let mut results: Vec<Option<Arrival>> = (0..batch.len()).map(|_| None).collect();
        let mut missing = batch.len();
        while missing > 0 {
            let delivery = rx.recv().map_err(|_| match self.cancelled.load(Ordering::SeqCst) {
                true => anyhow!("the batch was cancelled with {missing} of its {} evaluations not done", batch.len()),
                false => anyhow!("the cluster closed with {missing} evaluations of generation {generation} outstanding"),
            })?;
            match delivery {
                Delivery::Result { individual, attempt, zid, result } => {
                    let Some(&i) = place.get(&individual) else {
                        bail!(
                            "a result for individual {individual} of generation {generation}, which was not asked for"
                        )
                    };
                    let slot = &mut results[i];
                    if slot.is_some() {
                        self.shared.state.lock().expect("cluster state").stats.duplicates += 1;
                        continue;
                    }
                    let timed = !result.wall_seconds.is_nan();
                    self.log(DispatchRow {
                        generation,
                        individual,
                        attempt,
                        worker: result.worker.clone(),
                        outcome: "accepted".into(),
                        // A worker that measured no time (NaN) leaves both empty, as before.
                        wall_seconds: timed.then_some(result.wall_seconds),
                        cpu_seconds: timed.then_some(result.cpu_seconds),
                    })?;
                    *slot = Some(Arrival {
                        result: result.result,
                        zid,
                        worker: result.worker,
                        attempt,
                    });
                    missing -= 1;
                    self.accepted.fetch_add(1, Ordering::SeqCst);
                }
                Delivery::Retry { individual, attempt, worker, reason } => {
                    tracing::warn!(generation, individual, attempt, %worker, "re-queued: {reason}");
                    self.log(DispatchRow {
                        generation,
                        individual,
                        attempt,
                        worker: worker.clone(),
                        outcome: format!("requeued: {reason}"),
                        wall_seconds: None,
                        cpu_seconds: None,
                    })?;
                }
                Delivery::Failed { individual, reason } => {
                    bail!(
                        "the evaluation of generation {generation}, individual {individual} failed: {reason}"
                    );
                }
            }
        }
        let arrivals = results.into_iter().map(|r| r.expect("every result arrived")).collect();
        let results = self.check(generation, batch, arrivals)?;
        if let Some(log) = &mut self.log {
            log.flush().map_err(|e| self.log_error(e))?;
        }
        Ok(results)
    }

    fn served_from_cache(&mut self, generation: u32, individuals: &[u32]) -> anyhow::Result<()> {
        for &individual in individuals {
            self.log(DispatchRow {
                generation,
                individual,
                attempt: 0,
                worker: String::new(),
                outcome: "cached".into(),
                wall_seconds: None,
                cpu_seconds: None,
            })?;
        }
        if let Some(log) = &mut self.log {
            log.flush().map_err(|e| self.log_error(e))?;
        }
        Ok(())
    }
}

/// Whether result `individual` of `generation` of `run` is in the checked `share`: a hash of
/// the three, so that the choice is reproducible and the same whichever worker answered.
pub(super) fn sampled(run: &str, generation: u32, individual: usize, share: f64) -> bool {
    let mut h = fnv1a(run.as_bytes(), FNV_OFFSET);
    h = fnv1a(&generation.to_le_bytes(), h);
    h = fnv1a(&(individual as u64).to_le_bytes(), h);
    // splitmix64's finaliser: FNV's low bits alone are poorly mixed.
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^= h >> 31;
    ((h >> 11) as f64) / ((1u64 << 53) as f64) < share
}

impl ClusterEvaluator {
    /// A handle that calls off this run's next batch, or the one in flight (see [`Cancel`]).
    /// Once used, it stays used: every batch after it is called off too until a new
    /// canceller is made, so take one per batch.
    pub fn canceller(&mut self) -> Cancel {
        self.cancelled = Arc::new(AtomicBool::new(false));
        self.accepted = Arc::new(AtomicUsize::new(0));
        Cancel {
            shared: self.shared.clone(),
            run: self.run,
            cancelled: self.cancelled.clone(),
            accepted: self.accepted.clone(),
        }
    }

    /// Checks the remote results of a batch (see the module's doc) and returns the batch's
    /// results as an honest cluster gives them.
    fn check(
        &mut self,
        generation: u32,
        batch: &[Indexed<'_>],
        arrivals: Vec<Arrival>,
    ) -> anyhow::Result<Vec<EvaluationResult>> {
        let (run, share) = {
            let state = self.shared.state.lock().expect("cluster state");
            (state.runs[self.run].name.clone(), self.shared.options.verify_share)
        };
        let n = arrivals.len();
        let mut a = Arrived {
            trusted: arrivals.iter().map(|a| a.zid == self.shared.local_zid).collect(),
            results: Vec::with_capacity(n),
            from: Vec::with_capacity(n),
        };
        for arrival in arrivals {
            a.results.push(arrival.result);
            a.from.push((arrival.zid, arrival.worker, arrival.attempt));
        }
        // Results of a worker quarantined meanwhile (by this run or another) are redone.
        for (i, job) in batch.iter().enumerate() {
            if !a.trusted[i]
                && self
                    .shared
                    .state
                    .lock()
                    .expect("cluster state")
                    .quarantined
                    .contains(&a.from[i].0)
            {
                self.redo(generation, &a.from[i], job, &mut a.results[i])?;
                a.trusted[i] = true;
            }
        }
        let mut todo: Vec<usize> = (0..n)
            .filter(|&i| {
                !a.trusted[i] && sampled(&run, generation, batch[i].individual as usize, share)
            })
            .collect();
        loop {
            let best =
                (0..n).max_by(|&x, &y| a.results[x].score().total_cmp(&a.results[y].score()));
            if let Some(b) = best.filter(|&b| {
                !a.trusted[b] && a.results[b].score() > self.best && !todo.contains(&b)
            }) {
                todo.push(b);
            }
            if todo.is_empty() {
                break;
            }
            for i in std::mem::take(&mut todo) {
                // One redone meanwhile is trusted already.
                if !a.trusted[i] {
                    self.verify(&run, generation, batch, &mut a, i)?;
                }
            }
        }
        let results = a.results;
        let batch_best =
            results.iter().map(EvaluationResult::score).fold(f64::NEG_INFINITY, f64::max);
        self.best = self.best.max(batch_best);
        Ok(results)
    }

    /// Evaluates remote result `i` again here: the same bits, or the worker is quarantined,
    /// the result replaced, and its worker's other unchecked results of the batch redone.
    fn verify(
        &mut self,
        run: &str,
        generation: u32,
        batch: &[Indexed<'_>],
        a: &mut Arrived,
        i: usize,
    ) -> anyhow::Result<()> {
        let t = Instant::now();
        let own = (self.shared.simulator)(batch[i].request);
        let seconds = t.elapsed().as_secs_f64();
        a.trusted[i] = true;
        let same = own.same_bits(&a.results[i]);
        {
            let mut state = self.shared.state.lock().expect("cluster state");
            state.stats.verified += 1;
            if !same {
                state.stats.mismatches += 1;
                state.quarantined.insert(a.from[i].0.clone());
            }
        }
        let (zid, worker, attempt) = a.from[i].clone();
        if same {
            return self.log(DispatchRow {
                generation,
                individual: batch[i].individual,
                attempt,
                worker: worker.clone(),
                outcome: "verified".into(),
                wall_seconds: Some(seconds),
                cpu_seconds: Some(seconds),
            });
        }
        tracing::error!(
            run = %run, generation, individual = batch[i].individual, %worker,
            "a wrong result: fitness {} where this build gives {}; the worker is quarantined and its other results of the batch are redone here",
            a.results[i].score(), own.score()
        );
        self.log(DispatchRow {
            generation,
            individual: batch[i].individual,
            attempt,
            worker: worker.clone(),
            outcome: "wrong: replaced by this build's result, worker quarantined".into(),
            wall_seconds: Some(seconds),
            cpu_seconds: Some(seconds),
        })?;
        a.results[i] = own;
        self.shared.wake.notify_waiters();
        for (j, job) in batch.iter().enumerate() {
            if !a.trusted[j] && a.from[j].0 == zid {
                self.redo(generation, &a.from[j], job, &mut a.results[j])?;
                a.trusted[j] = true;
            }
        }
        Ok(())
    }

    /// Replaces an unchecked result of a quarantined worker by this build's.
    fn redo(
        &mut self,
        generation: u32,
        from: &(String, String, u32),
        job: &Indexed<'_>,
        result: &mut EvaluationResult,
    ) -> anyhow::Result<()> {
        let t = Instant::now();
        *result = (self.shared.simulator)(job.request);
        let seconds = t.elapsed().as_secs_f64();
        self.shared.state.lock().expect("cluster state").stats.redone += 1;
        self.log(DispatchRow {
            generation,
            individual: job.individual,
            attempt: from.2,
            worker: from.1.clone(),
            outcome: "redone here: its worker is quarantined".into(),
            wall_seconds: Some(seconds),
            cpu_seconds: Some(seconds),
        })
    }

    /// Writes `row` to the dispatch log, if there is one.
    fn log(&mut self, row: DispatchRow) -> anyhow::Result<()> {
        if let Some(log) = &mut self.log {
            log.serialize(row).map_err(|e| self.log_error(e.into()))?;
        }
        Ok(())
    }

    fn log_error(&self, e: std::io::Error) -> anyhow::Error {
        let path =
            self.log_path.as_ref().map_or("dispatch.csv".to_string(), |p| p.display().to_string());
        anyhow::Error::new(e).context(format!("writing {path}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cluster, ClusterOptions};
    use protocol::EvaluationRequest;

    /// The gap the Python package's batches have: the `Cancel` is handed out, and used,
    /// before the batch's thread has queued its jobs. The batch must still be called off.
    #[test]
    fn a_cancel_before_the_batch_is_queued_calls_it_off() {
        let simulated = Arc::new(AtomicUsize::new(0));
        let count = simulated.clone();
        let simulator: sim::Simulator = Arc::new(move |request: &EvaluationRequest| {
            count.fetch_add(1, Ordering::SeqCst);
            sim::noop(request)
        });
        let (_, fingerprint) = sim::simulation(true);
        let options = ClusterOptions {
            cluster: "test-cancel-early".into(),
            local_workers: 1,
            ..ClusterOptions::default()
        };
        let cluster = Cluster::start_with(options, simulator, fingerprint).unwrap();
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = protocol::Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let requests: Vec<EvaluationRequest> = (0..8)
            .map(|i| EvaluationRequest {
                body: body.clone(),
                controller: sim::controller::random(&body, &layout, i),
                target_deg: 0.0,
                profile: Default::default(),
            })
            .collect();
        let mut evaluator = cluster.evaluator("early", None, false).unwrap();

        let cancel = evaluator.canceller();
        assert_eq!(cancel.cancel(), 0, "nothing was queued yet");
        let error = evaluator.evaluate(0, &Indexed::all(&requests)).unwrap_err().to_string();
        assert!(error.contains("cancelled with 8 of its 8"), "{error}");
        // A used canceller stays used: the next batch is called off as well.
        assert!(evaluator.evaluate(1, &Indexed::all(&requests)).is_err());
        assert_eq!(simulated.load(Ordering::SeqCst), 0, "no job reached the worker");
        assert_eq!(cluster.status().queued, 0);
        assert_eq!(cancel.done(), 0);

        // A fresh canceller, unused, lets the next batch run whole, and counts its results.
        let fresh = evaluator.canceller();
        assert_eq!(evaluator.evaluate(2, &Indexed::all(&requests)).unwrap().len(), 8);
        assert_eq!(simulated.load(Ordering::SeqCst), 8);
        assert_eq!((fresh.done(), cancel.done()), (8, 0));
        cluster.shutdown();
    }
}
