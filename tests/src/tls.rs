//! The shipped TLS configs of deploy/ made usable in a scratch folder: certificates from
//! deploy/make-certs.sh, a password file, and the configs with their /etc/dirloco/ paths
//! moved there.

use crate::workspace;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Certificates for `names` (host names and addresses the workers connect by) and a password
/// file (`worker:right-password`, `observer:watching`), in `dir`.
pub fn credentials(dir: &Path, names: &[&str]) {
    let status = Command::new(workspace().join("deploy/make-certs.sh"))
        .arg(dir)
        .args(names)
        .status()
        .expect("running make-certs.sh");
    assert!(status.success(), "deploy/make-certs.sh failed");
    std::fs::write(dir.join("users.txt"), "worker:right-password\nobserver:watching\n").unwrap();
}

/// A deploy/ config with its /etc/dirloco/ paths moved to `dir` and `edit` applied, written
/// as `dir/<name>.json5`.
pub fn config(dir: &Path, file: &str, name: &str, edit: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(workspace().join("deploy").join(file))
        .unwrap()
        .replace("/etc/dirloco/", &format!("{}/", dir.display()));
    for (from, to) in edit {
        assert!(text.contains(from), "{file} has no {from:?}");
        text = text.replace(from, to);
    }
    let path = dir.join(format!("{name}.json5"));
    std::fs::write(&path, text).unwrap();
    path
}
