//! The dirloco worker: the simulator (the `sim` crate, in `worker/sim/`) served over Zenoh,
//! and what the `worker` command line needs beside it.
//!
//! # Layout
//!
//! * [`serve`]: `worker serve`, the Zenoh evaluation server (also the coordinator's local
//!   worker slots), and the Zenoh config helpers both binaries use.
//! * [`bench`]: the `worker bench` and `worker converge` measurements, and the MuJoCo baseline.
//! * [`cpu`]: a thread's CPU time, which the server reports per job and the benchmarks time.
//! * [`body_view`], [`output`], [`profile_edit`]: what the CLI prints, writes and edits.
//! * [`cli`]: the `worker` command line (one module per group of subcommands); `main.rs`
//!   only calls it.
pub mod bench;
pub mod body_view;
pub mod cli;
pub mod cpu;
pub mod output;
pub mod profile_edit;
pub mod serve;
