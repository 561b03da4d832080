//! The crate graph of ARCHITECTURE.md, from `cargo metadata` and `cargo tree`: each crate
//! depends only on what its job needs, and the Python wheel links no web server (issue 44).

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The workspace's packages and the packages each depends on (normal and build dependencies;
/// dev-dependencies are the tests'), from `cargo metadata`.
fn dependencies() -> Vec<(String, Vec<String>)> {
    let output = std::process::Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(output.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&output.stderr));
    let metadata: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    metadata["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["kind"] != "dev")
                .map(|d| d["name"].as_str().unwrap().to_string())
                .collect();
            (p["name"].as_str().unwrap().to_string(), deps)
        })
        .collect()
}

/// What each crate may depend on, by the job it has: the workspace crates it may use, and the
/// outside crates its job forbids.
type Rule = (&'static str, &'static [&'static str], &'static [&'static str]);

fn crate_rules() -> Vec<Rule> {
    vec![
        ("dirloco-protocol", &[], &["zenoh", "tokio", "rapier3d", "axum", "plotters", "clap"]),
        ("dirloco-sim", &["dirloco-protocol"], &["zenoh", "tokio", "axum", "plotters", "clap"]),
        ("dirloco-serve", &["dirloco-protocol", "dirloco-sim"], &["clap", "axum", "plotters"]),
        (
            "dirloco-learn",
            &["dirloco-protocol"],
            &[
                "zenoh",
                "tokio",
                "axum",
                "plotters",
                "rapier3d",
                "tracing",
                "tracing-subscriber",
                "indicatif",
                "csv",
                "flate2",
                "ctrlc",
                "toml",
                "serde_json",
                "postcard",
            ],
        ),
        (
            "dirloco-worker",
            &["dirloco-protocol", "dirloco-sim", "dirloco-serve"],
            &["axum", "plotters"],
        ),
        (
            "dirloco-runs",
            &["dirloco-protocol", "dirloco-sim", "dirloco-learn"],
            &["zenoh", "tokio", "axum", "hyper", "plotters", "indicatif", "rapier3d"],
        ),
        (
            "dirloco-cluster",
            &["dirloco-protocol", "dirloco-sim", "dirloco-serve", "dirloco-runs"],
            &["axum", "hyper", "plotters", "indicatif", "rapier3d"],
        ),
        (
            "dirloco-report",
            &["dirloco-protocol", "dirloco-sim", "dirloco-learn", "dirloco-runs"],
            &["zenoh", "tokio", "axum", "hyper", "indicatif", "clap", "rapier3d"],
        ),
        (
            "dirloco-dashboard",
            &["dirloco-protocol", "dirloco-sim", "dirloco-runs", "dirloco-report"],
            &["zenoh", "plotters", "indicatif", "clap", "rapier3d"],
        ),
        (
            "dirloco-coordinator",
            &[
                "dirloco-protocol",
                "dirloco-sim",
                "dirloco-learn",
                "dirloco-runs",
                "dirloco-cluster",
                "dirloco-report",
                "dirloco-dashboard",
            ],
            &["zenoh", "tokio", "axum", "hyper", "plotters", "rapier3d"],
        ),
        ("dirloco-tests", &["dirloco-protocol", "dirloco-sim", "dirloco-serve"], &[]),
        (
            "dirloco-python",
            &[
                "dirloco-protocol",
                "dirloco-sim",
                "dirloco-learn",
                "dirloco-runs",
                "dirloco-cluster",
                "dirloco-report",
            ],
            &["zenoh", "tokio", "rapier3d", "axum", "plotters", "clap"],
        ),
    ]
}

/// Which crate breaks a rule of [`crate_rules`], as one line each.
fn broken_rules(packages: &[(String, Vec<String>)]) -> Vec<String> {
    let rules = crate_rules();
    let mut broken = Vec::new();
    for (name, deps) in packages {
        let Some((_, allowed, forbidden)) = rules.iter().find(|(n, _, _)| n == name) else {
            broken.push(format!("{name}: a workspace crate without a rule in crate_rules"));
            continue;
        };
        for dep in deps {
            if dep.starts_with("dirloco-") && !allowed.contains(&dep.as_str()) {
                broken.push(format!("{name} depends on {dep}, which it may not"));
            }
            if forbidden.contains(&dep.as_str()) {
                broken.push(format!("{name} depends on {dep}, which its job forbids"));
            }
        }
    }
    broken
}

/// ARCHITECTURE.md's crate graph: each crate depends only on the crates below it, learning
/// on no IO crate, the simulator and the server on no learning, the coordinator not on the
/// worker binary's crate.
#[test]
fn each_crate_depends_only_on_what_its_job_needs() {
    let packages = dependencies();
    assert!(packages.len() >= 11, "{packages:?}");
    let broken = broken_rules(&packages);
    assert!(
        broken.is_empty(),
        "crate dependencies against ARCHITECTURE.md:\n{}",
        broken.join("\n")
    );
}

/// The Python wheel takes runs over the typed specs, not through the command line, so it
/// links no web server: not the dashboard's axum and hyper, nor the coordinator binary's crate
/// (issue 44). The command line does.
#[test]
fn the_wheel_links_no_web_server_and_the_command_line_does() {
    let tree = |package: &str| {
        let output = std::process::Command::new(env!("CARGO"))
            .args(["tree", "--offline", "-e", "normal", "--prefix", "none", "-f", "{p}", "-p"])
            .arg(package)
            .current_dir(root())
            .output()
            .expect("cargo tree runs");
        assert!(output.status.success(), "cargo tree: {}", String::from_utf8_lossy(&output.stderr));
        let text = String::from_utf8(output.stdout).unwrap();
        let names: Vec<String> =
            text.lines().filter_map(|l| l.split_whitespace().next()).map(String::from).collect();
        names
    };
    let linked = |names: &[String], name: &str| names.iter().any(|n| n == name);
    let wheel = tree("dirloco-python");
    for name in ["axum", "hyper", "dirloco-dashboard", "dirloco-coordinator", "indicatif"] {
        assert!(!linked(&wheel, name), "the wheel links {name}");
    }
    let cli = tree("dirloco-coordinator");
    assert!(linked(&cli, "axum") && linked(&cli, "dirloco-runs"), "the check would see them");
}

/// The check can fail: it finds the broken rules of a graph made to break them.
#[test]
fn the_rules_check_finds_what_it_looks_for() {
    let bad = vec![
        ("dirloco-learn".to_string(), vec!["dirloco-protocol".to_string(), "zenoh".to_string()]),
        ("dirloco-coordinator".to_string(), vec!["dirloco-worker".to_string()]),
        ("dirloco-new".to_string(), vec![]),
    ];
    let broken = broken_rules(&bad);
    assert_eq!(broken.len(), 3, "{broken:?}");
}
