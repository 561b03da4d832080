//! A real SLURM cluster for the tests (tests/slurm-cluster.sh: munged, slurmctld, a slurmd
//! per node, each node a network namespace on a bridge), and its jobs as the tests see them:
//! submitted with sbatch, read back with scontrol.

use crate::{wait_for, workspace};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// The cluster, stopped (daemons, job processes, namespaces, bridge) when dropped.
pub struct SlurmCluster {
    dir: PathBuf,
    conf: PathBuf,
}

/// A finished job: its state (COMPLETED, FAILED, ...), its exit code, how often SLURM
/// requeued it, and what it wrote.
#[derive(Debug)]
pub struct Finished {
    pub state: String,
    pub exit_code: i32,
    pub restarts: u32,
    pub output: String,
}

fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

impl SlurmCluster {
    /// Starts a cluster of `nodes` nodes n1, n2, … of one CPU each, its files in `dir`.
    pub fn up(dir: &Path, nodes: usize) -> SlurmCluster {
        let script = workspace().join("tests/slurm-cluster.sh");
        let output = Command::new(&script)
            .args(["up", &dir.display().to_string(), &nodes.to_string()])
            .output()
            .expect("running tests/slurm-cluster.sh");
        let cluster = SlurmCluster { dir: dir.to_path_buf(), conf: dir.join("slurm.conf") };
        assert!(output.status.success(), "tests/slurm-cluster.sh up failed:\n{}", text(&output));
        cluster
    }

    /// A SLURM command (sbatch, scontrol, scancel) against this cluster, in `cwd`.
    pub fn command(&self, program: &str, cwd: &Path) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf).current_dir(cwd);
        c
    }

    /// Submits `script args` with the `sbatch` options given; the job's ID. Its output goes
    /// to `dir/job-<ID>.out`.
    pub fn sbatch(&self, dir: &Path, options: &[&str], script: &Path, args: &[String]) -> u32 {
        let output = self
            .command("sbatch", dir)
            .arg("--parsable")
            .arg(format!("--output={}/job-%j.out", dir.display()))
            .args(options)
            .arg(script)
            .args(args)
            .output()
            .expect("running sbatch");
        assert!(output.status.success(), "sbatch {script:?} failed: {}", text(&output));
        let id = String::from_utf8_lossy(&output.stdout);
        id.trim()
            .split(';')
            .next()
            .unwrap()
            .parse()
            .unwrap_or_else(|_| panic!("sbatch printed {id}"))
    }

    /// A field of the job's record (`scontrol show job -o`), e.g. JobState.
    pub fn field(&self, job: u32, name: &str) -> Option<String> {
        let output = self
            .command("scontrol", &self.dir)
            .args(["show", "job", "-o", &job.to_string()])
            .output()
            .ok()?;
        let line = String::from_utf8_lossy(&output.stdout).into_owned();
        let key = format!("{name}=");
        line.split_whitespace().find_map(|f| f.strip_prefix(&key)).map(str::to_string)
    }

    /// Runs `scontrol args` or `scancel args` and asserts it succeeded.
    pub fn run(&self, program: &str, args: &[&str]) {
        let output =
            self.command(program, &self.dir).args(args).output().expect("running a SLURM command");
        assert!(output.status.success(), "{program} {args:?} failed: {}", text(&output));
    }

    /// Waits (at most `timeout`) until the job is RUNNING.
    pub fn wait_running(&self, job: u32, timeout: Duration) {
        wait_for(&format!("job {job} to run"), timeout, || {
            self.field(job, "JobState").as_deref() == Some("RUNNING")
        });
    }

    /// Waits (at most `timeout`) until the job has ended for good; what it ended as.
    pub fn wait_finished(&self, dir: &Path, job: u32, timeout: Duration) -> Finished {
        let start = Instant::now();
        let output =
            || std::fs::read_to_string(dir.join(format!("job-{job}.out"))).unwrap_or_default();
        loop {
            let state = self.field(job, "JobState").unwrap_or_default();
            if [
                "COMPLETED",
                "FAILED",
                "CANCELLED",
                "TIMEOUT",
                "NODE_FAIL",
                "OUT_OF_MEMORY",
                "PREEMPTED",
            ]
            .contains(&state.as_str())
            {
                let code = self.field(job, "ExitCode").unwrap_or_default();
                return Finished {
                    state,
                    exit_code: code.split(':').next().and_then(|c| c.parse().ok()).unwrap_or(-1),
                    restarts: self.field(job, "Restarts").and_then(|r| r.parse().ok()).unwrap_or(0),
                    output: output(),
                };
            }
            assert!(
                start.elapsed() < timeout,
                "job {job} still {state} after {timeout:?}; its output:\n{}",
                output()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// The controller's and the nodes' logs, for a failure's message.
    pub fn logs(&self) -> String {
        let mut all = String::new();
        for name in ["slurmctld", "slurmd-n1", "slurmd-n2"] {
            let path = self.dir.join(format!("log/{name}.log"));
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            all += &format!(
                "--- {}\n{}\n",
                path.display(),
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            );
        }
        all
    }
}

impl Drop for SlurmCluster {
    fn drop(&mut self) {
        let _ = Command::new(workspace().join("tests/slurm-cluster.sh"))
            .args(["down", &self.dir.display().to_string()])
            .output();
    }
}
