//! deploy/start-workers.sh, with `ssh` replaced by a stand-in that runs the remote command on
//! this machine (one home folder per "host"): the workers it starts serve a run, and --stop
//! ends them cleanly.

use harness::*;
use std::process::Command;
use std::time::Duration;

#[test]
fn start_workers_over_ssh_serves_a_run_and_stops_them() {
    let dir = scratch("deploy");
    let fake = dir.join("bin");
    std::fs::create_dir_all(&fake).unwrap();
    let ssh = fake.join("ssh");
    std::fs::write(
        &ssh,
        format!(
            "#!/usr/bin/env bash\n# ssh [-o X]... [-n] HOST COMMAND: run COMMAND here with HOME=<dir>/home-HOST\nwhile [[ $1 == -* ]]; do case $1 in -o) shift 2;; *) shift;; esac; done\nhost=$1; shift\nmkdir -p {d}/home-$host\nHOME={d}/home-$host exec bash -c \"$*\"\n",
            d = dir.display()
        ),
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&ssh).status().unwrap();
    let hosts = dir.join("hosts.txt");
    std::fs::write(&hosts, "# the lab\nalpha 1\n\nbeta 1\n").unwrap();
    let port = free_port();
    let (mut c, out) = coordinator(&dir, "run", 3, port, &[]);
    let path = format!("{}:{}", fake.display(), std::env::var("PATH").unwrap_or_default());
    let script = workspace().join("deploy/start-workers.sh");
    // Whatever happens below, the detached workers must not outlive the test.
    let _cleanup = StopOnDrop(vec![
        dir.join("home-alpha/dirloco-worker.pid"),
        dir.join("home-beta/dirloco-worker.pid"),
    ]);
    let start = Command::new(&script)
        .args([hosts.to_str().unwrap(), &format!("tcp/127.0.0.1:{port}"), "--cluster", "test"])
        .env("PATH", &path)
        .env("DIRLOCO_WORKER", bin("worker"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&start.stdout).into_owned()
        + &String::from_utf8_lossy(&start.stderr);
    assert!(start.status.success(), "start-workers.sh failed:\n{text}");
    assert!(text.contains("alpha: started pid") && text.contains("beta: started pid"), "{text}");
    c.wait_success(Duration::from_secs(240));
    let rows = assert_counted_once(&out, 3, 20);
    let workers: std::collections::BTreeSet<&str> =
        rows.iter().filter(|r| r.outcome != "cached").map(|r| r.worker.as_str()).collect();
    assert_eq!(workers.len(), 2, "both hosts' workers evaluated: {workers:?}");

    let stop = Command::new(&script)
        .args(["--stop", hosts.to_str().unwrap()])
        .env("PATH", &path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&stop.stdout).into_owned();
    assert!(stop.status.success() && text.matches("stopping").count() == 2, "{text}");
    for host in ["alpha", "beta"] {
        let log = dir.join(format!("home-{host}/dirloco-worker.log"));
        wait_for(&format!("{host}'s worker to stop"), Duration::from_secs(30), || {
            std::fs::read_to_string(&log).unwrap_or_default().contains("stopped")
        });
    }
}

/// Kills the workers named by pid files, if they still run.
struct StopOnDrop(Vec<std::path::PathBuf>);

impl Drop for StopOnDrop {
    fn drop(&mut self) {
        for pid in self
            .0
            .iter()
            .filter_map(|f| std::fs::read_to_string(f).ok())
            .filter_map(|p| p.trim().parse::<i32>().ok())
        {
            // SAFETY: kill(2) on a pid this test started.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    }
}
