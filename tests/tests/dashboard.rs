//! The dashboard (`--dashboard ADDR`, `coordinator dashboard DIR`): a real headless Chromium
//! watches a short run's page change without a reload; the overview of a 225-run suite
//! folder renders with no failed resource; issue 34's committed folder shows every evolution on
//! one chart and each relearning's groups with their intervals; and a path outside the folder, a malformed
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

/// A suite folder of 225 runs (9 robots × 5 targets × 5 seeds), each with a config.toml and a
/// few generations, made without simulating.
fn synthetic_suite(dir: &Path) -> PathBuf {
    let out = dir.join("suite225");
    let robots = [
        "spider9", "spider13", "spider17", "gecko7", "gecko12", "gecko17", "babyA", "babyB",
        "babyC",
    ];
    let mut n = 0;
    for robot in robots {
        for target in [-40, -20, 0, 20, 40] {
            for seed in 1..=5 {
                let run = out.join(format!("{robot}_t{target}_s{seed}"));
                std::fs::create_dir_all(&run).unwrap();
                let text = run_config(robot, target, seed);
                std::fs::write(run.join("config.toml"), text).unwrap();
                let mut csv = String::from(
                    "generation,best_fitness,mean_fitness,best_delta_deg,mean_delta_deg,mover_share,evaluations,wall_seconds\n",
                );
                for g in 0..(n % 7 + 1) {
                    csv.push_str(&format!(
                        "{g},{},{},{},{},{},{},{}\n",
                        0.1 * g as f64,
                        0.05 * g as f64,
                        30.0 - g as f64,
                        60.0 - g as f64,
                        0.5,
                        20 * (g + 1),
                        10 * (g + 1)
                    ));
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
        let args: Vec<String> = [
            "run",
            "spider9",
            "--target",
            "20",
            "--seed",
            "1",
            "--generations",
            "1",
            "--population",
            "4",
            "--duration",
            "1",
            "--in-process",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([dir.display().to_string()])
        .collect();
        Proc::start("template", &bin("coordinator"), &args, &dir.join("run.log"))
            .wait_success(Duration::from_secs(120));
        std::fs::read_to_string(dir.join("spider9_t20_s1/config.toml")).unwrap()
    });
    template
        .replace("robot = \"spider9\"", &format!("robot = \"{robot}\""))
        .replace("target_deg = 20.0", &format!("target_deg = {target}.0"))
        .replace("seed = 1\n", &format!("seed = {seed}\n"))
}

static TEMPLATE: std::sync::OnceLock<String> = std::sync::OnceLock::new();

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

/// Sends raw bytes to `port`; the status code of the answer.
fn status(port: u16, request: &[u8]) -> u16 {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(request).unwrap();
    let mut text = Vec::new();
    let _ = s.read_to_end(&mut text);
    let text = String::from_utf8_lossy(&text);
    text.split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status in {text:?}"))
}

fn get(port: u16, path: &str, extra: &str) -> u16 {
    status(
        port,
        format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n{extra}\r\n")
            .as_bytes(),
    )
}

#[test]
fn a_path_outside_the_folder_a_malformed_request_and_a_missing_token_are_refused() {
    let dir = scratch("dashboard-refusals");
    let out = synthetic_suite(&dir);
    std::fs::write(dir.join("secret.txt"), "not for the page").unwrap();
    let port = free_port();
    let args: Vec<String> = vec![
        "dashboard".into(),
        out.display().to_string(),
        "--bind".into(),
        format!("127.0.0.1:{port}"),
    ];
    let server = Proc::start("dashboard", &bin("coordinator"), &args, &dir.join("open.log"));
    dashboard_url(&server);
    assert_eq!(get(port, "/", ""), 200);
    assert_eq!(get(port, "/api/overview", ""), 200);
    assert_eq!(get(port, "/files/spider9_t20_s1/config.toml", ""), 200);
    for outside in [
        "/files/../secret.txt",
        "/files/%2e%2e/secret.txt",
        "/files/spider9_t20_s1/%2e%2e/%2e%2e/secret.txt",
        "/files/%2fetc%2fpasswd",
    ] {
        assert_eq!(get(port, outside, ""), 403, "{outside}");
    }
    assert_eq!(get(port, "/api/run?name=..%2F..%2Fsecret", ""), 404);
    assert_eq!(get(port, "/files/spider9_t20_s1/missing.png", ""), 404);
    assert_eq!(status(port, b"THIS IS NOT HTTP\r\n\r\n"), 400);
    assert_eq!(status(port, b"GET /\xff\xfe HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"), 400);
    drop(server);

    // Beyond loopback: refused to start without a token, and with one, every request needs it.
    let exposed: Vec<String> = vec![
        "dashboard".into(),
        out.display().to_string(),
        "--bind".into(),
        format!("0.0.0.0:{port}"),
    ];
    let mut refused =
        Proc::start("dashboard", &bin("coordinator"), &exposed, &dir.join("refused.log"));
    assert!(!refused.wait(Duration::from_secs(30)).unwrap().success());
    assert!(
        refused.log_text().contains("DIRLOCO_DASHBOARD_TOKEN")
            && refused.log_text().contains("ssh -L"),
        "{}",
        refused.log_text()
    );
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

/// The whole answer to one raw request: its status line, headers and body.
fn answer(port: u16, request: &str) -> String {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut text = Vec::new();
    let _ = s.read_to_end(&mut text);
    String::from_utf8_lossy(&text).into_owned()
}

fn request(path: &str, extra: &str) -> String {
    format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n{extra}\r\n")
}

fn code(answer: &str) -> u16 {
    answer
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status in {answer:?}"))
}

/// A header's value in an answer (the first of that name), lower-case name.
fn header_of<'a>(answer: &'a str, name: &str) -> Option<&'a str> {
    let head = answer.split("\r\n\r\n").next()?;
    head.lines().skip(1).find_map(|l| {
        l.split_once(':').filter(|(n, _)| n.eq_ignore_ascii_case(name)).map(|(_, v)| v.trim())
    })
}

/// `coordinator dashboard DIR` on a free loopback port, with `token` in the environment.
fn dashboard(dir: &Path, folder: &Path, token: Option<&str>, name: &str) -> (Proc, u16) {
    let port = free_port();
    let args: Vec<String> = vec![
        "dashboard".into(),
        folder.display().to_string(),
        "--bind".into(),
        format!("127.0.0.1:{port}"),
    ];
    let log = dir.join(format!("{name}.log"));
    let file = std::fs::File::create(&log).unwrap();
    let mut command = Command::new(bin("coordinator"));
    command
        .args(&args)
        .env("RUST_LOG", "info")
        .env("TMPDIR", dir.join("tmp"))
        .stdout(file.try_clone().unwrap())
        .stderr(file)
        .stdin(Stdio::null());
    std::fs::create_dir_all(dir.join("tmp")).unwrap();
    match token {
        Some(t) => command.env("DIRLOCO_DASHBOARD_TOKEN", t),
        None => command.env_remove("DIRLOCO_DASHBOARD_TOKEN"),
    };
    let server = Proc { child: command.spawn().unwrap(), log, name: name.to_string() };
    dashboard_url(&server);
    (server, port)
}

#[test]
fn a_token_is_percent_decoded_becomes_a_cookie_and_opens_every_resource() {
    let dir = scratch("dashboard-token");
    let out = synthetic_suite(&dir);
    let (_server, port) = dashboard(&dir, &out, Some("ab/cd+ef=="), "token");
    // The page's own requests encode it; a typed one may not; a `+` is a `+`, not a space.
    let first = answer(port, &request("/?token=ab%2Fcd%2Bef%3D%3D", ""));
    assert_eq!(code(&first), 200, "{first}");
    assert_eq!(code(&answer(port, &request("/?token=ab/cd+ef==", ""))), 200);
    assert_eq!(
        code(&answer(port, &request("/?token=ab/cd%20ef==", ""))),
        401,
        "a + is not a space"
    );
    assert_eq!(code(&answer(port, &request("/?token=ab/cd+ef=", ""))), 401);
    let cookie = header_of(&first, "set-cookie").expect("the first load sets the token's cookie");
    assert!(
        cookie.contains("HttpOnly")
            && cookie.contains("SameSite=Strict")
            && !cookie.contains("Secure"),
        "{cookie}"
    );
    let pair = cookie.split(';').next().unwrap();
    assert!(pair.starts_with(&format!("dirloco_token_{port}=")), "{pair}");
    // What the page loads next carries only the cookie: its assets, its JSON, its event stream.
    for path in [
        "/style.css",
        "/app.js",
        "/api/overview",
        "/api/cluster",
        "/files/spider9_t20_s1/config.toml",
    ] {
        assert_eq!(
            code(&answer(port, &request(path, &format!("Cookie: other=1; {pair}\r\n")))),
            200,
            "{path} with the cookie"
        );
        assert_eq!(code(&answer(port, &request(path, ""))), 401, "{path} without it");
    }
    assert_eq!(
        code(&answer(
            port,
            &request("/api/overview", "Cookie: dirloco_token_1=ab%2Fcd%2Bef%3D%3D\r\n")
        )),
        401,
        "another dashboard's cookie"
    );
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    stream.write_all(request("/api/events", &format!("Cookie: {pair}\r\n")).as_bytes()).unwrap();
    let mut head = [0u8; 512];
    let n = stream.read(&mut head).unwrap();
    assert!(
        String::from_utf8_lossy(&head[..n]).starts_with("HTTP/1.1 200"),
        "{}",
        String::from_utf8_lossy(&head[..n])
    );
    // The page drops the token from the address bar and sends no Referer.
    assert!(
        include_str!("../../coordinator/dashboard/src/page/app.js")
            .contains("history.replaceState")
    );
    assert_eq!(header_of(&first, "referrer-policy"), Some("no-referrer"));
}

#[test]
fn every_answer_carries_security_headers_and_a_loopback_bind_checks_the_host() {
    let dir = scratch("dashboard-headers");
    let out = synthetic_suite(&dir);
    let (_server, port) = dashboard(&dir, &out, None, "headers");
    for path in [
        "/",
        "/app.js",
        "/api/overview",
        "/files/spider9_t20_s1/config.toml",
        "/files/missing",
        "/files/../x",
    ] {
        let a = answer(port, &request(path, ""));
        assert_eq!(header_of(&a, "x-content-type-options"), Some("nosniff"), "{path}: {a}");
        assert!(
            header_of(&a, "content-security-policy")
                .is_some_and(|p| p.contains("default-src 'none'")),
            "{path}"
        );
        assert_eq!(header_of(&a, "referrer-policy"), Some("no-referrer"), "{path}");
    }
    let files = answer(port, &request("/files/spider9_t20_s1/config.toml", ""));
    assert!(
        header_of(&files, "content-security-policy").unwrap().starts_with("sandbox"),
        "a folder's HTML or SVG runs sandboxed"
    );
    // DNS rebinding: another name that points here is refused; an ssh -L tunnel's is not.
    for host in [
        "attacker.example",
        "attacker.example:80",
        "localhost.attacker.example",
        "127.0.0.1.nip.io",
    ] {
        let a = answer(
            port,
            &format!("GET /api/overview HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"),
        );
        assert_eq!(code(&a), 421, "Host: {host}");
    }
    for host in
        ["localhost", &format!("localhost:{port}"), "127.0.0.1:1", "[::1]:8080", "LOCALHOST"]
    {
        let a = answer(
            port,
            &format!("GET /api/overview HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"),
        );
        assert_eq!(code(&a), 200, "Host: {host}");
    }
    // Another site's page may link to the dashboard, not use it (an <img src> of a replay).
    assert_eq!(
        code(&answer(
            port,
            &request(
                "/viewer?name=spider9_t20_s1",
                "Sec-Fetch-Site: cross-site\r\nSec-Fetch-Mode: no-cors\r\n"
            )
        )),
        403
    );
    assert_eq!(
        code(&answer(
            port,
            &request("/api/overview", "Sec-Fetch-Site: cross-site\r\nSec-Fetch-Mode: cors\r\n")
        )),
        403
    );
    assert_eq!(
        code(&answer(
            port,
            &request("/", "Sec-Fetch-Site: cross-site\r\nSec-Fetch-Mode: navigate\r\n")
        )),
        200
    );
    assert_eq!(
        code(&answer(port, &request("/api/overview", "Sec-Fetch-Site: same-origin\r\n"))),
        200
    );
}

#[test]
fn a_damaged_run_is_marked_and_the_rest_of_the_folder_shows() {
    let dir = scratch("dashboard-damaged");
    let out = synthetic_suite(&dir);
    // What a killed run leaves: its last line cut.
    let cut = out.join("gecko7_t0_s3/generations.csv");
    let text = std::fs::read_to_string(&cut).unwrap();
    std::fs::write(&cut, format!("{text}7,0.5,0.2")).unwrap();
    std::fs::write(out.join("babyA_t40_s5/config.toml"), "robot = [unclosed").unwrap();
    // Nested folders and compressed dispatch logs, as committed results keep them.
    let nested = out.join("relearned_final/learned/spider9_t20_s1");
    std::fs::create_dir_all(&nested).unwrap();
    std::fs::copy(out.join("spider9_t20_s1/config.toml"), nested.join("config.toml")).unwrap();
    std::fs::copy(out.join("spider9_t20_s1/generations.csv"), nested.join("generations.csv"))
        .unwrap();
    let log = "job,generation,individual,worker,attempt,outcome,wall_seconds\n0,0,0,w1,1,accepted,0.5\n1,0,1,w1,1,accepted,0.7\n2,0,2,w1,1,cached,0\n";
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(nested.join("dispatch.csv.gz")).unwrap(),
        flate2::Compression::default(),
    );
    gz.write_all(log.as_bytes()).unwrap();
    gz.finish().unwrap();
    let (_server, port) = dashboard(&dir, &out, None, "damaged");
    let a = answer(port, &request("/api/overview", ""));
    assert_eq!(code(&a), 200, "{a}");
    let overview: Value = serde_json::from_str(a.split("\r\n\r\n").nth(1).unwrap()).unwrap();
    let runs = overview["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 226, "the 225 runs and the nested one");
    let row = |name: &str| {
        runs.iter()
            .find(|r| r["name"] == json!(name))
            .unwrap_or_else(|| panic!("no row {name}"))
            .clone()
    };
    for name in ["gecko7_t0_s3", "babyA_t40_s5"] {
        let r = row(name);
        assert_eq!(r["state"], json!("damaged"), "{r}");
        let reason = r["reason"].as_str().unwrap();
        assert!(
            !reason.contains(&dir.display().to_string()),
            "the reason names no path outside the folder: {reason}"
        );
    }
    assert!(row("gecko7_t0_s3")["reason"].as_str().unwrap().contains("generations.csv"));
    assert_eq!(
        row("gecko7_t0_s3")["robot"],
        json!("gecko7"),
        "a damaged run keeps its place in the grid"
    );
    assert_eq!(
        row("relearned_final/learned/spider9_t20_s1")["state"],
        row("spider9_t20_s1")["state"],
        "the nested copy reads as its original"
    );
    assert_eq!(runs.iter().filter(|r| r["state"] == json!("damaged")).count(), 2);
    // The chosen damaged run answers with its reason, no host path in it.
    let damaged = answer(port, &request("/api/run?name=gecko7_t0_s3", ""));
    assert_eq!(code(&damaged), 422);
    assert!(!damaged.contains(&dir.display().to_string()), "{damaged}");
    let cluster = answer(port, &request("/api/cluster", ""));
    let cluster: Value = serde_json::from_str(cluster.split("\r\n\r\n").nth(1).unwrap()).unwrap();
    assert_eq!(cluster["runs"], json!(1), "the nested run's compressed log: {cluster}");
    assert_eq!(cluster["workers"][0]["accepted"], json!(2));
    assert_eq!(cluster["cached"], json!(1));
}

#[test]
fn a_replay_is_made_in_memory_once_and_writes_nothing() {
    let dir = scratch("dashboard-replay");
    let runs = dir.join("runs");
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
    .chain([runs.display().to_string()])
    .collect();
    Proc::start("run", &bin("coordinator"), &args, &dir.join("run.log"))
        .wait_success(Duration::from_secs(120));
    let _ = std::fs::remove_file(runs.join("spider9_t20_s2/best/viewer.html"));
    let (server, port) = dashboard(&dir, &runs, None, "replay");
    // The old scratch file's name, a link to a victim: nothing may follow it.
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "keep me").unwrap();
    for n in 0..8 {
        let _ = std::os::unix::fs::symlink(
            &victim,
            dir.join("tmp").join(format!("dirloco-dashboard-viewer-{}-{n}.html", server.pid())),
        );
    }
    let before: Vec<_> =
        std::fs::read_dir(dir.join("tmp")).unwrap().map(|e| e.unwrap().file_name()).collect();
    // Six at once: one simulation; the rest wait for it or are told to come back.
    let answers: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..6)
            .map(|_| s.spawn(|| answer(port, &request("/viewer?name=spider9_t20_s2", ""))))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for a in &answers {
        assert!(matches!(code(a), 200 | 503), "{a}");
    }
    let made = answers.iter().find(|a| code(a) == 200).expect("a replay");
    assert!(made.len() > 10_000 && made.contains("<script"), "the replay page");
    assert!(
        header_of(made, "content-security-policy").unwrap().starts_with("sandbox allow-scripts")
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
    let after: Vec<_> =
        std::fs::read_dir(dir.join("tmp")).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(before, after, "nothing written to the temp folder");
    assert!(!runs.join("spider9_t20_s2/best/viewer.html").exists(), "nor into the run");
    // Again: from memory, the same page.
    let again = answer(port, &request("/viewer?name=spider9_t20_s2", ""));
    assert_eq!(again.split("\r\n\r\n").nth(1), made.split("\r\n\r\n").nth(1));
}

/// The dashboard's resident memory (kB) and CPU seconds so far, from /proc.
fn usage(pid: i32) -> (u64, f64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let rss = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(0);
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let fields: Vec<&str> =
        stat.rsplit_once(')').map_or("", |(_, rest)| rest).split_whitespace().collect();
    let ticks: f64 = fields.get(11).and_then(|u| u.parse::<f64>().ok()).unwrap_or(0.0)
        + fields.get(12).and_then(|s| s.parse::<f64>().ok()).unwrap_or(0.0);
    (rss, ticks / 100.0)
}

/// A flood of 500 event streams and 200 connections that send their request head slowly:
/// the streams beyond the cap are refused with a 503, the slow connections are closed after
/// the head timeout, and the overview still answers. The figures printed go to BENCHMARKS.md
/// (with `DIRLOCO_FLOOD_FOLDER=docs/results/evolution`); memory is the pass condition, not time.
#[test]
fn a_flood_of_streams_and_slow_connections_is_refused_or_closed() {
    let dir = scratch("dashboard-flood");
    let folder = std::env::var_os("DIRLOCO_FLOOD_FOLDER")
        .map_or_else(|| synthetic_suite(&dir), PathBuf::from);
    let (server, port) = dashboard(&dir, &folder, None, "flood");
    assert_eq!(code(&answer(port, &request("/api/overview", ""))), 200);
    let (rss0, cpu0) = usage(server.pid());
    let mut slow = Vec::new();
    for _ in 0..200 {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.write_all(b"GET /api/overview HTTP/1.1\r\nHost: 127.0.0.1\r\n").unwrap();
        slow.push(s);
    }
    let (mut open, mut refused) = (Vec::new(), 0);
    for _ in 0..500 {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        s.write_all(request("/api/events", "").replace("Connection: close\r\n", "").as_bytes())
            .unwrap();
        let mut head = [0u8; 64];
        let n = s.read(&mut head).unwrap_or(0);
        match code(&String::from_utf8_lossy(&head[..n])) {
            200 => open.push(s),
            503 => refused += 1,
            other => panic!("an event stream got {other}"),
        }
    }
    let started = Instant::now();
    let overview = answer(port, &request("/api/overview", ""));
    let during = started.elapsed();
    assert_eq!(code(&overview), 200, "the overview during the flood");
    std::thread::sleep(Duration::from_secs(3));
    let (rss1, cpu1) = usage(server.pid());
    // The slow connections are closed by the server once the head timeout has passed.
    std::thread::sleep(Duration::from_secs(10));
    let mut closed = 0;
    for s in &mut slow {
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut b = [0u8; 256];
        loop {
            match s.read(&mut b) {
                Ok(0) => break closed += 1,
                Ok(_) => continue,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    break;
                }
                Err(_) => break closed += 1,
            }
        }
    }
    eprintln!(
        "flood on {}: {} event streams open, {refused} refused; {closed} of 200 slow connections closed by the server; overview in {} ms during it; memory {} -> {} MB; CPU {:.2} s over the flood and 3 s after",
        folder.display(),
        open.len(),
        during.as_millis(),
        rss0 / 1024,
        rss1 / 1024,
        cpu1 - cpu0
    );
    assert_eq!(open.len(), 32, "the stream cap");
    assert_eq!(refused, 468);
    assert_eq!(closed, 200, "every slow connection closed");
    assert!(rss1 < rss0 + 64 * 1024, "memory grew from {rss0} kB to {rss1} kB");
    assert_eq!(code(&answer(port, &request("/api/overview", ""))), 200);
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
