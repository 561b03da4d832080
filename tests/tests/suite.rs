//! `coordinator suite`: kill -9 the coordinator of a small suite in the middle, resume it,
//! and every run's files equal those of the same suite never interrupted.

use harness::*;
use std::path::Path;
use std::time::Duration;

const SUITE: &str = r#"
[suite]
robots = ["spider9", "gecko7"]
targets = [-20.0, 20.0]
repeats = 1
first_seed = 5

[experiment.evolution]
population = 10
generations = 6

[profile.timing]
duration_seconds = 4.0
"#;

const RUNS: [&str; 4] = ["spider9_t-20_s5", "spider9_t20_s5", "gecko7_t-20_s5", "gecko7_t20_s5"];

fn suite(dir: &Path, out: &str, extra: &[&str]) -> Proc {
    let mut args: Vec<String> = vec![
        "suite".into(),
        dir.join("small.toml").display().to_string(),
        "--out".into(),
        dir.join(out).display().to_string(),
    ];
    args.extend(["--local-workers", "2"].iter().chain(extra).map(|s| s.to_string()));
    Proc::start(out, &bin("coordinator"), &args, &dir.join(format!("{out}-{}.log", extra.len())))
}

#[test]
fn a_killed_suite_resumes_to_the_same_results() {
    let dir = scratch("suite");
    std::fs::write(dir.join("small.toml"), SUITE).unwrap();
    suite(&dir, "whole", &[]).wait_success(Duration::from_secs(300));

    let cut = suite(&dir, "cut", &[]);
    let progress = dir.join("cut").join(RUNS[0]).join("generations.csv");
    wait_for("two generations of the first run", Duration::from_secs(300), || lines(&progress) > 2);
    cut.signal(libc::SIGKILL);
    drop(cut);
    // The report of an interrupted suite says what is missing.
    let text = report(&dir.join("cut"));
    assert!(
        text.contains("of 4 runs complete") && text.contains("in progress or interrupted"),
        "{text}"
    );
    // Without --resume the folder is refused; with another config, the difference is named.
    let mut again = suite(&dir, "cut", &["--repeats", "1"]);
    assert!(!again.wait(Duration::from_secs(60)).unwrap().success());
    assert!(again.log_text().contains("--resume"), "{}", again.log_text());
    let mut changed = suite(&dir, "cut", &["--resume", "--generations", "7"]);
    assert!(!changed.wait(Duration::from_secs(60)).unwrap().success());
    assert!(
        changed.log_text().contains("experiment.evolution.generations: stored 6, now 7"),
        "{}",
        changed.log_text()
    );

    suite(&dir, "cut", &["--resume"]).wait_success(Duration::from_secs(300));
    for run in RUNS {
        assert_same_run(&dir.join("whole").join(run), &dir.join("cut").join(run));
        assert_counted_once(&dir.join("cut").join(run), 6, 10);
    }

    let text = report(&dir.join("cut"));
    assert!(text.starts_with("4 of 4 runs complete"), "{text}");
    let report_dir = dir.join("cut/report");
    for file in [
        "index.html",
        "summary.md",
        "summary.csv",
        "fig4.png",
        "fig4_spider9.png",
        "fig4_gecko7.svg",
        "fig5_spider9.png",
        "fig5_gecko7.svg",
        "fig5_spider9_t-20.png",
        "fig5_gecko7_t20.svg",
    ] {
        assert!(report_dir.join(file).is_file(), "report/{file}");
    }
    let csv = std::fs::read_to_string(report_dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
    assert!(
        csv.lines().skip(1).all(|l| l.split(',').nth(2) == Some("1")),
        "one run with data per cell: {csv}"
    );
    let html = std::fs::read_to_string(report_dir.join("index.html")).unwrap();
    assert!(html.contains("fig5_gecko7_t-20.png") && html.contains("<table>"));
    // Titled by the suite's folder, not the machine's path; one repeat has no "± 0".
    assert!(
        html.contains("<title>dirloco report: cut</title>")
            && !html.contains(&dir.display().to_string()),
        "{html}"
    );
    let md = std::fs::read_to_string(report_dir.join("summary.md")).unwrap();
    assert!(md.contains("(n = 1)") && !md.contains("± 0.0000"), "{md}");
    // A folder of suites (as the paper grid's hyperneat/ and bo/) is reported as one: both
    // suites' runs, each cell now with two runs of the same seed.
    let text = report(&dir);
    assert!(text.starts_with("8 of 8 runs complete"), "{text}");
    let csv = std::fs::read_to_string(dir.join("report/summary.csv")).unwrap();
    assert!(
        csv.lines().skip(1).all(|l| l.split(',').nth(2) == Some("2")),
        "two runs per cell: {csv}"
    );
}

fn report(dir: &Path) -> String {
    let out =
        std::process::Command::new(bin("coordinator")).arg("report").arg(dir).output().unwrap();
    assert!(out.status.success(), "report failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}
