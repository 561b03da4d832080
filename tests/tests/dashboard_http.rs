//! The dashboard's HTTP server as an attacker meets it: a path outside the folder, a malformed
//! request and a missing token are refused with the right status; the token is
//! percent-decoded and becomes a cookie; every answer carries the security headers and a
//! loopback bind checks the host; a damaged run is marked; a replay is made in memory and
//! writes nothing; floods of streams and slow connections are refused or closed.

use harness::dashboards::*;
use harness::*;
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::time::{Duration, Instant};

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
