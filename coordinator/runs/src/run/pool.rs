//! Several learning runs at once over one pool of evaluators: what `coordinator run` does with
//! `--target -40,-20,0,20,40`, and what a suite, a relearning and each generation of a body
//! evolution build on.
//!
//! Each run learns on its own thread and blocks while its generation is evaluated; the runs'
//! jobs share the cluster round-robin, so the pool stays busy while any run has work.

use crate::evaluator::{Evaluator, LocalEvaluator, Slots};
use crate::rows::{self, DispatchRow};
use crate::run::{GenerationSummary, Progress, RunConfig, RunOutcome};
use anyhow::Context;
use protocol::Body;
use std::path::{Path, PathBuf};
use std::sync::Arc;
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

/// The evaluators the runs of a [`Pool`] share: slots in this process ([`Slots`]), or the
/// cluster crate's Zenoh workers. Started once, they serve batch after batch of runs (a body
/// evolution's generations).
pub trait Evaluators: Sync {
    /// The evaluator of one run: `run` names its jobs; it logs every attempt to `dispatch_log`
    /// (CSV) if given, after what the file holds if `append`.
    fn evaluator(
        &self,
        run: &str,
        dispatch_log: &Path,
        append: bool,
    ) -> anyhow::Result<Box<dyn Evaluator + Send>>;
    /// Tells the world that a run finished a generation (the cluster publishes it on Zenoh).
    fn publish_generation(&self, _run: &str, _summary: &GenerationSummary) {}
    /// What they are doing, for progress displays; None: nothing to show.
    fn status(&self) -> Option<ClusterStatus> {
        None
    }
    /// Their state as JSON, callable from another thread (the dashboard's live view).
    fn live(&self) -> Option<Live> {
        None
    }
    /// The endpoints remote workers connect to, with their bound ports; empty: none.
    fn listening(&self) -> Vec<String> {
        Vec::new()
    }
    /// Ends them (the cluster's local worker and session).
    fn shutdown(self: Box<Self>) {}
}

/// The file of an output folder that says where its coordinator listens for workers: one
/// endpoint a line, with the port bound (a job script reads the port of `--listen
/// tcp/0.0.0.0:0` there).
pub const LISTENING_FILE: &str = "listening";

/// The cluster's status as JSON, for as long as it is kept (the dashboard's live view).
pub type Live = Arc<dyn Fn() -> serde_json::Value + Send + Sync>;

/// What a pool's evaluators (the cluster's workers) are doing, for progress displays: the
/// observer's view, which the cluster keeps as its counters.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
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
    /// Worker slots that took work again after a missed deadline, once the worker answered.
    pub resumed: u64,
    /// Results dropped because their job was already answered.
    pub duplicates: u64,
    /// Replies or tokens refused as malformed, from another protocol version or another build.
    pub rejected: u64,
    /// Remote results re-evaluated here, and those that came out different.
    pub verified: u64,
    pub mismatches: u64,
    /// Unchecked results of a quarantined worker evaluated again here.
    pub redone: u64,
    /// Workers given no more work because a result of theirs was wrong.
    pub quarantined: usize,
}

/// In process, every run's simulations take turns in one pool of slots, however many runs
/// there are; no dispatch log.
impl Evaluators for Slots {
    fn evaluator(
        &self,
        _run: &str,
        _log: &Path,
        _append: bool,
    ) -> anyhow::Result<Box<dyn Evaluator + Send>> {
        Ok(Box::new(LocalEvaluator::sharing(self)))
    }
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

/// Forwards a run's generations to its display and to its evaluators (the cluster
/// publishes them on Zenoh).
struct Publishing<'a> {
    inner: Box<dyn Progress + 'a>,
    evaluators: &'a dyn Evaluators,
    run: &'a str,
}

impl Progress for Publishing<'_> {
    fn generation(&mut self, summary: &GenerationSummary, best_ever: f64) {
        self.evaluators.publish_generation(self.run, summary);
        self.inner.generation(summary, best_ever);
    }
}

/// The evaluators that runs share, behind one interface whichever they are.
pub struct Pool {
    evaluators: Box<dyn Evaluators>,
}

impl Pool {
    /// `threads` simulations at once in this process (0: one per core), no Zenoh.
    pub fn in_process(threads: usize) -> Pool {
        Pool::over(Box::new(Slots::new(LocalEvaluator::resolve(threads))))
    }

    /// Over evaluators started elsewhere (the cluster crate's).
    pub fn over(evaluators: Box<dyn Evaluators>) -> Pool {
        Pool { evaluators }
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
            evaluators.push(self.evaluators.evaluator(
                &run.name,
                &run.out.join("dispatch.csv"),
                run.resume,
            )?);
        }
        let done = AtomicBool::new(false);
        let shared: &dyn Evaluators = self.evaluators.as_ref();
        let outcomes = std::thread::scope(|s| {
            if shared.status().is_some() {
                let done = &done;
                s.spawn(move || {
                    let draw = || {
                        if let Some(status) = shared.status() {
                            observer.cluster(&status);
                        }
                    };
                    while !done.load(Ordering::SeqCst) {
                        draw();
                        std::thread::sleep(Duration::from_millis(500));
                    }
                    draw();
                });
            }
            let handles: Vec<_> = runs
                .iter()
                .zip(evaluators.iter_mut())
                .enumerate()
                .map(|(i, (run, evaluator))| {
                    s.spawn(move || {
                        let inner = observer.run(i);
                        let mut progress = Publishing { inner, evaluators: shared, run: &run.name };
                        let go = if run.resume { crate::run::resume } else { crate::run::run };
                        let outcome = go(
                            &run.config,
                            &run.body,
                            &run.out,
                            evaluator.as_mut(),
                            &mut progress,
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

    /// The evaluators' live status for the dashboard; None in process.
    pub fn live(&self) -> Option<Live> {
        self.evaluators.live()
    }

    /// See [`Evaluators::listening`].
    pub fn listening(&self) -> Vec<String> {
        self.evaluators.listening()
    }

    /// Writes where the pool listens into `out`'s [`LISTENING_FILE`] (creating `out`);
    /// nothing where it does not listen. (The cluster's log says it on stderr.)
    pub fn write_listening(&self, out: &Path) -> anyhow::Result<()> {
        let listening = self.listening();
        if !listening.is_empty() {
            let path = out.join(LISTENING_FILE);
            // Whole or not at all: a script polls for the file and reads it at once.
            let part = out.join(format!("{LISTENING_FILE}.part"));
            std::fs::create_dir_all(out)
                .and_then(|()| std::fs::write(&part, listening.join("\n") + "\n"))
                .and_then(|()| std::fs::rename(&part, &path))
                .with_context(|| format!("writing {}", path.display()))?;
        }
        Ok(())
    }

    pub fn shutdown(self) {
        self.evaluators.shutdown();
    }
}

/// Before a resume: drops the dispatch rows of generations the checkpoint does not hold
/// (they are evaluated again), so each evaluation stays counted once; a last row cut short by
/// the kill goes too.
fn prune_dispatch_log(out: &std::path::Path) -> anyhow::Result<()> {
    let path = out.join("dispatch.csv");
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(()) };
    let done =
        crate::run::Checkpoint::read(&out.join(crate::run::CHECKPOINT))?.map_or(0, |c| c.done);
    // Rows end with a newline: text after the last one is a row the kill cut short.
    let whole = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
    let rows: Vec<DispatchRow> = rows::read(whole.as_bytes(), &path)?;
    let mut kept = rows::writer(Vec::new());
    kept.write_record(DispatchRow::HEADER.split(','))?;
    for row in rows.into_iter().filter(|r| r.generation < done) {
        kept.serialize(row)?;
    }
    let kept = kept.into_inner().map_err(|e| anyhow::anyhow!("{}", e.error()))?;
    protocol::files::write_atomic_bytes(&path, &kept)
        .with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A kill between a dispatch log's creation and its first row leaves it empty (build
    /// 9cf3a354 then appended rows to it without a header): on resume it gets its header.
    #[test]
    fn a_resumed_dispatch_log_has_its_header_even_when_the_kill_left_it_empty() {
        let dir = std::env::temp_dir().join(format!("dirloco-prune-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("dispatch.csv"), "").unwrap();
        prune_dispatch_log(&dir).unwrap();
        let text = std::fs::read_to_string(dir.join("dispatch.csv")).unwrap();
        assert_eq!(text, format!("{}\n", DispatchRow::HEADER));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
