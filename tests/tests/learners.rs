//! Every learner behind the ask/tell seam, end to end through the real binaries: the same run
//! in process and on three worker processes, and after the coordinator is killed with -9 and
//! resumed. The seam keeps the learners out of the run loop, so what holds for HyperNEAT
//! (tests/cluster.rs, tests/suite.rs) must hold for each learner too.

use harness::*;
use std::path::Path;
use std::time::Duration;

const GENERATIONS: u32 = 6;
const POPULATION: u32 = 20;
const TIMEOUT: Duration = Duration::from_secs(300);

/// The run of `learner` with the shared experiment, in OUT; returns the run folder.
fn start(dir: &Path, name: &str, learner: &str, extra: &[&str]) -> (Proc, std::path::PathBuf) {
    let out = dir.join(name);
    let mut args = experiment_args(GENERATIONS, &out);
    args.extend(["--learner", learner].iter().chain(extra).map(|s| s.to_string()));
    (Proc::start(name, &bin("coordinator"), &args, &dir.join(format!("{name}-{}.log", extra.len()))), out.join(RUN))
}

fn same_everywhere(learner: &str) {
    let dir = scratch(&format!("learner-{learner}"));
    let (mut reference, whole) = start(&dir, "reference", learner, &["--in-process", "--local-workers", "1"]);
    reference.wait_success(TIMEOUT);
    assert!(std::fs::read_to_string(whole.join("config.toml")).unwrap().contains(&format!("learner = \"{learner}\"")));

    let port = free_port();
    let listen = format!("tcp/127.0.0.1:{port}");
    let (mut c, three) = start(&dir, "three", learner, &["--local-workers", "0", "--listen", &listen, "--cluster", "test"]);
    let _w: Vec<Proc> = (0..3).map(|i| worker(&dir, &format!("{learner}{i}"), port, 1, &[])).collect();
    c.wait_success(TIMEOUT);
    assert_same_run(&whole, &three);
    assert_counted_once(&three, GENERATIONS, POPULATION);

    let (cut, killed) = start(&dir, "killed", learner, &["--local-workers", "2"]);
    wait_for("two generations", TIMEOUT, || lines(&killed.join("generations.csv")) > 2);
    cut.signal(libc::SIGKILL);
    drop(cut);
    assert!(lines(&killed.join("generations.csv")) <= GENERATIONS as usize, "killed before the end");
    let (mut resumed, _) = start(&dir, "killed", learner, &["--local-workers", "1", "--resume"]);
    resumed.wait_success(TIMEOUT);
    assert_same_run(&whole, &killed);
    assert_counted_once(&killed, GENERATIONS, POPULATION);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn hyperneat_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("hyperneat");
}

#[test]
fn random_search_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("random");
}

#[test]
fn cmaes_gives_the_same_run_in_process_on_three_workers_and_after_kill_9() {
    same_everywhere("cmaes");
}
