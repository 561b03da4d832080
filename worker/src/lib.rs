//! The dirloco worker's command line: the simulator (the `sim` crate, in `worker/sim/`), its
//! benchmarks, and `worker serve`, which runs the evaluation server (the `serve` crate, in
//! `worker/serve/`).
//!
//! # Layout
//!
//! * [`bench`]: the `worker bench` and `worker converge` measurements, and the MuJoCo baseline.
//! * [`body_view`], [`output`], [`profile_edit`]: what the CLI prints, writes and edits.
//! * [`cli`]: the `worker` command line (one module per group of subcommands); `main.rs`
//!   only calls it.
pub mod bench;
pub mod body_view;
pub mod cli;
pub mod output;
pub mod profile_edit;
