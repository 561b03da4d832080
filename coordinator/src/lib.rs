//! The dirloco coordinator: learners of a robot's CPG (HyperNEAT over CPPNs, paper §3.2-3.3,
//! and four on a direct encoding), bodies that evolve with learning as their infancy, and the
//! runs, suites, cluster and reports around them.
//!
//! # Layout
//!
//! One folder per job:
//!
//! * the learners are the learning crate's ([`learn`], `coordinator/learn/`): the ask/tell seam,
//!   HyperNEAT, the direct encoding's learners and the body genotype, with no IO.
//! * [`evaluator`]: the seam where evaluations are computed: a local thread pool, or
//!   [`cluster`], Zenoh workers on any number of hosts (and `coordinator bench`).
//! * [`run`]: one learning run and its folder, its checkpoint and its result cache, and
//!   [`run::pool`], several runs at once over one pool of evaluators.
//! * [`suite`]: the grid of robots × targets × seeds (× learners).
//! * [`evolve`]: `coordinator evolve`, body evolution with an ordinary run as each newborn's
//!   infancy.
//! * [`relearn`]: `coordinator relearn`, bodies learned again from scratch with fresh
//!   seeds, in groups compared by the report ([`report::relearn`]).
//! * [`cli`]: the command line; `main.rs` only calls [`cli::main`].
//! * [`report`]: what is read back from run folders: the paper's figures and table, learners
//!   compared per evaluation, `coordinator compare`, the figures and the replay viewer.
//! * [`config`]: every learner parameter, and how a run gets its evaluations.
//!
//! **Invariant:** learning is a crate of its own ([`learn`]) that does no IO; this crate does
//! the IO around it (a test in `tests/` checks both).
pub mod cli;
pub mod cluster;
pub mod config;
pub mod dashboard;
pub mod evaluator;
pub mod evolve;
pub mod relearn;
pub mod report;
pub mod run;
pub mod suite;
