//! The dashboard (issue 27): `coordinator dashboard DIR` and `run|suite|evolve --dashboard
//! ADDR` serve a page that shows a folder of runs, suites or evolutions as it grows: the
//! overview of every run, each run's curves, trajectories, front and replay, the learners of
//! one case side by side, an evolution's bodies and lineage, and the cluster's workers.
//!
//! - `server`: the HTTP server (axum over hyper's connection loop), its limits and the folder's
//!   watcher; `guard`: the token, host and origin checks, the security headers and the files it
//!   may serve; `routes`: what each address answers, the replays and the event stream;
//! - `data`: the JSON the page reads, from the files the runs write (so a folder on disk and
//!   a running coordinator look the same); `page/`: the page, its script and style.
//!
//! **Invariant:** read-only. No route writes anything, anywhere: a replay made on demand is
//! kept in memory (tests/tests/invariants.rs checks the source).

mod data;
mod guard;
mod routes;
mod server;
mod state;

pub use guard::inside;
pub use server::{Dashboard, DashboardOptions, Live, TOKEN_VARIABLE};
