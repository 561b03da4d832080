//! Several learning runs at once over one pool of evaluators: what `coordinator run` does with
//! `--target -40,-20,0,20,40`, and what a suite, a relearning and each generation of a body
//! evolution build on.
//!
//! Each run learns on its own thread and blocks while its generation is evaluated; the runs'
//! jobs share the cluster round-robin, so the pool stays busy while any run has work.

use crate::cluster::{Cluster, ClusterOptions, ClusterStatus};
use crate::evaluator::{Evaluator, LocalEvaluator};
use crate::run::{GenerationSummary, Progress, RunConfig, RunOutcome};
use anyhow::Context;
use protocol::Body;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// One run to do.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// The run's name: its job ids and its key `dirloco/<cluster>/runs/<name>/generation`.
    pub name: String,
    pub config: RunConfig,
    pub body: Body,
    /// Its folder.
    pub out: PathBuf,
    /// Continue from the folder's checkpoint rather than start afresh.
    pub resume: bool,
}

/// The name of a run: `<robot>_t<target>_s<seed>`, with anything a Zenoh key cannot hold
/// replaced by `_`.
pub fn run_name(robot: &str, target_deg: f64, seed: u64) -> String {
    key_safe(&format!("{robot}_t{target_deg}_s{seed}"))
}

/// `name` with every character a Zenoh key chunk cannot hold replaced by `_`.
pub fn key_safe(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') { c } else { '_' })
        .collect();
    if safe.is_empty() { "_".into() } else { safe }
}

/// Where the evaluations are computed.
#[derive(Clone, Debug)]
pub enum Backend {
    /// Threads in this process, no Zenoh: `threads` simulations at once over all runs.
    InProcess { threads: usize },
    /// The Zenoh cluster: local and remote workers.
    Cluster(ClusterOptions),
}

/// Hooks for showing progress of several runs.
pub trait Observer: Sync {
    /// The progress hook of run `index` (called once, on the run's thread).
    fn run(&self, index: usize) -> Box<dyn Progress + '_>;
    /// The cluster's state, about twice a second while runs are going.
    fn cluster(&self, _status: &ClusterStatus) {}
    /// A run has ended (or stopped) with `outcome`, on its thread: what the command line draws
    /// from its folder (`report::draw_run`) is done here, so the runs below the report know
    /// nothing of figures. An error fails that run.
    fn finished(&self, _run: &PlannedRun, _outcome: &RunOutcome) -> anyhow::Result<()> {
        Ok(())
    }
}

/// No display.
pub struct Quiet;

impl Observer for Quiet {
    fn run(&self, _index: usize) -> Box<dyn Progress + '_> {
        Box::new(())
    }
}

/// Forwards a run's generations to its display and publishes them on Zenoh.
struct Publishing<'a> {
    inner: Box<dyn Progress + 'a>,
    cluster: &'a Cluster,
    run: &'a str,
}

impl Progress for Publishing<'_> {
    fn generation(&mut self, summary: &GenerationSummary, best_ever: f64) {
        let mut json = serde_json::to_value(summary).unwrap_or_default();
        json["run"] = serde_json::Value::from(self.run);
        self.cluster.publish_generation(self.run, json.to_string());
        self.inner.generation(summary, best_ever);
    }
}

/// The evaluators that runs share: the cluster, or slots in this process. Started once, it
/// serves batch after batch of runs (a body evolution's generations) with the same workers.
pub struct Pool {
    cluster: Option<Cluster>,
    slots: Option<crate::evaluator::Slots>,
}

impl Pool {
    pub fn start(backend: &Backend) -> anyhow::Result<Pool> {
        Ok(match backend {
            Backend::InProcess { threads } => Pool {
                cluster: None,
                slots: Some(crate::evaluator::Slots::new(LocalEvaluator::resolve(*threads))),
            },
            Backend::Cluster(options) => Pool {
                cluster: Some(
                    Cluster::start(options.clone()).context("starting the evaluation cluster")?,
                ),
                slots: None,
            },
        })
    }

    /// Runs every planned run to its end (or until `stop`), all at once, on this pool. One
    /// result per run, in order; a run that fails does not stop the others.
    pub fn run_all(
        &self,
        runs: &[PlannedRun],
        observer: &dyn Observer,
        stop: &AtomicBool,
    ) -> anyhow::Result<Vec<anyhow::Result<RunOutcome>>> {
        let mut evaluators: Vec<Box<dyn Evaluator + Send>> = Vec::new();
        for run in runs {
            std::fs::create_dir_all(&run.out)
                .with_context(|| format!("creating {}", run.out.display()))?;
            if run.resume {
                prune_dispatch_log(&run.out)?;
            }
            evaluators.push(match (&self.cluster, &self.slots) {
                (Some(c), _) => Box::new(c.evaluator(
                    &run.name,
                    Some(&run.out.join("dispatch.csv")),
                    run.resume,
                )?),
                // In process, every run's simulations take turns in one pool of slots, however
                // many runs there are.
                (None, Some(slots)) => Box::new(LocalEvaluator::sharing(slots)),
                (None, None) => unreachable!("a pool has a cluster or slots"),
            });
        }
        let done = AtomicBool::new(false);
        let cluster = self.cluster.as_ref();
        let outcomes = std::thread::scope(|s| {
            if let Some(c) = cluster {
                let done = &done;
                s.spawn(move || {
                    while !done.load(Ordering::SeqCst) {
                        observer.cluster(&c.status());
                        std::thread::sleep(Duration::from_millis(500));
                    }
                    observer.cluster(&c.status());
                });
            }
            let handles: Vec<_> = runs
                .iter()
                .zip(evaluators.iter_mut())
                .enumerate()
                .map(|(i, (run, evaluator))| {
                    s.spawn(move || {
                        let inner = observer.run(i);
                        let mut progress: Box<dyn Progress> = match cluster {
                            Some(c) => Box::new(Publishing { inner, cluster: c, run: &run.name }),
                            None => inner,
                        };
                        let go = if run.resume { crate::run::resume } else { crate::run::run };
                        let outcome = go(
                            &run.config,
                            &run.body,
                            &run.out,
                            evaluator.as_mut(),
                            progress.as_mut(),
                            stop,
                        )
                        .with_context(|| format!("run {}", run.name))?;
                        // The run writes data; what is drawn from it (figures) is the observer's.
                        observer.finished(run, &outcome)?;
                        Ok(outcome)
                    })
                })
                .collect();
            let outcomes: Vec<anyhow::Result<RunOutcome>> = handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| Err(anyhow::anyhow!("a run's thread panicked")))
                })
                .collect();
            done.store(true, Ordering::SeqCst);
            outcomes
        });
        Ok(outcomes)
    }

    /// The cluster's live status for the dashboard; None in process.
    pub fn live(&self) -> Option<crate::cluster::Live> {
        self.cluster.as_ref().map(Cluster::live)
    }

    pub fn shutdown(self) {
        if let Some(c) = self.cluster {
            c.shutdown();
        }
    }
}

/// Before a resume: drops the dispatch rows of generations the checkpoint does not hold
/// (they are evaluated again), so each evaluation stays counted once.
fn prune_dispatch_log(out: &std::path::Path) -> anyhow::Result<()> {
    let path = out.join("dispatch.csv");
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(()) };
    let done =
        crate::run::Checkpoint::read(&out.join(crate::run::CHECKPOINT))?.map_or(0, |c| c.done);
    let kept: String = text
        .lines()
        .enumerate()
        .filter(|(i, line)| {
            *i == 0
                || line
                    .split(',')
                    .next()
                    .and_then(|g| g.parse::<u32>().ok())
                    .is_some_and(|g| g < done)
        })
        .map(|(_, line)| format!("{line}\n"))
        .collect();
    protocol::files::write_atomic(&path, &kept)
        .with_context(|| format!("writing {}", path.display()))
}
