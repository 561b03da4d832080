//! The dashboard's HTTP server: the page and its assets (compiled in, so it needs no
//! network), the JSON the page reads, files of the folder, the replay of a run's best gait,
//! and a stream of server-sent events that says when the folder changed. Read-only: no route
//! writes anything, anywhere.
//!
//! A browser reaches it, so every web page the user opens does too (issue 36). Hence: every
//! answer carries security headers; a loopback bind answers only to loopback host names (DNS
//! rebinding); a request from another site is refused; with a token every request carries it
//! (the first load's `?token=` becomes a cookie); connections, event streams and replays are
//! capped with a clear refusal; a connection that sends no whole request head within
//! [`HEAD_TIMEOUT`] is closed.

use super::data;
use axum::Router;
use axum::extract::{Query, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use std::collections::{HashMap, VecDeque};
use std::net::SocketAddr;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};
use tokio::sync::{Semaphore, watch};

const INDEX: &str = include_str!("page/index.html");
const APP: &str = include_str!("page/app.js");
const STYLE: &str = include_str!("page/style.css");

/// The environment variable a token is read from (not the command line, where `ps` shows it).
pub const TOKEN_VARIABLE: &str = "DIRLOCO_DASHBOARD_TOKEN";

/// How often the folder is looked at for changes while a page listens: a generation's end
/// shows within this and one fetch.
const POLL: Duration = Duration::from_millis(400);

/// Connections served at once; beyond, a connection gets a 503 and is closed. Inside `run
/// --dashboard` they share the run's file limit, so this stays far below it.
pub const MAX_CONNECTIONS: usize = 256;
/// Event streams (open pages) at once.
pub const MAX_STREAMS: usize = 32;
/// A connection must send a whole request head within this, also between requests: a slow
/// or idle client does not hold a connection for ever.
pub const HEAD_TIMEOUT: Duration = Duration::from_secs(10);
/// Replays kept in memory, and replay requests that may wait for the one being made (a
/// replay simulates the run's best controller: about a CPU second).
const REPLAYS_KEPT: usize = 8;
const REPLAYS_WAITING: usize = 4;

pub use runs::run::pool::Live;

/// Where the dashboard listens and the token it asks for.
#[derive(Clone, Debug)]
pub struct DashboardOptions {
    pub bind: SocketAddr,
    pub token: Option<String>,
}

impl DashboardOptions {
    /// The options for `bind`, with the token of `token_file` or of [`TOKEN_VARIABLE`]; refused
    /// beyond loopback without one.
    pub fn new(bind: SocketAddr, token_file: Option<&Path>) -> anyhow::Result<DashboardOptions> {
        let token = match token_file {
            Some(path) => Some(
                std::fs::read_to_string(path)
                    .map_err(|e| {
                        anyhow::anyhow!("reading the dashboard token {}: {e}", path.display())
                    })?
                    .trim()
                    .to_string(),
            ),
            None => std::env::var(TOKEN_VARIABLE).ok().map(|t| t.trim().to_string()),
        };
        let token = token.filter(|t| !t.is_empty());
        if !bind.ip().is_loopback() && token.is_none() {
            anyhow::bail!(
                "the dashboard on {bind} would be open to every host that reaches it: set {TOKEN_VARIABLE} or give --dashboard-token-file FILE, or bind 127.0.0.1 and reach it with `ssh -L 8080:127.0.0.1:PORT host`"
            );
        }
        Ok(DashboardOptions { bind, token })
    }
}

/// A running dashboard; dropping it stops the server.
pub struct Dashboard {
    pub addr: SocketAddr,
    url: String,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
    cpu: Arc<AtomicU64>,
    process_at_start: f64,
}

#[derive(Clone)]
struct Shared {
    root: Arc<PathBuf>,
    token: Option<Arc<str>>,
    /// The token's cookie, named by port: two dashboards on one host keep their own.
    cookie: Arc<str>,
    /// On a loopback bind, the host names a request may name (else any).
    hosts: Option<Arc<Vec<String>>>,
    live: Option<Live>,
    /// CPU time of the dashboard's work (ns): its thread's, and the reads it hands to the
    /// blocking pool, so that its cost beside a run can be told.
    cpu: Arc<AtomicU64>,
    /// What the one watcher of the folder last saw; every event stream subscribes to it.
    signal: Arc<watch::Sender<Signal>>,
    streams: Arc<Semaphore>,
    replays: Arc<Replays>,
}

/// The folder's version and the live cluster's latest state, as the watcher last saw them.
#[derive(Clone, Default)]
struct Signal {
    version: u64,
    live: Option<Arc<str>>,
    /// Counts the live states sent, so a stream sends each once.
    live_seq: u64,
}

fn add_cpu(cpu: &AtomicU64, seconds: f64) {
    cpu.fetch_add((seconds.max(0.0) * 1e9) as u64, Ordering::Relaxed);
}

impl Dashboard {
    /// Serves `root` (a run, a suite, an evolution, or a folder of them) on its own thread.
    pub fn start(
        root: &Path,
        options: DashboardOptions,
        live: Option<Live>,
    ) -> anyhow::Result<Dashboard> {
        let root = root
            .canonicalize()
            .map_err(|e| anyhow::anyhow!("the dashboard's folder {}: {e}", root.display()))?;
        // Bound here, so that a port in use is an error now and port 0 is known at once.
        let listener = std::net::TcpListener::bind(options.bind)
            .map_err(|e| anyhow::anyhow!("the dashboard cannot listen on {}: {e}", options.bind))?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let host = if addr.ip().is_unspecified() {
            "127.0.0.1".to_string()
        } else {
            addr.ip().to_string()
        };
        let host =
            if addr.is_ipv6() && !addr.ip().is_unspecified() { format!("[{host}]") } else { host };
        let url = match &options.token {
            Some(_) => format!("http://{host}:{}/?token=<the token>", addr.port()),
            None => format!("http://{host}:{}/", addr.port()),
        };
        let hosts = addr.ip().is_loopback().then(|| {
            Arc::new(vec![
                "localhost".to_string(),
                "127.0.0.1".to_string(),
                "[::1]".to_string(),
                host.to_ascii_lowercase(),
            ])
        });
        let cpu = Arc::new(AtomicU64::new(0));
        let shared = Shared {
            root: Arc::new(root),
            token: options.token.map(Arc::from),
            cookie: Arc::from(format!("dirloco_token_{}", addr.port())),
            hosts,
            live,
            cpu: cpu.clone(),
            signal: Arc::new(watch::Sender::new(Signal::default())),
            streams: Arc::new(Semaphore::new(MAX_STREAMS)),
            replays: Arc::new(Replays::default()),
        };
        let thread_cpu = cpu.clone();
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let thread =
            std::thread::Builder::new().name("dirloco-dashboard".into()).spawn(move || {
                // One thread: the dashboard must cost the run next to nothing.
                let runtime = match tokio::runtime::Builder::new_current_thread()
                    .thread_name("dirloco-dashboard")
                    .enable_all()
                    .build()
                {
                    Ok(r) => r,
                    Err(e) => return tracing::error!("the dashboard's runtime: {e}"),
                };
                runtime.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => return tracing::error!("the dashboard's listener: {e}"),
                    };
                    tokio::spawn(watch_folder(shared.clone()));
                    // Not a graceful shutdown: a page left open holds its event stream for ever,
                    // and the run that served it must not wait for it.
                    tokio::select! {
                        () = serve(listener, router(shared)) => {}
                        _ = stopped => {}
                    }
                });
                runtime.shutdown_timeout(Duration::from_secs(1));
                add_cpu(&thread_cpu, sim::cpu::thread_seconds().unwrap_or(0.0));
            })?;
        let process_at_start = sim::cpu::process_seconds().unwrap_or(0.0);
        Ok(Dashboard { addr, url, stop: Some(stop), thread: Some(thread), cpu, process_at_start })
    }

    /// The page's address (with a placeholder for the token, which is never printed).
    pub fn url(&self) -> &str {
        &self.url
    }

    /// The dashboard's CPU seconds so far (its server thread's only once it has stopped).
    fn cpu_seconds(&self) -> f64 {
        self.cpu.load(Ordering::Relaxed) as f64 * 1e-9
    }
}

impl Drop for Dashboard {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        // What the dashboard cost beside the work it watched (BENCHMARKS.md quotes it).
        let process = sim::cpu::process_seconds().unwrap_or(0.0) - self.process_at_start;
        let own = self.cpu_seconds();
        tracing::info!(
            "the dashboard used {own:.3} s of CPU, {:.2}% of this process's {process:.1} s while it served",
            100.0 * own / process.max(1e-9)
        );
    }
}

/// Accepts connections for ever, at most [`MAX_CONNECTIONS`] at once, each closed if its
/// request head is slower than [`HEAD_TIMEOUT`]. Written out (not `axum::serve`) because
/// axum's server sets neither a limit nor a timeout.
async fn serve(listener: tokio::net::TcpListener, router: Router) {
    let open = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    loop {
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            Err(e) => {
                // Out of file descriptors, most likely: wait for some to close.
                tracing::warn!("the dashboard could not accept a connection: {e}");
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            }
        };
        let Ok(permit) = open.clone().try_acquire_owned() else {
            tokio::spawn(refuse(stream));
            continue;
        };
        let service = hyper_util::service::TowerToHyperService::new(router.clone());
        tokio::spawn(async move {
            let _permit = permit;
            let mut http = hyper::server::conn::http1::Builder::new();
            http.timer(hyper_util::rt::TokioTimer::new())
                .header_read_timeout(HEAD_TIMEOUT)
                .max_buf_size(64 * 1024);
            // A client that goes away or times out ends its connection: nothing to report.
            let _ = http.serve_connection(hyper_util::rt::TokioIo::new(stream), service).await;
        });
    }
}

/// A clear answer to a connection beyond the limit, then closed.
async fn refuse(stream: tokio::net::TcpStream) {
    let body = format!(
        "the dashboard serves at most {MAX_CONNECTIONS} connections at once; try again later\n"
    );
    let answer = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: text/plain; charset=utf-8\r\ncontent-length: {}\r\nretry-after: 5\r\nconnection: close\r\n\r\n{body}",
        body.len()
    );
    // One write: a new socket's buffer holds these 200 bytes, and a client that reads
    // nothing gets no more of the server's time.
    if let Ok(Ok(())) = tokio::time::timeout(Duration::from_secs(1), stream.writable()).await {
        let _ = stream.try_write(answer.as_bytes());
    }
}

/// The one watcher of the folder: while a page listens, it looks every [`POLL`] (and asks the
/// live cluster every third time), so the cost does not grow with the pages open.
async fn watch_folder(shared: Shared) {
    let watch = Arc::new(Mutex::new(data::Watch::new(&shared.root)));
    let mut ticks = 0u64;
    loop {
        tokio::time::sleep(POLL).await;
        if shared.signal.receiver_count() == 0 {
            continue;
        }
        ticks += 1;
        let watch = watch.clone();
        let Ok(version) =
            blocking(&shared, move || watch.lock().unwrap_or_else(|p| p.into_inner()).version())
                .await
        else {
            continue;
        };
        let live = if ticks.is_multiple_of(3) {
            shared.live.as_ref().map(|l| Arc::<str>::from(l().to_string()))
        } else {
            None
        };
        shared.signal.send_if_modified(|s| {
            let changed = s.version != version;
            s.version = version;
            if let Some(live) = live {
                s.live = Some(live);
                s.live_seq += 1;
                return true;
            }
            changed
        });
    }
}

fn router(shared: Shared) -> Router {
    Router::new()
        .route("/", get(|| async { asset(INDEX, "text/html; charset=utf-8") }))
        .route("/app.js", get(|| async { asset(APP, "text/javascript; charset=utf-8") }))
        .route("/style.css", get(|| async { asset(STYLE, "text/css; charset=utf-8") }))
        .route("/api/overview", get(overview))
        .route("/api/run", get(run))
        .route("/api/evolution", get(evolution))
        .route("/api/cluster", get(cluster))
        .route("/api/events", get(events))
        .route("/viewer", get(viewer))
        .route("/files/{*path}", get(file))
        .layer(middleware::from_fn_with_state(shared.clone(), guard))
        .with_state(shared)
}

fn asset(text: &'static str, kind: &'static str) -> Response {
    ([(header::CONTENT_TYPE, kind), (header::CACHE_CONTROL, "no-cache")], text).into_response()
}

fn refusal(status: StatusCode, text: impl Into<String>) -> Response {
    // Closed after: a refused client does not keep a connection.
    (
        status,
        [(header::CONTENT_TYPE, "text/plain; charset=utf-8"), (header::CONNECTION, "close")],
        text.into(),
    )
        .into_response()
}

/// The page's own policy: its script, style and the folder's images, from here only.
const PAGE_POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";
/// The replay and the folder's files (HTML, SVG: they may hold scripts): run sandboxed, in an
/// origin of their own, so that they cannot read the dashboard with the user's cookie.
const FILE_POLICY: &str = "sandbox allow-scripts; default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src 'self' data:; frame-ancestors 'none'";

/// Every request passes here: the Host check, the other-site check and the token; every
/// answer, refusals included, leaves with the security headers.
async fn guard(State(shared): State<Shared>, request: Request, next: Next) -> Response {
    let path = request.uri().path().to_string();
    let mut response =
        match admit(&shared, request.headers(), request.uri().query().unwrap_or(""), &path) {
            Ok(from_query) => {
                let mut response = next.run(request).await;
                // The first load's token becomes a cookie, so the address bar can drop it and the
                // page's requests (assets, event stream, replay) carry it without a query.
                if let (true, Some(token)) = (from_query, &shared.token) {
                    let value = percent_encoding::utf8_percent_encode(
                        token,
                        percent_encoding::NON_ALPHANUMERIC,
                    );
                    if let Ok(v) = HeaderValue::from_str(&format!(
                        "{}={value}; Path=/; HttpOnly; SameSite=Strict",
                        shared.cookie
                    )) {
                        response.headers_mut().insert(header::SET_COOKIE, v);
                    }
                }
                response
            }
            Err(refused) => refused,
        };
    let headers = response.headers_mut();
    let policy =
        if path == "/viewer" || path.starts_with("/files/") { FILE_POLICY } else { PAGE_POLICY };
    headers.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(policy));
    headers.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    headers.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    headers.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    headers.insert("cross-origin-resource-policy", HeaderValue::from_static("same-origin"));
    response
}

/// Whether a request may pass; if so, whether its token came in the query.
fn admit(shared: &Shared, headers: &HeaderMap, query: &str, path: &str) -> Result<bool, Response> {
    if let Some(hosts) = &shared.hosts {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok()).map(host_name);
        if !host.is_some_and(|h| hosts.contains(&h)) {
            // DNS rebinding: a page of another site that made its name point here.
            return Err(refusal(
                StatusCode::MISDIRECTED_REQUEST,
                "this dashboard listens on loopback and answers only to localhost, 127.0.0.1 and [::1]: open it by one of those names\n",
            ));
        }
    }
    // A browser says where a request comes from; another site may only link to the page.
    let site = headers.get("sec-fetch-site").and_then(|h| h.to_str().ok()).unwrap_or("");
    let navigation =
        headers.get("sec-fetch-mode").and_then(|h| h.to_str().ok()) == Some("navigate");
    if site == "cross-site" && !(path == "/" && navigation) {
        return Err(refusal(
            StatusCode::FORBIDDEN,
            "a request from another site is refused: open the dashboard's page itself\n",
        ));
    }
    let Some(token) = &shared.token else { return Ok(false) };
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(|t| t.as_bytes().to_vec());
    let in_query = query.split('&').find_map(|kv| kv.strip_prefix("token=")).map(decoded);
    let in_cookie = headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .find_map(|c| c.trim().strip_prefix(&*shared.cookie)?.strip_prefix('=').map(decoded));
    let from_query = bearer.is_none() && in_query.is_some();
    let given = bearer.or(in_query).or(in_cookie).unwrap_or_default();
    if same(&given, token.as_bytes()) {
        Ok(from_query)
    } else {
        Err(refusal(StatusCode::UNAUTHORIZED, "a token is needed: open the page as /?token=…\n"))
    }
}

/// A Host header's name without its port, lower case (`[::1]:8080` → `[::1]`).
fn host_name(host: &str) -> String {
    let host = host.trim().to_ascii_lowercase();
    if host.starts_with('[') {
        return host.split_inclusive(']').next().unwrap_or("").to_string();
    }
    match host.rsplit_once(':') {
        Some((name, port)) if port.bytes().all(|b| b.is_ascii_digit()) => name.to_string(),
        _ => host,
    }
}

/// A query or cookie value, percent-decoded as RFC 3986 says: `%2B` is `+`, and a `+` stays
/// a `+` (it means a space only in HTML forms).
fn decoded(value: &str) -> Vec<u8> {
    percent_encoding::percent_decode_str(value).collect()
}

/// Equal, in a time that does not depend on where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// `relative` inside `root`, or None: no `..`, no absolute path, and no symbolic link that
/// leads out of the folder.
pub fn inside(root: &Path, relative: &str) -> Option<PathBuf> {
    if !plain(relative) {
        return None;
    }
    let joined = root.join(relative).canonicalize().ok()?;
    joined.starts_with(root).then_some(joined)
}

/// Whether `relative` names a place below a folder: only plain names, no `..`, no root.
fn plain(relative: &str) -> bool {
    !relative.contains('\0')
        && Path::new(relative)
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

type Params = Query<HashMap<String, String>>;

/// The folder a `name` parameter names inside the root ("" is the root itself).
fn named(shared: &Shared, params: &HashMap<String, String>) -> Result<PathBuf, Response> {
    let name = params.get("name").map_or("", String::as_str);
    if name.is_empty() {
        return Ok(shared.root.to_path_buf());
    }
    inside(&shared.root, name).filter(|p| p.is_dir()).ok_or_else(|| {
        refusal(StatusCode::NOT_FOUND, format!("no folder {name} in the dashboard's folder\n"))
    })
}

fn json(root: &Path, result: anyhow::Result<serde_json::Value>) -> Response {
    match result {
        Ok(v) => (
            [(header::CONTENT_TYPE, "application/json"), (header::CACHE_CONTROL, "no-cache")],
            v.to_string(),
        )
            .into_response(),
        Err(e) => {
            refusal(StatusCode::UNPROCESSABLE_ENTITY, data::relative_to(root, &format!("{e:#}\n")))
        }
    }
}

/// Runs blocking reads of the folder off the server's one thread of async work, counting
/// their CPU time.
async fn blocking<T: Send + 'static>(
    shared: &Shared,
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<T, Response> {
    let cpu = shared.cpu.clone();
    let timed = move || {
        let start = sim::cpu::thread_seconds().unwrap_or(0.0);
        let out = work();
        add_cpu(&cpu, sim::cpu::thread_seconds().unwrap_or(0.0) - start);
        out
    };
    tokio::task::spawn_blocking(timed)
        .await
        .map_err(|e| refusal(StatusCode::INTERNAL_SERVER_ERROR, format!("{e}\n")))
}

/// `work` on the folder the request's `name` names, off the server's thread; 404 for a name
/// that is no folder inside the root.
async fn in_folder(
    shared: &Shared,
    params: &HashMap<String, String>,
    work: impl FnOnce(PathBuf) -> anyhow::Result<serde_json::Value> + Send + 'static,
) -> Response {
    match named(shared, params) {
        Ok(folder) => {
            let root = shared.root.clone();
            blocking(shared, move || json(&root, work(folder))).await.unwrap_or_else(|r| r)
        }
        Err(r) => r,
    }
}

async fn overview(State(shared): State<Shared>) -> Response {
    in_folder(&shared, &HashMap::new(), |root| data::overview(&root)).await
}

async fn run(State(shared): State<Shared>, Query(params): Params) -> Response {
    in_folder(&shared, &params, |folder| data::run(&folder)).await
}

async fn evolution(State(shared): State<Shared>, Query(params): Params) -> Response {
    in_folder(&shared, &params, |folder| data::evolution(&folder)).await
}

async fn cluster(State(shared): State<Shared>, Query(params): Params) -> Response {
    let live = shared.live.as_ref().map(|l| l());
    in_folder(&shared, &params, move |folder| {
        data::cluster(&folder).map(|mut v| {
            v["live"] = live.unwrap_or(serde_json::Value::Null);
            v
        })
    })
    .await
}

/// Replays made on demand, kept in memory (nothing is written), one made at a time.
struct Replays {
    kept: Mutex<VecDeque<(PathBuf, Stamp, Arc<str>)>>,
    making: Semaphore,
    waiting: AtomicUsize,
}

impl Default for Replays {
    fn default() -> Replays {
        Replays { kept: Mutex::default(), making: Semaphore::new(1), waiting: AtomicUsize::new(0) }
    }
}

/// The sizes and times of the files a replay is made from: a new best makes a new replay.
type Stamp = Vec<(u64, SystemTime)>;

fn stamp(folder: &Path) -> Stamp {
    ["best/controller.json", "best/trajectory.csv", runs::run::CHECKPOINT]
        .iter()
        .map(|f| {
            std::fs::metadata(folder.join(f)).map_or((0, SystemTime::UNIX_EPOCH), |m| {
                (m.len(), m.modified().unwrap_or(SystemTime::UNIX_EPOCH))
            })
        })
        .collect()
}

impl Replays {
    fn get(&self, folder: &Path, stamp: &Stamp) -> Option<Arc<str>> {
        let kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        kept.iter().find(|(f, s, _)| f == folder && s == stamp).map(|(_, _, html)| html.clone())
    }

    fn keep(&self, folder: PathBuf, stamp: Stamp, html: Arc<str>) {
        let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        kept.retain(|(f, _, _)| *f != folder);
        kept.push_back((folder, stamp, html));
        while kept.len() > REPLAYS_KEPT {
            kept.pop_front();
        }
    }
}

/// The replay of a run's best gait: the run's `best/viewer.html` if it has one, else made
/// now from its best controller (or its checkpoint's best so far) and kept in memory.
async fn viewer(State(shared): State<Shared>, Query(params): Params) -> Response {
    let folder = match named(&shared, &params) {
        Ok(f) => f,
        Err(r) => return r,
    };
    let html = |text: Arc<str>| {
        (
            [
                (header::CONTENT_TYPE, "text/html; charset=utf-8"),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            text.to_string(),
        )
            .into_response()
    };
    // Like every file served, only if it lies inside the folder (no link out).
    let written = folder
        .strip_prefix(&*shared.root)
        .ok()
        .and_then(|name| inside(&shared.root, &name.join("best/viewer.html").to_string_lossy()));
    if let Some(f) = written
        && let Ok(made) = tokio::fs::read_to_string(f).await
    {
        return html(Arc::from(made));
    }
    let looked = folder.clone();
    let Ok(now) = blocking(&shared, move || stamp(&looked)).await else {
        return refusal(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the replay's files could not be read\n",
        );
    };
    if let Some(kept) = shared.replays.get(&folder, &now) {
        return html(kept);
    }
    let replays = &shared.replays;
    if replays.waiting.fetch_add(1, Ordering::SeqCst) >= REPLAYS_WAITING {
        replays.waiting.fetch_sub(1, Ordering::SeqCst);
        return refusal(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "{REPLAYS_WAITING} replays are waiting to be made (each simulates a run again): try again in a minute\n"
            ),
        );
    }
    let permit = replays.making.acquire().await;
    replays.waiting.fetch_sub(1, Ordering::SeqCst);
    let Ok(_permit) = permit else {
        return refusal(StatusCode::SERVICE_UNAVAILABLE, "the dashboard is stopping\n");
    };
    // Another request may have made it while this one waited.
    if let Some(kept) = replays.get(&folder, &now) {
        return html(kept);
    }
    let made = folder.clone();
    match blocking(&shared, move || report::viewer::page(&made)).await {
        Ok(Ok(page)) => {
            let text: Arc<str> = Arc::from(page.html);
            replays.keep(folder, now, text.clone());
            html(text)
        }
        Ok(Err(e)) => refusal(
            StatusCode::NOT_FOUND,
            data::relative_to(&shared.root, &format!("no replay of this run: {e:#}\n")),
        ),
        Err(r) => r,
    }
}

async fn file(
    State(shared): State<Shared>,
    axum::extract::Path(path): axum::extract::Path<String>,
) -> Response {
    // The checks touch the disk (canonicalize, lstat): off the server's thread, as reads are.
    let (root, asked) = (shared.root.clone(), path.clone());
    let Ok(found) = blocking(&shared, move || {
        let found = inside(&root, &asked);
        // Outside (by `..`, an absolute path or a link out): refused; inside but absent: missing.
        let outside = !plain(&asked)
            || (found.is_none() && std::fs::symlink_metadata(root.join(&asked)).is_ok());
        (outside, found.filter(|f| f.is_file()))
    })
    .await
    else {
        return refusal(StatusCode::INTERNAL_SERVER_ERROR, "the file could not be looked up\n");
    };
    let found = match found {
        (true, _) => {
            return refusal(
                StatusCode::FORBIDDEN,
                "only files inside the dashboard's folder are served\n",
            );
        }
        (false, None) => return refusal(StatusCode::NOT_FOUND, format!("no file {path}\n")),
        (false, Some(found)) => found,
    };
    let kind = match found.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "png" => "image/png",
        "svg" => "image/svg+xml",
        "html" => "text/html; charset=utf-8",
        "json" => "application/json",
        "csv" | "md" | "toml" | "txt" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    };
    match tokio::fs::read(&found).await {
        Ok(bytes) => (
            [
                (header::CONTENT_TYPE, HeaderValue::from_static(kind)),
                (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
            ],
            bytes,
        )
            .into_response(),
        Err(e) => refusal(StatusCode::NOT_FOUND, format!("{path}: {e}\n")),
    }
}

/// `change` whenever the folder's data files change (the page then fetches again), and
/// with a live cluster `cluster` about once a second; at most [`MAX_STREAMS`] at once.
async fn events(State(shared): State<Shared>) -> Response {
    let Ok(permit) = shared.streams.clone().try_acquire_owned() else {
        return refusal(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "the dashboard serves at most {MAX_STREAMS} open pages at once: close one and reload\n"
            ),
        );
    };
    struct Listening {
        signal: watch::Receiver<Signal>,
        version: Option<u64>,
        live_seq: u64,
        _permit: tokio::sync::OwnedSemaphorePermit,
    }
    let start = Listening {
        signal: shared.signal.subscribe(),
        version: None,
        live_seq: 0,
        _permit: permit,
    };
    let stream = futures_util::stream::unfold(start, |mut l| async move {
        loop {
            let now = l.signal.borrow_and_update().clone();
            // The first event is always a change: the page's first fetch waits for it.
            if l.version != Some(now.version) {
                l.version = Some(now.version);
                return Some((
                    Ok::<Event, std::convert::Infallible>(
                        Event::default().event("change").data(now.version.to_string()),
                    ),
                    l,
                ));
            }
            if let Some(live) = now.live.filter(|_| now.live_seq != l.live_seq) {
                l.live_seq = now.live_seq;
                return Some((Ok(Event::default().event("cluster").data(&*live)), l));
            }
            l.signal.changed().await.ok()?;
        }
    });
    Sse::new(stream).keep_alive(KeepAlive::default()).into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_paths_inside_the_folder_are_served() {
        let root = std::env::temp_dir().join(format!("dirloco-inside-{}", std::process::id()));
        std::fs::create_dir_all(root.join("run/best")).unwrap();
        std::fs::write(root.join("run/best/a.csv"), "x").unwrap();
        let root = root.canonicalize().unwrap();
        assert_eq!(inside(&root, "run/best/a.csv"), Some(root.join("run/best/a.csv")));
        for bad in
            ["../etc/passwd", "run/../../x", "/etc/passwd", "run/best/a.csv\0", "run/missing.csv"]
        {
            assert_eq!(inside(&root, bad), None, "{bad}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("/etc", root.join("run/out")).unwrap();
            assert_eq!(inside(&root, "run/out/hostname"), None, "a link out of the folder");
        }
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn beyond_loopback_a_token_is_needed() {
        let exposed: SocketAddr = "0.0.0.0:0".parse().unwrap();
        let file = std::env::temp_dir().join(format!("dirloco-token-{}", std::process::id()));
        std::fs::write(&file, " s3cret\n").unwrap();
        assert_eq!(
            DashboardOptions::new(exposed, Some(&file)).unwrap().token.as_deref(),
            Some("s3cret")
        );
        std::fs::write(&file, "\n").unwrap();
        if std::env::var(TOKEN_VARIABLE).is_err() {
            let refused = DashboardOptions::new(exposed, Some(&file)).unwrap_err().to_string();
            assert!(refused.contains(TOKEN_VARIABLE) && refused.contains("ssh -L"), "{refused}");
        }
        assert!(DashboardOptions::new("127.0.0.1:0".parse().unwrap(), None).is_ok());
        let _ = std::fs::remove_file(file);
        assert!(same(b"abc", b"abc") && !same(b"abc", b"abd") && !same(b"abc", b"ab"));
    }

    #[test]
    fn a_token_is_percent_decoded_and_a_plus_stays_a_plus() {
        assert_eq!(decoded("ab%2Fcd%2Bef%3D%3D"), b"ab/cd+ef==");
        assert_eq!(decoded("ab/cd+ef=="), b"ab/cd+ef==");
        assert_eq!(decoded("a+b"), b"a+b");
        assert_eq!(decoded("%zz"), b"%zz", "a bad escape stays as it is, and so does not match");
    }

    #[test]
    fn a_host_is_named_without_its_port() {
        for (host, name) in [
            ("localhost:8080", "localhost"),
            ("LOCALHOST", "localhost"),
            ("127.0.0.1:1", "127.0.0.1"),
            ("[::1]:8080", "[::1]"),
            ("[::1]", "[::1]"),
            ("attacker.example", "attacker.example"),
            ("localhost.attacker.example:80", "localhost.attacker.example"),
        ] {
            assert_eq!(host_name(host), name, "{host}");
        }
    }

    #[test]
    fn a_paths_prefix_is_cut_from_errors() {
        assert_eq!(
            data::relative_to(
                Path::new("/home/u/runs"),
                "reading /home/u/runs/a/generations.csv: bad"
            ),
            "reading a/generations.csv: bad"
        );
    }
}
