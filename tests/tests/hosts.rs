//! Three hosts as network namespaces (tests/netns.sh): the coordinator in one, a worker in
//! each of the others, over TCP on their own addresses. Ignored by default (it needs root and
//! iproute2); `.ci/run` runs it with `-- --ignored`, and there it fails where namespaces
//! cannot be made.

use harness::*;
use std::process::Command;

#[test]
#[ignore = "needs root and network namespaces (tests/netns.sh); .ci/run runs it with -- --ignored"]
fn a_coordinator_and_two_worker_hosts_over_tcp() {
    let dir = scratch("hosts");
    let bin_dir = bin("coordinator").parent().unwrap().to_path_buf();
    let output = Command::new(workspace().join("tests/netns.sh"))
        .arg(&bin_dir)
        .arg(&dir)
        .output()
        .expect("running tests/netns.sh");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    // Asked for by name or by --ignored: a machine that cannot make namespaces fails it.
    assert_ne!(output.status.code(), Some(77), "cannot run here: {}", text.trim());
    assert!(output.status.success(), "tests/netns.sh failed:\n{text}");
    let run = dir.join("run").join(RUN);
    assert_same_run(&run, &reference_run(3, &dir));
    let rows = assert_counted_once(&run, 3, 20);
    for host in ["host0/", "host1/"] {
        assert!(
            rows.iter().any(|r| r.worker.starts_with(host) && r.outcome == "accepted"),
            "{host} evaluated nothing"
        );
    }
}
