//! The dashboard's HTTP server: the page and its assets (compiled in, so it needs no
//! network), the JSON the page reads, files of the folder, and a stream of server-sent events
//! that says when the folder changed. Read-only: no route writes anything into the folder.

use super::data;
use axum::Router;
use axum::extract::{Query, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

const INDEX: &str = include_str!("page/index.html");
const APP: &str = include_str!("page/app.js");
const STYLE: &str = include_str!("page/style.css");

/// The environment variable a token is read from (not the command line, where `ps` shows it).
pub const TOKEN_VARIABLE: &str = "DIRLOCO_DASHBOARD_TOKEN";

/// How often the folder is looked at for changes while a page listens: a generation's end
/// shows within this and one fetch.
const POLL: Duration = Duration::from_millis(400);

pub use crate::cluster::Live;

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
            Some(path) => Some(std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("reading the dashboard token {}: {e}", path.display()))?.trim().to_string()),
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
    cpu: Arc<std::sync::atomic::AtomicU64>,
    process_at_start: f64,
}

#[derive(Clone)]
struct Shared {
    root: Arc<PathBuf>,
    token: Option<Arc<str>>,
    live: Option<Live>,
    /// CPU time of the dashboard's work (ns): its thread's, and the reads it hands to the
    /// blocking pool, so that its cost beside a run can be told.
    cpu: Arc<std::sync::atomic::AtomicU64>,
}

fn add_cpu(cpu: &std::sync::atomic::AtomicU64, seconds: f64) {
    cpu.fetch_add((seconds.max(0.0) * 1e9) as u64, std::sync::atomic::Ordering::Relaxed);
}

impl Dashboard {
    /// Serves `root` (a run, a suite, an evolution, or a folder of them) on its own thread.
    pub fn start(root: &Path, options: DashboardOptions, live: Option<Live>) -> anyhow::Result<Dashboard> {
        let root = root.canonicalize().map_err(|e| anyhow::anyhow!("the dashboard's folder {}: {e}", root.display()))?;
        // Bound here, so that a port in use is an error now and port 0 is known at once.
        let listener = std::net::TcpListener::bind(options.bind).map_err(|e| anyhow::anyhow!("the dashboard cannot listen on {}: {e}", options.bind))?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let host = if addr.ip().is_unspecified() { "127.0.0.1".to_string() } else { addr.ip().to_string() };
        let host = if addr.is_ipv6() && !addr.ip().is_unspecified() { format!("[{host}]") } else { host };
        let url = match &options.token {
            Some(_) => format!("http://{host}:{}/?token=<the token>", addr.port()),
            None => format!("http://{host}:{}/", addr.port()),
        };
        let cpu = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let shared = Shared { root: Arc::new(root), token: options.token.map(Arc::from), live, cpu: cpu.clone() };
        let thread_cpu = cpu.clone();
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::Builder::new().name("dirloco-dashboard".into()).spawn(move || {
            // One thread: the dashboard must cost the run next to nothing.
            let runtime = match tokio::runtime::Builder::new_current_thread().thread_name("dirloco-dashboard").enable_all().build() {
                Ok(r) => r,
                Err(e) => return tracing::error!("the dashboard's runtime: {e}"),
            };
            runtime.block_on(async move {
                let listener = match tokio::net::TcpListener::from_std(listener) {
                    Ok(l) => l,
                    Err(e) => return tracing::error!("the dashboard's listener: {e}"),
                };
                // Not a graceful shutdown: a page left open holds its event stream for ever,
                // and the run that served it must not wait for it.
                tokio::select! {
                    served = axum::serve(listener, router(shared)).into_future() => {
                        if let Err(e) = served {
                            tracing::error!("the dashboard stopped: {e}");
                        }
                    }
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
        self.cpu.load(std::sync::atomic::Ordering::Relaxed) as f64 * 1e-9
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
        tracing::info!("the dashboard used {own:.3} s of CPU, {:.2}% of this process's {process:.1} s while it served", 100.0 * own / process.max(1e-9));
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
        .layer(middleware::from_fn_with_state(shared.clone(), authorise))
        .with_state(shared)
}

fn asset(text: &'static str, kind: &'static str) -> Response {
    ([(header::CONTENT_TYPE, kind), (header::CACHE_CONTROL, "no-cache")], text).into_response()
}

/// With a token, every request carries it: as `Authorization: Bearer …` or `?token=…` (the
/// page passes it on, and an event stream cannot set headers).
async fn authorise(State(shared): State<Shared>, request: Request, next: Next) -> Response {
    let Some(token) = &shared.token else { return next.run(request).await };
    let bearer = request.headers().get(header::AUTHORIZATION).and_then(|v| v.to_str().ok()).and_then(|v| v.strip_prefix("Bearer "));
    let query = request.uri().query().unwrap_or("");
    let in_query = query.split('&').filter_map(|kv| kv.strip_prefix("token=")).next();
    let given = bearer.or(in_query).unwrap_or("");
    if same(given.as_bytes(), token.as_bytes()) {
        next.run(request).await
    } else {
        (StatusCode::UNAUTHORIZED, "a token is needed: open the page as /?token=…\n").into_response()
    }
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
    !relative.contains('\0') && Path::new(relative).components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

type Params = Query<HashMap<String, String>>;

/// The folder a `name` parameter names inside the root ("" is the root itself).
fn named(shared: &Shared, params: &HashMap<String, String>) -> Result<PathBuf, Response> {
    let name = params.get("name").map_or("", String::as_str);
    if name.is_empty() {
        return Ok(shared.root.to_path_buf());
    }
    inside(&shared.root, name).filter(|p| p.is_dir()).ok_or_else(|| (StatusCode::NOT_FOUND, format!("no folder {name} in the dashboard's folder\n")).into_response())
}

fn json(result: anyhow::Result<serde_json::Value>) -> Response {
    match result {
        Ok(v) => ([(header::CONTENT_TYPE, "application/json"), (header::CACHE_CONTROL, "no-cache")], v.to_string()).into_response(),
        Err(e) => (StatusCode::UNPROCESSABLE_ENTITY, format!("{e:#}\n")).into_response(),
    }
}

/// Runs blocking reads of the folder off the server's one thread of async work, counting
/// their CPU time.
async fn blocking<T: Send + 'static>(shared: &Shared, work: impl FnOnce() -> T + Send + 'static) -> Result<T, Response> {
    let cpu = shared.cpu.clone();
    let timed = move || {
        let start = sim::cpu::thread_seconds().unwrap_or(0.0);
        let out = work();
        add_cpu(&cpu, sim::cpu::thread_seconds().unwrap_or(0.0) - start);
        out
    };
    tokio::task::spawn_blocking(timed).await.map_err(|e| (StatusCode::INTERNAL_SERVER_ERROR, format!("{e}\n")).into_response())
}

/// `work` on the folder the request's `name` names, off the server's thread; 404 for a name
/// that is no folder inside the root.
async fn in_folder(shared: &Shared, params: &HashMap<String, String>, work: impl FnOnce(PathBuf) -> Response + Send + 'static) -> Response {
    match named(shared, params) {
        Ok(folder) => blocking(shared, move || work(folder)).await.unwrap_or_else(|r| r),
        Err(r) => r,
    }
}

async fn overview(State(shared): State<Shared>) -> Response {
    in_folder(&shared, &HashMap::new(), |root| json(data::overview(&root))).await
}

async fn run(State(shared): State<Shared>, Query(params): Params) -> Response {
    in_folder(&shared, &params, |folder| json(data::run(&folder))).await
}

async fn evolution(State(shared): State<Shared>, Query(params): Params) -> Response {
    in_folder(&shared, &params, |folder| json(data::evolution(&folder))).await
}

async fn cluster(State(shared): State<Shared>, Query(params): Params) -> Response {
    let live = shared.live.as_ref().map(|l| l());
    in_folder(&shared, &params, move |folder| {
        json(data::cluster(&folder).map(|mut v| {
            v["live"] = live.unwrap_or(serde_json::Value::Null);
            v
        }))
    })
    .await
}

/// The replay of a run's best gait, made on demand (the run's `best/viewer.html` if it has
/// one; else simulated now into a scratch file, so nothing is written into the folder).
async fn viewer(State(shared): State<Shared>, Query(params): Params) -> Response {
    in_folder(&shared, &params, |folder| {
        let made = folder.join("best/viewer.html");
        let page = if made.is_file() {
            std::fs::read_to_string(&made).map_err(anyhow::Error::from)
        } else {
            let scratch = std::env::temp_dir().join(format!("dirloco-dashboard-viewer-{}-{}.html", std::process::id(), stamp()));
            let page = crate::report::viewer::write(&folder, Some(&scratch)).and_then(|_| Ok(std::fs::read_to_string(&scratch)?));
            let _ = std::fs::remove_file(&scratch);
            page
        };
        match page {
            Ok(html) => ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], html).into_response(),
            Err(e) => (StatusCode::NOT_FOUND, format!("no replay of this run: {e:#}\n")).into_response(),
        }
    })
    .await
}

/// A number for unique scratch names.
fn stamp() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

async fn file(State(shared): State<Shared>, axum::extract::Path(path): axum::extract::Path<String>) -> Response {
    let found = inside(&shared.root, &path);
    // Outside (by `..`, an absolute path or a link out): refused; inside but absent: missing.
    if !plain(&path) || (found.is_none() && std::fs::symlink_metadata(shared.root.join(&path)).is_ok()) {
        return (StatusCode::FORBIDDEN, "only files inside the dashboard's folder are served\n").into_response();
    }
    let Some(found) = found.filter(|f| f.is_file()) else {
        return (StatusCode::NOT_FOUND, format!("no file {path}\n")).into_response();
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
        Ok(bytes) => ([(header::CONTENT_TYPE, HeaderValue::from_static(kind)), (header::CACHE_CONTROL, HeaderValue::from_static("no-cache"))], bytes).into_response(),
        Err(e) => (StatusCode::NOT_FOUND, format!("{path}: {e}\n")).into_response(),
    }
}

/// `change` whenever the folder's data files change (the page then fetches again), and
/// with a live cluster `cluster` once a second.
async fn events(State(shared): State<Shared>) -> impl IntoResponse {
    struct Listening {
        shared: Shared,
        watch: data::Watch,
        version: u64,
        ticks: u64,
    }
    let start = Listening { watch: data::Watch::new(&shared.root), shared, version: 0, ticks: 0 };
    let stream = futures_util::stream::unfold(start, |mut l| async move {
        loop {
            if l.ticks > 0 {
                tokio::time::sleep(POLL).await;
            }
            l.ticks += 1;
            // Inline: a few hundred stat calls, cheaper than a trip to the blocking pool.
            let version = l.watch.version();
            if version != l.version {
                l.version = version;
                return Some((Ok::<Event, std::convert::Infallible>(Event::default().event("change").data(version.to_string())), l));
            }
            if let Some(live) = &l.shared.live
                && l.ticks % 3 == 0
            {
                return Some((Ok(Event::default().event("cluster").data(live().to_string())), l));
            }
        }
    });
    Sse::new(stream).keep_alive(KeepAlive::default())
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
        for bad in ["../etc/passwd", "run/../../x", "/etc/passwd", "run/best/a.csv\0", "run/missing.csv"] {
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
        assert_eq!(DashboardOptions::new(exposed, Some(&file)).unwrap().token.as_deref(), Some("s3cret"));
        std::fs::write(&file, "\n").unwrap();
        if std::env::var(TOKEN_VARIABLE).is_err() {
            let refused = DashboardOptions::new(exposed, Some(&file)).unwrap_err().to_string();
            assert!(refused.contains(TOKEN_VARIABLE) && refused.contains("ssh -L"), "{refused}");
        }
        assert!(DashboardOptions::new("127.0.0.1:0".parse().unwrap(), None).is_ok());
        let _ = std::fs::remove_file(file);
        assert!(same(b"abc", b"abc") && !same(b"abc", b"abd") && !same(b"abc", b"ab"));
    }
}
