//! The harness of the end-to-end tests: it starts the real `coordinator` and `worker`
//! binaries as processes, talks Zenoh to them, and compares run folders.
//!
//! The binaries are the ones `cargo test --workspace` builds beside the test executables
//! (`target/<profile>/`). Run the tests through the workspace (the README's test command) so
//! they are fresh.

pub mod chaos;
pub mod dashboards;
pub mod evolutions;
pub mod slurm;
pub mod tls;

use anyhow::{Context, anyhow, bail};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A built binary of the workspace.
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    // target/<profile>/deps/<test> -> target/<profile>/<name>; a binary of this crate (the
    // chaos soak) sits in target/<profile>/ itself.
    let parent = exe.parent().expect("target/<profile>/deps");
    let dir =
        if parent.ends_with("deps") { parent.parent().expect("target/<profile>") } else { parent };
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is missing: run the tests through the workspace (cargo test --profile ci --workspace), which builds it",
        path.display()
    );
    path
}

/// The workspace root (for deploy/ files).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is in the workspace")
        .to_path_buf()
}

/// A fresh empty folder under the system temp dir.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dirloco-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating a scratch dir");
    dir
}

/// Debian's Chromium (or another Chromium on PATH), for the page tests.
pub fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"].iter().find_map(|name| {
        std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths).map(|d| d.join(name)).find(|p| p.is_file())
        })
    })
}

/// A TCP port nobody listens on now.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

/// A child process, killed when dropped; its output goes to a log file.
pub struct Proc {
    pub child: Child,
    pub log: PathBuf,
    pub name: String,
}

impl Proc {
    /// Starts `program args`, logging to `log`, with `RUST_LOG` set so its decisions show.
    pub fn start(name: &str, program: &Path, args: &[String], log: &Path) -> Proc {
        let file = std::fs::File::create(log).expect("creating a log file");
        let child = Command::new(program)
            .args(args)
            .env("RUST_LOG", "info,zenoh=warn")
            .stdout(file.try_clone().expect("a log handle"))
            .stderr(file)
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {}: {e}", program.display()));
        Proc { child, log: log.to_path_buf(), name: name.to_string() }
    }

    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// Sends a signal (SIGKILL, SIGSTOP, SIGCONT, SIGTERM).
    pub fn signal(&self, signal: i32) {
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(self.pid(), signal) };
    }

    /// Waits for the process to exit, at most `timeout`; its exit status.
    pub fn wait(&mut self, timeout: Duration) -> anyhow::Result<std::process::ExitStatus> {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait()? {
                return Ok(status);
            }
            if start.elapsed() > timeout {
                bail!(
                    "{} did not exit within {timeout:?}; its log:\n{}",
                    self.name,
                    self.log_text()
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits for a successful exit.
    pub fn wait_success(&mut self, timeout: Duration) {
        let status = self.wait(timeout).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            status.success(),
            "{} exited with {status}; its log:\n{}",
            self.name,
            self.log_text()
        );
    }

    pub fn running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.signal(libc::SIGCONT);
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The arguments of a short experiment every test uses: `generations` × 20 with 5 s
/// evaluations on spider9, seed 3.
pub fn experiment_args(generations: u32, out: &Path) -> Vec<String> {
    let mut a: Vec<String> = [
        "run",
        "spider9",
        "--target",
        "20",
        "--seed",
        "3",
        "--population",
        "20",
        "--duration",
        "5",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.extend([
        "--generations".into(),
        generations.to_string(),
        "--out".into(),
        out.display().to_string(),
    ]);
    a
}

/// The run folder that [`experiment_args`] makes inside its OUT.
pub const RUN: &str = "spider9_t20_s3";

/// The same experiment evaluated in the coordinator's own threads, without Zenoh: the
/// reference every distributed run must equal. Returns the run folder.
pub fn reference_run(generations: u32, dir: &Path) -> PathBuf {
    let out = dir.join(format!("reference-{generations}"));
    let mut args = experiment_args(generations, &out);
    args.extend(["--in-process".into(), "--local-workers".into(), "2".into()]);
    let mut p = Proc::start(
        "reference coordinator",
        &bin("coordinator"),
        &args,
        &dir.join(format!("reference-{generations}.log")),
    );
    p.wait_success(Duration::from_secs(300));
    out.join(RUN)
}

/// A coordinator that only serves remote workers, listening on `port`, and its run folder.
pub fn coordinator(
    dir: &Path,
    name: &str,
    generations: u32,
    port: u16,
    extra: &[&str],
) -> (Proc, PathBuf) {
    let out = dir.join(name);
    let mut args = experiment_args(generations, &out);
    args.extend([
        "--local-workers".into(),
        "0".into(),
        "--listen".into(),
        format!("tcp/127.0.0.1:{port}"),
        "--cluster".into(),
        "test".into(),
    ]);
    args.extend(extra.iter().map(|s| s.to_string()));
    (Proc::start(name, &bin("coordinator"), &args, &dir.join(format!("{name}.log"))), out.join(RUN))
}

/// A worker process serving the test cluster on `port`.
pub fn worker(dir: &Path, name: &str, port: u16, slots: usize, extra: &[&str]) -> Proc {
    let mut args: Vec<String> = [
        "serve",
        "--cluster",
        "test",
        "--name",
        name,
        "--slots",
        &slots.to_string(),
        "--connect",
        &format!("tcp/127.0.0.1:{port}"),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(extra.iter().map(|s| s.to_string()));
    Proc::start(name, &bin("worker"), &args, &dir.join(format!("{name}.log")))
}

/// Polls `done` every 20 ms until it holds, failing after `timeout` with `what`.
pub fn wait_for(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < timeout, "timed out after {timeout:?} waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Lines in a file (0 if it does not exist yet).
pub fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

/// Asserts two run folders hold the same run (see [`run_differences`]).
pub fn assert_same_run(a: &Path, b: &Path) {
    let d = run_differences(a, b);
    assert!(d.is_empty(), "{}", d.join("\n"));
}

/// The lines of a CSV without the columns named (by its header).
pub fn without_columns(csv: &str, names: &[&str]) -> Vec<String> {
    let header: Vec<&str> = csv.lines().next().unwrap_or_default().split(',').collect();
    let drop: Vec<usize> =
        names.iter().filter_map(|n| header.iter().position(|h| h == n)).collect();
    csv.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| !drop.contains(i))
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

/// The columns of `generations.csv` that are measured times, which differ between equal runs.
pub const TIMES: [&str; 2] = ["wall_seconds", "learner_seconds"];

/// How two run folders differ: every result file must be equal byte for byte, and
/// `generations.csv` equal but for its measured times ([`TIMES`]). Empty when they hold the same run.
pub fn run_differences(a: &Path, b: &Path) -> Vec<String> {
    let read =
        |p: &Path| std::fs::read_to_string(p).map_err(|e| format!("reading {}: {e}", p.display()));
    let mut d = Vec::new();
    for file in [
        "config.toml",
        "body.json",
        "evaluations.csv",
        "best/genome.json",
        "best/controller.json",
        "best/trajectory.csv",
        "best/result.json",
    ] {
        match (read(&a.join(file)), read(&b.join(file))) {
            (Ok(x), Ok(y)) if x == y => {}
            (Ok(_), Ok(_)) => {
                d.push(format!("{file} differs between {} and {}", a.display(), b.display()))
            }
            (Err(e), _) | (_, Err(e)) => d.push(e),
        }
    }
    match (read(&a.join("generations.csv")), read(&b.join("generations.csv"))) {
        (Ok(x), Ok(y)) if without_columns(&x, &TIMES) == without_columns(&y, &TIMES) => {}
        (Ok(_), Ok(_)) => {
            d.push(format!("generations.csv differs between {} and {}", a.display(), b.display()))
        }
        (Err(e), _) | (_, Err(e)) => d.push(e),
    }
    d
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// One row of a run's `dispatch.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempt {
    pub generation: u32,
    pub individual: u32,
    pub attempt: u32,
    pub worker: String,
    pub outcome: String,
}

/// Reads a run's `dispatch.csv`.
pub fn dispatch(run: &Path) -> Vec<Attempt> {
    read(&run.join("dispatch.csv"))
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.splitn(5, ',').collect();
            Attempt {
                generation: f[0].parse().unwrap(),
                individual: f[1].parse().unwrap(),
                attempt: f[2].parse().unwrap(),
                worker: f[3].to_string(),
                outcome: f[4].split("\",").next().unwrap_or("").trim_matches('"').to_string(),
            }
        })
        .collect()
}

/// Asserts every evaluation of a `generations` × `population` run was accepted exactly once,
/// or served from the run's cache (`cached`) exactly once instead.
pub fn assert_counted_once(run: &Path, generations: u32, population: u32) -> Vec<Attempt> {
    let rows = dispatch(run);
    let mut accepted: Vec<(u32, u32)> = rows
        .iter()
        .filter(|r| r.outcome == "accepted" || r.outcome == "cached")
        .map(|r| (r.generation, r.individual))
        .collect();
    accepted.sort();
    let expected: Vec<(u32, u32)> =
        (0..generations).flat_map(|g| (0..population).map(move |i| (g, i))).collect();
    assert_eq!(accepted, expected, "every evaluation accepted or cached exactly once");
    rows
}

/// A Zenoh client session of the test itself, connected to `endpoint`: a worker's client
/// config, but giving up after 10 s instead of retrying for ever.
pub async fn client(endpoint: &str) -> anyhow::Result<zenoh::Session> {
    let mut c = serve::client_config(&[endpoint.to_string()], None)?;
    serve::set(&mut c, "connect/timeout_ms", "10000")?;
    serve::set(&mut c, "connect/exit_on_failure", "true")?;
    zenoh::open(c).await.map_err(|e| anyhow!("connecting to {endpoint}: {e}"))
}

/// Waits until `count` workers of `cluster` hold liveliness tokens (the same signal the
/// coordinator dispatches on); their zids.
pub async fn wait_for_workers(
    session: &zenoh::Session,
    cluster: &str,
    count: usize,
    timeout: Duration,
) -> anyhow::Result<Vec<String>> {
    let sub = session
        .liveliness()
        .declare_subscriber(protocol::keys::workers(cluster))
        .history(true)
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let mut alive = std::collections::BTreeSet::new();
    let deadline = tokio::time::Instant::now() + timeout;
    while alive.len() < count {
        let sample = tokio::time::timeout_at(deadline, sub.recv_async())
            .await
            .context("waiting for worker tokens")?
            .map_err(|e| anyhow!("{e}"))?;
        if let Ok(t) = protocol::keys::parse_worker_token(cluster, sample.key_expr().as_str()) {
            match sample.kind() {
                zenoh::sample::SampleKind::Put => alive.insert(t.zid),
                zenoh::sample::SampleKind::Delete => alive.remove(&t.zid),
            };
        }
    }
    Ok(alive.into_iter().collect())
}
