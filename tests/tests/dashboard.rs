//! The dashboard (`--dashboard ADDR`, `coordinator dashboard DIR`): a real headless Chromium
//! watches a short run's page change without a reload; the overview of a 225-run suite
//! folder renders with no failed resource; and a path outside the folder, a malformed
//! request and a missing token are refused with the right status.
//!
//! Chromium is driven over its DevTools protocol (a page with an open event stream never
//! settles, so `--dump-dom` and `--virtual-time-budget` cannot wait for it). The Chromium
//! tests are ignored by default; `.ci/run` installs Chromium and runs them.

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
        let chromium = chromium().expect("no chromium on PATH (apt install chromium): the dashboard test cannot open the page");
        let port = free_port();
        let profile = dir.join("chromium-profile");
        let child = Command::new(chromium)
            .args(["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"])
            .arg(format!("--remote-debugging-port={port}"))
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting chromium");
        let browser = Browser { child, port, profile };
        wait_for("Chromium's DevTools port", Duration::from_secs(60), || browser.http("GET", "/json/version").is_ok());
        browser
    }

    /// One request to the DevTools HTTP endpoint; the body (read by its Content-Length: the
    /// endpoint may keep the connection open).
    fn http(&self, method: &str, path: &str) -> std::io::Result<String> {
        let mut s = TcpStream::connect(("127.0.0.1", self.port))?;
        s.set_read_timeout(Some(Duration::from_secs(10)))?;
        write!(s, "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n", self.port)?;
        let mut bytes = Vec::new();
        let mut chunk = [0u8; 4096];
        loop {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            if let Some((head, body)) = text.split_once("\r\n\r\n") {
                let length = head.lines().find_map(|l| l.to_ascii_lowercase().strip_prefix("content-length:").map(|v| v.trim().parse::<usize>().unwrap_or(0)));
                if length.is_some_and(|n| body.len() >= n) {
                    return Ok(body.to_string());
                }
            }
            let n = s.read(&mut chunk)?;
            if n == 0 {
                return Ok(text.split_once("\r\n\r\n").map_or(String::new(), |(_, b)| b.to_string()));
            }
            bytes.extend_from_slice(&chunk[..n]);
        }
    }

    /// A new tab at `url`, attached.
    fn open(&self, url: &str) -> Page {
        let target: Value = serde_json::from_str(&self.http("PUT", &format!("/json/new?{url}")).unwrap()).expect("DevTools answered /json/new");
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
        self.socket.send(tungstenite::Message::text(json!({ "id": id, "method": method, "params": params }).to_string())).unwrap();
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
            Some("Network.loadingFailed") if p["type"] != json!("EventSource") => self.problems.push(format!("failed load: {p}")),
            Some("Runtime.exceptionThrown") => self.problems.push(format!("exception: {p}")),
            Some("Log.entryAdded") if p["entry"]["level"] == json!("error") => self.problems.push(format!("log: {}", p["entry"])),
            _ => {}
        }
    }

    /// The value of a JavaScript expression in the page.
    fn eval(&mut self, expression: &str) -> Value {
        let r = self.call("Runtime.evaluate", json!({ "expression": expression, "returnByValue": true }));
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
            assert!(Instant::now() < deadline, "the page never showed {what} ({expression}); problems: {:?}", self.problems);
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

/// The dashboard URL a coordinator printed in its log.
fn dashboard_url(p: &Proc) -> String {
    let mut url = String::new();
    wait_for("the dashboard's URL", Duration::from_secs(60), || {
        let log = p.log_text();
        match log.split("dashboard on ").nth(1).and_then(|rest| rest.split_whitespace().next()) {
            Some(u) => {
                url = u.to_string();
                true
            }
            None => false,
        }
    });
    url
}

#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn a_running_runs_page_changes_without_a_reload() {
    let dir = scratch("dashboard-live");
    // Long enough (and uncached) that it is still learning when the page has opened.
    let args: Vec<String> = ["run", "spider9", "--target", "20", "--seed", "4", "--generations", "40", "--population", "20", "--duration", "30", "--no-cache", "--local-workers", "2", "--dashboard", "127.0.0.1:0", "--out"]
        .iter()
        .map(|s| s.to_string())
        .chain([dir.join("runs").display().to_string()])
        .collect();
    let mut run = Proc::start("run", &bin("coordinator"), &args, &dir.join("run.log"));
    let url = dashboard_url(&run);
    let browser = Browser::start(&dir);
    let mut page = browser.open(&url);
    page.wait_until("a first render", Duration::from_secs(60), "Number(document.body.dataset.updates) >= 1");
    // A mark that a reload would wipe.
    page.eval("window.__same_page = true");
    let (g0, p0) = (page.number("document.getElementById('run-generations').textContent"), page.number("document.getElementById('fitness-chart').dataset.points"));
    page.wait_until(
        "the generation count and the fitness curve grow",
        Duration::from_secs(300),
        &format!("Number(document.getElementById('run-generations').textContent) > {g0} && Number(document.getElementById('fitness-chart').dataset.points) > {p0}"),
    );
    assert_eq!(page.eval("window.__same_page === true && performance.getEntriesByType('navigation').length === 1"), json!(true), "the page was reloaded");
    assert_eq!(page.eval("document.getElementById('status').textContent"), json!("live"));
    // The cluster panel shows the coordinator's own workers, live.
    page.wait_until("the live cluster", Duration::from_secs(30), "document.getElementById('live').textContent.includes('2 slots')");
    page.wait_until("the live worker's row", Duration::from_secs(30), "document.querySelectorAll('#live-workers tr').length === 2");
    // The Pareto front of the evaluations so far.
    page.wait_until("a Pareto front", Duration::from_secs(60), "Number(document.getElementById('front-chart').dataset.points) > 0");
    // The replay of the best gait so far, made on demand and written nowhere in the run.
    page.wait_until("a replay link", Duration::from_secs(120), "!document.getElementById('replay').hidden");
    let replay = page.call("Runtime.evaluate", json!({ "expression": "fetch(document.getElementById('replay').href).then(r => r.text()).then(t => t.length)", "awaitPromise": true, "returnByValue": true }));
    assert!(replay["result"]["value"].as_f64().unwrap_or(0.0) > 10_000.0, "the replay page: {replay}");
    let best = std::fs::read_dir(dir.join("runs")).unwrap().next().unwrap().unwrap().path().join("best");
    assert!(run.running() && !best.join("viewer.html").exists(), "the dashboard wrote nothing into the running run's folder");
    assert!(page.problems.is_empty(), "{:?}", page.problems);
    run.signal(libc::SIGINT);
    let _ = run.wait(Duration::from_secs(120));
}

/// A suite folder of 225 runs (9 robots × 5 targets × 5 seeds), each with a config.toml and a
/// few generations, made without simulating.
fn synthetic_suite(dir: &Path) -> PathBuf {
    let out = dir.join("suite225");
    let robots = ["spider9", "spider13", "spider17", "gecko7", "gecko12", "gecko17", "babyA", "babyB", "babyC"];
    let mut n = 0;
    for robot in robots {
        for target in [-40, -20, 0, 20, 40] {
            for seed in 1..=5 {
                let run = out.join(format!("{robot}_t{target}_s{seed}"));
                std::fs::create_dir_all(&run).unwrap();
                let text = run_config(robot, target, seed);
                std::fs::write(run.join("config.toml"), text).unwrap();
                let mut csv = String::from("generation,best_fitness,mean_fitness,best_delta_deg,mean_delta_deg,mover_share,evaluations,wall_seconds\n");
                for g in 0..(n % 7 + 1) {
                    csv.push_str(&format!("{g},{},{},{},{},{},{},{}\n", 0.1 * g as f64, 0.05 * g as f64, 30.0 - g as f64, 60.0 - g as f64, 0.5, 20 * (g + 1), 10 * (g + 1)));
                }
                std::fs::write(run.join("generations.csv"), csv).unwrap();
                n += 1;
            }
        }
    }
    out
}

/// A run's config.toml for `robot`, `target`, `seed`: that of a tiny run made once, edited.
fn run_config(robot: &str, target: i32, seed: u64) -> String {
    let template = TEMPLATE.get_or_init(|| {
        let dir = scratch("dashboard-template");
        let args: Vec<String> = ["run", "spider9", "--target", "20", "--seed", "1", "--generations", "1", "--population", "4", "--duration", "1", "--in-process", "--out"]
            .iter()
            .map(|s| s.to_string())
            .chain([dir.display().to_string()])
            .collect();
        Proc::start("template", &bin("coordinator"), &args, &dir.join("run.log")).wait_success(Duration::from_secs(120));
        std::fs::read_to_string(dir.join("spider9_t20_s1/config.toml")).unwrap()
    });
    template.replace("robot = \"spider9\"", &format!("robot = \"{robot}\"")).replace("target_deg = 20.0", &format!("target_deg = {target}.0")).replace("seed = 1\n", &format!("seed = {seed}\n"))
}

static TEMPLATE: std::sync::OnceLock<String> = std::sync::OnceLock::new();

#[test]
#[ignore = "needs Chromium (apt install chromium); .ci/run runs it with -- --ignored"]
fn a_225_run_suites_overview_renders_without_a_failed_resource() {
    let dir = scratch("dashboard-225");
    let out = synthetic_suite(&dir);
    let log = dir.join("dashboard.log");
    let args: Vec<String> = vec!["dashboard".into(), out.display().to_string(), "--bind".into(), "127.0.0.1:0".into()];
    let server = Proc::start("dashboard", &bin("coordinator"), &args, &log);
    let url = dashboard_url(&server);
    let browser = Browser::start(&dir);
    let started = Instant::now();
    let mut page = browser.open(&url);
    page.wait_until("every run in the table", Duration::from_secs(60), "document.querySelectorAll('#runs tr').length === 226");
    let loaded = started.elapsed();
    assert_eq!(page.eval("document.querySelectorAll('#grid .cell').length"), json!(225));
    assert_eq!(page.eval("document.querySelectorAll('#grid tr').length"), json!(10), "9 robots and a header");
    assert!(page.number("document.getElementById('fitness-chart').dataset.points") > 0.0, "the first run's curve is drawn");
    assert!(page.problems.is_empty(), "{:?}", page.problems);
    // A figure for BENCHMARKS.md, not a pass condition (timed tests race under load).
    eprintln!("the overview of 225 runs rendered {} ms after the tab opened", loaded.as_millis());
    drop(server);
}

/// Sends raw bytes to `port`; the status code of the answer.
fn status(port: u16, request: &[u8]) -> u16 {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(request).unwrap();
    let mut text = Vec::new();
    let _ = s.read_to_end(&mut text);
    let text = String::from_utf8_lossy(&text);
    text.split_whitespace().nth(1).and_then(|c| c.parse().ok()).unwrap_or_else(|| panic!("no status in {text:?}"))
}

fn get(port: u16, path: &str, extra: &str) -> u16 {
    status(port, format!("GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n{extra}\r\n").as_bytes())
}

#[test]
fn a_path_outside_the_folder_a_malformed_request_and_a_missing_token_are_refused() {
    let dir = scratch("dashboard-refusals");
    let out = synthetic_suite(&dir);
    std::fs::write(dir.join("secret.txt"), "not for the page").unwrap();
    let port = free_port();
    let args: Vec<String> = vec!["dashboard".into(), out.display().to_string(), "--bind".into(), format!("127.0.0.1:{port}")];
    let server = Proc::start("dashboard", &bin("coordinator"), &args, &dir.join("open.log"));
    dashboard_url(&server);
    assert_eq!(get(port, "/", ""), 200);
    assert_eq!(get(port, "/api/overview", ""), 200);
    assert_eq!(get(port, "/files/spider9_t20_s1/config.toml", ""), 200);
    for outside in ["/files/../secret.txt", "/files/%2e%2e/secret.txt", "/files/spider9_t20_s1/%2e%2e/%2e%2e/secret.txt", "/files/%2fetc%2fpasswd"] {
        assert_eq!(get(port, outside, ""), 403, "{outside}");
    }
    assert_eq!(get(port, "/api/run?name=..%2F..%2Fsecret", ""), 404);
    assert_eq!(get(port, "/files/spider9_t20_s1/missing.png", ""), 404);
    assert_eq!(status(port, b"THIS IS NOT HTTP\r\n\r\n"), 400);
    assert_eq!(status(port, b"GET /\xff\xfe HTTP/1.1\r\nHost: x\r\n\r\n"), 400);
    drop(server);

    // Beyond loopback: refused to start without a token, and with one, every request needs it.
    let exposed: Vec<String> = vec!["dashboard".into(), out.display().to_string(), "--bind".into(), format!("0.0.0.0:{port}")];
    let mut refused = Proc::start("dashboard", &bin("coordinator"), &exposed, &dir.join("refused.log"));
    assert!(!refused.wait(Duration::from_secs(30)).unwrap().success());
    assert!(refused.log_text().contains("DIRLOCO_DASHBOARD_TOKEN") && refused.log_text().contains("ssh -L"), "{}", refused.log_text());
    std::fs::write(dir.join("token"), "t0ken-of-the-test\n").unwrap();
    let mut with_token = exposed.clone();
    with_token.extend(["--token-file".to_string(), dir.join("token").display().to_string()]);
    let server = Proc::start("dashboard", &bin("coordinator"), &with_token, &dir.join("token.log"));
    dashboard_url(&server);
    assert!(!server.log_text().contains("t0ken-of-the-test"), "the token is never printed");
    assert_eq!(get(port, "/", ""), 401);
    assert_eq!(get(port, "/api/overview?token=wrong", ""), 401);
    assert_eq!(get(port, "/api/overview?token=t0ken-of-the-test", ""), 200);
    assert_eq!(get(port, "/api/overview", "Authorization: Bearer t0ken-of-the-test\r\n"), 200);
    assert_eq!(get(port, "/files/%2e%2e/secret.txt?token=t0ken-of-the-test", ""), 403);
}
