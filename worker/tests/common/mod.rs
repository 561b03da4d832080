//! What the worker's test files share: the binary, scratch folders, and one simulation.
// Each test file uses some of these, not all.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn worker(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_worker")).args(args).output().expect("the worker binary runs")
}

/// A fresh folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dirloco-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

pub fn simulate(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "simulate",
        "spider9",
        "--target",
        "-20",
        "--duration",
        "5",
        "--seed",
        "9",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    worker(&args)
}

/// spider9's random controller of seed 9, written as a controller file in `dir`.
pub fn spider9_controller_file(dir: &Path) -> PathBuf {
    let body = protocol::robot_file::builtin("spider9").unwrap();
    let layout = protocol::Layout::new(&body, &Default::default(), Default::default()).unwrap();
    let params = sim::controller::random(&body, &layout, 9);
    let file = dir.join("cpg.json");
    std::fs::write(&file, serde_json::to_string_pretty(&params).unwrap()).unwrap();
    file
}
