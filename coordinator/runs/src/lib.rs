//! dirloco's runs: what the `coordinator` command line and the Python package do with a body
//! and a learner, over whatever evaluates.
//!
//! A tour, from the bottom:
//!
//! * [`evaluator`]: the seam where evaluations are computed ([`evaluator::Evaluator`]); a
//!   thread pool in this process is here, the Zenoh cluster is the cluster crate's.
//! * [`config`]: how a run gets its evaluations, beside the learning crate's parameters.
//! * [`run`]: one learning run and its folder, its checkpoint and its result cache, and
//!   [`run::pool`], several runs at once over one pool of evaluators.
//! * [`suite`]: the grid of robots × targets × seeds (× learners).
//! * [`evolve`]: body evolution with an ordinary run as each newborn's infancy.
//! * [`relearn`]: bodies learned again from scratch with fresh seeds, in groups.
//! * [`spec`]: each command's spec (its flags as data) and what a run gave.
//! * [`rows`]: one type per CSV row of the folders, written and read by that type.
//!
//! **Invariant:** no network, web server or plotting here (the crate's Cargo.toml cannot name
//! them: a test reads it); learning itself is the learning crate's, which does no IO.
pub mod config;
pub mod evaluator;
pub mod evolve;
pub mod relearn;
pub mod rows;
pub mod run;
pub mod spec;
pub mod suite;
