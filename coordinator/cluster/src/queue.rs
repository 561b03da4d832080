//! The cluster's shared state: every run's queue of pending jobs, the workers' slots, and
//! the jobs' way back to the batch that waits for them.

use super::ClusterOptions;
use super::ClusterStatus;
use protocol::EvaluationRequest;
use protocol::wire::JobResult;
use std::collections::{BTreeMap, HashSet, VecDeque};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tokio::sync::Notify;

pub(super) struct Shared {
    pub(super) options: ClusterOptions,
    pub(super) state: Mutex<State>,
    /// Woken when a job is queued or a worker leaves.
    pub(super) wake: Notify,
    /// The Zenoh id of this process's session, which its local worker shares: its results
    /// are this build's own and need no check.
    pub(super) local_zid: String,
    /// What the local worker runs, and what verification re-runs.
    pub(super) simulator: sim::Simulator,
    /// This build's fingerprint, which a worker's must equal.
    pub(super) fingerprint: protocol::Fingerprint,
}

#[derive(Default)]
pub(super) struct State {
    pub(super) runs: Vec<RunQueue>,
    /// Round-robin cursor over `runs`.
    pub(super) next_run: usize,
    pub(super) workers: BTreeMap<String, WorkerState>,
    pub(super) stats: ClusterStatus,
    pub(super) recent: VecDeque<Instant>,
    /// Token keys already reported as bad (one error each, not one per sample).
    pub(super) reported: HashSet<String>,
    /// Workers that gave a wrong result: they get no work for as long as this process runs,
    /// whatever their tokens say.
    pub(super) quarantined: HashSet<String>,
    pub(super) closing: bool,
}

pub(super) struct RunQueue {
    pub(super) name: String,
    pub(super) queue: VecDeque<PendingJob>,
}

pub(super) struct WorkerState {
    pub(super) slots: usize,
    pub(super) alive: bool,
    /// Bumped on every Put and Delete: slot tasks of an older epoch retire.
    pub(super) epoch: u64,
    pub(super) busy: usize,
}

pub(super) struct PendingJob {
    pub(super) run: usize,
    pub(super) generation: u32,
    pub(super) individual: u32,
    pub(super) attempt: u32,
    pub(super) request: Arc<EvaluationRequest>,
    pub(super) deliver: mpsc::Sender<Delivery>,
}

/// What a batch hears from the dispatch tasks.
pub(super) enum Delivery {
    /// `zid`: the worker the job was sent to (not what the reply says of itself).
    Result {
        individual: u32,
        attempt: u32,
        zid: String,
        result: Box<JobResult>,
    },
    Retry {
        individual: u32,
        attempt: u32,
        worker: String,
        reason: String,
    },
    Failed {
        individual: u32,
        reason: String,
    },
}

/// Why an attempt did not produce a result.
pub(super) enum Failure {
    /// The worker is stopping and handed the job back.
    HandedBack,
    /// The get ended without any reply: the worker died, or is not routable yet.
    Empty,
    /// The deadline passed.
    Timeout,
    /// The worker answered something unusable.
    Bad(String),
}

impl Failure {
    pub(super) fn reason(&self) -> String {
        match self {
            Failure::HandedBack => "handed back by a stopping worker".into(),
            Failure::Empty => "no reply (the worker left)".into(),
            Failure::Timeout => "no reply before the deadline".into(),
            Failure::Bad(why) => why.clone(),
        }
    }
}

/// Puts a failed job back at the front of its run's queue, or fails it for good.
pub(super) fn requeue(
    state: &mut State,
    mut job: PendingJob,
    zid: &str,
    failure: &Failure,
    max: u32,
) {
    let reason = failure.reason();
    let _ = job.deliver.send(Delivery::Retry {
        individual: job.individual,
        attempt: job.attempt,
        worker: zid.to_string(),
        reason: reason.clone(),
    });
    job.attempt += 1;
    if job.attempt >= max && !matches!(failure, Failure::HandedBack) {
        let _ = job.deliver.send(Delivery::Failed {
            individual: job.individual,
            reason: format!("{max} attempts failed; the last: {reason}"),
        });
        return;
    }
    let run = job.run;
    state.runs[run].queue.push_front(job);
}

/// Waits for the next job for a slot of worker `zid`; None when the slot should retire.
pub(super) async fn next_job(shared: &Shared, zid: &str, epoch: u64) -> Option<PendingJob> {
    loop {
        // Register for wake-ups before looking, so a job queued in between is not missed.
        let notified = shared.wake.notified();
        tokio::pin!(notified);
        notified.as_mut().enable();
        {
            let mut state = shared.state.lock().expect("cluster state");
            let current = state.workers.get(zid).is_some_and(|w| w.alive && w.epoch == epoch)
                && !state.quarantined.contains(zid);
            if state.closing || !current {
                return None;
            }
            if let Some(job) = pop_round_robin(&mut state) {
                state.workers.get_mut(zid).expect("checked above").busy += 1;
                return Some(job);
            }
        }
        notified.await;
    }
}

/// The next job of the next run that has one.
pub(super) fn pop_round_robin(state: &mut State) -> Option<PendingJob> {
    let n = state.runs.len();
    for k in 0..n {
        let i = (state.next_run + k) % n;
        if let Some(job) = state.runs[i].queue.pop_front() {
            state.next_run = (i + 1) % n;
            return Some(job);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_share_the_pool_round_robin() {
        let request = Arc::new(EvaluationRequest {
            body: protocol::robot_file::load("spider9").unwrap(),
            controller: protocol::CpgParams { oscillators: Vec::new(), couplings: Vec::new() },
            target_deg: 0.0,
            profile: Default::default(),
        });
        let (tx, _rx) = mpsc::channel();
        let mut state = State::default();
        // Run 0 queues 4 jobs, run 1 two, run 2 none, run 3 three.
        for (run, n) in [4, 2, 0, 3].into_iter().enumerate() {
            let queue = (0..n)
                .map(|i| PendingJob {
                    run,
                    generation: 0,
                    individual: i,
                    attempt: 0,
                    request: request.clone(),
                    deliver: tx.clone(),
                })
                .collect();
            state.runs.push(RunQueue { name: format!("r{run}"), queue });
        }
        let order: Vec<(usize, u32)> = std::iter::from_fn(|| pop_round_robin(&mut state))
            .map(|j| (j.run, j.individual))
            .collect();
        assert_eq!(order, [(0, 0), (1, 0), (3, 0), (0, 1), (1, 1), (3, 1), (0, 2), (3, 2), (0, 3)]);
    }
}
