//! The `coordinator` command line: flags parsed into calls of the runs, cluster, report and
//! dashboard crates, with progress bars. `main.rs` only calls [`cli::main`]; the Python package
//! builds the same specs (`runs::spec`) from keyword arguments.
//!
//! The crates under it, lowest first (ARCHITECTURE.md has the graph and what each may not use):
//!
//! * `learn` (`coordinator/learn/`): the ask/tell seam, the learners and the body genotype;
//!   no IO.
//! * `runs` (`coordinator/runs/`): runs, suites, evolutions and relearn over an evaluator trait.
//! * `cluster` (`coordinator/cluster/`): the Zenoh workers behind that trait.
//! * `report` (`coordinator/report/`): figures and tables read back from the folders.
//! * `dashboard` (`coordinator/dashboard/`): the browser's live view of a folder.
pub mod cli;
