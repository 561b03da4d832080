//! The coordinator stops on SIGTERM as on Ctrl-C: after the batch in flight, with exit status
//! 130 and a folder that `--resume` finishes exactly as a run never stopped. SLURM sends
//! SIGTERM at a job's time limit (`--signal=B:TERM@N`, forwarded by the batch script).

use harness::*;
use std::path::Path;
use std::time::Duration;

fn run(dir: &Path, out: &str, extra: &[&str]) -> Proc {
    let mut args: Vec<String> = [
        "run",
        "gecko7",
        "--target",
        "20",
        "--seed",
        "3",
        "--learner",
        "hyperneat",
        "--population",
        "6",
        "--generations",
        "20",
        "--duration",
        "3",
        "--local-workers",
        "1",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.push(dir.join(out).display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    Proc::start(out, &bin("coordinator"), &args, &dir.join(format!("{out}-{}.log", extra.len())))
}

#[test]
fn sigterm_stops_after_the_batch_in_flight_and_resume_finishes_the_same_run() {
    let dir = scratch("signals");
    run(&dir, "whole", &[]).wait_success(Duration::from_secs(300));
    let mut cut = run(&dir, "cut", &[]);
    let progress = dir.join("cut/gecko7_t20_s3/generations.csv");
    wait_for("two generations", Duration::from_secs(300), || lines(&progress) > 2);
    cut.signal(libc::SIGTERM);
    let status = cut.wait(Duration::from_secs(120)).unwrap();
    assert_eq!(status.code(), Some(130), "{}", cut.log_text());
    assert!(cut.log_text().contains("stopping after the batch in flight"), "{}", cut.log_text());
    assert!(lines(&progress) < 21, "it stopped before the end: {} rows", lines(&progress));
    run(&dir, "cut", &["--resume"]).wait_success(Duration::from_secs(300));
    assert_same_run(&dir.join("whole/gecko7_t20_s3"), &dir.join("cut/gecko7_t20_s3"));
}
