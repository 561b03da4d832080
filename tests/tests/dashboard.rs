//! The dashboard in a real headless Chromium (`--dashboard ADDR`, `coordinator dashboard
//! DIR`): a short run's page changes without a reload; the overview of a 225-run suite folder
//! renders with no failed resource; issue 34's committed folder shows every evolution on one
//! chart and each relearning's groups with their intervals; the token mode, the selection in
//! the address and the table work.
//!
//! Chromium is driven over its DevTools protocol (a page with an open event stream never
//! settles, so `--dump-dom` and `--virtual-time-budget` cannot wait for it). These tests are
//! ignored by default; `.ci/run` installs Chromium and runs them.

use harness::dashboards::*;
use harness::*;
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A headless Chromium with the DevTools protocol on a local port.
struct Browser {
    child: Child,
    port: u16,
    profile: PathBuf,
}

impl Browser {
    fn start(dir: &Path) -> Browser {
        let chromium = chromium().expect(
            "no chromium on PATH (apt install chromium): the dashboard test cannot open the page",
        );
        let port = free_port();
        let profile = dir.join("chromium-profile");
        let child = Command::new(chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
            ])
            .arg(format!("--remote-debugging-port={port}"))
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting chromium");
        let browser = Browser { child, port, profile };
        wait_for("Chromium's DevTools port", Duration::from_secs(60), || {
            browser.http("GET", "/json/version").is_ok()
        });
        browser
    }

    /// One request to the DevTools HTTP endpoint; the body (read by its Content-Length: the
    /// endpoint may keep the connection open).
    fn http(&self, method: &str, path: &str) -> std::io::Result<String> {
        let mut s = TcpStream::connect(("127.0.0.1", self.port))?;
        s.set_read_timeout(Some(Duration::from_secs(10)))?;
        write!(
            s,
            "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n",
            self.port
        )?;
        let mut bytes = Vec::new();
        let mut chunk = [0u8; 4096];
        loop {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            if let Some((head, body)) = text.split_once("\r\n\r\n") {
                let length = head.lines().find_map(|l| {
                    l.to_ascii_lowercase()
                        .strip_prefix("content-length:")
                        .map(|v| v.trim().parse::<usize>().unwrap_or(0))
                });
                if length.is_some_and(|n| body.len() >= n) {
                    return Ok(body.to_string());
                }
            }
            let n = s.read(&mut chunk)?;
            if n == 0 {
                return Ok(text
                    .split_once("\r\n\r\n")
                    .map_or(String::new(), |(_, b)| b.to_string()));
            }
            bytes.extend_from_slice(&chunk[..n]);
        }
    }

    /// A new tab at `url`, attached.
    fn open(&self, url: &str) -> Page {
        let target: Value =
            serde_json::from_str(&self.http("PUT", &format!("/json/new?{url}")).unwrap())
                .expect("DevTools answered /json/new");
        let ws = target["webSocketDebuggerUrl"].as_str().expect("a page's WebSocket").to_string();
        let (socket, _) = tungstenite::connect(ws.as_str()).expect("connecting to the page");
        let mut page = Page { socket, next: 0, problems: Vec::new() };
        for domain in ["Runtime.enable", "Log.enable", "Network.enable"] {
            page.call(domain, json!({}));
        }
        page
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}

struct Page {
    socket: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>,
    next: u64,
    /// Failed loads, exceptions and error messages the page's events reported.
    problems: Vec<String>,
}

impl Page {
    fn call(&mut self, method: &str, params: Value) -> Value {
        self.next += 1;
        let id = self.next;
        self.socket
            .send(tungstenite::Message::text(
                json!({ "id": id, "method": method, "params": params }).to_string(),
            ))
            .unwrap();
        loop {
            let message = self.socket.read().expect("reading from the page");
            let Ok(text) = message.to_text() else { continue };
            let v: Value = serde_json::from_str(text).unwrap();
            if v["id"] == json!(id) {
                return v["result"].clone();
            }
            self.note(&v);
        }
    }

    fn note(&mut self, event: &Value) {
        let p = &event["params"];
        match event["method"].as_str() {
            // An event stream cut when the test ends is not a failure of the page.
            Some("Network.loadingFailed") if p["type"] != json!("EventSource") => {
                self.problems.push(format!("failed load: {p}"))
            }
            Some("Runtime.exceptionThrown") => self.problems.push(format!("exception: {p}")),
            Some("Log.entryAdded") if p["entry"]["level"] == json!("error") => {
                self.problems.push(format!("log: {}", p["entry"]))
            }
            _ => {}
        }
    }

    /// The value of a JavaScript expression in the page.
    fn eval(&mut self, expression: &str) -> Value {
        let r = self
            .call("Runtime.evaluate", json!({ "expression": expression, "returnByValue": true }));
        r["result"]["value"].clone()
    }

    fn number(&mut self, expression: &str) -> f64 {
        let v = self.eval(expression);
        v.as_f64().or_else(|| v.as_str().and_then(|s| s.parse().ok())).unwrap_or(f64::NAN)
    }

    /// Waits until `expression` is true in the page.
    fn wait_until(&mut self, what: &str, timeout: Duration, expression: &str) {
        let deadline = Instant::now() + timeout;
        while self.eval(expression) != json!(true) {
            assert!(
                Instant::now() < deadline,
                "the page never showed {what} ({expression}); problems: {:?}",
                self.problems
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn a_running_runs_page_changes_without_a_reload() {
    let dir = scratch("dashboard-live");
    // Long enough (and uncached) that it is still learning when the page has opened.
    let args: Vec<String> = [
        "run",
        "spider9",
        "--target",
        "20",
        "--seed",
        "4",
        "--generations",
        "40",
        "--population",
        "20",
        "--duration",
        "30",
        "--no-cache",
        "--local-workers",
        "2",
        "--dashboard",
        "127.0.0.1:0",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([dir.join("runs").display().to_string()])
    .collect();
    let mut run = Proc::start("run", &bin("coordinator"), &args, &dir.join("run.log"));
    let url = dashboard_url(&run);
    let browser = Browser::start(&dir);
    let mut page = browser.open(&url);
    page.wait_until(
        "a first render",
        Duration::from_secs(60),
        "Number(document.body.dataset.updates) >= 1",
    );
    // A mark that a reload would wipe.
    page.eval("window.__same_page = true");
    let (g0, p0) = (
        page.number("document.getElementById('run-generations').textContent"),
        page.number("document.getElementById('fitness-chart').dataset.points"),
    );
    page.wait_until(
        "the generation count and the fitness curve grow",
        Duration::from_secs(300),
        &format!("Number(document.getElementById('run-generations').textContent) > {g0} && Number(document.getElementById('fitness-chart').dataset.points) > {p0}"),
    );
    assert_eq!(
        page.eval(
            "window.__same_page === true && performance.getEntriesByType('navigation').length === 1"
        ),
        json!(true),
        "the page was reloaded"
    );
    assert_eq!(page.eval("document.getElementById('status').textContent"), json!("live"));
    // The cluster panel shows the coordinator's own workers, live.
    page.wait_until(
        "the live cluster",
        Duration::from_secs(30),
        "document.getElementById('live').textContent.includes('2 slots')",
    );
    page.wait_until(
        "the live worker's row",
        Duration::from_secs(30),
        "document.querySelectorAll('#live-workers tr').length === 2",
    );
    // The Pareto front of the evaluations so far.
    page.wait_until(
        "a Pareto front",
        Duration::from_secs(60),
        "Number(document.getElementById('front-chart').dataset.points) > 0",
    );
    // The replay of the best gait so far, made on demand and written nowhere in the run.
    page.wait_until(
        "a replay link",
        Duration::from_secs(120),
        "!document.getElementById('replay').hidden",
    );
    let replay = page.call("Runtime.evaluate", json!({ "expression": "fetch(document.getElementById('replay').href).then(r => r.text()).then(t => t.length)", "awaitPromise": true, "returnByValue": true }));
    assert!(
        replay["result"]["value"].as_f64().unwrap_or(0.0) > 10_000.0,
        "the replay page: {replay}"
    );
    let best =
        std::fs::read_dir(dir.join("runs")).unwrap().next().unwrap().unwrap().path().join("best");
    assert!(
        run.running() && !best.join("viewer.html").exists(),
        "the dashboard wrote nothing into the running run's folder"
    );
    assert!(page.problems.is_empty(), "{:?}", page.problems);
    run.signal(libc::SIGINT);
    let _ = run.wait(Duration::from_secs(120));
}

#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn a_225_run_suites_overview_renders_without_a_failed_resource() {
    let dir = scratch("dashboard-225");
    let out = synthetic_suite(&dir);
    let log = dir.join("dashboard.log");
    let args: Vec<String> =
        vec!["dashboard".into(), out.display().to_string(), "--bind".into(), "127.0.0.1:0".into()];
    let server = Proc::start("dashboard", &bin("coordinator"), &args, &log);
    let url = dashboard_url(&server);
    let browser = Browser::start(&dir);
    let started = Instant::now();
    let mut page = browser.open(&url);
    page.wait_until(
        "every run in the table",
        Duration::from_secs(60),
        "document.querySelectorAll('#runs tr').length === 226",
    );
    let loaded = started.elapsed();
    assert_eq!(page.eval("document.querySelectorAll('#grid .cell').length"), json!(225));
    assert_eq!(
        page.eval("document.querySelectorAll('#grid tr').length"),
        json!(10),
        "9 robots and a header"
    );
    assert!(
        page.number("document.getElementById('fitness-chart').dataset.points") > 0.0,
        "the first run's curve is drawn"
    );
    assert!(page.problems.is_empty(), "{:?}", page.problems);
    // A figure for BENCHMARKS.md, not a pass condition (timed tests race under load).
    eprintln!("the overview of 225 runs rendered {} ms after the tab opened", loaded.as_millis());
    drop(server);
}

/// Issue 43: on docs/results/evolution_robust as committed, the chart of the folder's
/// evolutions draws all 15 (it drew the first seven), and each of its three relearnings shows
/// its groups, means and intervals as relearn.md has them.
#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn a_folder_of_evolutions_and_relearnings_shows_them_all() {
    let dir = scratch("dashboard-evolutions");
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results/evolution_robust");
    let args: Vec<String> = vec![
        "dashboard".into(),
        folder.display().to_string(),
        "--bind".into(),
        "127.0.0.1:0".into(),
    ];
    let server = Proc::start("dashboard", &bin("coordinator"), &args, &dir.join("dashboard.log"));
    let url = dashboard_url(&server);
    let browser = Browser::start(&dir);
    let mut page = browser.open(&format!("{url}#evolution=plain_s1"));
    page.wait_until(
        "the folder's evolutions on one chart",
        Duration::from_secs(120),
        "document.querySelectorAll('#evolutions-chart text.legend').length > 0",
    );
    assert_eq!(
        page.eval("document.querySelectorAll('#evolutions tr').length"),
        json!(16),
        "15 evolutions and a header"
    );
    assert_eq!(
        page.eval("document.querySelectorAll('#evolutions-chart text.legend').length"),
        json!(15)
    );
    assert_eq!(
        page.eval("document.querySelectorAll('#evolutions-chart polyline').length"),
        json!(15)
    );
    for name in ["plain_s1", "robust_s3", "other_s1", "pilot/d_plain"] {
        let shown = page.eval(&format!("[...document.querySelectorAll('#evolutions-chart text.legend')].some((t) => t.textContent.startsWith('{name}'))"));
        assert_eq!(shown, json!(true), "{name} on the chart");
    }
    page.wait_until(
        "the relearnings",
        Duration::from_secs(60),
        "document.querySelectorAll('#relearnings .relearning').length === 3",
    );
    let rows = page.eval("[...document.querySelectorAll('#relearnings .relearning')].find((r) => r.querySelector('h3').textContent.endsWith(': relearn')).querySelector('table').innerText");
    let rows = rows.as_str().unwrap_or_default().to_string();
    for row in [
        "plain\t9\t0.513\t0.323 – 0.704\t0.518",
        "handmade\t9\t0.699\t0.527 – 0.871\t0.741",
        "random\t20\t0.091",
    ] {
        assert!(rows.contains(row), "{row:?} in {rows}");
    }
    assert!(
        page.number("document.querySelector('#relearnings .relearning svg').dataset.points") > 0.0,
        "the groups' figure is drawn"
    );
    assert!(page.problems.is_empty(), "{:?}", page.problems);
    drop(server);
}

#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn token_mode_the_selection_in_the_address_and_the_table_work_in_chromium() {
    let dir = scratch("dashboard-token-page");
    let out = synthetic_suite(&dir);
    let (_server, port) = dashboard(&dir, &out, Some("ab/cd+ef=="), "token-page");
    let browser = Browser::start(&dir);
    // The address a user is given, with the run to show in it.
    let mut page = browser
        .open(&format!("http://127.0.0.1:{port}/?token=ab%2Fcd%2Bef%3D%3D#run=gecko7_t-20_s3"));
    page.wait_until(
        "every run in the table",
        Duration::from_secs(60),
        "document.querySelectorAll('#runs tr').length === 226",
    );
    page.wait_until(
        "the run the address names",
        Duration::from_secs(30),
        "document.getElementById('run-title').textContent.startsWith('gecko7_t-20_s3:')",
    );
    assert_eq!(page.eval("location.search"), json!(""), "the token left the address bar");
    assert_eq!(page.eval("location.hash"), json!("#run=gecko7_t-20_s3"));
    page.wait_until(
        "the event stream",
        Duration::from_secs(30),
        "document.getElementById('status').textContent === 'live'",
    );
    // A legend keeps its series' colour; the chart's ticks are round numbers.
    assert_eq!(page.eval("[...document.querySelectorAll('#fitness-chart text.legend')].map(t => getComputedStyle(t).fill)"), json!(["rgb(31, 119, 180)", "rgb(214, 39, 40)", "rgb(44, 160, 44)"]));
    let ticks: Vec<f64> = serde_json::from_value(page.eval("[...document.querySelectorAll('#fitness-chart text[text-anchor=end]')].map(t => Number(t.textContent))")).unwrap();
    let step = ticks[1] - ticks[0];
    let mantissa = step / 10f64.powf(step.log10().floor());
    assert!(
        ticks.len() >= 3
            && ticks.windows(2).all(|w| ((w[1] - w[0]) - step).abs() < 1e-9)
            && [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6),
        "round ticks: {ticks:?}"
    );
    assert_eq!(page.eval("document.querySelectorAll('#grid .cell').length"), json!(225));
    // A click on a row shows it and puts it in the address; a reload keeps it.
    page.eval("[...document.querySelectorAll('#runs tr')].find(r => r.cells[0].textContent === 'babyB_t40_s2').click()");
    page.wait_until(
        "the clicked run",
        Duration::from_secs(30),
        "document.getElementById('run-title').textContent.startsWith('babyB_t40_s2:')",
    );
    assert_eq!(page.eval("location.hash"), json!("#run=babyB_t40_s2"));
    page.eval("location.reload()");
    std::thread::sleep(Duration::from_secs(1));
    page.wait_until("the run after a reload", Duration::from_secs(60), "document.getElementById('run-title') && document.getElementById('run-title').textContent.startsWith('babyB_t40_s2:')");
    // The table: filtered, then sorted by best fitness, highest first.
    page.eval("const f = document.getElementById('filter'); f.value = 'gecko7_'; f.dispatchEvent(new Event('input'))");
    page.wait_until(
        "the filtered table",
        Duration::from_secs(10),
        "document.querySelectorAll('#runs tr').length === 26",
    );
    page.eval("[...document.querySelectorAll('#runs th')].find(h => h.textContent.startsWith('best fitness')).click()");
    page.eval("[...document.querySelectorAll('#runs th')].find(h => h.textContent.startsWith('best fitness')).click()");
    let column: Vec<f64> = serde_json::from_value(page.eval("[...document.querySelectorAll('#runs tr')].slice(1).map(r => Number(r.cells[5].textContent))")).unwrap();
    assert!(
        column.windows(2).all(|w| w[0] >= w[1]) && column[0] > column[column.len() - 1],
        "sorted highest first: {column:?}"
    );
    assert!(page.problems.is_empty(), "no failed resource, no error: {:?}", page.problems);
}
