//! Which files of the folder say that a generation ended, and whether any changed.

use super::evolution::NEWEST_INFANCIES;
use super::*;

/// The data files a page's view depends on, listed again every so often (a suite's folders
/// appear as it goes); between listings only these are looked at.
pub struct Watch {
    root: PathBuf,
    files: Vec<PathBuf>,
    listed: Option<Instant>,
}

/// How often the list of watched files is made again.
const RELIST: Duration = Duration::from_secs(10);

/// Files whose change is a new generation (not those that grow with every evaluation, so the
/// page fetches once a generation).
const WATCHED: [&str; 4] = ["generations.csv", "bodies.csv", "evolution.bin", "config.toml"];

impl Watch {
    pub fn new(root: &Path) -> Watch {
        Watch { root: root.to_path_buf(), files: Vec::new(), listed: None }
    }

    /// A number that changes when a watched file does (its size or time).
    pub fn version(&mut self) -> u64 {
        if self.listed.is_none_or(|t| t.elapsed() > RELIST) {
            self.files = watched(&self.root);
            self.listed = Some(Instant::now());
        }
        let mut hash = protocol::fnv::FNV_OFFSET;
        for f in &self.files {
            let (len, time) = std::fs::metadata(f).map_or((0, 0), |m| {
                (
                    m.len(),
                    m.modified()
                        .ok()
                        .and_then(|t| t.duration_since(SystemTime::UNIX_EPOCH).ok())
                        .map_or(0, |d| d.as_nanos() as u64),
                )
            });
            hash = protocol::fnv::fnv1a(
                &time.to_le_bytes(),
                protocol::fnv::fnv1a(&len.to_le_bytes(), hash),
            );
        }
        protocol::fnv::fnv1a(&(self.files.len() as u64).to_le_bytes(), hash)
    }
}

/// The watched files of `root`, of its runs and evolutions (found as the overview finds
/// them), and of each evolution's newest infancies.
fn watched(root: &Path) -> Vec<PathBuf> {
    let found = find(root);
    let mut dirs: Vec<PathBuf> = vec![root.to_path_buf()];
    dirs.extend(found.runs.into_iter().map(|(f, _, _)| f));
    for (evolution, _) in found.evolutions {
        let infancy = evolution.join("infancy");
        let names = subfolders(&infancy, |_| true).unwrap_or_default();
        dirs.extend(names.iter().rev().take(NEWEST_INFANCIES).map(|n| infancy.join(n)));
        dirs.push(evolution);
    }
    dirs.sort();
    dirs.dedup();
    dirs.iter().flat_map(|d| WATCHED.iter().map(move |f| d.join(f))).collect()
}
