//! The evaluation server on Zenoh, as a library with no command line: `worker serve` runs it,
//! and so do the coordinator's local worker slots. Stateless: each job is one simulation.
//!
//! The worker declares its job queryable and then its liveliness token (in that order, so
//! that a coordinator that sees the token can reach the queryable; ZENOH.md §1.5). Each query
//! carries one [`Job`]; the worker simulates it on a blocking thread (never on Zenoh's
//! threads, which must keep draining the network) and replies with a [`JobResult`]. At most
//! `slots` simulations run at once: the coordinator sends one job per free slot.
//!
//! Shutdown: the token goes first, so the coordinator stops sending; jobs already running
//! finish and are answered; jobs that arrive after that are handed back with an error reply,
//! which the coordinator re-queues. The queryable stays until nothing has arrived for
//! [`LINGER`], because undeclaring it would drop unanswered the jobs still in its channel.

use anyhow::{Context, anyhow, bail};
use protocol::wire::{self, Job, JobResult, PROTOCOL_VERSION};
use protocol::{EvaluationRequest, keys};
use sim::Simulator;
use std::future::Future;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio::sync::Semaphore;

/// The error text a worker that is stopping answers jobs with; the coordinator re-queues
/// such a job without counting it against the worker.
pub const SHUTTING_DOWN: &str = "dirloco worker shutting down";

/// For tests of result verification only (`worker serve --lie-every N`, hidden): the
/// simulator, but every `every`-th result it gives is altered by the smallest amount (the
/// fitness, or for an invalid result the simulated time, moved by one ulp), as a build with
/// slightly different physics or bad memory would.
pub fn lying(simulator: Simulator, every: u64) -> Simulator {
    let count = AtomicU64::new(0);
    Arc::new(move |request: &EvaluationRequest| {
        let mut result = simulator(request);
        if (count.fetch_add(1, Ordering::Relaxed) + 1).is_multiple_of(every.max(1)) {
            match &mut result.fitness {
                Some(f) => f.fitness = f.fitness.next_up(),
                None => result.sim_seconds = result.sim_seconds.next_up(),
            }
        }
        result
    })
}

/// How a worker serves.
#[derive(Clone)]
pub struct ServeOptions {
    /// The cluster's name: the keys are `dirloco/<cluster>/...`.
    pub cluster: String,
    /// Simulations at once.
    pub slots: usize,
    /// A human name for logs and results (`host-pid` by default).
    pub name: String,
    pub simulator: Simulator,
    /// What decides the simulator's results ([`sim::fingerprint`]), announced in the token.
    pub fingerprint: protocol::Fingerprint,
    /// After the stop, how long the worker goes on handing back jobs that arrive, once its
    /// running jobs have answered: a coordinator may send one more job per slot before it
    /// has seen the token go. [`LINGER`] for a worker process; zero for the coordinator's
    /// own worker, which stops only after the coordinator's dispatch has.
    pub linger: Duration,
    /// For tests only: answer no job before the stop begins, so that a test can stop a
    /// worker that certainly has jobs in progress.
    pub hold_until_stop: bool,
}

/// How long a stopping worker process lingers (see [`ServeOptions::linger`]): on a LAN a
/// job already on its way arrives within milliseconds, and a coordinator sends no more once
/// it has had one handed back.
pub const LINGER: Duration = Duration::from_secs(1);

/// What a worker did, for its exit log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ServeStats {
    pub evaluated: u64,
    pub refused: u64,
    pub handed_back: u64,
}

/// A worker name that tells hosts and processes apart: `host-pid`.
pub fn default_name() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_default();
    let host = if host.is_empty() { "worker".to_string() } else { host };
    format!("{host}-{}", std::process::id())
}

/// The Zenoh config of a worker: client mode towards `connect` (which overrides the file's
/// endpoints), retrying for ever while the coordinator is not up, and never multicast
/// scouting, which would join whatever answers on the LAN (ZENOH.md §3.2).
pub fn client_config(connect: &[String], file: Option<&Path>) -> anyhow::Result<zenoh::Config> {
    let mut config = match file {
        Some(path) => zenoh::Config::from_file(path)
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("reading the Zenoh config {}", path.display()))?,
        None => {
            let mut c = zenoh::Config::default();
            set(&mut c, "mode", r#""client""#)?;
            set(&mut c, "connect/timeout_ms", "-1")?;
            set(&mut c, "connect/exit_on_failure", "false")?;
            c
        }
    };
    set(&mut config, "scouting/multicast/enabled", "false")?;
    if !connect.is_empty() {
        set(&mut config, "connect/endpoints", &serde_json::to_string(connect)?)?;
    }
    let endpoints = config.get_json("connect/endpoints").unwrap_or_default();
    if endpoints.trim() == "[]" || endpoints.is_empty() {
        bail!(
            "no coordinator to connect to: give --connect tcp/HOST:PORT (or connect/endpoints in the Zenoh config)"
        );
    }
    Ok(config)
}

/// Sets one Zenoh config key, saying which one failed.
pub fn set(config: &mut zenoh::Config, key: &str, json5: &str) -> anyhow::Result<()> {
    config
        .insert_json5(key, json5)
        .map_err(|e| anyhow!("the Zenoh config key {key} = {json5}: {e}"))
}

/// Serves jobs on `session` until `shutdown` resolves, then stops cleanly.
///
/// The stop keeps the promise that every job the worker has taken is answered or handed
/// back. Undeclaring the queryable drops, unanswered, every query still in its channel, and
/// the coordinator sees those gets end empty, as if the worker had died. Such queries exist:
/// a coordinator goes on sending to a slot until it has seen the token go, so a job can
/// arrive just after the stop. So the worker keeps reading its queryable, handing back what
/// arrives, until its running jobs have answered and `linger` has passed with nothing new.
pub async fn serve(
    session: zenoh::Session,
    options: ServeOptions,
    shutdown: impl Future<Output = ()>,
) -> anyhow::Result<ServeStats> {
    keys::check_chunk("cluster", &options.cluster).map_err(anyhow::Error::msg)?;
    if options.slots == 0 {
        bail!("a worker needs at least one slot");
    }
    let zid = session.zid().to_string();
    let jobs_key = keys::worker_jobs(&options.cluster, &zid);
    let queryable = session
        .declare_queryable(&jobs_key)
        .complete(true)
        .await
        .map_err(|e| anyhow!("declaring {jobs_key}: {e}"))?;
    let token_key = keys::worker_token(
        &options.cluster,
        &zid,
        PROTOCOL_VERSION,
        options.slots,
        &options.fingerprint,
    );
    let token = session
        .liveliness()
        .declare_token(&token_key)
        .await
        .map_err(|e| anyhow!("declaring {token_key}: {e}"))?;
    tracing::info!(worker = %options.name, %zid, slots = options.slots, cluster = %options.cluster, "serving");

    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let context = Arc::new(JobContext {
        simulator: options.simulator.clone(),
        worker_id: format!("{}/{zid}", options.name),
        reply_key: jobs_key.clone(),
        slots: Arc::new(Semaphore::new(options.slots)),
        stopping: stop_rx,
        hold_until_stop: options.hold_until_stop,
        counters: Counters::default(),
    });
    // Every query's task, including those still waiting for a slot: the stop waits for all
    // of them, so none is dropped unanswered when the process exits.
    let mut tasks = tokio::task::JoinSet::new();
    let mut closed = false;
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            q = queryable.recv_async() => match q {
                Ok(query) => {
                    tasks.spawn(answer(query, context.clone()));
                }
                Err(_) => {
                    closed = true; // the session closed
                    break;
                }
            },
            Some(_) = tasks.join_next(), if !tasks.is_empty() => {}
            () = &mut shutdown => break,
        }
    }

    // Stop taking work: the token goes first, so the coordinator stops sending once it has
    // seen it go (or has had a job handed back). The count is read before the stop releases
    // any held job.
    let in_progress = context.counters.in_progress.load(Ordering::SeqCst);
    let _ = stop_tx.send(true);
    let _ = token.undeclare().await;
    tracing::info!(worker = %options.name, in_progress, "stopping: finishing the jobs in progress");
    let mut quiet_until = tokio::time::Instant::now() + options.linger;
    loop {
        tokio::select! {
            q = queryable.recv_async(), if !closed => match q {
                Ok(query) => {
                    hand_back(query, &context.counters).await;
                    quiet_until = tokio::time::Instant::now() + options.linger;
                }
                Err(_) => closed = true,
            },
            Some(_) = tasks.join_next(), if !tasks.is_empty() => {
                quiet_until = tokio::time::Instant::now() + options.linger;
            }
            () = tokio::time::sleep_until(quiet_until), if tasks.is_empty() => break,
            // Nothing can arrive any more and nothing is running.
            () = std::future::ready(()), if closed && tasks.is_empty() => break,
        }
    }
    let _ = queryable.undeclare().await;
    let c = &context.counters;
    let stats = ServeStats {
        evaluated: c.evaluated.load(Ordering::Relaxed),
        refused: c.refused.load(Ordering::Relaxed),
        handed_back: c.handed_back.load(Ordering::Relaxed),
    };
    tracing::info!(worker = %options.name, evaluated = stats.evaluated, refused = stats.refused, handed_back = stats.handed_back, "stopped");
    Ok(stats)
}

/// What every job's task shares.
struct JobContext {
    simulator: Simulator,
    worker_id: String,
    reply_key: String,
    /// One permit per simulation at once; a job holds its permit until it has replied.
    slots: Arc<Semaphore>,
    /// Becomes true when the worker starts to stop.
    stopping: tokio::sync::watch::Receiver<bool>,
    hold_until_stop: bool,
    counters: Counters,
}

#[derive(Default)]
struct Counters {
    evaluated: AtomicU64,
    refused: AtomicU64,
    handed_back: AtomicU64,
    /// Jobs that hold a slot now.
    in_progress: AtomicUsize,
}

/// Answers one query: waits for a slot, simulates on a blocking thread, replies. A query
/// that gets its slot after the stop began is handed back; a [`wire::Probe`] is answered
/// with a probe once a slot is free.
async fn answer(query: zenoh::query::Query, context: Arc<JobContext>) {
    let Ok(_permit) = context.slots.clone().acquire_owned().await else { return };
    if *context.stopping.borrow() {
        return hand_back(query, &context.counters).await;
    }
    let bytes = query.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default();
    // A probe asks whether this worker takes work: holding a free slot, it does.
    if wire::kind(&bytes) == Ok(wire::MessageKind::Probe) {
        if let Ok(answer) = wire::encode(&wire::Probe) {
            let _ = query.reply(&context.reply_key, answer).await;
        }
        return;
    }
    context.counters.in_progress.fetch_add(1, Ordering::SeqCst);
    // The simulation blocks a thread for up to a second: keep it off the runtime's and
    // Zenoh's threads.
    let job_context = context.clone();
    let outcome = tokio::task::spawn_blocking(move || {
        let job = wire::decode::<Job>(&bytes).map_err(|e| Refusal::Job(e.to_string()))?;
        let result = run_job(job, &job_context.simulator, &job_context.worker_id);
        let encoded = wire::encode(&result).map_err(|e| Refusal::Result(e.to_string()))?;
        Ok((result.id.to_string(), encoded))
    })
    .await
    .unwrap_or_else(|e| Err(Refusal::Result(format!("the simulation panicked: {e}"))));
    if context.hold_until_stop {
        if let Ok((id, _)) = &outcome {
            tracing::info!(job = %id, "holding the result until the stop");
        }
        let mut stopping = context.stopping.clone();
        let _ = stopping.wait_for(|s| *s).await;
    }
    match outcome {
        Ok((id, bytes)) => {
            if let Err(e) = query.reply(&context.reply_key, bytes).await {
                tracing::warn!(job = %id, "the reply could not be sent: {e}");
            }
            context.counters.evaluated.fetch_add(1, Ordering::Relaxed);
        }
        Err(Refusal::Job(e)) => {
            tracing::error!("refused a job on {}: {e}", context.reply_key);
            context.counters.refused.fetch_add(1, Ordering::Relaxed);
            let _ = query.reply_err(format!("refused: {e}")).await;
        }
        Err(Refusal::Result(e)) => {
            let _ = query.reply_err(e).await;
        }
    }
    context.counters.in_progress.fetch_sub(1, Ordering::SeqCst);
}

/// Gives a job back unanswered ([`SHUTTING_DOWN`]): the coordinator sends it elsewhere.
async fn hand_back(query: zenoh::query::Query, counters: &Counters) {
    counters.handed_back.fetch_add(1, Ordering::Relaxed);
    let _ = query.reply_err(SHUTTING_DOWN).await;
}

/// Why a job got an error reply instead of a result.
enum Refusal {
    /// The job did not decode.
    Job(String),
    /// The result could not be made or encoded.
    Result(String),
}

/// Runs one job and times it.
fn run_job(job: Job, simulator: &Simulator, worker_id: &str) -> JobResult {
    let wall = Instant::now();
    let cpu = sim::cpu::thread_seconds().unwrap_or(f64::NAN);
    let result = simulator(&job.request);
    JobResult {
        id: job.id,
        result,
        worker: worker_id.to_string(),
        wall_seconds: wall.elapsed().as_secs_f64(),
        cpu_seconds: sim::cpu::thread_seconds().unwrap_or(f64::NAN) - cpu,
    }
}
