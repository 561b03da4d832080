//! Computes the parts of the build's fingerprint (`protocol::fingerprint`) that only the
//! build knows: rapier's version, from the workspace's Cargo.lock, and a digest of the
//! sources that decide a result (this crate's, the protocol's, the patched rapier's under
//! vendor/) and of the lock itself.

use std::path::{Path, PathBuf};

fn main() {
    let manifest =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    // worker/sim/ sits two folders below the workspace root.
    let root = manifest
        .ancestors()
        .nth(2)
        .expect("the simulator crate sits in worker/ of the workspace")
        .to_path_buf();
    let lock_path = root.join("Cargo.lock");
    let lock = std::fs::read_to_string(&lock_path).unwrap_or_else(|e| {
        panic!(
            "the worker's fingerprint needs the workspace's Cargo.lock at {}: {e}",
            lock_path.display()
        )
    });
    let rapier = rapier_version(&lock)
        .unwrap_or_else(|| panic!("{} lists no rapier3d package", lock_path.display()));

    let mut files = Vec::new();
    for dir in [manifest.join("src"), root.join("protocol/src"), root.join("vendor")] {
        collect(&dir, &mut files);
        println!("cargo:rerun-if-changed={}", dir.display());
    }
    files.sort();
    let mut hash = FNV_OFFSET;
    for file in &files {
        let relative = file.strip_prefix(&root).unwrap_or(file);
        hash = fnv1a(relative.to_string_lossy().as_bytes(), hash);
        hash = fnv1a(
            &std::fs::read(file).unwrap_or_else(|e| panic!("reading {}: {e}", file.display())),
            hash,
        );
    }
    hash = fnv1a(lock.as_bytes(), hash);
    println!("cargo:rerun-if-changed={}", lock_path.display());
    println!("cargo:rustc-env=DIRLOCO_RAPIER_VERSION={rapier}");
    println!("cargo:rustc-env=DIRLOCO_SOURCE_DIGEST={hash:016x}");
}

/// The version under `name = "rapier3d"` in a Cargo.lock.
fn rapier_version(lock: &str) -> Option<String> {
    let mut lines = lock.lines();
    while let Some(line) = lines.next() {
        if line.trim() == r#"name = "rapier3d""# {
            let version = lines.next()?.trim().strip_prefix("version = ")?;
            return Some(version.trim_matches('"').to_string());
        }
    }
    None
}

fn collect(dir: &Path, files: &mut Vec<PathBuf>) {
    let entries =
        std::fs::read_dir(dir).unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            collect(&path, files);
        } else {
            files.push(path);
        }
    }
}

// The protocol crate's FNV-1a (FNV_OFFSET, fnv1a), one copy for both.
include!("../../protocol/src/fnv.rs");
