//! ARCHITECTURE.md's invariants, checked on the source tree: each test fails with the file
//! and line that breaks one. Code under `#[cfg(test)]` is left out (tests may read files).

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The `.rs` files under `dir`, with their text up to the first `#[cfg(test)]`.
fn sources(dir: &str) -> Vec<(PathBuf, String)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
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

/// Every line of `files` (outside comments) that holds one of `words`, as `file:line: text`.
fn offending(files: &[(PathBuf, String)], words: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for (path, code) in files {
        for (n, line) in code.lines().enumerate() {
            let text = line.trim_start();
            if text.starts_with("//") {
                continue;
            }
            if let Some(w) = words.iter().find(|w| text.contains(*w)) {
                found.push(format!("{}:{}: `{w}` in {}", path.strip_prefix(root()).unwrap_or(path).display(), n + 1, text));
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
    files.extend(sources("coordinator/src"));
    files.extend(sources("coordinator/learn/src"));
    let found = offending(&files, &["rapier3d::", "use rapier3d", "extern crate rapier3d"]);
    assert!(found.is_empty(), "rapier outside worker/sim/src/physics.rs (nalgebra itself is fine):\n{}", found.join("\n"));
}

#[test]
fn the_simulator_is_a_library_with_no_network_and_no_command_line() {
    let found = offending(&sources("worker/sim/src"), &["zenoh", "tokio", "clap", "std::net", "println!", "eprintln!", "std::process"]);
    assert!(found.is_empty(), "the simulator library (worker/sim) serves or parses a command line:\n{}", found.join("\n"));
    let manifest = std::fs::read_to_string(root().join("worker/sim/Cargo.toml")).unwrap();
    for crate_name in ["zenoh", "tokio", "clap"] {
        assert!(!manifest.lines().any(|l| l.starts_with(crate_name)), "worker/sim/Cargo.toml depends on {crate_name}");
    }
}

#[test]
fn the_learners_do_no_io_and_read_no_clock() {
    let files = sources("coordinator/learn/src");
    let io = [
        "std::fs", "std::io", "std::net", "std::env", "File::", "println!", "eprintln!", "print!(", "eprint!(", "dbg!", "tracing::", "zenoh", "tokio", "Instant", "SystemTime",
        "thread_rng", "OsRng", "from_entropy",
    ];
    let found = offending(&files, &io);
    assert!(found.is_empty(), "IO, a clock or unseeded randomness in the learning code:\n{}", found.join("\n"));
}

#[test]
fn nothing_outside_the_learners_matches_on_which_learner_it_is() {
    let files: Vec<(PathBuf, String)> =
        sources("coordinator/src").into_iter().filter(|(p, _)| !p.ends_with("coordinator/src/config.rs")).collect();
    let variants = ["LearnerName::Hyperneat", "LearnerName::Random", "LearnerName::Cmaes", "LearnerName::Nsga2", "LearnerName::Bo", "LearnerState::"];
    let found = offending(&files, &variants);
    assert!(found.is_empty(), "code outside the learning crate that names a learner (a report setting or the seam should):\n{}", found.join("\n"));
}

/// The dashboard is read-only: nothing in it writes, creates, renames or removes a folder
/// (its on-demand replay goes to a scratch file, which it removes).
#[test]
fn the_dashboard_writes_nothing() {
    let files = sources("coordinator/src/dashboard");
    assert!(!files.is_empty());
    let writes = ["fs::write", "File::create", "OpenOptions", "create_dir", "fs::rename", "remove_dir", "fs::copy", "write_all"];
    let found = offending(&files, &writes);
    assert!(found.is_empty(), "the dashboard writes:\n{}", found.join("\n"));
}

/// The checks can fail: each finds what it looks for in a file made to break it.
#[test]
fn the_checks_find_what_they_look_for() {
    let planted = vec![(PathBuf::from("planted.rs"), "use rapier3d::na;\n// println! in a comment\nfn f() { println!(\"x\"); }\nmatch l { LearnerName::Bo => 1 }\n".to_string())];
    assert_eq!(offending(&planted, &["use rapier3d"]).len(), 1);
    assert_eq!(offending(&planted, &["println!"]).len(), 1, "comments are skipped, code is not");
    assert_eq!(offending(&planted, &["LearnerName::Bo"]).len(), 1);
}
