//! `coordinator bench`: evaluations per second through the cluster, and what each costs the
//! coordinator and the wire.

use crate::{Cluster, ClusterOptions};
use anyhow::bail;
use protocol::wire::{self, Job, JobId, JobResult};
use protocol::{Body, EvaluationRequest, Layout, SimProfile};
use runs::evaluator::{Evaluator, Indexed};
use sim::Simulator;
use std::time::{Duration, Instant};

/// What to measure.
pub struct BenchSetup {
    pub options: ClusterOptions,
    /// The local worker's simulation (the real one, or [`sim::noop`]).
    pub simulator: Simulator,
    /// What decides `simulator`'s results: remote workers must announce the same.
    pub fingerprint: protocol::Fingerprint,
    pub body: Body,
    pub profile: SimProfile,
    /// Jobs per round; the round is one batch, as a generation is.
    pub jobs: usize,
    pub rounds: usize,
    /// Wait for this many worker slots before timing.
    pub min_slots: usize,
}

/// What was measured.
#[derive(Clone, Debug)]
pub struct BenchReport {
    pub slots: usize,
    pub workers: usize,
    /// Evaluations per second of each round.
    pub rates: Vec<f64>,
    /// Wall seconds per evaluation at the median round's rate.
    pub seconds_per_evaluation: f64,
    /// Encoded sizes of one job and its result (payloads; Zenoh adds its framing).
    pub job_bytes: usize,
    pub result_bytes: usize,
    /// Results accepted, of the rounds × jobs sent; results dropped as duplicates; jobs
    /// re-queued; replies and tokens refused.
    pub accepted: u64,
    pub sent: u64,
    pub duplicates: u64,
    pub requeued: u64,
    pub rejected: u64,
}

/// Runs the benchmark: `rounds` batches of `jobs` random controllers.
pub fn run(setup: BenchSetup, waiting: &dyn Fn(usize)) -> anyhow::Result<BenchReport> {
    let layout = Layout::for_profile(&setup.body, &setup.profile)?;
    let requests: Vec<EvaluationRequest> = (0..setup.jobs)
        .map(|i| EvaluationRequest {
            body: setup.body.clone(),
            controller: sim::controller::random(&setup.body, &layout, i as u64),
            target_deg: 0.0,
            profile: setup.profile.clone(),
        })
        .collect();
    let cluster = Cluster::start_with(
        setup.options.clone(),
        setup.simulator.clone(),
        setup.fingerprint.clone(),
    )?;
    let started = Instant::now();
    while cluster.status().slots < setup.min_slots {
        if started.elapsed() > Duration::from_secs(300) {
            bail!(
                "only {} of {} worker slots connected within 300 s",
                cluster.status().slots,
                setup.min_slots
            );
        }
        waiting(cluster.status().slots);
        std::thread::sleep(Duration::from_millis(200));
    }
    let mut evaluator = cluster.evaluator("bench", None, false)?;
    let mut rates = Vec::new();
    let mut first = None;
    for round in 0..setup.rounds {
        let t = Instant::now();
        let results = evaluator.evaluate(round as u32, &Indexed::all(&requests))?;
        rates.push(requests.len() as f64 / t.elapsed().as_secs_f64());
        first.get_or_insert(results[0].clone());
    }
    let status = cluster.status();
    cluster.shutdown();
    let id = JobId {
        experiment: "bench".into(),
        run: "bench".into(),
        generation: 0,
        individual: 0,
        attempt: 0,
    };
    let job_bytes = wire::encode(&Job { id: id.clone(), request: requests[0].clone() })?.len();
    let result = JobResult {
        id,
        result: first.expect("at least one round"),
        worker: "host-12345/0123456789abcdef0123456789abcdef".into(),
        wall_seconds: 0.0,
        cpu_seconds: 0.0,
    };
    let result_bytes = wire::encode(&result)?.len();
    let median = protocol::stats::median(rates.clone());
    Ok(BenchReport {
        slots: status.slots,
        workers: status.workers,
        rates,
        seconds_per_evaluation: 1.0 / median,
        job_bytes,
        result_bytes,
        accepted: status.completed,
        sent: (setup.rounds * setup.jobs) as u64,
        duplicates: status.duplicates,
        requeued: status.requeued,
        rejected: status.rejected,
    })
}
