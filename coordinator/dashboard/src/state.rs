//! What the server's parts share: the state every request sees, the replays kept, and the
//! limits on streams and replays.

use runs::run::pool::Live;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;
use tokio::sync::{Semaphore, watch};

/// Event streams (open pages) at once.
pub const MAX_STREAMS: usize = 32;
/// Replays kept in memory, and replay requests that may wait for the one being made (a
/// replay simulates the run's best controller: about a CPU second).
pub(crate) const REPLAYS_KEPT: usize = 8;
pub(crate) const REPLAYS_WAITING: usize = 4;

#[derive(Clone)]
pub(crate) struct Shared {
    pub(crate) root: Arc<PathBuf>,
    pub(crate) token: Option<Arc<str>>,
    /// The token's cookie, named by port: two dashboards on one host keep their own.
    pub(crate) cookie: Arc<str>,
    /// On a loopback bind, the host names a request may name (else any).
    pub(crate) hosts: Option<Arc<Vec<String>>>,
    pub(crate) live: Option<Live>,
    /// CPU time of the dashboard's work (ns): its thread's, and the reads it hands to the
    /// blocking pool, so that its cost beside a run can be told.
    pub(crate) cpu: Arc<AtomicU64>,
    /// What the one watcher of the folder last saw; every event stream subscribes to it.
    pub(crate) signal: Arc<watch::Sender<Signal>>,
    pub(crate) streams: Arc<Semaphore>,
    pub(crate) replays: Arc<Replays>,
}

/// The folder's version and the live cluster's latest state, as the watcher last saw them.
#[derive(Clone, Default)]
pub(crate) struct Signal {
    pub(crate) version: u64,
    pub(crate) live: Option<Arc<str>>,
    /// Counts the live states sent, so a stream sends each once.
    pub(crate) live_seq: u64,
}

pub(crate) fn add_cpu(cpu: &AtomicU64, seconds: f64) {
    cpu.fetch_add((seconds.max(0.0) * 1e9) as u64, Ordering::Relaxed);
}

/// Replays made on demand, kept in memory (nothing is written), one made at a time.
pub(crate) struct Replays {
    pub(crate) kept: Mutex<VecDeque<(PathBuf, Stamp, Arc<str>)>>,
    pub(crate) making: Semaphore,
    pub(crate) waiting: AtomicUsize,
}

impl Default for Replays {
    fn default() -> Replays {
        Replays { kept: Mutex::default(), making: Semaphore::new(1), waiting: AtomicUsize::new(0) }
    }
}

/// The sizes and times of the files a replay is made from: a new best makes a new replay.
pub(crate) type Stamp = Vec<(u64, SystemTime)>;

pub(crate) fn stamp(folder: &Path) -> Stamp {
    ["best/controller.json", "best/trajectory.csv", runs::run::CHECKPOINT]
        .iter()
        .map(|f| {
            std::fs::metadata(folder.join(f)).map_or((0, SystemTime::UNIX_EPOCH), |m| {
                (m.len(), m.modified().unwrap_or(SystemTime::UNIX_EPOCH))
            })
        })
        .collect()
}

impl Replays {
    pub(crate) fn get(&self, folder: &Path, stamp: &Stamp) -> Option<Arc<str>> {
        let kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        kept.iter().find(|(f, s, _)| f == folder && s == stamp).map(|(_, _, html)| html.clone())
    }

    pub(crate) fn keep(&self, folder: PathBuf, stamp: Stamp, html: Arc<str>) {
        let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        kept.retain(|(f, _, _)| *f != folder);
        kept.push_back((folder, stamp, html));
        while kept.len() > REPLAYS_KEPT {
            kept.pop_front();
        }
    }
}
