//! dirloco's evaluation cluster, coordinator side: Zenoh workers discovered by their liveliness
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
//! dispatch tasks run on this crate's own multi-thread tokio runtime.
//!
//! - `backend`: where a command evaluates ([`backend::BackendSpec`], its flags), in this
//!   process or on the cluster;
//! - `queue`: the shared state, the runs' queues and the round robin over them;
//! - `workers`: worker discovery by liveliness, one task per slot, one attempt per job;
//! - `dispatch`: a run's [`ClusterEvaluator`] and its `dispatch.csv`.

pub mod backend;
pub mod bench;
pub mod endpoint;

mod dispatch;
mod queue;
mod workers;

pub use dispatch::{Cancel, ClusterEvaluator};

use anyhow::{Context, anyhow, bail};
use protocol::keys;
use queue::{RunQueue, Shared, State, WorkerState};
use runs::evaluator::Evaluator;
use runs::rows::DispatchRow;
use runs::run::GenerationSummary;
pub use runs::run::pool::{ClusterStatus, Evaluators, Live};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::Notify;
use workers::watch_workers;
use zenoh::Wait;

/// The default share of remote results re-evaluated: about one per generation of 50.
pub const DEFAULT_VERIFY_SHARE: f64 = 0.02;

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
    /// Give work to workers whose build fingerprint differs from this coordinator's (they
    /// are refused by default: their results may differ).
    pub allow_mixed_builds: bool,
    /// The share of remote workers' results re-evaluated here and compared bit for bit, on
    /// top of every new best (`verify`). 0 checks only the new bests.
    pub verify_share: f64,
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
            allow_mixed_builds: false,
            verify_share: DEFAULT_VERIFY_SHARE,
        }
    }
}

/// The Zenoh config of the coordinator: a router (workers connect to it directly, no zenohd
/// needed) listening on `listen`, and never multicast scouting (ZENOH.md §3.2).
pub fn router_config(listen: &[String], file: Option<&Path>) -> anyhow::Result<zenoh::Config> {
    let mut config = match file {
        Some(path) => zenoh::Config::from_file(path)
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("reading the Zenoh config {}", path.display()))?,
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

/// Whether a Zenoh endpoint is plain TCP on an address other than loopback.
pub fn plain_and_exposed(endpoint: &str) -> bool {
    let Some(address) = endpoint.strip_prefix("tcp/") else { return false };
    // Drop the port and any #metadata: tcp/127.0.0.1:7447, tcp/[::1]:7447, tcp/localhost:7447.
    let address = address.split('#').next().unwrap_or(address);
    let host = address.rsplit_once(':').map_or(address, |(h, _)| h).trim_matches(['[', ']']);
    let loopback =
        host == "localhost" || host.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_loopback());
    !loopback
}

fn status_of(shared: &Shared) -> ClusterStatus {
    let mut state = shared.state.lock().expect("cluster state");
    let cutoff = Instant::now() - Duration::from_secs(30);
    while state.recent.front().is_some_and(|t| *t < cutoff) {
        state.recent.pop_front();
    }
    let mut s = state.stats.clone();
    let alive: Vec<&WorkerState> = state.workers.values().filter(|w| w.alive).collect();
    s.workers = alive.len();
    s.slots = alive.iter().map(|w| w.slots).sum();
    s.busy = state.workers.values().map(|w| w.busy).sum();
    s.quarantined = state.quarantined.len();
    s.queued = state.runs.iter().map(|r| r.queue.len()).sum();
    s.per_second = match (state.recent.front(), state.recent.back()) {
        (Some(first), Some(last)) if state.recent.len() > 1 => {
            (state.recent.len() - 1) as f64 / (*last - *first).as_secs_f64().max(1e-9)
        }
        _ => 0.0,
    };
    s
}

/// The Zenoh side of a coordinator. Dropping it closes the session.
pub struct Cluster {
    runtime: tokio::runtime::Runtime,
    session: zenoh::Session,
    shared: Arc<Shared>,
    local_stop: Option<tokio::sync::oneshot::Sender<()>>,
    local_done: Option<tokio::task::JoinHandle<anyhow::Result<serve::ServeStats>>>,
    listening: Vec<String>,
}

impl Cluster {
    /// Opens the coordinator's Zenoh session, starts watching for workers and, if asked,
    /// starts the local worker.
    pub fn start(options: ClusterOptions) -> anyhow::Result<Cluster> {
        Cluster::start_with(options, Arc::new(sim::simulate), sim::fingerprint::of_build())
    }

    /// As [`Cluster::start`], with the local worker and the verification running `simulator`,
    /// whose results `fingerprint` describes (benchmarks of the dispatch path use one that
    /// does nothing, and `fingerprint::of_noop`).
    pub fn start_with(
        options: ClusterOptions,
        simulator: sim::Simulator,
        fingerprint: protocol::Fingerprint,
    ) -> anyhow::Result<Cluster> {
        keys::check_chunk("cluster", &options.cluster).map_err(anyhow::Error::msg)?;
        if options.listen.is_empty() && options.local_workers == 0 && options.zenoh_config.is_none()
        {
            bail!(
                "with --local-workers 0 the coordinator needs --listen ENDPOINT, or no worker could ever reach it"
            );
        }
        if options.max_attempts == 0 {
            bail!("max_attempts must be at least 1");
        }
        if !(0.0..=1.0).contains(&options.verify_share) {
            bail!(
                "the share of results to verify is {}: expected a number from 0 to 1",
                options.verify_share
            );
        }
        let mut config = router_config(&options.listen, options.zenoh_config.as_deref())?;
        let listening: Vec<String> =
            serde_json::from_str(&config.get_json("listen/endpoints").unwrap_or_default())
                .unwrap_or_default();
        // A port 0 is chosen here, so that the coordinator can tell workers (and a job
        // script) where it listens.
        let listening = listening
            .iter()
            .map(|e| endpoint::with_free_port(e))
            .collect::<anyhow::Result<Vec<String>>>()?;
        if !listening.is_empty() {
            serve::set(&mut config, "listen/endpoints", &serde_json::to_string(&listening)?)?;
        }
        for endpoint in listening.iter().filter(|e| plain_and_exposed(e)) {
            tracing::warn!(
                "listening on {endpoint}: plain TCP on an address other hosts can reach, so anyone who can reach the port can join as a worker or read the jobs; deploy/coordinator-tls.json5 (with --zenoh-config, and deploy/worker-tls.json5 on the workers) adds TLS and a password"
            );
        }
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("dirloco-cluster")
            .enable_all()
            .build()?;
        let session = runtime
            .block_on(async { zenoh::open(config).await })
            .map_err(|e| anyhow!("opening the Zenoh session (listening on {listening:?}): {e}"))?;
        for endpoint in &listening {
            tracing::info!("listening for workers on {endpoint}");
        }
        let shared = Arc::new(Shared {
            options: options.clone(),
            state: Mutex::new(State::default()),
            wake: Notify::new(),
            local_zid: session.zid().to_string(),
            simulator: simulator.clone(),
            fingerprint: fingerprint.clone(),
        });
        let subscriber = runtime
            .block_on(async {
                session
                    .liveliness()
                    .declare_subscriber(keys::workers(&options.cluster))
                    .history(true)
                    .await
            })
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
                fingerprint,
                // It stops after this coordinator's dispatch has (see shutdown): nothing
                // can be on its way to it.
                linger: Duration::ZERO,
                hold_until_stop: false,
            };
            // The local worker shares this session: the same keys and messages as a remote
            // one, without a port to pick.
            local_done =
                Some(runtime.spawn(serve::serve(session.clone(), serve_options, async move {
                    let _ = rx.await;
                })));
            local_stop = Some(tx);
        }
        Ok(Cluster { runtime, session, shared, local_stop, local_done, listening })
    }

    /// The endpoints workers connect to, each with its bound port (a port 0 given is the
    /// port chosen); empty when nothing listens.
    pub fn listening(&self) -> &[String] {
        &self.listening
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
    pub fn evaluator(
        &self,
        run: &str,
        dispatch_log: Option<&Path>,
        append: bool,
    ) -> anyhow::Result<ClusterEvaluator> {
        keys::check_chunk("run", run).map_err(anyhow::Error::msg)?;
        let log = match dispatch_log {
            None => None,
            Some(path) if append && path.exists() => Some(runs::rows::writer(
                std::fs::OpenOptions::new()
                    .append(true)
                    .open(path)
                    .with_context(|| format!("opening {}", path.display()))?,
            )),
            Some(path) => {
                let mut f = runs::rows::writer(
                    std::fs::File::create(path)
                        .with_context(|| format!("creating {}", path.display()))?,
                );
                // Written through at once: a kill before the first row must not leave an
                // empty file that a resume appends rows to without their header.
                f.write_record(DispatchRow::HEADER.split(','))
                    .and_then(|()| Ok(f.flush()?))
                    .with_context(|| format!("writing {}", path.display()))?;
                Some(f)
            }
        };
        let mut state = self.shared.state.lock().expect("cluster state");
        state.runs.push(RunQueue { name: run.to_string(), queue: VecDeque::new() });
        Ok(ClusterEvaluator {
            shared: self.shared.clone(),
            run: state.runs.len() - 1,
            log,
            log_path: dispatch_log.map(Path::to_path_buf),
            best: f64::NEG_INFINITY,
            cancelled: Default::default(),
            accepted: Default::default(),
        })
    }

    /// The cluster now.
    pub fn status(&self) -> ClusterStatus {
        status_of(&self.shared)
    }

    /// The cluster's status as JSON, callable from another thread for as long as it is
    /// kept (the dashboard's live view).
    pub fn live(&self) -> Live {
        let shared = self.shared.clone();
        Arc::new(move || {
            let mut v = serde_json::to_value(status_of(&shared)).unwrap_or_default();
            let state = shared.state.lock().expect("cluster state");
            let each: Vec<serde_json::Value> = state
                .workers
                .iter()
                .map(|(zid, w)| serde_json::json!({ "zid": zid, "slots": w.slots, "busy": w.busy, "alive": w.alive, "quarantined": state.quarantined.contains(zid) }))
                .collect();
            v["each"] = serde_json::Value::Array(each);
            v
        })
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
        let _ = self.runtime.block_on(async {
            tokio::time::timeout(Duration::from_secs(10), session.close()).await
        });
    }
}

/// A pool of runs over the cluster: each run's jobs go to its workers.
impl Evaluators for Cluster {
    fn evaluator(
        &self,
        run: &str,
        dispatch_log: &Path,
        append: bool,
    ) -> anyhow::Result<Box<dyn Evaluator + Send>> {
        Ok(Box::new(Cluster::evaluator(self, run, Some(dispatch_log), append)?))
    }

    fn publish_generation(&self, run: &str, summary: &GenerationSummary) {
        let mut json = serde_json::to_value(summary).unwrap_or_default();
        json["run"] = serde_json::Value::from(run);
        Cluster::publish_generation(self, run, json.to_string());
    }

    fn status(&self) -> Option<ClusterStatus> {
        Some(Cluster::status(self))
    }

    fn live(&self) -> Option<Live> {
        Some(Cluster::live(self))
    }

    fn listening(&self) -> Vec<String> {
        Cluster::listening(self).to_vec()
    }

    fn shutdown(self: Box<Self>) {
        Cluster::shutdown(*self);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_tcp_beyond_loopback_is_named() {
        for exposed in
            ["tcp/0.0.0.0:7447", "tcp/10.0.0.5:7447", "tcp/[::]:7447", "tcp/lab-head:7447"]
        {
            assert!(plain_and_exposed(exposed), "{exposed}");
        }
        for safe in [
            "tcp/127.0.0.1:7447",
            "tcp/[::1]:7447",
            "tcp/localhost:7447",
            "tls/0.0.0.0:7447",
            "quic/10.0.0.5:7447",
        ] {
            assert!(!plain_and_exposed(safe), "{safe}");
        }
    }

    #[test]
    fn the_checked_share_is_reproducible_and_about_its_size() {
        let picks = |run: &str, share: f64| {
            (0..50u32)
                .flat_map(|g| (0..20).map(move |i| (g, i)))
                .filter(|&(g, i)| dispatch::sampled(run, g, i, share))
                .collect::<Vec<_>>()
        };
        let a = picks("spider9_t20_s1", 0.02);
        assert_eq!(a, picks("spider9_t20_s1", 0.02));
        assert_ne!(a, picks("spider9_t20_s2", 0.02));
        assert!((10..=30).contains(&a.len()), "{} of 1000 at 2%", a.len());
        assert_eq!(picks("x", 1.0).len(), 1000);
        assert!(picks("x", 0.0).is_empty());
    }
}
