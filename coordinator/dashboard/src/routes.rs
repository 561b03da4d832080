//! The routes: the JSON the page reads, the folder's files, the replay of a run's best gait
//! (made in memory, a few kept) and the stream of server-sent events.

use crate::data;
use crate::guard::{inside, plain, refusal};
use crate::state::{MAX_STREAMS, REPLAYS_WAITING, Shared, Signal, add_cpu, stamp};
use axum::extract::{Query, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use tokio::sync::watch;

pub(crate) type Params = Query<HashMap<String, String>>;

/// The folder a `name` parameter names inside the root ("" is the root itself).
pub(crate) fn named(
    shared: &Shared,
    params: &HashMap<String, String>,
) -> Result<PathBuf, Response> {
    let name = params.get("name").map_or("", String::as_str);
    if name.is_empty() {
        return Ok(shared.root.to_path_buf());
    }
    inside(&shared.root, name).filter(|p| p.is_dir()).ok_or_else(|| {
        refusal(StatusCode::NOT_FOUND, format!("no folder {name} in the dashboard's folder\n"))
    })
}

pub(crate) fn json(root: &Path, result: anyhow::Result<serde_json::Value>) -> Response {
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
pub(crate) async fn blocking<T: Send + 'static>(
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
pub(crate) async fn in_folder(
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

pub(crate) async fn overview(State(shared): State<Shared>) -> Response {
    in_folder(&shared, &HashMap::new(), |root| data::overview(&root)).await
}

pub(crate) async fn run(State(shared): State<Shared>, Query(params): Params) -> Response {
    in_folder(&shared, &params, |folder| data::run(&folder)).await
}

pub(crate) async fn evolution(State(shared): State<Shared>, Query(params): Params) -> Response {
    in_folder(&shared, &params, |folder| data::evolution(&folder)).await
}

pub(crate) async fn cluster(State(shared): State<Shared>, Query(params): Params) -> Response {
    let live = shared.live.as_ref().map(|l| l());
    in_folder(&shared, &params, move |folder| {
        data::cluster(&folder).map(|mut v| {
            v["live"] = live.unwrap_or(serde_json::Value::Null);
            v
        })
    })
    .await
}

/// The replay of a run's best gait: the run's `best/viewer.html` if it has one, else made
/// now from its best controller (or its checkpoint's best so far) and kept in memory.
pub(crate) async fn viewer(State(shared): State<Shared>, Query(params): Params) -> Response {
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

pub(crate) async fn file(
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
pub(crate) async fn events(State(shared): State<Shared>) -> Response {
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
