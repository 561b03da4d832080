//! Arguments that several commands share beyond their specs (runs::spec): the dashboard.

use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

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
