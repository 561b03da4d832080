//! ARCHITECTURE.md's invariants, checked on the source tree: each test fails with the file
//! and line that breaks one. Code under `#[cfg(test)]` is left out (tests may read files), and
//! so are the `tests.rs` files that hold such modules.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The sources of the coordinator's crates: the command line and the libraries under it.
const COORDINATOR_CRATES: [&str; 6] = [
    "coordinator/src",
    "coordinator/learn/src",
    "coordinator/runs/src",
    "coordinator/cluster/src",
    "coordinator/report/src",
    "coordinator/dashboard/src",
];

/// The `.rs` files under `dir`, with their text up to the first `#[cfg(test)]`.
fn sources(dir: &str) -> Vec<(PathBuf, String)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") && !path.ends_with("tests.rs") {
                // A `tests.rs` is a module under `#[cfg(test)]` (`mod tests;`), as its name says.
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(&root().join(dir), &mut files);
    files.sort();
    assert!(!files.is_empty(), "no sources under {dir}");
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let code = text.split("#[cfg(test)]").next().unwrap_or_default().to_string();
            (p, code)
        })
        .collect()
}

/// A line as the checks read it: a grouped import is spelled out, so that `use std::{fs, io}`
/// holds `std::fs` and `std::io` (and `use rand::{rng, Rng}` holds `rand::rng`).
fn spelled_out(line: &str) -> String {
    let Some((head, rest)) = line.split_once("::{") else { return line.to_string() };
    let root = head.trim_start_matches("pub ").trim_start_matches("use ").trim();
    let inside = rest.split('}').next().unwrap_or_default();
    let mut out = line.to_string();
    for name in inside.split(',') {
        let name = name.split_whitespace().next().unwrap_or_default();
        if !name.is_empty() {
            out.push_str(&format!(" {root}::{name}"));
        }
    }
    out
}

/// Every line of `files` (outside comments) that holds one of `words`, as `file:line: text`.
fn offending(files: &[(PathBuf, String)], words: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for (path, code) in files {
        for (n, line) in code.lines().enumerate() {
            let text = line.trim_start();
            if text.starts_with("//") {
                continue;
            }
            let text = spelled_out(text);
            if let Some(w) = words.iter().find(|w| text.contains(*w)) {
                found.push(format!(
                    "{}:{}: `{w}` in {}",
                    path.strip_prefix(root()).unwrap_or(path).display(),
                    n + 1,
                    text
                ));
            }
        }
    }
    found
}

#[test]
fn only_the_simulators_physics_uses_rapier() {
    let mut files = sources("worker/sim/src");
    files.retain(|(p, _)| !p.ends_with("worker/sim/src/physics.rs"));
    files.extend(sources("worker/src"));
    files.extend(sources("protocol/src"));
    for dir in COORDINATOR_CRATES {
        files.extend(sources(dir));
    }
    let found = offending(&files, &["rapier3d::", "use rapier3d", "extern crate rapier3d"]);
    assert!(
        found.is_empty(),
        "rapier outside worker/sim/src/physics.rs (nalgebra itself is fine):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_simulator_is_a_library_with_no_network_and_no_command_line() {
    let found = offending(
        &sources("worker/sim/src"),
        &["zenoh", "tokio", "clap", "std::net", "println!", "eprintln!", "std::process"],
    );
    assert!(
        found.is_empty(),
        "the simulator library (worker/sim) serves or parses a command line:\n{}",
        found.join("\n")
    );
    let manifest = std::fs::read_to_string(root().join("worker/sim/Cargo.toml")).unwrap();
    for crate_name in ["zenoh", "tokio", "clap"] {
        assert!(
            !manifest.lines().any(|l| l.starts_with(crate_name)),
            "worker/sim/Cargo.toml depends on {crate_name}"
        );
    }
}

#[test]
fn the_learners_do_no_io_and_read_no_clock() {
    let files = sources("coordinator/learn/src");
    let io = [
        "std::fs",
        "std::io",
        "std::net",
        "std::env",
        "File::",
        "println!",
        "eprintln!",
        "print!(",
        "eprint!(",
        "dbg!",
        "tracing::",
        "zenoh",
        "tokio",
        "Instant",
        "SystemTime",
        // rand 0.8's and 0.9's ways to an unseeded generator.
        "thread_rng",
        "OsRng",
        "from_entropy",
        "from_os_rng",
        "rand::rng",
        "rand::random",
        "getrandom",
    ];
    let found = offending(&files, &io);
    assert!(
        found.is_empty(),
        "IO, a clock or unseeded randomness in the learning code:\n{}",
        found.join("\n")
    );
}

#[test]
fn nothing_outside_the_learners_matches_on_which_learner_it_is() {
    let files: Vec<(PathBuf, String)> = COORDINATOR_CRATES[2..]
        .iter()
        .chain(&COORDINATOR_CRATES[..1])
        .flat_map(|dir| sources(dir))
        .filter(|(p, _)| !p.ends_with("coordinator/runs/src/config.rs"))
        .collect();
    let variants = [
        "LearnerName::Hyperneat",
        "LearnerName::Random",
        "LearnerName::Cmaes",
        "LearnerName::Nsga2",
        "LearnerName::Bo",
        "LearnerState::",
    ];
    let found = offending(&files, &variants);
    assert!(
        found.is_empty(),
        "code outside the learning crate that names a learner (a report setting or the seam should):\n{}",
        found.join("\n")
    );
}

/// The dashboard is read-only: nothing in it writes, creates, renames or removes a file or a
/// folder, itself or through the writers of other rooms (its on-demand replay is made in
/// memory, by `viewer::page`).
#[test]
fn the_dashboard_writes_nothing() {
    let files = sources("coordinator/dashboard/src");
    assert!(!files.is_empty());
    let writes = [
        "fs::write",
        "File::create",
        "OpenOptions",
        "create_dir",
        "fs::rename",
        "remove_dir",
        "remove_file",
        "fs::copy",
        "write_all",
        "write_atomic",
        "viewer::write",
        "files::write",
        "folder::write",
        "temp_dir",
        "tempfile",
    ];
    let found = offending(&files, &writes);
    assert!(found.is_empty(), "the dashboard writes:\n{}", found.join("\n"));
}

/// Inside the worker binary, Zenoh is spoken only by its `serve` command (which crates may
/// use Zenoh at all is [`crate_rules`]'s, held by the compiler).
#[test]
fn zenoh_in_the_worker_only_where_it_serves() {
    let mut worker = sources("worker/src");
    worker.retain(|(p, _)| !p.ends_with("worker/src/cli/serve.rs"));
    let found = offending(&worker, &["zenoh::", "use zenoh"]);
    assert!(
        found.is_empty(),
        "Zenoh in the worker outside its serve command:\n{}",
        found.join("\n")
    );
}

/// Every crate's source folder.
const CRATE_SOURCES: [&str; 12] = [
    "protocol/src",
    "worker/sim/src",
    "worker/serve/src",
    "worker/src",
    "coordinator/learn/src",
    "coordinator/runs/src",
    "coordinator/cluster/src",
    "coordinator/report/src",
    "coordinator/dashboard/src",
    "coordinator/src",
    "python/src",
    "tests/src",
];

/// A crate's top-level modules (the files and folders under `dir`, its root file aside) and
/// the others each imports: a `crate::m` path, or `super::m` in a top-level file, outside
/// comments, tests and `pub use` re-exports (a facade names what lives elsewhere).
fn module_graph(
    dir: &str,
) -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    let root = root().join(dir);
    let mut graph: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> =
        Default::default();
    for (path, code) in sources(dir) {
        let relative = path.strip_prefix(&root).unwrap();
        let top = relative.components().next().unwrap().as_os_str().to_string_lossy();
        let top = top.trim_end_matches(".rs").to_string();
        if ["lib", "main", "mod"].contains(&top.as_str()) {
            continue;
        }
        let at_top = relative.components().count() == 1;
        let imports = graph.entry(top.clone()).or_default();
        for line in code.lines().map(str::trim_start) {
            if line.starts_with("//") || line.starts_with("pub use") {
                continue;
            }
            let line = spelled_out(line);
            let prefixes: &[&str] = if at_top { &["crate::", "super::"] } else { &["crate::"] };
            for prefix in prefixes {
                for (i, _) in line.match_indices(prefix) {
                    let name: String = line[i + prefix.len()..]
                        .chars()
                        .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                        .collect();
                    if !name.is_empty() && name != top {
                        imports.insert(name);
                    }
                }
            }
        }
    }
    let names: std::collections::BTreeSet<String> = graph.keys().cloned().collect();
    for imports in graph.values_mut() {
        imports.retain(|m| names.contains(m));
    }
    graph
}

/// A circle of `graph`, as the modules around it, if it has one.
fn circle(
    graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
) -> Option<Vec<String>> {
    fn visit(
        graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
        at: &str,
        path: &mut Vec<String>,
        done: &mut std::collections::BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|m| m == at) {
            let mut found = path[k..].to_vec();
            found.push(at.to_string());
            return Some(found);
        }
        if !done.insert(at.to_string()) {
            return None;
        }
        path.push(at.to_string());
        for next in graph.get(at).into_iter().flatten() {
            if let Some(found) = visit(graph, next, path, done) {
                return Some(found);
            }
        }
        path.pop();
        None
    }
    let mut done = std::collections::BTreeSet::new();
    graph.keys().find_map(|m| visit(graph, m, &mut Vec::new(), &mut done))
}

/// Inside every crate, the top-level modules import one another without a circle, so each
/// can be read (and moved) below the ones it uses.
#[test]
fn no_circle_of_imports_inside_a_crate() {
    let circles: Vec<String> = CRATE_SOURCES
        .iter()
        .filter_map(|dir| circle(&module_graph(dir)).map(|c| format!("{dir}: {}", c.join(" -> "))))
        .collect();
    assert!(
        circles.is_empty(),
        "modules that import each other in a circle:\n{}",
        circles.join("\n")
    );
}

/// The checks can fail: each finds what it looks for in a file made to break it.
#[test]
fn the_checks_find_what_they_look_for() {
    let planted = vec![(
        PathBuf::from("planted.rs"),
        "use rapier3d::na;\n// println! in a comment\nfn f() { println!(\"x\"); }\nmatch l { LearnerName::Bo => 1 }\nuse std::{collections::HashMap, fs};\nuse rand::{Rng, rng};\nlet z = zenoh::open(c);\n".to_string(),
    )];
    assert_eq!(offending(&planted, &["use rapier3d"]).len(), 1);
    assert_eq!(offending(&planted, &["println!"]).len(), 1, "comments are skipped, code is not");
    assert_eq!(offending(&planted, &["LearnerName::Bo"]).len(), 1);
    assert_eq!(offending(&planted, &["std::fs"]).len(), 1, "a grouped import is spelled out");
    assert_eq!(offending(&planted, &["rand::rng"]).len(), 1, "rand 0.9's unseeded generator");
    assert_eq!(offending(&planted, &["zenoh::"]).len(), 1);
    let graph = [("a", vec!["b"]), ("b", vec!["c"]), ("c", vec!["a"]), ("d", vec!["a"])]
        .into_iter()
        .map(|(m, to)| (m.to_string(), to.into_iter().map(String::from).collect()))
        .collect();
    assert_eq!(circle(&graph).map(|c| c.join(" ")), Some("a b c a".to_string()));
    let mut open = graph;
    open.get_mut("c").unwrap().clear();
    assert_eq!(circle(&open), None, "a chain is no circle");
}
