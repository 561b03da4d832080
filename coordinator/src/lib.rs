//! The dirloco coordinator: learners of a robot's CPG, HyperNEAT over CPPNs (paper §3.2-3.3)
//! first, and the runs, suites, cluster and reports around them.
//!
//! # Layout
//!
//! * [`learner`]: the ask/tell seam every learner sits behind, HyperNEAT and random search
//!   behind it, and the direct encoding of a CPG.
//! * [`population`]: HyperNEAT's evolution loop; start reading here.
//! * [`genome`], [`innovation`], [`species`], [`activation`]: NEAT for CPPNs.
//! * [`cppn`]: a genome as a network; [`substrate`]: querying it for a body's CPG.
//! * [`evaluator`]: the seam where evaluations are computed: a local thread pool, or
//!   [`cluster`], Zenoh workers on any number of hosts.
//! * [`run`]: one learning run and its folder; [`plots`]: its figures; [`launch`]: several
//!   runs at once over one pool; [`suite`]: the grid of robots × targets × seeds; [`report`]:
//!   the paper's figures and table from a suite; [`viewer`]: an HTML replay of a run's best.
//! * [`compare`]: runs side by side over a window of generations (`coordinator compare`);
//!   [`curves`]: best-so-far fitness against evaluations, to compare learners.
//! * [`table`]: a run folder's CSV read back by its header.
//! * [`config`]: every learner parameter.
//!
//! **Invariant:** the algorithm modules do no IO.
pub mod activation;
pub mod bench;
pub mod cluster;
pub mod compare;
pub mod config;
pub mod cppn;
pub mod curves;
pub mod evaluator;
pub mod genome;
pub mod innovation;
pub mod launch;
pub mod learner;
pub mod plots;
pub mod population;
pub mod report;
pub mod run;
pub mod species;
pub mod substrate;
pub mod table;
pub mod viewer;
pub mod suite;
