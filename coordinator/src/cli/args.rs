//! Arguments that several commands share: shortening an experiment, where the evaluations
//! run, and the sim profile.

use anyhow::{Context, bail};
use clap::Args;
use cluster::ClusterOptions;
use runs::config::ExperimentConfig;
use runs::run::pool::{self, Pool};
use std::path::PathBuf;
use std::time::Duration;

/// Overrides that shorten an experiment.
#[derive(Args)]
pub(super) struct Shorter {
    /// Generations per run (default: the config's, 300 as in the paper).
    #[arg(long)]
    generations: Option<u32>,
    /// Population size (default: the config's, 20 as in the paper).
    #[arg(long)]
    population: Option<usize>,
    /// Seconds per evaluation after settling (default: the sim profile's, 60).
    #[arg(long)]
    duration: Option<f64>,
}

impl Shorter {
    /// Only the evaluations' duration (a body's infancy sets its own generations and population).
    pub(super) fn duration_only(duration: Option<f64>) -> Shorter {
        Shorter { generations: None, population: None, duration }
    }

    pub(super) fn apply(
        &self,
        experiment: &mut ExperimentConfig,
        profile: &mut protocol::SimProfile,
    ) {
        if let Some(g) = self.generations {
            experiment.evolution.generations = g;
        }
        if let Some(n) = self.population {
            experiment.evolution.population = n;
        }
        if let Some(d) = self.duration {
            profile.timing.duration_seconds = d;
        }
    }
}

/// The learner's and the simulation's settings.
#[derive(Args)]
pub(super) struct LearnerArgs {
    /// The learner (default: the config's `learner`, hyperneat). Every learner gets the
    /// same budget, population × generations evaluations, in batches of the population.
    #[arg(long, value_enum)]
    pub(super) learner: Option<runs::config::LearnerName>,
    /// The fitness the learner optimises (default: the config's `fitness`, directed, the
    /// paper's Eq. 1-5; projection is the distance along the target only).
    #[arg(long, value_enum)]
    pub(super) fitness: Option<learn::fitness::FitnessName>,
    /// An experiment config TOML file (see experiments/default.toml).
    #[arg(long, value_name = "FILE.toml")]
    pub(super) config: Option<PathBuf>,
    /// A sim profile TOML file (`worker profile` prints the default).
    #[arg(long, value_name = "FILE.toml")]
    profile: Option<PathBuf>,
    /// Change one setting, after --config, --learner and --profile: `experiment.SECTION.KEY=VALUE`
    /// (e.g. experiment.mutation.weight_sigma=0.2) or `profile.SECTION.KEY=VALUE` (e.g.
    /// profile.servo.p_gain=2). Repeatable; stored in config.toml like every setting.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

impl LearnerArgs {
    /// The experiment config and sim profile: the defaults, then --config, --profile, the
    /// shortening flags, --learner and each --set in order. A --set key that starts neither
    /// with `experiment.` nor `profile.` goes to `other` (a command's own sections), which
    /// refuses it or applies it.
    pub(super) fn resolve(
        &self,
        shorter: &Shorter,
        other: &mut dyn FnMut(&str, &str) -> anyhow::Result<()>,
    ) -> anyhow::Result<(ExperimentConfig, protocol::SimProfile)> {
        let mut experiment = match &self.config {
            None => ExperimentConfig::default(),
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading {}", p.display()))?;
                toml::from_str(&text)
                    .with_context(|| format!("{}: not a valid experiment config", p.display()))?
            }
        };
        let mut sim = sim_profile(self.profile.as_deref())?;
        shorter.apply(&mut experiment, &mut sim);
        if let Some(l) = self.learner {
            experiment.learner = l;
        }
        if let Some(f) = self.fitness {
            experiment.fitness = f;
        }
        for assignment in &self.set {
            match assignment.split_once('.') {
                Some(("experiment", rest)) => {
                    experiment =
                        protocol::settings::set(&experiment, rest).map_err(anyhow::Error::msg)?
                }
                Some(("profile", rest)) => {
                    sim = protocol::settings::set(&sim, rest).map_err(anyhow::Error::msg)?
                }
                _ => other(assignment, assignment.split_once('.').map_or("", |(_, rest)| rest))?,
            }
        }
        experiment.validate().map_err(anyhow::Error::msg).context("the experiment config")?;
        sim.validate()?;
        Ok((experiment, sim))
    }
}

/// The dashboard served while the work runs.
#[derive(Args)]
pub(super) struct DashboardArgs {
    /// Serve the live dashboard (a web page of the runs, their curves and the cluster) on
    /// ADDR while this runs, e.g. 127.0.0.1:8080 (127.0.0.1:0 picks a free port; the URL is
    /// printed). Beyond loopback it needs a token: DIRLOCO_DASHBOARD_TOKEN or
    /// --dashboard-token-file; or keep it on 127.0.0.1 and use `ssh -L`.
    #[arg(long, value_name = "ADDR")]
    pub(super) dashboard: Option<std::net::SocketAddr>,
    /// A file holding the dashboard's token (not the command line, where `ps` shows it).
    #[arg(long, value_name = "FILE", requires = "dashboard")]
    pub(super) dashboard_token_file: Option<PathBuf>,
}

impl DashboardArgs {
    /// Starts the dashboard on `out` if asked, with the pool's live cluster.
    pub(super) fn start(
        &self,
        out: &std::path::Path,
        pool: &runs::run::pool::Pool,
    ) -> anyhow::Result<Option<dashboard::Dashboard>> {
        let Some(bind) = self.dashboard else { return Ok(None) };
        let options = dashboard::DashboardOptions::new(bind, self.dashboard_token_file.as_deref())?;
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let dashboard = dashboard::Dashboard::start(out, options, pool.live())?;
        eprintln!("coordinator: dashboard on {}", dashboard.url());
        Ok(Some(dashboard))
    }
}

/// Where the evaluations run.
#[derive(Args)]
pub(super) struct ClusterArgs {
    /// Simulations this process runs itself, over the same Zenoh keys as remote workers
    /// (default: one per core; 0: remote workers only).
    #[arg(long)]
    local_workers: Option<usize>,
    /// Where remote workers connect, e.g. tcp/0.0.0.0:7447 (repeatable). Without it nothing
    /// listens and only the local workers evaluate.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// The cluster: keys live under dirloco/<cluster>/, so clusters on one network never mix.
    #[arg(long, default_value = protocol::keys::DEFAULT_CLUSTER)]
    cluster: String,
    /// A Zenoh config file (JSON5), e.g. deploy/coordinator-tls.json5; --listen overrides its
    /// endpoints.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// Seconds after which a job that has not come back goes to another worker.
    #[arg(long, default_value_t = 120.0)]
    eval_timeout: f64,
    /// Evaluate in this process's threads, without Zenoh (for comparison and debugging).
    #[arg(long, conflicts_with_all = ["listen", "zenoh_config"])]
    in_process: bool,
    /// The share of remote workers' results that this process evaluates again and compares
    /// bit for bit, chosen by a hash of run, generation and individual; every result that
    /// would be a run's new best is checked too. A worker with a wrong result gets no more
    /// work, and its other results of the generation are redone here. 0: new bests only.
    #[arg(long, default_value_t = cluster::DEFAULT_VERIFY_SHARE, value_name = "SHARE")]
    verify_share: f64,
    /// Give work to workers of another build (their fingerprint: worker and rapier versions,
    /// profile version, architecture, source digest), which are refused by default because
    /// their results may differ. The checks above still apply.
    #[arg(long)]
    allow_mixed_builds: bool,
}

/// Where the evaluations are computed.
#[derive(Clone, Debug)]
pub(super) enum Backend {
    /// Threads in this process, no Zenoh: `threads` simulations at once over all runs.
    InProcess { threads: usize },
    /// The Zenoh cluster: local and remote workers.
    Cluster(ClusterOptions),
}

impl Backend {
    /// Starts the evaluators (the cluster's session and local workers) that the runs share.
    pub(super) fn start(&self) -> anyhow::Result<Pool> {
        Ok(match self {
            Backend::InProcess { threads } => Pool::in_process(*threads),
            Backend::Cluster(options) => Pool::over(Box::new(
                cluster::Cluster::start(options.clone())
                    .context("starting the evaluation cluster")?,
            )),
        })
    }
}

impl ClusterArgs {
    pub(super) fn backend(&self, experiment: &str) -> anyhow::Result<Backend> {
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

/// The sim profile of `--profile FILE`, or the default.
pub(super) fn sim_profile(file: Option<&std::path::Path>) -> anyhow::Result<protocol::SimProfile> {
    file.map_or_else(
        || Ok(protocol::SimProfile::default()),
        |f| Ok(protocol::files::load_profile(f)?),
    )
}
