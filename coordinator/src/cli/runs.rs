//! `coordinator run` and `coordinator suite`: learning runs, one or a grid, over the pool.

use super::args::DashboardArgs;
use super::bars::{Stop, launch_runs};
use anyhow::Context;
use clap::Args;
use cluster::backend::BackendSpec;
use runs::spec::{RunSpec, SuiteSpec, experiment_name};
use std::process::ExitCode;

/// `coordinator run`: see its help.
#[derive(Args)]
pub(super) struct RunArgs {
    #[command(flatten)]
    pub(super) spec: RunSpec,
    #[command(flatten)]
    pub(super) cluster: BackendSpec,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

pub(super) fn run(args: RunArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let RunArgs { spec, cluster, dashboard } = args;
    let runs = spec.plan()?;
    let backend = cluster.backend(&experiment_name(&spec.out, "experiment"))?;
    let code = launch_runs(&runs, &backend, &spec.out, &dashboard, stop)?;
    // The replay page of each run's best individual, and where to look.
    for r in runs.iter().filter(|r| r.out.join("best/controller.json").is_file()) {
        let v = report::viewer::write(&r.out.join("best"), None)
            .with_context(|| format!("the replay page of {}", r.out.display()))?;
        let d = r.out.display();
        println!(
            "  figures: {d}/fitness.png, {d}/delta.png (Fig. 4), {d}/trajectories.png (Fig. 5)"
        );
        println!("  replay page (open it in a browser): {}", v.file.display());
    }
    Ok(code)
}

/// `coordinator suite`: see its help.
#[derive(Args)]
pub(super) struct SuiteArgs {
    #[command(flatten)]
    pub(super) spec: SuiteSpec,
    #[command(flatten)]
    pub(super) cluster: BackendSpec,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

pub(super) fn suite(args: SuiteArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let SuiteArgs { spec, cluster, dashboard } = args;
    let runs = spec.plan()?;
    let backend = cluster.backend(&experiment_name(&spec.out, "suite"))?;
    launch_runs(&runs, &backend, &spec.out, &dashboard, stop)
}
