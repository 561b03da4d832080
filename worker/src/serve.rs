//! `worker serve`: a stateless evaluation server on Zenoh.
//!
//! The worker declares its job queryable and then its liveliness token (in that order, so
//! that a coordinator that sees the token can reach the queryable; ZENOH.md §1.5). Each query
//! carries one [`Job`]; the worker simulates it on a blocking thread (never on Zenoh's
//! threads, which must keep draining the network) and replies with a [`JobResult`]. At most
//! `slots` simulations run at once: the coordinator sends one job per free slot.
//!
//! Shutdown: the token goes first, so the coordinator stops sending; jobs already running
//! finish and are answered; jobs that arrive after that are handed back with an error reply,
//! which the coordinator re-queues.

use anyhow::{Context, anyhow, bail};
use protocol::wire::{self, Job, JobResult, PROTOCOL_VERSION};
use protocol::{EvaluationRequest, EvaluationResult, Validity, keys};
use std::future::Future;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;
use tokio::sync::Semaphore;
use zenoh::Wait;

/// The error text a worker that is stopping answers jobs with; the coordinator re-queues
/// such a job without counting it against the worker.
pub const SHUTTING_DOWN: &str = "dirloco worker shutting down";

/// What a worker does with a request. The real one is [`simulate`]; benchmarks of the
/// dispatch path plug in one that does nothing.
pub type Simulator = Arc<dyn Fn(&EvaluationRequest) -> EvaluationResult + Send + Sync>;

/// The real simulation, with a request the simulator refuses (a bad body, say) answered as an
/// invalid result that says why, as the in-process evaluator does.
pub fn simulate(request: &EvaluationRequest) -> EvaluationResult {
    match crate::evaluate::evaluate(request) {
        Ok(result) => result,
        Err(e) => EvaluationResult {
            trajectory: Vec::new(),
            fitness: None,
            validity: Validity::Invalid(format!("the request was refused: {e}")),
            sim_seconds: 0.0,
        },
    }
}

/// A simulation that does nothing, for measuring the dispatch path: it answers at once with
/// a result as large as a real one (a trajectory of the same length, all zeros).
pub fn noop(request: &EvaluationRequest) -> EvaluationResult {
    let t = &request.profile.timing;
    let samples = (t.duration_seconds * t.sample_hz as f64) as usize + 1 + request.profile.path_steps().len();
    let zero = protocol::Sample { t: 0.0, x: 0.0, y: 0.0, z: 0.0, heading: 0.0 };
    EvaluationResult {
        trajectory: vec![zero; samples],
        fitness: Some(protocol::Fitness { delta: 0.0, dist_projection: 0.0, penalty: 0.0, length_tra: 0.0, fitness: 0.0 }),
        validity: Validity::Valid,
        sim_seconds: t.duration_seconds,
    }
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
}

/// What a worker did, for its exit log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ServeStats {
    pub evaluated: u64,
    pub refused: u64,
    pub handed_back: u64,
}

/// A worker name that tells hosts and processes apart: `host-pid`.
pub fn default_name() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").map(|h| h.trim().to_string()).unwrap_or_default();
    let host = if host.is_empty() { "worker".to_string() } else { host };
    format!("{host}-{}", std::process::id())
}

/// The Zenoh config of a worker: client mode towards `connect` (which overrides the file's
/// endpoints), retrying for ever while the coordinator is not up, and never multicast
/// scouting, which would join whatever answers on the LAN (ZENOH.md §3.2).
pub fn client_config(connect: &[String], file: Option<&Path>) -> anyhow::Result<zenoh::Config> {
    let mut config = match file {
        Some(path) => zenoh::Config::from_file(path).map_err(|e| anyhow!("{e}")).with_context(|| format!("reading the Zenoh config {}", path.display()))?,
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
        bail!("no coordinator to connect to: give --connect tcp/HOST:PORT (or connect/endpoints in the Zenoh config)");
    }
    Ok(config)
}

/// Sets one Zenoh config key, saying which one failed.
pub fn set(config: &mut zenoh::Config, key: &str, json5: &str) -> anyhow::Result<()> {
    config.insert_json5(key, json5).map_err(|e| anyhow!("the Zenoh config key {key} = {json5}: {e}"))
}

/// Serves jobs on `session` until `shutdown` resolves, then stops cleanly.
pub async fn serve(session: zenoh::Session, options: ServeOptions, shutdown: impl Future<Output = ()>) -> anyhow::Result<ServeStats> {
    keys::check_chunk("cluster", &options.cluster).map_err(anyhow::Error::msg)?;
    if options.slots == 0 {
        bail!("a worker needs at least one slot");
    }
    let zid = session.zid().to_string();
    let jobs_key = keys::worker_jobs(&options.cluster, &zid);
    let queryable = session.declare_queryable(&jobs_key).complete(true).await.map_err(|e| anyhow!("declaring {jobs_key}: {e}"))?;
    let token_key = keys::worker_token(&options.cluster, &zid, PROTOCOL_VERSION, options.slots);
    let token = session.liveliness().declare_token(&token_key).await.map_err(|e| anyhow!("declaring {token_key}: {e}"))?;
    tracing::info!(worker = %options.name, %zid, slots = options.slots, cluster = %options.cluster, "serving");

    let worker_id = format!("{}/{zid}", options.name);
    let slots = Arc::new(Semaphore::new(options.slots));
    let stopping = Arc::new(AtomicBool::new(false));
    let counters = Arc::new([AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0)]);
    tokio::pin!(shutdown);
    loop {
        let query = tokio::select! {
            q = queryable.recv_async() => match q {
                Ok(q) => q,
                Err(_) => break, // the session closed
            },
            () = &mut shutdown => break,
        };
        let (slots, stopping, counters) = (slots.clone(), stopping.clone(), counters.clone());
        let (simulator, worker_id, reply_key) = (options.simulator.clone(), worker_id.clone(), jobs_key.clone());
        tokio::spawn(async move {
            let Ok(_permit) = slots.acquire_owned().await else { return };
            if stopping.load(Ordering::SeqCst) {
                counters[2].fetch_add(1, Ordering::Relaxed);
                let _ = query.reply_err(SHUTTING_DOWN).await;
                return;
            }
            // The simulation blocks a thread for up to a second: keep it off the runtime's
            // and Zenoh's threads. The permit lives until the reply is sent.
            let _ = tokio::task::spawn_blocking(move || {
                let bytes = query.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default();
                match wire::decode::<Job>(&bytes) {
                    Ok(job) => {
                        let result = run_job(job, &simulator, &worker_id);
                        match wire::encode(&result) {
                            Ok(out) => {
                                if let Err(e) = query.reply(&reply_key, out).wait() {
                                    tracing::warn!(job = %result.id, "the reply could not be sent: {e}");
                                }
                                counters[0].fetch_add(1, Ordering::Relaxed);
                            }
                            Err(e) => {
                                let _ = query.reply_err(e.to_string()).wait();
                            }
                        }
                    }
                    Err(e) => {
                        tracing::error!("refused a job on {reply_key}: {e}");
                        counters[1].fetch_add(1, Ordering::Relaxed);
                        let _ = query.reply_err(format!("refused: {e}")).wait();
                    }
                }
            })
            .await;
        });
    }

    // Stop taking work: the token goes first so the coordinator sends nothing more, then the
    // jobs in progress finish (each holds a slot until it has replied).
    stopping.store(true, Ordering::SeqCst);
    let _ = token.undeclare().await;
    tracing::info!(worker = %options.name, "stopping: finishing the jobs in progress");
    let _all = slots.acquire_many(options.slots as u32).await;
    let _ = queryable.undeclare().await;
    let stats = ServeStats {
        evaluated: counters[0].load(Ordering::Relaxed),
        refused: counters[1].load(Ordering::Relaxed),
        handed_back: counters[2].load(Ordering::Relaxed),
    };
    tracing::info!(worker = %options.name, evaluated = stats.evaluated, refused = stats.refused, handed_back = stats.handed_back, "stopped");
    Ok(stats)
}

/// Runs one job and times it.
fn run_job(job: Job, simulator: &Simulator, worker_id: &str) -> JobResult {
    let wall = Instant::now();
    let cpu = thread_cpu_seconds();
    let result = simulator(&job.request);
    JobResult {
        id: job.id,
        result,
        worker: worker_id.to_string(),
        wall_seconds: wall.elapsed().as_secs_f64(),
        cpu_seconds: thread_cpu_seconds() - cpu,
    }
}

/// The CPU time of the calling thread (the simulation is single-threaded).
fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_THREAD_CPUTIME_ID exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc == 0 { ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9 } else { f64::NAN }
}
