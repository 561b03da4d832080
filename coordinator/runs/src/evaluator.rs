//! The evaluation seam: the learner hands over a batch of requests and gets one result per
//! request back, in the batch's order, whoever computed them and in whatever order they ended.
//! [`LocalEvaluator`] is a thread pool in this process; [`crate::cluster`] sends the batch to
//! Zenoh workers.

use protocol::{EvaluationRequest, EvaluationResult};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};

/// A request of a generation and its individual, its place in the generation: what
/// `dispatch.csv` and the cluster's choice of results to check go by, so that a batch the run
/// thinned (requests it served from its own results) keeps every individual's number.
#[derive(Clone, Copy, Debug)]
pub struct Indexed<'a> {
    pub individual: u32,
    pub request: &'a EvaluationRequest,
}

impl<'a> Indexed<'a> {
    /// A whole generation: request `i` is individual `i`.
    pub fn all(requests: &'a [EvaluationRequest]) -> Vec<Indexed<'a>> {
        requests
            .iter()
            .enumerate()
            .map(|(i, request)| Indexed { individual: i as u32, request })
            .collect()
    }
}

/// Evaluates batches of requests.
pub trait Evaluator {
    /// One result per request, in the order of `batch` (some of generation `generation`'s
    /// individuals). An error means the batch could not be evaluated at all (no result is made
    /// up).
    fn evaluate(
        &mut self,
        generation: u32,
        batch: &[Indexed<'_>],
    ) -> anyhow::Result<Vec<EvaluationResult>>;

    /// Notes the individuals of `generation` whose results the run took from its own earlier
    /// evaluations, without a simulation (`dispatch.csv`'s `cached` rows).
    fn served_from_cache(&mut self, _generation: u32, _individuals: &[u32]) -> anyhow::Result<()> {
        Ok(())
    }
}

/// Runs evaluations on this machine, one simulation per thread, at most as many at once as
/// its [`Slots`] allow (shared by the evaluators of runs that go at once).
pub struct LocalEvaluator {
    threads: usize,
    slots: Slots,
    simulate: fn(&EvaluationRequest) -> EvaluationResult,
}

impl LocalEvaluator {
    /// `threads` simulations at once; 0 means one per core.
    pub fn new(threads: usize) -> Self {
        let threads = Self::resolve(threads);
        LocalEvaluator { threads, slots: Slots::new(threads), simulate: evaluate_one }
    }

    /// An evaluator whose simulations take their turn in `slots`, with the others that share
    /// them: several runs on one pool of `slots.count()` simulations at once.
    pub fn sharing(slots: &Slots) -> Self {
        LocalEvaluator { threads: slots.count(), slots: slots.clone(), simulate: evaluate_one }
    }

    /// The same, simulating with `simulate` (tests count with it).
    pub fn with_simulator(mut self, simulate: fn(&EvaluationRequest) -> EvaluationResult) -> Self {
        self.simulate = simulate;
        self
    }

    /// 0 threads: one per core.
    pub fn resolve(threads: usize) -> usize {
        if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        }
    }

    pub fn threads(&self) -> usize {
        self.threads
    }
}

/// A count of simulations that may run at once, shared by clones.
#[derive(Clone, Debug)]
pub struct Slots {
    count: usize,
    free: Arc<(Mutex<usize>, Condvar)>,
}

impl Slots {
    pub fn new(count: usize) -> Slots {
        let count = count.max(1);
        Slots { count, free: Arc::new((Mutex::new(count), Condvar::new())) }
    }

    pub fn count(&self) -> usize {
        self.count
    }

    /// Runs `f` once a slot is free, and frees it after.
    fn run<T>(&self, f: impl FnOnce() -> T) -> T {
        let (free, changed) = &*self.free;
        let mut n = changed.wait_while(free.lock().expect("slots"), |n| *n == 0).expect("slots");
        *n -= 1;
        drop(n);
        let out = f();
        *free.lock().expect("slots") += 1;
        changed.notify_one();
        out
    }
}

/// One evaluation, with a bad request turned into an invalid result rather than an abort
/// (the same function the Zenoh workers run).
pub fn evaluate_one(request: &EvaluationRequest) -> EvaluationResult {
    sim::simulate(request)
}

impl Evaluator for LocalEvaluator {
    fn evaluate(
        &mut self,
        _generation: u32,
        batch: &[Indexed<'_>],
    ) -> anyhow::Result<Vec<EvaluationResult>> {
        let next = AtomicUsize::new(0);
        let results: Vec<Mutex<Option<EvaluationResult>>> =
            batch.iter().map(|_| Mutex::new(None)).collect();
        std::thread::scope(|s| {
            for _ in 0..self.threads.min(batch.len()) {
                s.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(job) = batch.get(i) else { break };
                        let result = self.slots.run(|| (self.simulate)(job.request));
                        *results[i].lock().expect("no panics while holding") = Some(result);
                    }
                });
            }
        });
        Ok(results
            .into_iter()
            .map(|m| m.into_inner().expect("unpoisoned").expect("every job ran"))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    static RUNNING: AtomicUsize = AtomicUsize::new(0);
    static MOST: AtomicUsize = AtomicUsize::new(0);

    /// Counts the simulations at once; the first waits until a second has begun (no sleep:
    /// both slots are then in use for certain), or 10 s, after which the test fails.
    fn counting(request: &EvaluationRequest) -> EvaluationResult {
        let now = RUNNING.fetch_add(1, Ordering::SeqCst) + 1;
        MOST.fetch_max(now, Ordering::SeqCst);
        let started = std::time::Instant::now();
        while MOST.load(Ordering::SeqCst) < 2
            && started.elapsed() < std::time::Duration::from_secs(10)
        {
            std::thread::yield_now();
        }
        RUNNING.fetch_sub(1, Ordering::SeqCst);
        sim::noop(request)
    }

    #[test]
    fn runs_that_share_slots_never_simulate_more_at_once() {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = protocol::Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let request = EvaluationRequest {
            body: body.clone(),
            controller: sim::controller::random(&body, &layout, 1),
            target_deg: 0.0,
            profile: Default::default(),
        };
        let batch = vec![request; 12];
        let slots = Slots::new(2);
        // Five runs at once, as five targets of one `run --in-process`.
        std::thread::scope(|s| {
            for _ in 0..5 {
                let mut evaluator = LocalEvaluator::sharing(&slots).with_simulator(counting);
                let batch = &batch;
                s.spawn(move || {
                    assert_eq!(evaluator.evaluate(0, &Indexed::all(batch)).unwrap().len(), 12)
                });
            }
        });
        assert_eq!(
            MOST.load(Ordering::SeqCst),
            2,
            "at most the slots' count at once, and all of them used"
        );
    }
}
