//! What the coordinator's test files share: scratch folders, a small run's config and its
//! files read back.
// Each test file uses some of these, not all.
#![allow(dead_code)]

use protocol::SimProfile;
use runs::config::ExperimentConfig;
use runs::run::RunConfig;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dirloco-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

pub fn small(seed: u64) -> RunConfig {
    let mut experiment = ExperimentConfig::default();
    experiment.evolution.generations = 3;
    experiment.evolution.population = 8;
    let mut profile = SimProfile::default();
    profile.timing.duration_seconds = 3.0;
    RunConfig {
        robot: "gecko7".into(),
        target_deg: -20.0,
        seed,
        experiment,
        profile,
        evaluation: Default::default(),
        inherited: Default::default(),
    }
}

pub fn body() -> protocol::Body {
    protocol::robot_file::builtin("gecko7").unwrap()
}

pub fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()))
}

/// generations.csv without its wall-clock column.
pub fn generations_without_time(dir: &Path) -> String {
    generations_without(dir, &["wall_seconds", "learner_seconds"])
}

/// generations.csv without the columns named.
pub fn generations_without(dir: &Path, names: &[&str]) -> String {
    let text = read(dir, "generations.csv");
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let drop: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap_or_else(|| panic!("no column {n}")))
        .collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| !drop.contains(i))
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Stops the run after `n` generations, as a crash or Ctrl-C would.
pub struct StopAfter<'a>(pub &'a AtomicBool, pub u32);

impl runs::run::Progress for StopAfter<'_> {
    fn generation(&mut self, s: &runs::run::GenerationSummary, _: f64) {
        if s.generation + 1 >= self.1 {
            self.0.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }
}
