//! deploy/slurm/ on a real SLURM (22.05, Debian's packages): one slurmctld and two nodes,
//! each a slurmd in a network namespace of its own, joined by a bridge
//! (tests/slurm-cluster.sh). The jobs are submitted with sbatch as a lab submits them, and
//! their folders compared with in-process runs: refusals, a run over both nodes, one over
//! TLS with no worker on the coordinator's node, an evolution stopped and requeued twice, and
//! a job of workers joining a running one and cancelled mid-run.
//!
//! Ignored by default (it needs root, network namespaces and the SLURM packages); `.ci/run`
//! installs slurmctld, slurmd, slurm-client and munge and runs it, and there it fails rather
//! than skips where it cannot run.
//!
//! What differs from a production cluster, and why: SLURM holds a requeued job for
//! `cred_expire` seconds (120 by default) before it may start again; the test cluster sets
//! 10. The time limit's `--signal=B:TERM@N` comes from slurmctld's periodic check, up to a
//! minute early (measured: @30 of a 1-minute job came 2 s in, @10 at 32 s), so the test
//! sends the same signal to the same process itself, `scancel --batch --signal=TERM`, when
//! the evolution is half-way.

use harness::evolutions::{assert_same_evolution, read};
use harness::slurm::SlurmCluster;
use harness::tls;
use harness::*;
use std::path::Path;
use std::time::Duration;

const JOB: Duration = Duration::from_secs(600);
/// The runs' length: long enough on one worker for a second job to join it.
const GENERATIONS: u32 = 10;

fn script(name: &str) -> std::path::PathBuf {
    workspace().join("deploy/slurm").join(name)
}

/// The tests' evolution (tests/src/evolutions.rs), two generations longer, so that it can be
/// stopped twice half-way.
fn evolution_args(out: &Path) -> Vec<String> {
    harness::evolutions::evolution_args(out, 6)
}

/// Lines of the evolution's generations.csv: 1 + the generations it finished.
fn generations(out: &Path) -> usize {
    lines(&out.join("generations.csv"))
}

#[test]
#[ignore = "needs root, network namespaces and SLURM (slurmctld, slurmd, slurm-client, munge); .ci/run runs it with -- --ignored"]
fn dirloco_on_a_slurm_cluster_of_two_nodes() {
    let dir = scratch("slurm");
    let slurm = SlurmCluster::up(&dir.join("slurm"), 2);
    let coordinator = bin("coordinator").display().to_string();
    let worker = bin("worker").display().to_string();
    let dirloco = script("dirloco.sbatch");
    let workers = script("workers.sbatch");
    // The undisturbed runs to compare with, computed in this process's threads meanwhile.
    let mut reference_evolution = {
        let mut args = evolution_args(&dir.join("reference-evolution"));
        args.extend(["--in-process".into(), "--local-workers".into(), "1".into()]);
        Proc::start(
            "reference evolution",
            &bin("coordinator"),
            &args,
            &dir.join("reference-evolution.log"),
        )
    };
    let reference = {
        let out = dir.join("reference");
        let mut args = experiment_args(GENERATIONS, &out);
        args.extend(["--in-process".into(), "--local-workers".into(), "1".into()]);
        (
            Proc::start("reference run", &bin("coordinator"), &args, &dir.join("reference.log")),
            out.join(RUN),
        )
    };
    let (mut reference_run, reference) = reference;

    // Each script's help works anywhere, a job or not.
    for s in [&dirloco, &workers] {
        let help = std::process::Command::new(s).arg("--help").output().unwrap();
        let text = String::from_utf8_lossy(&help.stdout);
        assert!(
            help.status.success() && text.contains("Options") && text.contains("sbatch"),
            "{s:?} --help: {text}"
        );
    }

    // Refused at the start of the job, before any worker: no command, no --out, another
    // command, addresses that are none, the wildcard the coordinator listens on, a folder
    // with no coordinator. One node each, side by side.
    let refusals = [
        (&dirloco, vec![], "no coordinator command given"),
        (&dirloco, vec![coordinator.clone(), "run".into(), "spider9".into()], "needs --out FOLDER"),
        (
            &dirloco,
            vec![coordinator.clone(), "bench".into()],
            "bench is not a command this script runs",
        ),
        (&workers, vec!["tcp/n1".into()], "tcp/n1 is not an endpoint to connect to"),
        (
            &workers,
            vec!["--worker".into(), worker.clone(), "tcp/0.0.0.0:7447".into()],
            "not an address to reach it at",
        ),
        (&workers, vec![dir.display().to_string()], "has no connect file"),
    ];
    let jobs: Vec<u32> =
        refusals.iter().map(|(s, args, _)| slurm.sbatch(&dir, &["--nodes=1"], s, args)).collect();
    for (job, (_, args, message)) in jobs.into_iter().zip(&refusals) {
        let end = slurm.wait_finished(&dir, job, JOB);
        assert_eq!((end.state.as_str(), end.exit_code), ("FAILED", 2), "{args:?}: {end:?}");
        assert!(end.output.contains(message), "{args:?}: expected {message:?} in\n{}", end.output);
        assert!(!end.output.contains("serving"), "a worker started: {}", end.output);
    }

    // A run over both nodes equals the in-process run, each node's worker serving jobs.
    let out = dir.join("run");
    let mut args = vec![coordinator.clone()];
    args.extend(experiment_args(GENERATIONS, &out));
    let job = slurm.sbatch(&dir, &["--nodes=2"], &dirloco, &args);
    let end = slurm.wait_finished(&dir, job, JOB);
    assert_eq!((end.state.as_str(), end.exit_code), ("COMPLETED", 0), "{end:?}\n{}", slurm.logs());
    reference_run.wait_success(JOB);
    assert_same_run(&out.join(RUN), &reference);
    let rows = assert_counted_once(&out.join(RUN), GENERATIONS, 20);
    for node in ["n1/", "n2/"] {
        assert!(
            rows.iter().any(|r| r.worker.starts_with(node) && r.outcome == "accepted"),
            "no evaluation by {node}: {:?}",
            rows.iter().map(|r| &r.worker).collect::<std::collections::BTreeSet<_>>()
        );
    }
    let listening = read(&out.join("listening"));
    let port = listening.trim().strip_prefix("tcp/0.0.0.0:").expect("the bound endpoint");
    assert!(port.parse::<u16>().is_ok_and(|p| p > 0), "{listening}");
    assert_eq!(read(&out.join("connect")).trim(), format!("tcp/10.202.0.11:{port}"));

    // Over TLS with a password (deploy/'s configs as shipped, the certificate for the first
    // node's address), and the coordinator's node left to the coordinator: the same run,
    // every evaluation by the other node's worker.
    let secrets = dir.join("tls");
    std::fs::create_dir_all(&secrets).unwrap();
    tls::credentials(&secrets, &["n1", "10.202.0.11"]);
    let coordinator_tls = tls::config(&secrets, "coordinator-tls.json5", "coordinator", &[]);
    let worker_tls =
        tls::config(&secrets, "worker-tls.json5", "worker", &[("CHANGE-ME", "right-password")]);
    let out = dir.join("tls-run");
    let mut args = vec![
        "--tls".into(),
        worker_tls.display().to_string(),
        "--no-worker-here".into(),
        coordinator.clone(),
    ];
    args.extend(experiment_args(GENERATIONS, &out));
    args.extend(["--zenoh-config".into(), coordinator_tls.display().to_string()]);
    let job = slurm.sbatch(&dir, &["--nodes=2"], &dirloco, &args);
    let end = slurm.wait_finished(&dir, job, JOB);
    assert_eq!((end.state.as_str(), end.exit_code), ("COMPLETED", 0), "{end:?}\n{}", slurm.logs());
    assert_same_run(&out.join(RUN), &reference);
    let rows = assert_counted_once(&out.join(RUN), GENERATIONS, 20);
    assert!(
        rows.iter().filter(|r| r.outcome == "accepted").all(|r| r.worker.starts_with("n2/")),
        "a worker on n1"
    );
    assert!(read(&out.join("connect")).starts_with("tls/10.202.0.11:"));

    // An evolution stopped twice and requeued, once as at its time limit (SIGTERM to the
    // batch shell, which requeues the job itself) and once from outside (scontrol requeue:
    // SIGTERM to every process, SIGKILL after KillWait), finishes as an undisturbed one.
    let out = dir.join("evolution");
    let mut args = vec![coordinator.clone()];
    args.extend(evolution_args(&out));
    let job =
        slurm.sbatch(&dir, &["--nodes=2", "--time=30", "--signal=B:TERM@120"], &dirloco, &args);
    slurm.wait_running(job, JOB);
    wait_for("the evolution's first generation", JOB, || generations(&out) >= 2);
    slurm.run("scancel", &["--batch", "--signal=TERM", &job.to_string()]);
    wait_for("the job to requeue itself", JOB, || {
        slurm.field(job, "Restarts").as_deref() == Some("1")
    });
    let stopped_at = generations(&out);
    slurm.wait_running(job, JOB);
    wait_for("a generation after the requeue", JOB, || generations(&out) > stopped_at);
    assert!(generations(&out) < 8, "the evolution finished before the second stop");
    slurm.run("scontrol", &["requeue", &job.to_string()]);
    let end = slurm.wait_finished(&dir, job, JOB);
    assert_eq!(
        (end.state.as_str(), end.exit_code, end.restarts),
        ("COMPLETED", 0, 2),
        "{end:?}\n{}",
        slurm.logs()
    );
    // The script requeued the job after the first stop only: the second was SLURM's own.
    assert_eq!(end.output.matches("requeueing job").count(), 1, "{}", end.output);
    assert_eq!(end.output.matches("(restart 2)").count(), 1, "{}", end.output);
    reference_evolution.wait_success(JOB);
    let infancies = std::fs::read_dir(dir.join("reference-evolution/infancy")).unwrap().count();
    assert_same_evolution(&out, &dir.join("reference-evolution"), infancies);

    // A job of workers joins a running one-node job from its folder, is cancelled while it
    // computes, and the run loses nothing.
    let out = dir.join("joined");
    let mut args = vec![coordinator.clone()];
    args.extend(experiment_args(GENERATIONS, &out));
    let job = slurm.sbatch(&dir, &["--nodes=1", "--nodelist=n1"], &dirloco, &args);
    wait_for("the coordinator's connect file", JOB, || out.join("connect").is_file());
    let extra = slurm.sbatch(
        &dir,
        &["--nodes=1"],
        &workers,
        &["--worker".into(), worker.clone(), out.display().to_string()],
    );
    let dispatch = out.join(RUN).join("dispatch.csv");
    wait_for("the joined worker's first result", JOB, || {
        assert!(
            slurm.field(job, "JobState").as_deref() == Some("RUNNING"),
            "the run ended before the worker job joined it"
        );
        std::fs::read_to_string(&dispatch).is_ok_and(|t| t.lines().any(|l| l.contains(",n2/")))
    });
    slurm.run("scancel", &[&extra.to_string()]);
    let cancelled = slurm.wait_finished(&dir, extra, JOB);
    assert_eq!(cancelled.state, "CANCELLED", "{cancelled:?}");
    let end = slurm.wait_finished(&dir, job, JOB);
    assert_eq!((end.state.as_str(), end.exit_code), ("COMPLETED", 0), "{end:?}");
    assert_same_run(&out.join(RUN), &reference);
    let rows = assert_counted_once(&out.join(RUN), GENERATIONS, 20);
    let last_by_n2 =
        rows.iter().filter(|r| r.worker.starts_with("n2/")).map(|r| r.generation).max().unwrap();
    assert!(
        last_by_n2 + 1 < GENERATIONS,
        "the worker job was cancelled only in the run's last generation"
    );
}
