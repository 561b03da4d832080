//! `coordinator view`: the page is self-contained, and in headless Chromium (Debian's
//! `chromium`) it loads without errors, its frames advance, and its screenshot is not blank.
//! The Chromium test is ignored by default; `.ci/run` installs Chromium and runs it with
//! `-- --ignored`, and there it fails without one.

use harness::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"].iter().find_map(|name| {
        std::env::var_os("PATH").and_then(|paths| std::env::split_paths(&paths).map(|d| d.join(name)).find(|p| p.is_file()))
    })
}

fn headless(chromium: &Path, args: &[&str], url: &str) -> std::process::Output {
    Command::new(chromium)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run"])
        .arg(format!("--user-data-dir={}", std::env::temp_dir().join(format!("dirloco-chromium-{}", std::process::id())).display()))
        .args(args)
        .arg(url)
        .output()
        .expect("running chromium")
}

/// A short run's best individual and its viewer page, in a fresh scratch folder.
fn viewer_page(name: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let out = dir.join("runs").join("spider9_t20_s2");
    let args: Vec<String> = ["run", "spider9", "--target", "20", "--seed", "2", "--generations", "2", "--population", "6", "--duration", "6", "--in-process", "--out"]
        .iter()
        .map(|s| s.to_string())
        .chain([dir.join("runs").display().to_string()])
        .collect();
    Proc::start("run", &bin("coordinator"), &args, &dir.join("run.log")).wait_success(Duration::from_secs(120));
    let view = Command::new(bin("coordinator")).arg("view").arg(out.join("best")).output().unwrap();
    assert!(view.status.success(), "{}", String::from_utf8_lossy(&view.stderr));
    (dir, out.join("best/viewer.html"))
}

#[test]
fn the_viewer_needs_no_network() {
    let (_, page) = viewer_page("viewer-offline");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://"), "the viewer must not need the network");
}

#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn the_viewer_plays_in_headless_chromium() {
    let (dir, page) = viewer_page("viewer");
    let chromium = chromium().expect("no chromium on PATH (apt install chromium): the viewer test cannot open the page");
    let url = format!("file://{}", page.display());
    // Let the page play for 3 s of virtual time, then read its state from the DOM.
    let dom = headless(&chromium, &["--virtual-time-budget=3000", "--dump-dom"], &url);
    let dom_text = String::from_utf8_lossy(&dom.stdout);
    assert!(dom.status.success(), "chromium failed: {}", String::from_utf8_lossy(&dom.stderr));
    assert!(!dom_text.contains("data-error"), "the page reported an error: {dom_text}");
    let attr = |name: &str| -> u64 {
        let key = format!("data-{name}=\"");
        let at = dom_text.find(&key).unwrap_or_else(|| panic!("no {key} in the page: {dom_text}")) + key.len();
        dom_text[at..].split('"').next().unwrap().parse().unwrap()
    };
    assert!(attr("drawn") > 2 && attr("frame") > 0, "frames advanced: drawn {} frame {}", attr("drawn"), attr("frame"));

    // A screenshot of the viewer holds much more than one of an empty page.
    let shot = dir.join("viewer.png");
    let blank = dir.join("blank.png");
    let size = "--window-size=900,1100";
    headless(&chromium, &[size, "--virtual-time-budget=1000", &format!("--screenshot={}", shot.display())], &url);
    headless(&chromium, &[size, &format!("--screenshot={}", blank.display())], "about:blank");
    let (ours, empty) = (std::fs::metadata(&shot).map_or(0, |m| m.len()), std::fs::metadata(&blank).map_or(0, |m| m.len()));
    assert!(empty > 0 && ours > 3 * empty, "the screenshot looks blank: {ours} bytes against {empty} for an empty page");
}
