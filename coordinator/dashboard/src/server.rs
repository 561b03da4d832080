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

use crate::data;
use crate::guard::guard;
use crate::routes::{blocking, cluster, events, evolution, file, overview, run, viewer};
pub use crate::state::MAX_STREAMS;
use crate::state::{Replays, Shared, Signal, add_cpu};
use axum::Router;
use axum::http::header;
use axum::middleware::{self};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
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
/// A connection must send a whole request head within this, also between requests: a slow
/// or idle client does not hold a connection for ever.
pub const HEAD_TIMEOUT: Duration = Duration::from_secs(10);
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
