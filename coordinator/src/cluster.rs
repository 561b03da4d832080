//! The evaluation cluster, coordinator side: Zenoh workers discovered by their liveliness
//! tokens, fed one job per free slot (ZENOH.md §2a).
//!
//! Why it is built this way:
//! * Zenoh has no load balancing, so the coordinator chooses: every worker slot is a task that
//!   takes the next job and sends it with a `get` to that worker's own key. A fast worker
//!   frees its slots sooner and so gets more jobs.
//! * The reply to a job's get is its result. A get that ends without one (the worker died:
//!   its link closed and Zenoh ended the query; the deadline passed; it answered garbage)
//!   puts the job back at the front of its run's queue for another worker. An ended get never
//!   delivers, and a result for a job already answered is dropped and counted, so every
//!   evaluation is counted exactly once.
//! * Several runs share the pool: their queues are served round-robin, so five runs of 20 keep
//!   100 slots busy.
//! * Results go back to the run in its batch order, so a run does not depend on which worker
//!   answered or when.
//!
//! The learner's threads are plain threads that block in [`ClusterEvaluator::evaluate`]; the
//! dispatch tasks run on this module's own multi-thread tokio runtime.

use crate::evaluator::Evaluator;
use anyhow::{Context, anyhow, bail};
use protocol::wire::{self, Job, JobId, JobResult, PROTOCOL_VERSION};
use protocol::{EvaluationRequest, EvaluationResult, keys};
use std::collections::{BTreeMap, HashSet, VecDeque};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::Notify;
use worker::serve;
use zenoh::Wait;
use zenoh::query::{ConsolidationMode, QueryTarget};
use zenoh::sample::SampleKind;

/// How the coordinator's side of the cluster is set up.
#[derive(Clone, Debug)]
pub struct ClusterOptions {
    /// Keys live under `dirloco/<cluster>/`.
    pub cluster: String,
    /// Names the evaluations of this coordinator (the output folder's name).
    pub experiment: String,
    /// Endpoints remote workers connect to, e.g. `tcp/0.0.0.0:7447`. None: local workers only.
    pub listen: Vec<String>,
    /// A Zenoh config file (JSON5) for TLS, passwords or an ACL; `listen` overrides its endpoints.
    pub zenoh_config: Option<PathBuf>,
    /// Slots of the worker this process runs itself, over the same Zenoh keys. 0: none.
    pub local_workers: usize,
    /// A job that has not come back after this long is given to another worker.
    pub job_timeout: Duration,
    /// A job that fails this many times stops its run with an error.
    pub max_attempts: u32,
}

impl Default for ClusterOptions {
    fn default() -> Self {
        ClusterOptions {
            cluster: keys::DEFAULT_CLUSTER.to_string(),
            experiment: "experiment".to_string(),
            listen: Vec::new(),
            zenoh_config: None,
            local_workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            job_timeout: Duration::from_secs(120),
            max_attempts: 5,
        }
    }
}

/// The Zenoh config of the coordinator: a router (workers connect to it directly, no zenohd
/// needed) listening on `listen`, and never multicast scouting (ZENOH.md §3.2).
pub fn router_config(listen: &[String], file: Option<&Path>) -> anyhow::Result<zenoh::Config> {
    let mut config = match file {
        Some(path) => zenoh::Config::from_file(path).map_err(|e| anyhow!("{e}")).with_context(|| format!("reading the Zenoh config {}", path.display()))?,
        None => {
            let mut c = zenoh::Config::default();
            serve::set(&mut c, "mode", r#""router""#)?;
            serve::set(&mut c, "scouting/gossip/enabled", "false")?;
            // Without --listen nothing listens: the local workers share this session.
            serve::set(&mut c, "listen/endpoints", "[]")?;
            c
        }
    };
    serve::set(&mut config, "scouting/multicast/enabled", "false")?;
    if !listen.is_empty() {
        serve::set(&mut config, "listen/endpoints", &serde_json::to_string(listen)?)?;
    }
    Ok(config)
}

/// What the cluster looks like now, for progress displays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClusterStatus {
    /// Connected workers and their slots.
    pub workers: usize,
    pub slots: usize,
    /// Jobs being computed now, and waiting in the queues.
    pub busy: usize,
    pub queued: usize,
    /// Results accepted since the start.
    pub completed: u64,
    /// Results accepted per second over the last 30 s.
    pub per_second: f64,
    /// Jobs handed to another worker after a failure.
    pub requeued: u64,
    /// Results dropped because their job was already answered.
    pub duplicates: u64,
    /// Replies or tokens refused as malformed or from another protocol version.
    pub rejected: u64,
}

/// The Zenoh side of a coordinator. Dropping it closes the session.
pub struct Cluster {
    runtime: tokio::runtime::Runtime,
    session: zenoh::Session,
    shared: Arc<Shared>,
    local_stop: Option<tokio::sync::oneshot::Sender<()>>,
    local_done: Option<tokio::task::JoinHandle<anyhow::Result<serve::ServeStats>>>,
}

struct Shared {
    options: ClusterOptions,
    state: Mutex<State>,
    /// Woken when a job is queued or a worker leaves.
    wake: Notify,
}

#[derive(Default)]
struct State {
    runs: Vec<RunQueue>,
    /// Round-robin cursor over `runs`.
    next_run: usize,
    workers: BTreeMap<String, WorkerState>,
    stats: ClusterStatus,
    recent: VecDeque<Instant>,
    /// Token keys already reported as bad (one error each, not one per sample).
    reported: HashSet<String>,
    closing: bool,
}

struct RunQueue {
    name: String,
    queue: VecDeque<PendingJob>,
}

struct WorkerState {
    slots: usize,
    alive: bool,
    /// Bumped on every Put and Delete: slot tasks of an older epoch retire.
    epoch: u64,
    busy: usize,
}

struct PendingJob {
    run: usize,
    generation: u32,
    individual: u32,
    attempt: u32,
    request: Arc<EvaluationRequest>,
    deliver: mpsc::Sender<Delivery>,
}

/// What a batch hears from the dispatch tasks.
enum Delivery {
    Result { individual: u32, attempt: u32, result: Box<JobResult> },
    Retry { individual: u32, attempt: u32, worker: String, reason: String },
    Failed { individual: u32, reason: String },
}

/// Why an attempt did not produce a result.
enum Failure {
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
    fn reason(&self) -> String {
        match self {
            Failure::HandedBack => "handed back by a stopping worker".into(),
            Failure::Empty => "no reply (the worker left)".into(),
            Failure::Timeout => "no reply before the deadline".into(),
            Failure::Bad(why) => why.clone(),
        }
    }
}

impl Cluster {
    /// Opens the coordinator's Zenoh session, starts watching for workers and, if asked,
    /// starts the local worker.
    pub fn start(options: ClusterOptions) -> anyhow::Result<Cluster> {
        Cluster::start_with(options, Arc::new(serve::simulate))
    }

    /// As [`Cluster::start`], with the local worker running `simulator` (benchmarks of the
    /// dispatch path use one that does nothing).
    pub fn start_with(options: ClusterOptions, simulator: serve::Simulator) -> anyhow::Result<Cluster> {
        keys::check_chunk("cluster", &options.cluster).map_err(anyhow::Error::msg)?;
        if options.listen.is_empty() && options.local_workers == 0 && options.zenoh_config.is_none() {
            bail!("with --local-workers 0 the coordinator needs --listen ENDPOINT, or no worker could ever reach it");
        }
        if options.max_attempts == 0 {
            bail!("max_attempts must be at least 1");
        }
        let config = router_config(&options.listen, options.zenoh_config.as_deref())?;
        let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).thread_name("dirloco-cluster").enable_all().build()?;
        let session = runtime
            .block_on(async { zenoh::open(config).await })
            .map_err(|e| anyhow!("opening the Zenoh session (listening on {:?}): {e}", options.listen))?;
        let shared = Arc::new(Shared { options: options.clone(), state: Mutex::new(State::default()), wake: Notify::new() });
        let subscriber = runtime
            .block_on(async { session.liveliness().declare_subscriber(keys::workers(&options.cluster)).history(true).await })
            .map_err(|e| anyhow!("watching for workers: {e}"))?;
        runtime.spawn(watch_workers(session.clone(), shared.clone(), subscriber));

        let (mut local_stop, mut local_done) = (None, None);
        if options.local_workers > 0 {
            let (tx, rx) = tokio::sync::oneshot::channel::<()>();
            let serve_options = serve::ServeOptions {
                cluster: options.cluster.clone(),
                slots: options.local_workers,
                name: format!("local-{}", std::process::id()),
                simulator,
                // It stops after this coordinator's dispatch has (see shutdown): nothing
                // can be on its way to it.
                linger: Duration::ZERO,
                hold_until_stop: false,
            };
            // The local worker shares this session: the same keys and messages as a remote
            // one, without a port to pick.
            local_done = Some(runtime.spawn(serve::serve(session.clone(), serve_options, async move {
                let _ = rx.await;
            })));
            local_stop = Some(tx);
        }
        Ok(Cluster { runtime, session, shared, local_stop, local_done })
    }

    fn stop_local(&mut self) {
        if let Some(stop) = self.local_stop.take() {
            let _ = stop.send(());
        }
        if let Some(done) = self.local_done.take() {
            let _ = self.runtime.block_on(done);
        }
    }

    /// An evaluator for one run; its jobs are named `run` and it writes every attempt to
    /// `dispatch_log` (CSV) if given, after what the file holds if `append`.
    pub fn evaluator(&self, run: &str, dispatch_log: Option<&Path>, append: bool) -> anyhow::Result<ClusterEvaluator> {
        keys::check_chunk("run", run).map_err(anyhow::Error::msg)?;
        let log = match dispatch_log {
            None => None,
            Some(path) if append && path.exists() => {
                Some(std::io::BufWriter::new(std::fs::OpenOptions::new().append(true).open(path).with_context(|| format!("opening {}", path.display()))?))
            }
            Some(path) => {
                let mut f = std::io::BufWriter::new(std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?);
                writeln!(f, "generation,individual,attempt,worker,outcome,wall_seconds,cpu_seconds")?;
                Some(f)
            }
        };
        let mut state = self.shared.state.lock().expect("cluster state");
        state.runs.push(RunQueue { name: run.to_string(), queue: VecDeque::new() });
        Ok(ClusterEvaluator { shared: self.shared.clone(), run: state.runs.len() - 1, log })
    }

    /// The cluster now.
    pub fn status(&self) -> ClusterStatus {
        let mut state = self.shared.state.lock().expect("cluster state");
        let cutoff = Instant::now() - Duration::from_secs(30);
        while state.recent.front().is_some_and(|t| *t < cutoff) {
            state.recent.pop_front();
        }
        let mut s = state.stats.clone();
        let alive: Vec<&WorkerState> = state.workers.values().filter(|w| w.alive).collect();
        s.workers = alive.len();
        s.slots = alive.iter().map(|w| w.slots).sum();
        s.busy = state.workers.values().map(|w| w.busy).sum();
        s.queued = state.runs.iter().map(|r| r.queue.len()).sum();
        s.per_second = match (state.recent.front(), state.recent.back()) {
            (Some(first), Some(last)) if state.recent.len() > 1 => (state.recent.len() - 1) as f64 / (*last - *first).as_secs_f64().max(1e-9),
            _ => 0.0,
        };
        s
    }

    /// Publishes a finished generation's summary (JSON) on `dirloco/<cluster>/runs/<run>/generation`.
    pub fn publish_generation(&self, run: &str, json: String) {
        let key = keys::run_generation(&self.shared.options.cluster, run);
        if let Err(e) = self.session.put(&key, json).wait() {
            tracing::warn!("publishing on {key}: {e}");
        }
    }

    /// Stops the local worker and closes the session (bounded: Zenoh's close can take 10 s).
    pub fn shutdown(mut self) {
        self.shared.state.lock().expect("cluster state").closing = true;
        self.shared.wake.notify_waiters();
        self.stop_local();
        let session = self.session.clone();
        let _ = self.runtime.block_on(async { tokio::time::timeout(Duration::from_secs(10), session.close()).await });
    }
}

/// Follows the workers' liveliness tokens: a Put opens slots, a Delete closes them.
async fn watch_workers(
    session: zenoh::Session,
    shared: Arc<Shared>,
    subscriber: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
) {
    let cluster = shared.options.cluster.clone();
    while let Ok(sample) = subscriber.recv_async().await {
        let key = sample.key_expr().as_str().to_string();
        let token = match keys::parse_worker_token(&cluster, &key) {
            Ok(t) if t.version == PROTOCOL_VERSION => t,
            Ok(t) => {
                reject_once(&shared, &key, &format!("worker {} speaks protocol version {}, this coordinator {PROTOCOL_VERSION}: ignored", t.zid, t.version));
                continue;
            }
            Err(e) => {
                reject_once(&shared, &key, &format!("ignoring a malformed worker token: {e}"));
                continue;
            }
        };
        let mut state = shared.state.lock().expect("cluster state");
        let worker = state.workers.entry(token.zid.clone()).or_insert(WorkerState { slots: token.slots, alive: false, epoch: 0, busy: 0 });
        worker.epoch += 1;
        let epoch = worker.epoch;
        match sample.kind() {
            SampleKind::Put => {
                worker.alive = true;
                worker.slots = token.slots;
                drop(state);
                tracing::info!(zid = %token.zid, slots = token.slots, "worker joined");
                tokio::spawn(open_slots(session.clone(), shared.clone(), token, epoch));
            }
            SampleKind::Delete => {
                worker.alive = false;
                drop(state);
                tracing::info!(zid = %token.zid, "worker left");
                shared.wake.notify_waiters();
            }
        }
    }
}

fn reject_once(shared: &Shared, key: &str, message: &str) {
    let mut state = shared.state.lock().expect("cluster state");
    if state.reported.insert(key.to_string()) {
        state.stats.rejected += 1;
        tracing::error!("{message}");
    }
}

/// Declares the querier for a worker's key and starts one task per slot.
async fn open_slots(session: zenoh::Session, shared: Arc<Shared>, token: keys::WorkerToken, epoch: u64) {
    let key = keys::worker_jobs(&shared.options.cluster, &token.zid);
    let querier = match session
        .declare_querier(key.clone())
        .target(QueryTarget::BestMatching)
        .consolidation(ConsolidationMode::None)
        .timeout(shared.options.job_timeout)
        .await
    {
        Ok(q) => Arc::new(q),
        Err(e) => {
            tracing::error!("cannot query {key}: {e}");
            return;
        }
    };
    // The token is declared after the queryable, so it should be routable already; wait for
    // the matching status anyway rather than lose the first jobs (ZENOH.md §1.5).
    if !querier.matching_status().await.is_ok_and(|m| m.matching()) {
        if let Ok(listener) = querier.matching_listener().await {
            let _ = tokio::time::timeout(Duration::from_secs(5), async {
                while let Ok(status) = listener.recv_async().await {
                    if status.matching() {
                        break;
                    }
                }
            })
            .await;
        }
    }
    for _ in 0..token.slots {
        tokio::spawn(slot(shared.clone(), querier.clone(), token.zid.clone(), epoch));
    }
}

/// One worker slot: takes jobs and sends them to the worker until it leaves or fails.
async fn slot(shared: Arc<Shared>, querier: Arc<zenoh::query::Querier<'static>>, zid: String, epoch: u64) {
    let mut empties = 0u32;
    while let Some(job) = next_job(&shared, &zid, epoch).await {
        let outcome = attempt(&shared, &querier, &job).await;
        // The lock is taken and released in this block: it must not be held across an await.
        let (failure, worker_alive) = {
            let mut state = shared.state.lock().expect("cluster state");
            if let Some(w) = state.workers.get_mut(&zid) {
                w.busy -= 1;
            }
            let worker_alive = state.workers.get(&zid).is_some_and(|w| w.alive && w.epoch == epoch);
            match outcome {
                Ok(result) => {
                    state.stats.completed += 1;
                    state.recent.push_back(Instant::now());
                    let _ = job.deliver.send(Delivery::Result { individual: job.individual, attempt: job.attempt, result: Box::new(result) });
                    (None, worker_alive)
                }
                Err(failure) => {
                    state.stats.requeued += 1;
                    requeue(&mut state, job, &zid, &failure, shared.options.max_attempts);
                    (Some(failure), worker_alive)
                }
            }
        };
        let Some(failure) = failure else {
            empties = 0;
            continue;
        };
        shared.wake.notify_waiters();
        match failure {
            // The worker is stopping: send it nothing more, on any of its slots, without
            // waiting for its token's Delete (it hands back whatever arrives meanwhile).
            Failure::HandedBack => {
                if let Some(w) = shared.state.lock().expect("cluster state").workers.get_mut(&zid).filter(|w| w.epoch == epoch) {
                    w.alive = false;
                }
                return;
            }
            // The worker left (its Delete follows) or is not routable yet (#2767): back off,
            // and give up the slot if it keeps happening.
            Failure::Empty if worker_alive && empties < 5 => {
                empties += 1;
                tokio::time::sleep(Duration::from_millis(100 << empties)).await;
            }
            Failure::Empty => return,
            // A worker that hangs or answers garbage gets no more work on this slot.
            Failure::Timeout | Failure::Bad(_) => {
                tracing::warn!(%zid, "retiring a worker slot: {}", failure.reason());
                return;
            }
        }
    }
}

/// Puts a failed job back at the front of its run's queue, or fails it for good.
fn requeue(state: &mut State, mut job: PendingJob, zid: &str, failure: &Failure, max: u32) {
    let reason = failure.reason();
    let _ = job.deliver.send(Delivery::Retry { individual: job.individual, attempt: job.attempt, worker: zid.to_string(), reason: reason.clone() });
    job.attempt += 1;
    if job.attempt >= max && !matches!(failure, Failure::HandedBack) {
        let _ = job.deliver.send(Delivery::Failed { individual: job.individual, reason: format!("{max} attempts failed; the last: {reason}") });
        return;
    }
    let run = job.run;
    state.runs[run].queue.push_front(job);
}

/// Waits for the next job for a slot of worker `zid`; None when the slot should retire.
async fn next_job(shared: &Shared, zid: &str, epoch: u64) -> Option<PendingJob> {
    loop {
        // Register for wake-ups before looking, so a job queued in between is not missed.
        let notified = shared.wake.notified();
        tokio::pin!(notified);
        notified.as_mut().enable();
        {
            let mut state = shared.state.lock().expect("cluster state");
            let current = state.workers.get(zid).is_some_and(|w| w.alive && w.epoch == epoch);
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
fn pop_round_robin(state: &mut State) -> Option<PendingJob> {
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

/// Sends one job and reads what comes back.
async fn attempt(shared: &Shared, querier: &zenoh::query::Querier<'static>, job: &PendingJob) -> Result<JobResult, Failure> {
    let id = {
        let state = shared.state.lock().expect("cluster state");
        JobId {
            experiment: shared.options.experiment.clone(),
            run: state.runs[job.run].name.clone(),
            generation: job.generation,
            individual: job.individual,
            attempt: job.attempt,
        }
    };
    let bytes = wire::encode(&Job { id: id.clone(), request: (*job.request).clone() }).map_err(|e| Failure::Bad(e.to_string()))?;
    let replies = querier.get().payload(bytes).await.map_err(|e| Failure::Bad(format!("the get failed: {e}")))?;
    let mut outcome = Err(Failure::Empty);
    while let Ok(reply) = replies.recv_async().await {
        match reply.result() {
            Ok(sample) => {
                let decoded = wire::decode::<JobResult>(&sample.payload().to_bytes());
                match decoded {
                    Ok(result) if result.id == id && outcome.is_err() => outcome = Ok(result),
                    Ok(result) if result.id == id => shared.state.lock().expect("cluster state").stats.duplicates += 1,
                    Ok(result) => outcome = Err(Failure::Bad(format!("asked for {id}, the worker answered {}", result.id))),
                    Err(e) => {
                        shared.state.lock().expect("cluster state").stats.rejected += 1;
                        tracing::error!(job = %id, "refused a reply: {e}");
                        outcome = Err(Failure::Bad(format!("an unreadable reply: {e}")));
                    }
                }
            }
            Err(error) => {
                let text = error.payload().try_to_string().map(|s| s.into_owned()).unwrap_or_else(|_| "a binary error".into());
                if outcome.is_err() {
                    outcome = Err(match text.as_str() {
                        serve::SHUTTING_DOWN => Failure::HandedBack,
                        "Timeout" => Failure::Timeout,
                        _ => Failure::Bad(format!("the worker answered an error: {text}")),
                    });
                }
            }
        }
    }
    outcome
}

/// The evaluator of one run on the cluster.
pub struct ClusterEvaluator {
    shared: Arc<Shared>,
    run: usize,
    log: Option<std::io::BufWriter<std::fs::File>>,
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
                .map(|i| PendingJob { run, generation: 0, individual: i, attempt: 0, request: request.clone(), deliver: tx.clone() })
                .collect();
            state.runs.push(RunQueue { name: format!("r{run}"), queue });
        }
        let order: Vec<(usize, u32)> = std::iter::from_fn(|| pop_round_robin(&mut state)).map(|j| (j.run, j.individual)).collect();
        assert_eq!(order, [(0, 0), (1, 0), (3, 0), (0, 1), (1, 1), (3, 1), (0, 2), (3, 2), (0, 3)]);
    }
}
