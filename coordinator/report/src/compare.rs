//! `coordinator compare`: runs side by side over a window of generations, from their folders
//! (`generations.csv`, `best/`, `config.toml`, `body.json`), as a Markdown table. It is how an
//! ablation is read: whether a population walks (movers), in the target direction (mean δ),
//! and what its champion's controller does (oscillating hinges).

use super::table::Table;
use anyhow::{Context, bail};
use protocol::{CpgParams, Layout};
use runs::rows::EvaluationRow;
use runs::rows::GenerationRow;
use runs::run::RunConfig;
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
    /// From `evaluations.csv` (or its `.gz`), when it is there: over the bred
    /// (non-elite) children of the window, the share whose first parent was a mover, and
    /// the share of those that are movers themselves: whether selection breeds from walkers,
    /// and whether their children keep walking.
    pub descent: Option<Descent>,
}

/// Who breeds, and what their children do, over a window.
#[derive(Clone, Debug, PartialEq)]
pub struct Descent {
    /// The bred (non-elite) children of the window.
    pub children: usize,
    /// The share of them whose first parent was a mover.
    pub of_movers: f64,
    /// Of those, the share that are movers themselves (NaN without any).
    pub movers_among_children_of_movers: f64,
    /// Of the children of a well-directed mover (δ < [`DIRECTED_PARENT_DEG`]), the share that
    /// are movers within [`DIRECTED_CHILD_DEG`] of the target: whether the direction is
    /// inherited (NaN without any).
    pub directed_kept: f64,
    /// Of the same children, the share that are movers walking away from the target
    /// (δ > 90°): a turned-around gait, which a symmetric body makes one mutation away.
    pub directed_reversed: f64,
    /// The median |δ child − δ first parent| over children that move, of parents that moved
    /// (degrees; NaN without any).
    pub median_delta_change_deg: f64,
    /// The children of well-directed movers by what made them, in name order.
    pub by_making: Vec<MadeBy>,
}

/// The children of well-directed movers that one operator made: its name is the `origin`,
/// with the `mutation` in brackets where `evaluations.csv` records it ("mutant (weights+node)").
#[derive(Clone, Debug, PartialEq)]
pub struct MadeBy {
    pub name: String,
    pub children: usize,
    /// Movers within [`DIRECTED_CHILD_DEG`] of the target.
    pub kept: usize,
    /// Movers with δ > 90°.
    pub reversed: usize,
}

/// A mover with a δ below this (degrees) is a well-directed parent.
pub const DIRECTED_PARENT_DEG: f64 = 20.0;
/// A child of a well-directed parent keeps the direction if it moves within this δ (degrees).
pub const DIRECTED_CHILD_DEG: f64 = 30.0;

/// Reads the descent of generations `from..=to` from a run's `evaluations.csv`.
fn descent(dir: &Path, from: u32, to: u32, threshold: f64) -> anyhow::Result<Option<Descent>> {
    let Some(table) = Table::read_either(&dir.join("evaluations.csv"))? else { return Ok(None) };
    descent_of(&table, from, to, threshold)
}

fn descent_of(t: &Table, from: u32, to: u32, threshold: f64) -> anyhow::Result<Option<Descent>> {
    struct Row {
        /// δ if it moved.
        mover_delta: Option<f64>,
        origin: String,
        mutation: String,
        first_parent: Option<u32>,
    }
    if from.max(1) > to {
        return Ok(None); // generation 0 has no parents
    }
    let mut rows = std::collections::BTreeMap::new();
    for r in t.rows::<EvaluationRow>()? {
        let moved = r.displacement_m.is_some_and(|d| d >= threshold);
        let row = Row {
            mover_delta: if moved { r.delta_deg } else { None },
            origin: r.origin,
            mutation: r.mutation,
            first_parent: r.parent1,
        };
        rows.insert((r.generation, r.individual as u32), row);
    }
    let (mut children, mut of_movers, mut kept, mut of_directed, mut directed_kept, mut reversed) =
        (0usize, 0usize, 0usize, 0usize, 0usize, 0usize);
    let mut changes = Vec::new();
    let mut by_making = std::collections::BTreeMap::<String, MadeBy>::new();
    for (&(g, _), child) in rows.range((from.max(1), 0)..=(to, u32::MAX)) {
        let Some(p) = child.first_parent.filter(|_| child.origin != "elite") else { continue };
        children += 1;
        let Some(parent_delta) = rows.get(&(g - 1, p)).and_then(|r| r.mover_delta) else {
            continue;
        };
        of_movers += 1;
        if let Some(d) = child.mover_delta {
            kept += 1;
            changes.push((d - parent_delta).abs());
        }
        if parent_delta < DIRECTED_PARENT_DEG {
            let (is_kept, is_reversed) = (
                child.mover_delta.is_some_and(|d| d < DIRECTED_CHILD_DEG),
                child.mover_delta.is_some_and(|d| d > 90.0),
            );
            of_directed += 1;
            directed_kept += usize::from(is_kept);
            reversed += usize::from(is_reversed);
            let name = if child.mutation.is_empty() {
                child.origin.to_string()
            } else {
                format!("{} ({})", child.origin, child.mutation)
            };
            let made = by_making.entry(name.clone()).or_insert(MadeBy {
                name,
                children: 0,
                kept: 0,
                reversed: 0,
            });
            made.children += 1;
            made.kept += usize::from(is_kept);
            made.reversed += usize::from(is_reversed);
        }
    }
    if children == 0 {
        return Ok(None);
    }
    let share =
        |part: usize, whole: usize| if whole == 0 { f64::NAN } else { part as f64 / whole as f64 };
    changes.sort_by(f64::total_cmp);
    let median = match changes.len() {
        0 => f64::NAN,
        m if m % 2 == 1 => changes[m / 2],
        m => (changes[m / 2 - 1] + changes[m / 2]) / 2.0,
    };
    Ok(Some(Descent {
        children,
        of_movers: share(of_movers, children),
        movers_among_children_of_movers: share(kept, of_movers),
        directed_kept: share(directed_kept, of_directed),
        directed_reversed: share(reversed, of_directed),
        median_delta_change_deg: median,
        by_making: by_making.into_values().collect(),
    }))
}

/// Reads the run in `dir` over generations `from..=to` (`to` = None: its last generation).
pub fn window(dir: &Path, from: u32, to: Option<u32>) -> anyhow::Result<RunWindow> {
    let (path, rows) = generations(dir)?;
    let Some(last) = rows.last() else { bail!("{} has no generation yet", path.display()) };
    let to = to.unwrap_or(last.generation);
    if from > to {
        bail!("--from {from} is after --to {to}");
    }
    // The rows of generations from..=to, all of them.
    let pick = |from: u32, to: u32| -> anyhow::Result<Vec<&GenerationRow>> {
        let picked: Vec<&GenerationRow> =
            rows.iter().filter(|r| (from..=to).contains(&r.generation)).collect();
        if picked.len() != (to - from + 1) as usize {
            bail!(
                "{} holds {} of generations {from}-{to}: the run is not that far yet",
                path.display(),
                picked.len()
            );
        }
        Ok(picked)
    };
    let picked = pick(from, to)?;
    let first = pick(0, to - from)?;
    // A column older runs lack reads as NaN (not measured): its mean is none.
    let mean_over = |rows: &[&GenerationRow], value: fn(&GenerationRow) -> f64| {
        let mean = rows.iter().map(|r| value(r)).sum::<f64>() / rows.len() as f64;
        (!mean.is_nan()).then_some(mean)
    };
    let mean_of = |value: fn(&GenerationRow) -> f64| mean_over(&picked, value);
    let at_to = *picked.last().expect("the window is not empty");
    let config: RunConfig = toml::from_str(&read(dir, "config.toml")?)
        .with_context(|| format!("{}/config.toml", dir.display()))?;
    let body = protocol::robot_file::parse(&read(dir, "body.json")?, "body.json")?;
    let layout = Layout::for_profile(&body, &config.profile)?;
    // A run still going has no best/ yet: its checkpoint holds the champion so far.
    let controller: CpgParams = match read(dir, "best/controller.json") {
        Ok(text) => serde_json::from_str(&text)
            .with_context(|| format!("{}/best/controller.json", dir.display()))?,
        Err(e) => match runs::run::Checkpoint::read(&dir.join(runs::run::CHECKPOINT))? {
            Some(c) if !c.champions.is_empty() => c.champions[0].controller.clone(),
            _ => return Err(e),
        },
    };
    controller.validate(&body, &layout)?;
    let oscillating =
        sim::oscillation::oscillating_hinges(&body, &layout, &controller, &config.profile);
    Ok(RunWindow {
        dir: dir.to_path_buf(),
        from,
        to,
        mover_share: mean_of(|r| r.mover_share),
        mean_delta_deg: mean_of(|r| r.mean_delta_deg).unwrap_or(f64::NAN),
        mean_delta_deg_movers: mean_of(|r| r.mean_delta_deg_movers),
        first_mean_delta_deg: mean_over(&first, |r| r.mean_delta_deg).unwrap_or(f64::NAN),
        best_fitness: at_to.best_fitness,
        best_delta_deg: at_to.best_delta_deg,
        best_dist_projection: at_to.best_dist_projection_m,
        champion_oscillating: (oscillating, controller.oscillators.len()),
        descent: descent(dir, from, to, config.experiment.diagnostics.mover_displacement_m)?,
    })
}

/// A run folder's `generations.csv`: its path and its rows.
fn generations(dir: &Path) -> anyhow::Result<(std::path::PathBuf, Vec<GenerationRow>)> {
    let path = dir.join("generations.csv");
    if !path.is_file() {
        bail!("{} is missing: is {} a run folder?", path.display(), dir.display());
    }
    let rows = Table::read(&path)?.rows()?;
    Ok((path, rows))
}

fn read(dir: &Path, name: &str) -> anyhow::Result<String> {
    let p = dir.join(name);
    std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
}

/// A run's name in a table or legend: the last `depth` components of its folder.
pub fn row_name(dir: &Path, depth: usize) -> String {
    let parts: Vec<String> =
        dir.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    parts[parts.len().saturating_sub(depth.max(1))..].join("/")
}

/// The windows as a Markdown table, one row per run, named by the last `depth` components of
/// its folder.
pub fn markdown(windows: &[RunWindow], depth: usize) -> String {
    // n/a: the CSV predates the column, or nothing to count (no child of a mover).
    let optional = |v: Option<f64>, scale: f64| {
        v.filter(|v| !v.is_nan()).map_or("n/a".to_string(), |v| format!("{:.1}", v * scale))
    };
    let mut t = String::from(
        "| run | generations | movers (%) | mean δ, all (°) | mean δ, movers (°) | mean δ / first generations' | best fitness (last gen) | best δ (°) | best distProjection (m) | champion's oscillating hinges | children of movers (%) | movers among them (%) | direction kept (%) | reversed (%) | median δ change (°) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for w in windows {
        let name = row_name(&w.dir, depth);
        t += &format!(
            "| {name} | {}-{} | {} | {:.1} | {} | {:.2} | {:.3} | {:.1} | {:.3} | {} of {} | {} | {} | {} | {} | {} |\n",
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
            optional(w.descent.as_ref().map(|d| d.of_movers), 100.0),
            optional(w.descent.as_ref().map(|d| d.movers_among_children_of_movers), 100.0),
            optional(w.descent.as_ref().map(|d| d.directed_kept), 100.0),
            optional(w.descent.as_ref().map(|d| d.directed_reversed), 100.0),
            optional(w.descent.as_ref().map(|d| d.median_delta_change_deg), 1.0),
        );
    }
    t
}

/// Of the children of well-directed movers, per run and by what made them, the share that
/// keep the direction and the share that turn around, as a Markdown table; None if no run has
/// `evaluations.csv` for its window.
pub fn made_by_markdown(windows: &[RunWindow], depth: usize) -> Option<String> {
    let mut t = format!(
        "| run | generations | made by | children of movers with δ < {DIRECTED_PARENT_DEG}° | direction kept (%) | reversed (%) |\n|---|---|---|---|---|---|\n"
    );
    let mut any = false;
    for w in windows {
        let Some(d) = &w.descent else { continue };
        for m in &d.by_making {
            any = true;
            let pct = |part: usize| 100.0 * part as f64 / m.children as f64;
            t += &format!(
                "| {} | {}-{} | {} | {} | {:.1} | {:.1} |\n",
                row_name(&w.dir, depth),
                w.from,
                w.to,
                m.name,
                m.children,
                pct(m.kept),
                pct(m.reversed)
            );
        }
    }
    any.then_some(t)
}

/// The population's mean δ and share of movers per generation of the run in `dir`, from its
/// `generations.csv` (no movers for a CSV that predates the column): one line of a figure.
pub fn delta_line(dir: &Path, label: String) -> anyhow::Result<super::plots::DeltaLine> {
    let (_, rows) = generations(dir)?;
    let mut line = super::plots::DeltaLine {
        label,
        points: Vec::new(),
        movers: Vec::new(),
        colour: None,
        thin: false,
    };
    for r in &rows {
        line.points.push((r.generation, r.mean_delta_deg));
        // NaN where the CSV predates the column: no movers.
        if !r.mover_share.is_nan() {
            line.movers.push((r.generation, r.mover_share));
        }
    }
    Ok(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An `evaluations.csv` of rows `generation,individual,origin,parent1,parent2,delta_deg,
    /// displacement_m,mutation`, the other columns filled in.
    fn evaluations(rows: &str) -> Table {
        let mut csv = format!("{}\n", EvaluationRow::HEADER);
        for row in rows.lines() {
            let f: Vec<&str> = row.split(',').collect();
            let mutation = f.get(7).copied().unwrap_or("");
            csv += &format!(
                "{},{},{},{},{},0.5,{},1,0,1,{},2,true,,{mutation}\n",
                f[0], f[1], f[2], f[3], f[4], f[5], f[6]
            );
        }
        Table::parse(csv.as_bytes(), Path::new("e.csv")).unwrap()
    }

    #[test]
    fn descent_follows_first_parents_into_the_previous_generation() {
        // Generation 0: 0 a well-directed mover (δ 10°), 1 a mover at δ 50°, 2 does not move.
        // Generation 1: an elite (not counted), children of 0 (kept: δ 25°; lost: δ 40°;
        // reversed: δ 120°),
        // of 1 (a mover at δ 44°) and of 2 (a mover, but its parent was not).
        let t = evaluations(
            "0,0,random,,,10,0.5\n0,1,random,,,50,0.5\n0,2,random,,,5,0.01\n\
             1,0,elite,0,,10,0.5\n1,1,mutant,0,,25,0.4\n1,2,crossover,0,1,40,0.3\n1,3,mutant,1,,44,0.2\n1,4,mutant,2,,80,0.2\n1,5,mutant,0,,120,0.2",
        );
        let d = descent_of(&t, 1, 1, 0.1).unwrap().unwrap();
        assert_eq!(d.children, 5);
        assert_eq!(d.of_movers, 0.8);
        assert_eq!(d.movers_among_children_of_movers, 1.0);
        assert_eq!(d.directed_kept, 1.0 / 3.0, "of 0's three children, one within 30°");
        assert_eq!(d.directed_reversed, 1.0 / 3.0, "and one walks away");
        // |25 − 10|, |40 − 10|, |44 − 50|, |120 − 10| → 6, 15, 30, 110.
        assert_eq!(d.median_delta_change_deg, 22.5);
        assert_eq!(descent_of(&t, 0, 0, 0.1).unwrap(), None, "generation 0 has no parents");
        let made: Vec<(&str, usize, usize, usize)> =
            d.by_making.iter().map(|m| (m.name.as_str(), m.children, m.kept, m.reversed)).collect();
        assert_eq!(made, [("crossover", 1, 0, 0), ("mutant", 2, 1, 1)]);
    }

    #[test]
    fn descent_names_the_mutation_where_it_is_recorded() {
        let t = evaluations(
            "0,0,initial,,,10,0.5,\n0,1,initial,,,12,0.5,\n\
             1,0,mutant,0,,11,0.4,weights\n1,1,mutant,0,,170,0.4,weights+node\n1,2,mutant,1,,15,0.4,weights\n1,3,clone,1,,12,0.5,",
        );
        let d = descent_of(&t, 1, 1, 0.1).unwrap().unwrap();
        let made: Vec<(&str, usize, usize, usize)> =
            d.by_making.iter().map(|m| (m.name.as_str(), m.children, m.kept, m.reversed)).collect();
        assert_eq!(
            made,
            [("clone", 1, 1, 0), ("mutant (weights)", 2, 2, 0), ("mutant (weights+node)", 1, 0, 1)]
        );
    }
}
