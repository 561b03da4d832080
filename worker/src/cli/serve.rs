//! `worker serve`: the simulator served over Zenoh until SIGTERM or Ctrl-C.

use anyhow::bail;
use clap::Args;
use std::path::PathBuf;

// `worker serve`: see its help.
#[derive(Args)]
pub(super) struct ServeArgs {
    /// The coordinator's endpoint, e.g. tcp/10.0.0.5:7447 (repeatable; overrides the
    /// endpoints of --zenoh-config).
    #[arg(long, value_name = "ENDPOINT")]
    pub(super) connect: Vec<String>,
    /// Simulations at once; default one per core.
    #[arg(long)]
    pub(super) slots: Option<usize>,
    /// The cluster to serve: keys live under dirloco/<cluster>/.
    #[arg(long, default_value = protocol::keys::DEFAULT_CLUSTER)]
    pub(super) cluster: String,
    /// A Zenoh config file (JSON5), e.g. deploy/worker-tls.json5 for TLS and a password.
    #[arg(long, value_name = "FILE")]
    pub(super) zenoh_config: Option<PathBuf>,
    /// The name this worker gives in logs and results; default host-pid.
    #[arg(long)]
    pub(super) name: Option<String>,
    /// Answer every job at once with an empty result of the right size, without
    /// simulating: for measuring the dispatch path (`coordinator bench --noop`).
    #[arg(long)]
    pub(super) noop: bool,
    /// For tests only: answer no job before SIGTERM, so a test can stop a worker that
    /// certainly has jobs in progress.
    #[arg(long, hide = true)]
    pub(super) hold_until_stop: bool,
    /// For tests only: alter every N-th result by one ulp, to test that a coordinator
    /// catches a worker whose results are wrong.
    #[arg(long, hide = true, value_name = "N")]
    pub(super) lie_every: Option<u64>,
}

pub(super) fn serve(args: ServeArgs) -> anyhow::Result<()> {
    let ServeArgs { connect, slots, cluster, zenoh_config, name, noop, hold_until_stop, lie_every } =
        args;
    protocol::keys::check_chunk("cluster", &cluster).map_err(anyhow::Error::msg)?;
    let slots =
        slots.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if slots == 0 {
        bail!("--slots must be at least 1");
    }
    let config = serve::client_config(&connect, zenoh_config.as_deref())?;
    let (simulator, fingerprint) = sim::simulation(noop);
    let options = serve::ServeOptions {
        cluster,
        slots,
        name: name.unwrap_or_else(serve::default_name),
        simulator: match (noop, lie_every) {
            (false, Some(0)) => bail!("--lie-every must be at least 1"),
            (false, Some(n)) => serve::lying(simulator, n),
            (true, _) | (false, None) => simulator,
        },
        fingerprint,
        linger: serve::LINGER,
        hold_until_stop,
    };
    // Zenoh needs the multi-thread runtime; two threads drive the network side, the
    // simulations run on blocking threads.
    let runtime =
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
    let endpoints = config.get_json("connect/endpoints").unwrap_or_default();
    runtime.block_on(async move {
        // open() returns once connected: it retries while the coordinator is down.
        tracing::info!("connecting to {endpoints} (retrying until the coordinator is up)");
        let session = zenoh::open(config)
            .await
            .map_err(|e| anyhow::anyhow!("opening the Zenoh session: {e}"))?;
        serve::serve(session.clone(), options, stop_signal()).await?;
        let _ = session.close().await;
        anyhow::Ok(())
    })?;
    Ok(())
}

/// Resolves on SIGTERM (systemd, kill) or Ctrl-C.
async fn stop_signal() {
    use tokio::signal::unix::{SignalKind, signal};
    match signal(SignalKind::terminate()) {
        Ok(mut term) => {
            tokio::select! {
                _ = term.recv() => {}
                _ = tokio::signal::ctrl_c() => {}
            }
        }
        Err(_) => {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}
