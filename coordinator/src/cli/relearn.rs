//! `coordinator relearn`: bodies learned again from scratch with fresh seeds.

use super::args::DashboardArgs;
use super::bars::{Stop, launch_runs};
use anyhow::Context;
use clap::Args;
use cluster::backend::BackendSpec;
use runs::spec::{RelearnSpec, experiment_name};
use std::process::ExitCode;

/// `coordinator relearn`: see its help.
#[derive(Args)]
pub(super) struct RelearnArgs {
    #[command(flatten)]
    pub(super) spec: RelearnSpec,
    #[command(flatten)]
    pub(super) cluster: BackendSpec,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

pub(super) fn relearn(args: RelearnArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let RelearnArgs { spec, cluster, dashboard } = args;
    let runs = spec.plan()?;
    let out = &spec.out;
    let backend = cluster.backend(&experiment_name(out, "relearn"))?;
    let code = launch_runs(&runs, &backend, out, &dashboard, stop)?;
    let (done, planned) = report::relearn::write(out).context("the relearning's table")?;
    println!("{done} of {planned} runs finished -> {}", out.join("relearn.md").display());
    Ok(code)
}
