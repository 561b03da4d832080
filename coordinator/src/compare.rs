//! `coordinator compare`: runs side by side over a window of generations, from their folders
//! (`generations.csv`, `best/`, `config.toml`, `body.json`), as a Markdown table. It is how an
//! ablation is read: whether a population walks (movers), in the target direction (mean δ),
//! and what its champion's controller does (oscillating hinges).

use crate::run::RunConfig;
use anyhow::{Context, bail};
use protocol::{CpgParams, Layout};
use std::path::{Path, PathBuf};

/// One run over a window of generations.
#[derive(Clone, Debug, PartialEq)]
pub struct RunWindow {
    pub dir: PathBuf,
    /// The generations averaged (inclusive).
    pub from: u32,
    pub to: u32,
    /// Means over the window of the per-generation figures (each generation has the same
    /// number of evaluations). `None` where the run's CSV predates the column.
    pub mover_share: Option<f64>,
    pub mean_delta_deg: f64,
    pub mean_delta_deg_movers: Option<f64>,
    /// The population's mean δ over as many generations from generation 0: the window's
    /// mean δ over this one is the fall of the paper's Fig. 4.
    pub first_mean_delta_deg: f64,
    /// At generation `to`: the best individual's fitness, δ and distProjection.
    pub best_fitness: f64,
    pub best_delta_deg: f64,
    pub best_dist_projection: f64,
    /// The stored best controller's oscillating hinges, of all its hinges.
    pub champion_oscillating: (usize, usize),
    /// From `evaluations.csv`, when it is there (not the committed `.gz`): over the bred
    /// (non-elite) children of the window, the share whose first parent was a mover, and
    /// the share of those that are movers themselves: whether selection breeds from walkers,
    /// and whether their children keep walking.
    pub descent: Option<Descent>,
}

/// Who breeds, and what their children do, over a window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Descent {
    pub children: usize,
    pub of_movers: f64,
    pub movers_among_children_of_movers: f64,
}

/// Reads the descent of generations `from..=to` from a run's `evaluations.csv`.
fn descent(dir: &Path, from: u32, to: u32, threshold: f64) -> anyhow::Result<Option<Descent>> {
    let path = dir.join("evaluations.csv");
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(None) };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).with_context(|| format!("{} has no {name} column", path.display()));
    let (generation, individual, origin, parent, displacement) = (col("generation")?, col("individual")?, col("origin")?, col("parent1")?, col("displacement_m")?);
    // (generation, individual) -> (mover, origin, first parent)
    let mut rows = std::collections::BTreeMap::new();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let field = |c: usize| f.get(c).copied().with_context(|| format!("{} line {}: too few fields", path.display(), k + 2));
        let at = |c: usize| -> anyhow::Result<u32> { field(c)?.parse().with_context(|| format!("{} line {}: not a number", path.display(), k + 2)) };
        let moved = field(displacement)?.parse::<f64>().is_ok_and(|d| d >= threshold);
        let first_parent = field(parent)?.parse::<u32>().ok();
        rows.insert((at(generation)?, at(individual)?), (moved, field(origin)?.to_string(), first_parent));
    }
    let (mut children, mut of_movers, mut kept) = (0usize, 0usize, 0usize);
    for (&(g, _), (moved, origin, first_parent)) in rows.range((from.max(1), 0)..=(to, u32::MAX)) {
        let Some(p) = first_parent.filter(|_| origin != "elite") else { continue };
        children += 1;
        if rows.get(&(g - 1, p)).is_some_and(|r| r.0) {
            of_movers += 1;
            kept += usize::from(*moved);
        }
    }
    if children == 0 {
        return Ok(None);
    }
    Ok(Some(Descent {
        children,
        of_movers: of_movers as f64 / children as f64,
        movers_among_children_of_movers: if of_movers == 0 { f64::NAN } else { kept as f64 / of_movers as f64 },
    }))
}

/// Reads the run in `dir` over generations `from..=to` (`to` = None: its last generation).
pub fn window(dir: &Path, from: u32, to: Option<u32>) -> anyhow::Result<RunWindow> {
    let path = dir.join("generations.csv");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {} (is {} a run folder?)", path.display(), dir.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.filter(|l| !l.is_empty()).map(|l| l.split(',').collect()).collect();
    let Some(last) = rows.last() else { bail!("{} has no generation yet", path.display()) };
    let column = |names: &[&str]| names.iter().find_map(|n| header.iter().position(|h| h == n));
    let number = |row: &[&str], c: usize, line: usize| -> anyhow::Result<f64> {
        let v = row.get(c).with_context(|| format!("{} line {}: too few fields", path.display(), line + 2))?;
        v.parse::<f64>().with_context(|| format!("{} line {}: {v:?} is not a number", path.display(), line + 2))
    };
    let generation = column(&["generation"]).with_context(|| format!("{} has no generation column", path.display()))?;
    let to = match to {
        Some(t) => t,
        None => number(last, generation, rows.len() - 1)? as u32,
    };
    if from > to {
        bail!("--from {from} is after --to {to}");
    }
    let pick = |from: u32, to: u32| -> anyhow::Result<Vec<(usize, &Vec<&str>)>> {
        let mut picked = Vec::new();
        for (i, r) in rows.iter().enumerate() {
            if (from..=to).contains(&(number(r, generation, i)? as u32)) {
                picked.push((i, r));
            }
        }
        if picked.len() != (to - from + 1) as usize {
            bail!("{} holds {} of generations {from}-{to}: the run is not that far yet", path.display(), picked.len());
        }
        Ok(picked)
    };
    let picked = pick(from, to)?;
    let first = pick(0, to - from)?;
    let mean_over = |picked: &[(usize, &Vec<&str>)], names: &[&str]| -> anyhow::Result<Option<f64>> {
        let Some(c) = column(names) else { return Ok(None) };
        let mut sum = 0.0;
        for (i, r) in picked {
            sum += number(r, c, *i)?;
        }
        Ok(Some(sum / picked.len() as f64))
    };
    let mean_of = |names: &[&str]| mean_over(&picked, names);
    let at_to = |names: &[&str]| -> anyhow::Result<f64> {
        let c = column(names).with_context(|| format!("{} has no {} column", path.display(), names[0]))?;
        let (i, r) = picked.last().expect("the window is not empty");
        number(r, c, *i)
    };
    let config: RunConfig = toml::from_str(&read(dir, "config.toml")?).with_context(|| format!("{}/config.toml", dir.display()))?;
    let body = protocol::robot_file::parse(&read(dir, "body.json")?, "body.json")?;
    let layout = Layout::new(&body, &config.profile.geometry)?;
    // A run still going has no best/ yet: its checkpoint holds the champion so far.
    let controller: CpgParams = match read(dir, "best/controller.json") {
        Ok(text) => serde_json::from_str(&text).with_context(|| format!("{}/best/controller.json", dir.display()))?,
        Err(e) => match crate::run::Checkpoint::read(&dir.join(crate::run::CHECKPOINT))? {
            Some(c) if !c.champions.is_empty() => c.champions[0].controller.clone(),
            _ => return Err(e),
        },
    };
    controller.validate(&body, &layout)?;
    let report = worker::oscillation::analyse(&body, &layout, &controller, &config.profile);
    Ok(RunWindow {
        dir: dir.to_path_buf(),
        from,
        to,
        mover_share: mean_of(&["mover_share"])?,
        mean_delta_deg: mean_of(&["mean_delta_deg"])?.with_context(|| format!("{} has no mean_delta_deg column", path.display()))?,
        mean_delta_deg_movers: mean_of(&["mean_delta_deg_movers"])?,
        first_mean_delta_deg: mean_over(&first, &["mean_delta_deg"])?.expect("checked above"),
        best_fitness: at_to(&["best_fitness"])?,
        best_delta_deg: at_to(&["best_delta_deg"])?,
        best_dist_projection: at_to(&["best_dist_projection_m", "best_dist_projection"])?,
        champion_oscillating: (report.oscillating(), report.hinges.len()),
        descent: descent(dir, from, to, config.experiment.diagnostics.mover_displacement_m)?,
    })
}

fn read(dir: &Path, name: &str) -> anyhow::Result<String> {
    let p = dir.join(name);
    std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
}

/// A run's name in a table or legend: the last `depth` components of its folder.
pub fn row_name(dir: &Path, depth: usize) -> String {
    let parts: Vec<String> = dir.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    parts[parts.len().saturating_sub(depth.max(1))..].join("/")
}

/// The windows as a Markdown table, one row per run, named by the last `depth` components of
/// its folder.
pub fn markdown(windows: &[RunWindow], depth: usize) -> String {
    let optional = |v: Option<f64>, scale: f64| v.map_or("n/a".to_string(), |v| format!("{:.1}", v * scale));
    let mut t = String::from(
        "| run | generations | movers (%) | mean δ, all (°) | mean δ, movers (°) | mean δ / first generations' | best fitness (last gen) | best δ (°) | best distProjection (m) | champion's oscillating hinges | children of movers (%) | movers among them (%) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for w in windows {
        let name = row_name(&w.dir, depth);
        t += &format!(
            "| {name} | {}-{} | {} | {:.1} | {} | {:.2} | {:.3} | {:.1} | {:.3} | {} of {} | {} | {} |\n",
            w.from,
            w.to,
            optional(w.mover_share, 100.0),
            w.mean_delta_deg,
            optional(w.mean_delta_deg_movers, 1.0),
            w.mean_delta_deg / w.first_mean_delta_deg,
            w.best_fitness,
            w.best_delta_deg,
            w.best_dist_projection,
            w.champion_oscillating.0,
            w.champion_oscillating.1,
            optional(w.descent.map(|d| d.of_movers), 100.0),
            optional(w.descent.map(|d| d.movers_among_children_of_movers), 100.0),
        );
    }
    t
}

/// The population's mean δ and share of movers per generation of the run in `dir`, from its
/// `generations.csv` (no movers for a CSV that predates the column): one line of a figure.
pub fn delta_line(dir: &Path, label: String) -> anyhow::Result<crate::plots::DeltaLine> {
    let path = dir.join("generations.csv");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {} (is {} a run folder?)", path.display(), dir.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(generation), Some(delta)) = (col("generation"), col("mean_delta_deg")) else {
        bail!("{} has no generation or mean_delta_deg column", path.display());
    };
    let movers = col("mover_share");
    let mut line = crate::plots::DeltaLine { label, points: Vec::new(), movers: Vec::new() };
    for (k, row) in lines.enumerate() {
        let f: Vec<&str> = row.split(',').collect();
        let value = |c: usize| -> anyhow::Result<f64> {
            let v = f.get(c).with_context(|| format!("{} line {}: too few fields", path.display(), k + 2))?;
            v.parse().with_context(|| format!("{} line {}: {v:?} is not a number", path.display(), k + 2))
        };
        let g = value(generation)? as u32;
        line.points.push((g, value(delta)?));
        if let Some(m) = movers {
            line.movers.push((g, value(m)?));
        }
    }
    Ok(line)
}
