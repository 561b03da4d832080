//! Where a command's evaluations run: threads in this process, or the Zenoh cluster of local
//! and remote workers. [`BackendSpec`] is what the command line's flags (and the Python
//! package's keywords) say; [`Backend`] is what they were checked into.

use crate::{ClusterOptions, DEFAULT_VERIFY_SHARE};
use anyhow::{Context, bail};
use runs::run::pool::{self, Pool};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Duration;

/// Where the evaluations run.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct BackendSpec {
    /// Simulations this process runs itself, over the same Zenoh keys as remote workers
    /// (default: one per core; 0: remote workers only).
    #[cfg_attr(feature = "clap", arg(long))]
    pub local_workers: Option<usize>,
    /// Where remote workers connect, e.g. tcp/0.0.0.0:7447 (repeatable). Without it nothing
    /// listens and only the local workers evaluate.
    #[cfg_attr(feature = "clap", arg(long, value_name = "ENDPOINT"))]
    pub listen: Vec<String>,
    /// The cluster: keys live under dirloco/<cluster>/, so clusters on one network never mix.
    #[cfg_attr(feature = "clap", arg(long, default_value = protocol::keys::DEFAULT_CLUSTER))]
    pub cluster: String,
    /// A Zenoh config file (JSON5), e.g. deploy/coordinator-tls.json5; --listen overrides its
    /// endpoints.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE"))]
    pub zenoh_config: Option<PathBuf>,
    /// Seconds after which a job that has not come back goes to another worker.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = DEFAULT_EVAL_TIMEOUT))]
    pub eval_timeout: f64,
    /// Evaluate in this process's threads, without Zenoh (for comparison and debugging).
    #[cfg_attr(feature = "clap", arg(long, conflicts_with_all = ["listen", "zenoh_config"]))]
    pub in_process: bool,
    /// The share of remote workers' results that this process evaluates again and compares
    /// bit for bit, chosen by a hash of run, generation and individual; every result that
    /// would be a run's new best is checked too. A worker with a wrong result gets no more
    /// work, and its other results of the generation are redone here. 0: new bests only.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = DEFAULT_VERIFY_SHARE, value_name = "SHARE"))]
    pub verify_share: f64,
    /// Give work to workers of another build (their fingerprint: worker and rapier versions,
    /// profile version, architecture, source digest), which are refused by default because
    /// their results may differ. The checks above still apply.
    #[cfg_attr(feature = "clap", arg(long))]
    pub allow_mixed_builds: bool,
}

/// Seconds before a job that has not come back is sent again.
pub const DEFAULT_EVAL_TIMEOUT: f64 = 120.0;

impl Default for BackendSpec {
    fn default() -> BackendSpec {
        BackendSpec {
            local_workers: None,
            listen: Vec::new(),
            cluster: protocol::keys::DEFAULT_CLUSTER.into(),
            zenoh_config: None,
            eval_timeout: DEFAULT_EVAL_TIMEOUT,
            in_process: false,
            verify_share: DEFAULT_VERIFY_SHARE,
            allow_mixed_builds: false,
        }
    }
}

/// Where the evaluations are computed.
#[derive(Clone, Debug)]
pub enum Backend {
    /// Threads in this process, no Zenoh: `threads` simulations at once over all runs.
    InProcess { threads: usize },
    /// The Zenoh cluster: local and remote workers.
    Cluster(ClusterOptions),
}

impl Backend {
    /// Starts the evaluators (the cluster's session and local workers) that the runs share.
    pub fn start(&self) -> anyhow::Result<Pool> {
        Ok(match self {
            Backend::InProcess { threads } => Pool::in_process(*threads),
            Backend::Cluster(options) => Pool::over(Box::new(
                crate::Cluster::start(options.clone())
                    .context("starting the evaluation cluster")?,
            )),
        })
    }

    /// How the command line says where it evaluates.
    pub fn describe(&self) -> String {
        match self {
            Backend::InProcess { threads } => format!("{threads} threads in this process"),
            Backend::Cluster(o) => format!(
                "{} local worker slots{}, cluster {:?}",
                o.local_workers,
                if o.listen.is_empty() {
                    String::new()
                } else {
                    format!(", remote workers on {}", o.listen.join(" "))
                },
                o.cluster
            ),
        }
    }
}

impl BackendSpec {
    /// The backend for the command whose evaluations go under `experiment`; refused: no
    /// worker that could evaluate, a timeout or share out of range, a bad cluster name.
    pub fn backend(&self, experiment: &str) -> anyhow::Result<Backend> {
        if self.in_process && (!self.listen.is_empty() || self.zenoh_config.is_some()) {
            bail!(
                "--in-process evaluates without Zenoh: it takes neither --listen nor --zenoh-config"
            );
        }
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let local_workers = self.local_workers.unwrap_or(cores);
        if self.in_process {
            if local_workers == 0 {
                bail!("--in-process needs at least one local worker");
            }
            return Ok(Backend::InProcess { threads: local_workers });
        }
        if !(self.eval_timeout.is_finite() && self.eval_timeout > 0.0) {
            bail!("--eval-timeout {}: expected a positive number of seconds", self.eval_timeout);
        }
        protocol::keys::check_chunk("cluster", &self.cluster).map_err(anyhow::Error::msg)?;
        if local_workers == 0 && self.listen.is_empty() && self.zenoh_config.is_none() {
            bail!(
                "--local-workers 0 needs --listen ENDPOINT (or a --zenoh-config that listens): no worker could reach this coordinator"
            );
        }
        if !(0.0..=1.0).contains(&self.verify_share) {
            bail!(
                "--verify-share {}: expected a share from 0 to 1 (0.02 checks one result in 50)",
                self.verify_share
            );
        }
        Ok(Backend::Cluster(ClusterOptions {
            cluster: self.cluster.clone(),
            experiment: pool::key_safe(experiment),
            listen: self.listen.clone(),
            zenoh_config: self.zenoh_config.clone(),
            local_workers,
            job_timeout: Duration::from_secs_f64(self.eval_timeout),
            verify_share: self.verify_share,
            allow_mixed_builds: self.allow_mixed_builds,
            ..ClusterOptions::default()
        }))
    }
}
