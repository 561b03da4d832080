//! The file helpers that the worker and the coordinator both use. This module and
//! [`crate::robot_file::load`] are the only ones in `protocol` that do IO.

use crate::{Sample, SimProfile};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `text` to `path` through a temporary file and a rename, so that a reader never sees
/// half a file.
pub fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    write_atomic_bytes(path, text.as_bytes())
}

/// [`write_atomic`] for bytes.
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()));
    if let Err(e) = written {
        // A full disk: give back what the partial file holds; the old file stays as it was.
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(tmp, path)
}

/// `t,x,y,z,heading`, one row per sample; t in s since T0, x, y, z in m, heading in rad.
pub fn trajectory_csv(samples: &[Sample]) -> String {
    let mut out = String::from("t,x,y,z,heading\n");
    for s in samples {
        out.push_str(&format!("{},{},{},{},{}\n", s.t, s.x, s.y, s.z, s.heading));
    }
    out
}

/// Why a sim profile file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ProfileFileError {
    #[error("reading {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{}: not a valid sim profile: {message}", path.display())]
    Parse { path: PathBuf, message: String },
}

/// Reads a sim profile TOML file (the form `worker profile` prints).
pub fn load_profile(path: &Path) -> Result<SimProfile, ProfileFileError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ProfileFileError::Read { path: path.to_path_buf(), source })?;
    toml::from_str(&text)
        .map_err(|e| ProfileFileError::Parse { path: path.to_path_buf(), message: e.to_string() })
}
