//! `coordinator view` and `coordinator report`: the viewer page is self-contained, and in
//! headless Chromium (Debian's `chromium`) it loads without errors, its frames advance, and its
//! screenshot is not blank; the report's page links only files that are there, loads them all,
//! and is not blank. The Chromium tests are ignored by default; `.ci/run` installs Chromium
//! and runs them with `-- --ignored`, and there they fail without one.

use harness::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn headless(chromium: &Path, args: &[&str], url: &str) -> std::process::Output {
    // A profile per start: two Chromiums on one profile (tests run in parallel) refuse each other.
    static STARTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let start = STARTS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let profile =
        std::env::temp_dir().join(format!("dirloco-chromium-{}-{start}", std::process::id()));
    let output = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
        ])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .output()
        .expect("running chromium");
    let _ = std::fs::remove_dir_all(profile);
    output
}

/// A short run's best individual and its viewer page, in a fresh scratch folder.
fn viewer_page(name: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let out = dir.join("runs").join("spider9_t20_s2");
    let args: Vec<String> = [
        "run",
        "spider9",
        "--target",
        "20",
        "--seed",
        "2",
        "--generations",
        "2",
        "--population",
        "6",
        "--duration",
        "6",
        "--in-process",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([dir.join("runs").display().to_string()])
    .collect();
    Proc::start("run", &bin("coordinator"), &args, &dir.join("run.log"))
        .wait_success(Duration::from_secs(120));
    let view = Command::new(bin("coordinator")).arg("view").arg(out.join("best")).output().unwrap();
    assert!(view.status.success(), "{}", String::from_utf8_lossy(&view.stderr));
    (dir, out.join("best/viewer.html"))
}

#[test]
fn the_viewer_needs_no_network() {
    let (_, page) = viewer_page("viewer-offline");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "the viewer must not need the network"
    );
}

#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn the_viewer_plays_in_headless_chromium() {
    let (dir, page) = viewer_page("viewer");
    let chromium = chromium()
        .expect("no chromium on PATH (apt install chromium): the viewer test cannot open the page");
    let url = format!("file://{}", page.display());
    // Let the page play for 3 s of virtual time, then read its state from the DOM.
    let dom = headless(&chromium, &["--virtual-time-budget=3000", "--dump-dom"], &url);
    let dom_text = String::from_utf8_lossy(&dom.stdout);
    assert!(dom.status.success(), "chromium failed: {}", String::from_utf8_lossy(&dom.stderr));
    assert!(!dom_text.contains("data-error"), "the page reported an error: {dom_text}");
    let attr = |name: &str| -> u64 {
        let key = format!("data-{name}=\"");
        let at = dom_text.find(&key).unwrap_or_else(|| panic!("no {key} in the page: {dom_text}"))
            + key.len();
        dom_text[at..].split('"').next().unwrap().parse().unwrap()
    };
    assert!(
        attr("drawn") > 2 && attr("frame") > 0,
        "frames advanced: drawn {} frame {}",
        attr("drawn"),
        attr("frame")
    );

    assert_not_blank(&chromium, &dir, &url, "--window-size=900,1100");
}

/// A screenshot of the page at `url` holds much more than one of an empty page.
fn assert_not_blank(chromium: &Path, dir: &Path, url: &str, size: &str) {
    let shot = dir.join("page.png");
    let blank = dir.join("blank.png");
    headless(
        chromium,
        &[size, "--virtual-time-budget=1000", &format!("--screenshot={}", shot.display())],
        url,
    );
    headless(chromium, &[size, &format!("--screenshot={}", blank.display())], "about:blank");
    let (ours, empty) = (
        std::fs::metadata(&shot).map_or(0, |m| m.len()),
        std::fs::metadata(&blank).map_or(0, |m| m.len()),
    );
    assert!(
        empty > 0 && ours > 3 * empty,
        "the screenshot looks blank: {ours} bytes against {empty} for an empty page"
    );
}

/// A suite's report (`coordinator report`) of four short runs: every image and file its
/// index.html links exists, Chromium loads it without a failed resource, and its screenshot
/// is not blank.
#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn the_report_loads_in_headless_chromium() {
    let dir = scratch("report-page");
    let suite = "[suite]\nrobots = [\"spider9\", \"gecko7\"]\ntargets = [-20.0, 20.0]\nrepeats = 1\nfirst_seed = 2\n\n\
                 [experiment.evolution]\npopulation = 6\ngenerations = 2\n\n[profile.timing]\nduration_seconds = 4.0\n";
    std::fs::write(dir.join("small.toml"), suite).unwrap();
    let out = dir.join("suite");
    let args: Vec<String> = vec![
        "suite".into(),
        dir.join("small.toml").display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--in-process".into(),
    ];
    Proc::start("suite", &bin("coordinator"), &args, &dir.join("suite.log"))
        .wait_success(Duration::from_secs(300));
    let report = Command::new(bin("coordinator")).arg("report").arg(&out).output().unwrap();
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stderr));
    let page = out.join("report/index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    // Every src="..." and href="..." is a file beside the page.
    let mut linked = Vec::new();
    for key in ["src=\"", "href=\""] {
        for part in html.split(key).skip(1) {
            linked.push(part.split('"').next().unwrap().to_string());
        }
    }
    for name in
        ["fig4.png", "fig4_spider9.png", "fig5_gecko7.png", "fig5_spider9_t-20.png", "summary.csv"]
    {
        assert!(linked.iter().any(|l| l == name), "index.html does not link {name}");
    }
    for l in &linked {
        assert!(out.join("report").join(l).is_file(), "index.html links {l}, which is not there");
    }

    let chromium = chromium()
        .expect("no chromium on PATH (apt install chromium): the report test cannot open the page");
    let url = format!("file://{}", page.display());
    let dom = headless(
        &chromium,
        &["--enable-logging=stderr", "--v=0", "--virtual-time-budget=2000", "--dump-dom"],
        &url,
    );
    let (dom_text, log) =
        (String::from_utf8_lossy(&dom.stdout), String::from_utf8_lossy(&dom.stderr));
    assert!(dom.status.success(), "chromium failed: {log}");
    assert!(dom_text.contains("<table>") && dom_text.contains("fig4.png"), "{dom_text}");
    assert!(
        !log.contains("ERR_FILE_NOT_FOUND") && !log.contains("Uncaught"),
        "the page failed to load a resource: {log}"
    );
    assert_not_blank(&chromium, &dir, &url, "--window-size=1200,1600");
}
