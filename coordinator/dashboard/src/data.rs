//! What the dashboard's page reads, as JSON, from the folder on disk: the files every run,
//! suite and evolution writes as it goes (`config.toml`, `generations.csv`, `dispatch.csv`,
//! `bodies.csv`, `evolution.bin`), so that a folder still growing and a finished one look the
//! same. Nothing here writes.

use report::folders::{run_names, subfolders};
use report::table::Table;
use runs::rows::{DispatchRow, EvolutionRow, GenerationRow};
use runs::run::RunConfig;
use runs::suite::SUITE_FILE;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

mod evolution;
mod watch;

pub use evolution::evolution;
use evolution::evolution_row;
pub use watch::Watch;

/// A run whose files changed within this long is shown as running.
const RUNNING_WITHIN: Duration = Duration::from_secs(300);

/// JSON has no NaN or infinity: those become null.
fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// How many folders below the root runs and evolutions are looked for
/// (`docs/results/evolution/relearned_final/learned/RUN` is 3 down).
const DEPTH: usize = 4;

/// The runs and evolutions of a folder, each with its name relative to it.
#[derive(Default)]
struct Found {
    /// A run's folder, its name, and its config if a suite plans it.
    runs: Vec<(PathBuf, String, Option<RunConfig>)>,
    evolutions: Vec<(PathBuf, String)>,
    /// Relearnings (`coordinator relearn`): their runs are among `runs` too.
    relearnings: Vec<(PathBuf, String)>,
    /// Folders that could not be read (a damaged `suite.toml`), with the reason.
    damaged: Vec<(String, String)>,
}

/// The runs and evolutions of `root`: itself if it is one, else every one below it down to
/// [`DEPTH`] folders, not looking inside a run or an evolution (an evolution's infancies are
/// its own).
fn find(root: &Path) -> Found {
    let mut found = Found::default();
    if root.join("config.toml").is_file() {
        found.runs.push((root.to_path_buf(), String::new(), None));
    } else if runs::evolve::is_evolution(root) {
        found.evolutions.push((root.to_path_buf(), String::new()));
    } else {
        walk(root, "", 0, &mut found);
    }
    found
}

fn walk(dir: &Path, prefix: &str, depth: usize, found: &mut Found) {
    match run_names(dir) {
        Ok(names) => found.runs.extend(
            names
                .into_iter()
                .map(|(name, planned)| (dir.join(&name), format!("{prefix}{name}"), planned)),
        ),
        Err(e) => found.damaged.push((prefix.trim_end_matches('/').to_string(), reason(dir, &e))),
    }
    if depth >= DEPTH {
        return;
    }
    let Ok(names) = subfolders(dir, |f| f.is_dir() && !f.join("config.toml").is_file()) else {
        return;
    };
    for name in names.into_iter().filter(|n| !n.starts_with('.')) {
        let sub = dir.join(&name);
        if runs::evolve::is_evolution(&sub) {
            found.evolutions.push((sub, format!("{prefix}{name}")));
        } else {
            if runs::relearn::is_relearning(&sub) {
                found.relearnings.push((sub.clone(), format!("{prefix}{name}")));
            }
            walk(&sub, &format!("{prefix}{name}/"), depth + 1, found);
        }
    }
}

/// Why a run or evolution cannot be shown: the error, with paths relative to its folder.
fn reason(folder: &Path, e: &anyhow::Error) -> String {
    relative_to(folder, &format!("{e:#}"))
}

/// An error's text with a folder's own path cut off (the folder itself becomes `.`): a page
/// sees names inside the dashboard's folder, not where it lies on the host.
pub(super) fn relative_to(folder: &Path, text: &str) -> String {
    let folder = folder.display().to_string();
    text.replace(&format!("{folder}/"), "").replace(&folder, ".")
}

/// A row for what cannot be read: the rest of the folder still shows.
fn damaged(name: &str, reason: String) -> Value {
    json!({ "name": name, "state": "damaged", "reason": reason })
}

/// Every run and evolution of `root`, one row each; a damaged one says why.
pub fn overview(root: &Path) -> anyhow::Result<Value> {
    let kind = if root.join("config.toml").is_file() {
        "run"
    } else if runs::evolve::is_evolution(root) {
        "evolution"
    } else if root.join(SUITE_FILE).is_file() {
        "suite"
    } else {
        "folder"
    };
    let found = find(root);
    let mut runs: Vec<Value> = found
        .runs
        .into_iter()
        .map(|(folder, name, planned)| {
            run_row(&folder, name.clone(), planned)
                .unwrap_or_else(|e| damaged_run(&folder, &name, e))
        })
        .collect();
    runs.extend(found.damaged.into_iter().map(|(name, why)| damaged(&name, why)));
    let evolutions: Vec<Value> = found
        .evolutions
        .into_iter()
        .map(|(folder, name)| {
            evolution_row(&folder, name.clone())
                .unwrap_or_else(|e| damaged(&name, reason(&folder, &e)))
        })
        .collect();
    let relearnings: Vec<Value> = found
        .relearnings
        .into_iter()
        .map(|(folder, name)| {
            relearning_row(&folder, name.clone())
                .unwrap_or_else(|e| damaged(&name, reason(&folder, &e)))
        })
        .collect();
    let folder = root.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
    Ok(
        json!({ "folder": folder, "kind": kind, "runs": runs, "evolutions": evolutions, "relearnings": relearnings }),
    )
}

/// A relearning's comparison, as its relearn.md tabulates it: each group's bodies, the mean
/// of their means with its 95% interval, the median, and every body's mean.
fn relearning_row(folder: &Path, name: String) -> anyhow::Result<Value> {
    use report::relearn::{groups, mean_interval, results};
    let config = runs::relearn::read_config(folder)?;
    let results = results(folder, &config)?;
    let done: usize = results.iter().map(|r| r.fitness.len()).sum();
    let groups: Vec<Value> = groups(&results)
        .into_iter()
        .map(|(group, means)| {
            let (mean, half) = mean_interval(&means);
            json!({ "group": group, "bodies": means.len(), "mean": number(mean), "low": number(mean - half), "high": number(mean + half), "median": number(protocol::stats::median(means.clone())), "means": means.iter().map(|&m| number(m)).collect::<Vec<_>>() })
        })
        .collect();
    Ok(
        json!({ "name": name, "done": done, "planned": config.bodies.len() * config.seeds.len(), "seeds": config.seeds, "evaluations": config.infancy_evaluations, "groups": groups }),
    )
}

/// A damaged run's row keeps what its name tells (robot, target, seed) for the grid.
fn damaged_run(folder: &Path, name: &str, e: anyhow::Error) -> Value {
    let mut row = damaged(name, reason(folder, &e));
    if let Some(config) = std::fs::read_to_string(folder.join("config.toml"))
        .ok()
        .and_then(|t| toml::from_str::<RunConfig>(&t).ok())
    {
        row["robot"] = json!(config.robot);
        row["target"] = json!(config.target_deg);
        row["seed"] = json!(config.seed.to_string());
        row["learner"] = json!(config.experiment.learner.name());
    }
    row
}

/// The newest modification of `files` in `dir`, if any exists.
fn modified(dir: &Path, files: &[&str]) -> Option<SystemTime> {
    files
        .iter()
        .filter_map(|f| std::fs::metadata(dir.join(f)).and_then(|m| m.modified()).ok())
        .max()
}

fn recently(time: Option<SystemTime>) -> bool {
    time.and_then(|t| t.elapsed().ok()).is_some_and(|age| age < RUNNING_WITHIN)
}

/// The rows of the folder's `generations.csv` as `T` (a run's or an evolution's), or none
/// if the file is not there yet.
fn generations<T: serde::de::DeserializeOwned>(folder: &Path) -> anyhow::Result<Option<Vec<T>>> {
    let path = folder.join("generations.csv");
    if !path.is_file() {
        return Ok(None);
    }
    Table::read(&path)?.rows().map(Some)
}

/// A curve of the page: its name and how a row gives its value (NaN for none).
type Curve<T> = (&'static str, fn(&T) -> f64);

/// `curves` of the folder's `generations.csv`, each as a JSON array (empty before the first
/// generation).
fn curves<T: serde::de::DeserializeOwned>(
    folder: &Path,
    curves: &[Curve<T>],
) -> anyhow::Result<serde_json::Map<String, Value>> {
    let mut columns = serde_json::Map::new();
    if let Some(rows) = generations::<T>(folder)? {
        for (name, value) in curves {
            columns.insert(name.to_string(), rows.iter().map(|r| number(value(r))).collect());
        }
    }
    Ok(columns)
}

fn run_row(folder: &Path, name: String, planned: Option<RunConfig>) -> anyhow::Result<Value> {
    let stored = match std::fs::read_to_string(folder.join("config.toml")) {
        Ok(text) => Some(
            toml::from_str::<RunConfig>(&text).map_err(|e| anyhow::anyhow!("config.toml: {e}"))?,
        ),
        Err(_) => None,
    };
    let Some(config) = stored.or(planned) else { anyhow::bail!("no config.toml") };
    // Progress in evaluations, which every learner spends alike (a batch of BO is not a
    // generation of HyperNEAT).
    let budget = config.experiment.budget();
    let rows: Option<Vec<GenerationRow>> = generations(folder)?;
    let (done, best, delta, evaluations, eta) = match rows.as_deref() {
        Some(rows @ [.., last]) => {
            // The best generation, the first of equals.
            let at = (0..rows.len())
                .max_by(|&a, &b| {
                    rows[a].best_fitness.total_cmp(&rows[b].best_fitness).then(b.cmp(&a))
                })
                .unwrap_or(0);
            let spent = last.evaluations as f64;
            let eta = last.wall_seconds / spent * (budget as f64 - spent).max(0.0);
            (rows.len(), rows[at].best_fitness, rows[at].best_delta_deg, spent, eta)
        }
        _ => (0, f64::NAN, f64::NAN, 0.0, f64::NAN),
    };
    let state = if evaluations >= budget as f64 {
        "finished"
    } else if recently(modified(folder, &["generations.csv", "evaluations.csv", "dispatch.csv"])) {
        "running"
    } else if done == 0 && !folder.join("evaluations.csv").is_file() {
        "planned"
    } else {
        "stopped"
    };
    Ok(json!({
        "name": name,
        "robot": config.robot,
        "target": config.target_deg,
        "seed": config.seed.to_string(),
        "learner": config.experiment.learner.name(),
        "state": state,
        "done": done,
        "evaluations": evaluations,
        "budget": budget,
        "best_fitness": number(best),
        "best_delta_deg": number(delta),
        "eta_seconds": if state == "finished" { Value::Null } else { number(eta) },
    }))
}

/// One run: its curves per generation, its front, and which figures it has.
pub fn run(folder: &Path) -> anyhow::Result<Value> {
    let config: RunConfig =
        toml::from_str(&std::fs::read_to_string(folder.join("config.toml"))?)
            .map_err(|e| anyhow::anyhow!("{}: {e}", folder.join("config.toml").display()))?;
    let curves = curves::<GenerationRow>(
        folder,
        &[
            ("generation", |r| r.generation as f64),
            ("best_fitness", |r| r.best_fitness),
            ("mean_fitness", |r| r.mean_fitness),
            ("best_delta_deg", |r| r.best_delta_deg),
            ("mean_delta_deg", |r| r.mean_delta_deg),
            ("mover_share", |r| r.mover_share),
            ("evaluations", |r| r.evaluations as f64),
            ("simulations", |r| r.simulations.map_or(f64::NAN, |n| n as f64)),
            ("wall_seconds", |r| r.wall_seconds),
            ("species", |r| r.species as f64),
        ],
    )?;
    // The Pareto front in (distProjection, δ) of the evaluations so far, as the report draws
    // it (NSGA-II's objectives; any learner's evaluations have a front).
    let points: Vec<(f64, f64)> = report::objectives_of(folder)?
        .unwrap_or_default()
        .into_iter()
        .map(|(d, a, _)| (d, a))
        .collect();
    let front: Vec<Value> = report::curves::front(&points)
        .into_iter()
        .map(|(d, a)| json!([number(d), number(a)]))
        .collect();
    let has = |f: &str| folder.join(f).is_file();
    Ok(json!({
        "robot": config.robot,
        "target": config.target_deg,
        "seed": config.seed.to_string(),
        "learner": config.experiment.learner.name(),
        "budget": config.experiment.budget(),
        "generations": curves,
        "front": front,
        "trajectories": has("trajectories.png"),
        "replay": has("best/controller.json") || has(runs::run::CHECKPOINT),
    }))
}

/// The run folders under `folder` whose dispatch logs count: its runs wherever they are,
/// and its evolutions' infancies; a committed run keeps its log compressed.
fn run_folders(folder: &Path) -> Vec<PathBuf> {
    let found = find(folder);
    let mut runs: Vec<PathBuf> = found.runs.into_iter().map(|(f, _, _)| f).collect();
    for (evolution, _) in found.evolutions {
        let infancy = evolution.join("infancy");
        runs.extend(
            subfolders(&infancy, |_| true).unwrap_or_default().into_iter().map(|n| infancy.join(n)),
        );
    }
    runs.retain(|r| r.join("dispatch.csv").is_file() || r.join("dispatch.csv.gz").is_file());
    runs
}

/// The workers as the dispatch logs tell them: per worker its evaluations, re-queued jobs,
/// checks and failed checks.
pub fn cluster(folder: &Path) -> anyhow::Result<Value> {
    #[derive(Default)]
    struct Worker {
        accepted: u64,
        requeued: u64,
        verified: u64,
        wrong: u64,
        redone: u64,
        seconds: f64,
    }
    let mut workers: std::collections::BTreeMap<String, Worker> = Default::default();
    let mut cached = 0u64;
    let runs = run_folders(folder);
    for run in &runs {
        // A committed run may keep it only compressed.
        let Ok(Some(t)) = Table::read_either(&run.join("dispatch.csv")) else { continue };
        let Ok(rows) = t.rows::<DispatchRow>() else { continue };
        for row in rows {
            let outcome = row.outcome.as_str();
            if outcome == "cached" {
                cached += 1;
                continue;
            }
            let worker = workers.entry(row.worker.clone()).or_default();
            match outcome {
                "accepted" => {
                    worker.accepted += 1;
                    worker.seconds += row.wall_seconds.unwrap_or(0.0);
                }
                "verified" => worker.verified += 1,
                o if o.starts_with("requeued") => worker.requeued += 1,
                o if o.starts_with("wrong") => worker.wrong += 1,
                o if o.starts_with("redone") => worker.redone += 1,
                _ => {}
            }
        }
    }
    let rows: Vec<Value> = workers
        .into_iter()
        .map(|(name, w)| {
            json!({
                "worker": name, "accepted": w.accepted, "requeued": w.requeued, "verified": w.verified,
                "wrong": w.wrong, "redone": w.redone, "quarantined": w.wrong > 0,
                "mean_seconds": number(w.seconds / w.accepted as f64),
            })
        })
        .collect();
    Ok(json!({ "runs": runs.len(), "workers": rows, "cached": cached }))
}
