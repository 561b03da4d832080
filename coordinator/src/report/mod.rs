//! `coordinator report DIR`: the paper's figures and table from a suite folder (or any
//! folder of run folders), finished, running or interrupted: it uses what the runs'
//! checkpoints hold and says what is missing.
//!
//! * Fig. 4: per robot, the population's mean δ against generation, one line per target,
//!   averaged over the repeats that reached that generation, with the share of movers below.
//! * Fig. 5: per robot and target, the best three trajectories over all repeats.
//! * A table per robot × target: the best individual's fitness, δ, distProjection, speed
//!   (distProjection over the evaluation's duration) and lengthTra, mean ± sd over repeats.

pub mod compare;
pub mod curves;
pub mod evolution;
pub mod plots;
pub mod table;
pub mod viewer;

use crate::config::LearnerName;
use plots::DeltaLine;
use crate::run::{Champion, Checkpoint, RunConfig};
use crate::suite::{SUITE_FILE, SuiteConfig};
use anyhow::{Context, bail};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The Pareto front of a run's evaluations in (distProjection, δ): `NAME.csv` and the figure
/// `NAME.png`/`.svg` (all evaluations and the front) in `out`; its hypervolume and the best
/// Eq. 5 fitness of a front member. None if the run has no `evaluations.csv` (nor `.gz`).
pub fn run_front(run: &Path, out: &Path, name: &str, title: &str) -> anyhow::Result<Option<(f64, Option<f64>)>> {
    let Some(evaluations) = objectives_of(run).with_context(|| format!("run {}", run.display()))? else { return Ok(None) };
    let points: Vec<(f64, f64)> = evaluations.iter().map(|&(d, a, _)| (d, a)).collect();
    let front_fitness = curves::front_with_fitness(&evaluations);
    let front: Vec<(f64, f64)> = front_fitness.iter().map(|&(d, a, _)| (d, a)).collect();
    let mut csv = String::from("dist_projection_m,delta_deg,fitness\n");
    for (d, a, f) in &front_fitness {
        let _ = writeln!(csv, "{d},{a},{f}");
    }
    write_file(&out.join(format!("{name}.csv")), &csv)?;
    plots::front_figure(out, name, &points, &front, &format!("{title}: {} evaluations and their Pareto front", points.len()))?;
    Ok(Some((curves::hypervolume(&front), curves::best_on_front(&front_fitness))))
}

/// One run as the report sees it.
#[derive(Clone, Debug)]
pub struct RunState {
    pub name: String,
    pub robot: String,
    pub target_deg: f64,
    pub seed: u64,
    pub learner: LearnerName,
    /// Generations done, of how many; None when the run has no checkpoint yet.
    pub progress: Option<(u32, u32)>,
    /// The run's budget of evaluations.
    budget: usize,
    checkpoint: Option<Checkpoint>,
    duration_seconds: f64,
}

/// What the report found and wrote.
#[derive(Clone, Debug)]
pub struct ReportSummary {
    pub dir: PathBuf,
    pub runs: usize,
    pub complete: usize,
    /// Runs that have started but not finished: name, generations done, of how many.
    pub partial: Vec<(String, u32, u32)>,
    /// Runs of the suite with nothing to report yet.
    pub missing: Vec<String>,
}

/// Mean and sample standard deviation (0 for one value).
fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

/// The runs of `dir`: those its `suite.toml` plans, or else every sub-folder with a run in it.
fn find_runs(dir: &Path) -> anyhow::Result<Vec<RunState>> {
    let mut expected: Vec<(String, Option<RunConfig>)> = Vec::new();
    if dir.join(SUITE_FILE).is_file() {
        let suite = SuiteConfig::load(&dir.join(SUITE_FILE))?;
        for cell in suite.cells() {
            let robot_name = protocol::robot_file::builtin(cell.robot).map_or_else(|| robot_stem(cell.robot), |b| b.name.clone());
            expected.push((cell.name(&robot_name), Some(suite.run_config(&robot_name, &cell))));
        }
    } else {
        let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
        let mut names: Vec<String> = entries.filter_map(|e| e.ok()).filter(|e| e.path().join("config.toml").is_file()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        expected.extend(names.into_iter().map(|n| (n, None)));
    }
    if expected.is_empty() {
        // A folder of suites (the paper grid's hyperneat/ and bo/): their runs together, each
        // named by its suite's folder and its own.
        let mut suites: Vec<String> = std::fs::read_dir(dir)
            .with_context(|| format!("reading {}", dir.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| e.path().join(SUITE_FILE).is_file())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        suites.sort();
        let mut runs = Vec::new();
        for suite in suites {
            for mut run in find_runs(&dir.join(&suite))? {
                run.name = format!("{suite}/{}", run.name);
                runs.push(run);
            }
        }
        if runs.is_empty() {
            bail!("{} holds no suite.toml, no run folders and no suite folders", dir.display());
        }
        return Ok(runs);
    }
    let mut runs = Vec::new();
    for (name, planned) in expected {
        let folder = dir.join(&name);
        let stored: Option<RunConfig> = std::fs::read_to_string(folder.join("config.toml")).ok().and_then(|t| toml::from_str(&t).ok());
        let Some(config) = stored.or(planned) else { continue };
        let checkpoint = Checkpoint::read(&folder.join(crate::run::CHECKPOINT)).with_context(|| format!("run {name}"))?;
        let generations = config.experiment.evolution.generations;
        runs.push(RunState {
            name,
            robot: config.robot.clone(),
            target_deg: config.target_deg,
            seed: config.seed,
            learner: config.experiment.learner,
            progress: checkpoint.as_ref().map(|c| (c.done, generations)),
            budget: config.experiment.budget(),
            checkpoint,
            duration_seconds: config.profile.timing.duration_seconds,
        });
    }
    Ok(runs)
}

fn robot_stem(robot: &str) -> String {
    Path::new(robot).file_stem().map_or(robot.to_string(), |s| s.to_string_lossy().into_owned())
}

/// How a report is drawn.
#[derive(Clone, Copy, Debug)]
pub struct ReportOptions {
    /// The learner whose final best the others are measured against (evaluations to reach
    /// 50% and 90% of it), when a suite compares learners.
    pub reference: LearnerName,
}

/// Writes `dir/report/`: figures (PNG and SVG), `summary.md`, `summary.csv` and `index.html`.
pub fn write(dir: &Path, options: &ReportOptions) -> anyhow::Result<ReportSummary> {
    let runs = find_runs(dir)?;
    let out = dir.join("report");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    // Robots in the order they first appear, targets sorted.
    let mut robots: Vec<String> = Vec::new();
    for r in &runs {
        if !robots.contains(&r.robot) {
            robots.push(r.robot.clone());
        }
    }
    // Learners in the order they first appear; with more than one, each robot × target is
    // split by learner, and the learners are compared per evaluation.
    let mut learners: Vec<LearnerName> = Vec::new();
    for r in &runs {
        if !learners.contains(&r.learner) {
            learners.push(r.learner);
        }
    }
    let several = learners.len() > 1;
    let learner_index = |l: LearnerName| learners.iter().position(|&m| m == l).expect("listed above");
    let mut rows = Vec::new();
    let mut comparison = Vec::new();
    let mut html_sections = String::new();
    let mut html_learners = String::new();
    let mut grid: Vec<(String, Vec<DeltaLine>)> = Vec::new();
    for robot in &robots {
        let mine: Vec<&RunState> = runs.iter().filter(|r| &r.robot == robot).collect();
        let mut by_target: BTreeMap<i64, Vec<&RunState>> = BTreeMap::new();
        let mut by_cell: BTreeMap<(i64, usize), Vec<&RunState>> = BTreeMap::new();
        for r in &mine {
            let key = (r.target_deg * 1000.0).round() as i64;
            by_target.entry(key).or_default().push(r);
            by_cell.entry((key, learner_index(r.learner))).or_default().push(r);
        }
        let label = |group: &[&RunState]| {
            if several { format!("{:+}° {}", group[0].target_deg, group[0].learner.name()) } else { format!("{:+}°", group[0].target_deg) }
        };
        // Fig. 4.
        let lines: Vec<DeltaLine> = by_cell
            .values()
            .map(|group| {
                let longest = group.iter().filter_map(|r| r.checkpoint.as_ref()).map(|c| c.summaries.len()).max().unwrap_or(0);
                // The mean over the repeats that have generation g.
                let mean_at = |g: usize, figure: fn(&crate::run::GenerationSummary) -> f64| {
                    let values: Vec<f64> =
                        group.iter().filter_map(|r| r.checkpoint.as_ref()?.summaries.get(g).map(figure)).filter(|v| v.is_finite()).collect();
                    (!values.is_empty()).then(|| (g as u32, values.iter().sum::<f64>() / values.len() as f64))
                };
                DeltaLine {
                    label: label(group),
                    points: (0..longest).filter_map(|g| mean_at(g, |s| s.mean_delta_deg)).collect(),
                    movers: (0..longest).filter_map(|g| mean_at(g, |s| s.mover_share)).collect(),
                }
            })
            .collect();
        let fig4 = format!("fig4_{robot}");
        let repeats = by_cell.values().map(|g| g.len()).max().unwrap_or(0);
        plots::delta_by_target(&out, &fig4, &lines, &format!("{robot}: mean δ of the population, averaged over up to {repeats} repeats"))?;
        // Fig. 5 as the paper draws it: the best path per target, in the robot's frame.
        let framed: Vec<plots::FramedPath> = by_target
            .values()
            .filter_map(|group| {
                let best = group.iter().filter_map(|r| r.checkpoint.as_ref()?.champions.first()).max_by(|a, b| a.fitness().total_cmp(&b.fitness()))?;
                Some(plots::FramedPath { target_deg: group[0].target_deg, champion: best.clone() })
            })
            .collect();
        let fig5 = format!("fig5_{robot}");
        plots::robot_frame_figure(&out, &fig5, &framed, &format!("{robot}: the best path per target"))?;
        let _ = writeln!(
            html_sections,
            "<h2>{robot}</h2>\n<p><img src=\"{fig4}.png\" alt=\"Fig. 4, {robot}\" width=\"540\"> <img src=\"{fig5}.png\" alt=\"Fig. 5, {robot}, robot frame\" width=\"480\"></p>\n<p>Per target, the best three paths in the world frame (the robot starts facing −y):</p>\n<div class=\"row\">"
        );
        grid.push((robot.clone(), lines));
        // Fig. 5 and the table rows.
        for group in by_target.values() {
            let target = group[0].target_deg;
            let mut champions: Vec<&Champion> = group.iter().filter_map(|r| r.checkpoint.as_ref()).flat_map(|c| c.champions.iter()).collect();
            champions.sort_by(|a, b| b.fitness().total_cmp(&a.fitness()));
            let best3: Vec<Champion> = champions.iter().take(3).map(|c| (*c).clone()).collect();
            let fig5 = format!("fig5_{}", crate::suite::launch::key_safe(&format!("{robot}_t{target}")));
            let with_data = group.iter().filter(|r| r.checkpoint.is_some()).count();
            plots::trajectories_figure(&out, &fig5, &best3, target, &format!("{robot}, target {target:+}°: best 3 of {with_data} run(s)"))?;
            let _ = writeln!(html_sections, "<img src=\"{fig5}.png\" alt=\"Fig. 5, {robot} {target:+}\" width=\"360\">");
        }
        html_sections.push_str("</div>\n");
        // The table, per target (and learner).
        for group in by_cell.values() {
            let bests: Vec<(&Champion, f64)> = group
                .iter()
                .filter_map(|r| r.checkpoint.as_ref().and_then(|c| c.champions.first()).map(|c| (c, r.duration_seconds)))
                .collect();
            let name = if several { format!("{robot} · {}", group[0].learner.name()) } else { robot.clone() };
            rows.push(TableRow { robot: name, target: group[0].target_deg, bests: bests.iter().map(|(c, d)| Best::of(c, *d)).collect(), of: group.len() });
        }
        // The learners per evaluation.
        if several {
            for (&key, group) in &by_target {
                let target = group[0].target_deg;
                let cells: Vec<&Vec<&RunState>> = by_cell.iter().filter(|((k, _), _)| *k == key).map(|(_, g)| g).collect();
                let name = format!("learners_{}", crate::suite::launch::key_safe(&format!("{robot}_t{target}")));
                let lines: Vec<plots::CurveLine> = cells.iter().map(|g| curve_line(g)).collect();
                plots::best_so_far_figure(&out, &name, &lines, &format!("{robot}, target {target:+}°: best fitness so far, mean and range over repeats"))?;
                let _ = writeln!(html_learners, "<img src=\"{name}.png\" alt=\"learners, {robot} {target:+}\" width=\"540\">");
                comparison.extend(compare_learners(dir, &out, robot, target, &cells, options.reference)?);
            }
        }
    }
    plots::delta_grid(&out, "fig4", &grid, "Fig. 4: the population's mean δ per target, averaged over the repeats")?;
    let complete = runs.iter().filter(|r| r.progress.is_some_and(|(d, g)| d >= g)).count();
    let partial: Vec<(String, u32, u32)> = runs.iter().filter_map(|r| r.progress.filter(|(d, g)| d < g).map(|(d, g)| (r.name.clone(), d, g))).collect();
    let missing: Vec<String> = runs.iter().filter(|r| r.progress.is_none()).map(|r| r.name.clone()).collect();
    let summary = ReportSummary { dir: out.clone(), runs: runs.len(), complete, partial, missing };

    if several {
        write_file(&out.join("learners.csv"), &learners_csv(&comparison, options.reference))?;
        write_file(&out.join("learners.md"), &learners_markdown(&comparison, options.reference))?;
        let _ = write!(
            html_sections,
            "<h2>Learners per evaluation</h2>\n<p>Best fitness so far against evaluations (<a href=\"learners.md\">table</a>, <a href=\"learners.csv\">CSV</a>):</p>\n<div class=\"row\">\n{html_learners}</div>\n"
        );
    }
    write_file(&out.join("summary.csv"), &table_csv(&rows))?;
    write_file(&out.join("summary.md"), &(status_markdown(&summary) + "\n" + &table_markdown(&rows)))?;
    write_file(&out.join("index.html"), &index_html(dir, &summary, &rows, &html_sections))?;
    Ok(summary)
}

/// The best-so-far curve of each run of `group` that has a checkpoint.
fn curves_of(group: &[&RunState]) -> Vec<Vec<curves::Point>> {
    group.iter().filter_map(|r| r.checkpoint.as_ref()).map(|c| curves::best_so_far(&c.summaries)).collect()
}

/// The runs' best-so-far curves as one line: the mean and range over the runs that reached
/// each batch's evaluation count.
fn curve_line(group: &[&RunState]) -> plots::CurveLine {
    let curves = curves_of(group);
    let mut marks: Vec<usize> = curves.iter().flatten().map(|p| p.evaluations).collect();
    marks.sort_unstable();
    marks.dedup();
    let mut line = plots::CurveLine { label: group[0].learner.name().to_string(), mean: vec![], low: vec![], high: vec![] };
    for e in marks {
        let values: Vec<f64> = curves.iter().filter_map(|c| curves::at(c, e)).map(|p| p.fitness).collect();
        if values.is_empty() {
            continue;
        }
        let x = e as f64;
        line.mean.push((x, values.iter().sum::<f64>() / values.len() as f64));
        line.low.push((x, values.iter().copied().fold(f64::INFINITY, f64::min)));
        line.high.push((x, values.iter().copied().fold(f64::NEG_INFINITY, f64::max)));
    }
    line
}

/// One learner on one robot and target, per evaluation.
struct LearnerRow {
    robot: String,
    target: f64,
    learner: String,
    runs: usize,
    /// At a quarter, half and all of the budget: (evaluations, mean fitness, δ, distProjection
    /// of the best so far), None where no run has got that far.
    marks: Vec<(usize, Option<(f64, f64, f64)>)>,
    /// Evaluations to reach 50% and 90% of the reference learner's final best (mean over its
    /// runs): per run, None for a run that never does; the whole None without its runs.
    to_reach: Option<[Vec<Option<usize>>; 2]>,
    /// The hypervolume of each run's evaluations (distProjection and δ as two objectives),
    /// for the runs whose evaluations.csv is there.
    hypervolumes: Vec<f64>,
    /// Of the same runs, the best fitness (Eq. 5) of a member of the front.
    front_best: Vec<f64>,
}

impl LearnerRow {
    /// The mean hypervolume over the runs whose evaluations were read; None without any.
    fn mean_hypervolume(&self) -> Option<f64> {
        (!self.hypervolumes.is_empty()).then(|| self.hypervolumes.iter().sum::<f64>() / self.hypervolumes.len() as f64)
    }

    /// The mean over runs of the front's best fitness; None without any run's evaluations.
    fn mean_front_best(&self) -> Option<f64> {
        (!self.front_best.is_empty()).then(|| self.front_best.iter().sum::<f64>() / self.front_best.len() as f64)
    }
}

/// The (distProjection, δ°, fitness) of every valid evaluation of a run, from its
/// `evaluations.csv`; None if it is not there (a committed run may hold it only compressed).
fn objectives_of(run: &Path) -> anyhow::Result<Option<Vec<(f64, f64, f64)>>> {
    let path = run.join("evaluations.csv");
    if !path.is_file() {
        return Ok(None);
    }
    let table = self::table::Table::read(&path)?;
    let (d, a, f) = (table.require("dist_projection_m")?, table.require("delta_deg")?, table.require("fitness")?);
    let mut points = Vec::with_capacity(table.len());
    for row in 0..table.len() {
        if let (Some(d), Some(a), Some(f)) = (table.optional_number(row, d)?, table.optional_number(row, a)?, table.optional_number(row, f)?) {
            points.push((d, a, f));
        }
    }
    Ok(Some(points))
}

/// The evaluation counts a learner comparison is read at: about a quarter, a half and all of
/// the budget, each where every learner's batch has ended (BO asks 5 at a time, the others
/// 20), so that every learner is read after the same number of evaluations.
fn marks(budget: usize, batches: impl Iterator<Item = usize>) -> [usize; 3] {
    let step = batches.fold(1, lcm);
    [budget / 4, budget / 2, budget].map(|e| e / step * step)
}

fn lcm(a: usize, b: usize) -> usize {
    fn gcd(a: usize, b: usize) -> usize {
        if b == 0 { a } else { gcd(b, a % b) }
    }
    if a == 0 || b == 0 { a.max(b) } else { a / gcd(a, b) * b }
}

fn compare_learners(dir: &Path, out: &Path, robot: &str, target: f64, cells: &[&Vec<&RunState>], reference: LearnerName) -> anyhow::Result<Vec<LearnerRow>> {
    let reference: Option<f64> = cells.iter().find(|g| g[0].learner == reference).and_then(|g| {
        let finals: Vec<f64> = curves_of(g).iter().filter_map(|c| c.last().map(|p| p.fitness)).collect();
        (!finals.is_empty()).then(|| finals.iter().sum::<f64>() / finals.len() as f64)
    });
    let batches = cells.iter().flat_map(|g| g.iter()).filter_map(|r| r.checkpoint.as_ref()?.summaries.first().map(|s| s.evaluations));
    let marks = marks(cells.iter().flat_map(|g| g.iter()).map(|r| r.budget).max().unwrap_or(0), batches);
    cells
        .iter()
        .map(|g| {
            let curves = curves_of(g);
            let marks = marks
                .into_iter()
                .map(|e| {
                    let at: Vec<curves::Point> = curves.iter().filter_map(|c| curves::at(c, e)).collect();
                    let mean = |f: fn(&curves::Point) -> f64| at.iter().map(f).sum::<f64>() / at.len() as f64;
                    (e, (!at.is_empty()).then(|| (mean(|p| p.fitness), mean(|p| p.delta_deg), mean(|p| p.dist_projection))))
                })
                .collect();
            let to_reach = reference.map(|best| [0.5, 0.9].map(|share| curves.iter().map(|c| curves::to_reach(c, share * best)).collect()));
            // Each run's front of its evaluations, as a CSV beside the report's figures.
            let (mut hypervolumes, mut front_best) = (Vec::new(), Vec::new());
            for r in g.iter() {
                let Some((hypervolume, best)) = run_front(&dir.join(&r.name), out, &format!("front_{}", r.name.replace('/', "_")), &r.name)? else { continue };
                hypervolumes.push(hypervolume);
                front_best.extend(best);
            }
            Ok(LearnerRow { robot: robot.to_string(), target, learner: g[0].learner.name().to_string(), runs: curves.len(), marks, to_reach, hypervolumes, front_best })
        })
        .collect()
}

/// Evaluations to reach a fitness over the runs: their mean if every run got there, else ∞
/// and how many did.
fn reach_cell(runs: &[Option<usize>]) -> String {
    let reached: Vec<usize> = runs.iter().flatten().copied().collect();
    match (reached.len(), runs.len()) {
        (_, 0) => "–".into(),
        (k, n) if k == n => format!("{:.0}", reached.iter().sum::<usize>() as f64 / n as f64),
        (k, n) => format!("∞ ({k} of {n} runs reached it)"),
    }
}

fn learners_markdown(rows: &[LearnerRow], reference: LearnerName) -> String {
    let reference = reference.title();
    let mut s = String::from("| robot | target | learner | runs |");
    let marks: Vec<usize> = rows.first().map_or(vec![], |r| r.marks.iter().map(|m| m.0).collect());
    for e in &marks {
        let _ = write!(s, " best at {e}: fitness, δ (°), distProjection (m) |");
    }
    let _ = write!(s, " evaluations to 50% of {reference}'s final best | to 90% | hypervolume (m·°) | best fitness on the front |\n|---|---|---|---|");
    s.push_str(&"---|".repeat(marks.len() + 4));
    s.push('\n');
    for r in rows {
        let _ = write!(s, "| {} | {:+}° | {} | {} |", r.robot, r.target, r.learner, r.runs);
        for (_, m) in &r.marks {
            match m {
                Some((f, d, p)) => {
                    let _ = write!(s, " {f:.4}, {d:.1}, {p:.3} |");
                }
                None => s.push_str(" – |"),
            }
        }
        match &r.to_reach {
            Some([half, most]) => {
                let _ = write!(s, " {} | {} |", reach_cell(half), reach_cell(most));
            }
            None => s.push_str(" – | – |"),
        }
        for value in [r.mean_hypervolume().map(|h| format!("{h:.1}")), r.mean_front_best().map(|f| format!("{f:.4}"))] {
            let _ = write!(s, " {} |", value.as_deref().unwrap_or("–"));
        }
        s.push('\n');
    }
    let _ = write!(s, "\nThe best individual so far after that many evaluations (of the batch that ended by then), the mean over runs; {reference}'s final best is the mean of its runs' last best so far. Hypervolume: of the Pareto front of all of a run's evaluations, with distProjection maximised and δ minimised, up to the reference point distProjection 0 m, δ 180° (the mean over the runs whose evaluations.csv is there; each front is in front_<run>.csv, and drawn with all of the run's evaluations in front_<run>.png). Best fitness on the front: the best Eq. 5 fitness of a front member, the mean over the same runs; for NSGA-II, the member to set against the other learners' best at the full budget (Eq. 5 also weighs the path's length and the penalty, so a run's best need not be on its front).\n");
    s
}

fn learners_csv(rows: &[LearnerRow], reference: LearnerName) -> String {
    let r = reference.name();
    let mut s = format!("robot,target_deg,learner,runs,evaluations,best_fitness,best_delta_deg,best_dist_projection_m,evaluations_to_50pct_of_{r},evaluations_to_90pct_of_{r},hypervolume_m_deg,front_best_fitness\n");
    for r in rows {
        let mean_or_empty = |runs: &[Option<usize>]| {
            let reached: Vec<usize> = runs.iter().flatten().copied().collect();
            if reached.len() == runs.len() && !runs.is_empty() { format!("{}", reached.iter().sum::<usize>() as f64 / runs.len() as f64) } else { "inf".into() }
        };
        let reach = match &r.to_reach {
            Some([half, most]) => format!("{},{}", mean_or_empty(half), mean_or_empty(most)),
            None => ",".into(),
        };
        let hypervolume = r.mean_hypervolume().map_or(String::new(), |h| h.to_string());
        let front_best = r.mean_front_best().map_or(String::new(), |f| f.to_string());
        for (e, m) in &r.marks {
            let values = m.map_or(",,".to_string(), |(f, d, p)| format!("{f},{d},{p}"));
            let _ = writeln!(s, "{},{},{},{},{e},{values},{reach},{hypervolume},{front_best}", r.robot, r.target, r.learner, r.runs);
        }
    }
    s
}

fn write_file(path: &Path, text: &str) -> anyhow::Result<()> {
    protocol::files::write_atomic(path, text).with_context(|| format!("writing {}", path.display()))
}

/// The best individual of one run, in the table's units.
struct Best {
    fitness: f64,
    delta_deg: f64,
    dist_projection: f64,
    speed: f64,
    length_tra: f64,
}

impl Best {
    fn of(c: &Champion, duration_seconds: f64) -> Best {
        let f = c.result.fitness.expect("champions are valid");
        Best { fitness: f.fitness, delta_deg: f.delta.to_degrees(), dist_projection: f.dist_projection, speed: f.dist_projection / duration_seconds, length_tra: f.length_tra }
    }
}

struct TableRow {
    robot: String,
    target: f64,
    bests: Vec<Best>,
    /// Runs planned for this robot and target.
    of: usize,
}

const COLUMNS: [(&str, fn(&Best) -> f64, usize); 5] = [
    ("best fitness", |b| b.fitness, 4),
    ("δ (°)", |b| b.delta_deg, 1),
    ("distProjection (m)", |b| b.dist_projection, 3),
    ("speed (m/s)", |b| b.speed, 4),
    ("lengthTra (m)", |b| b.length_tra, 3),
];

fn stats(row: &TableRow) -> Vec<Option<(f64, f64)>> {
    COLUMNS.iter().map(|(_, f, _)| (!row.bests.is_empty()).then(|| mean_sd(&row.bests.iter().map(f).collect::<Vec<_>>()))).collect()
}

/// The row's columns as "mean ± sd" at each column's precision, "value (n = 1)" for a single
/// run, or "–" without data.
fn formatted(row: &TableRow) -> Vec<String> {
    stats(row)
        .into_iter()
        .zip(COLUMNS)
        .map(|(st, (_, _, digits))| match st {
            None => "–".to_string(),
            // One repeat has no spread: say so rather than print a standard deviation of 0.
            Some((m, _)) if row.bests.len() == 1 => format!("{m:.digits$} (n = 1)"),
            Some((m, sd)) => format!("{m:.digits$} ± {sd:.digits$}"),
        })
        .collect()
}

fn table_csv(rows: &[TableRow]) -> String {
    let mut s = String::from("robot,target_deg,runs,of,best_fitness_mean,best_fitness_sd,delta_deg_mean,delta_deg_sd,dist_projection_mean,dist_projection_sd,speed_mean,speed_sd,length_tra_mean,length_tra_sd\n");
    for r in rows {
        let _ = write!(s, "{},{},{},{}", r.robot, r.target, r.bests.len(), r.of);
        for st in stats(r) {
            match st {
                Some((m, sd)) => {
                    let _ = write!(s, ",{m},{sd}");
                }
                None => s.push_str(",,"),
            }
        }
        s.push('\n');
    }
    s
}

fn table_markdown(rows: &[TableRow]) -> String {
    let mut s = String::from("| robot | target | runs |");
    for (name, _, _) in COLUMNS {
        let _ = write!(s, " {name} |");
    }
    s.push_str("\n|---|---|---|");
    s.push_str(&"---|".repeat(COLUMNS.len()));
    s.push('\n');
    for r in rows {
        let _ = write!(s, "| {} | {:+}° | {}/{} |", r.robot, r.target, r.bests.len(), r.of);
        for cell in formatted(r) {
            let _ = write!(s, " {cell} |");
        }
        s.push('\n');
    }
    s.push_str("\nMean ± sample standard deviation over the repeats, of each run's best individual; speed is distProjection over the evaluation's duration.\n");
    s
}

fn status_markdown(s: &ReportSummary) -> String {
    let mut text = format!("{} of {} runs complete.", s.complete, s.runs);
    if !s.partial.is_empty() {
        let list: Vec<String> = s.partial.iter().map(|(n, d, g)| format!("{n} ({d}/{g} generations)")).collect();
        let _ = write!(text, " In progress or interrupted: {}.", list.join(", "));
    }
    if !s.missing.is_empty() {
        let _ = write!(text, " Not started (no checkpoint): {}.", s.missing.join(", "));
    }
    text + "\n"
}

/// The suite's name: its folder's, not the path of the machine that made the report (a
/// committed report names no one's home directory).
fn suite_name(dir: &Path) -> String {
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    dir.file_name().map_or_else(|| "suite".to_string(), |n| n.to_string_lossy().into_owned())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn index_html(dir: &Path, summary: &ReportSummary, rows: &[TableRow], sections: &str) -> String {
    let mut table = String::from("<table>\n<tr><th>robot</th><th>target</th><th>runs</th>");
    for (name, _, _) in COLUMNS {
        let _ = write!(table, "<th>{}</th>", html_escape(name));
    }
    table.push_str("</tr>\n");
    for r in rows {
        let _ = write!(table, "<tr><td>{}</td><td>{:+}°</td><td>{}/{}</td>", html_escape(&r.robot), r.target, r.bests.len(), r.of);
        for cell in formatted(r) {
            let _ = write!(table, "<td>{cell}</td>");
        }
        table.push_str("</tr>\n");
    }
    table.push_str("</table>\n");
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>dirloco report: {title}</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em; }}\ntable {{ border-collapse: collapse; }}\ntd, th {{ border: 1px solid #999; padding: 0.2em 0.6em; text-align: right; }}\n.row img {{ margin: 0.2em; border: 1px solid #ddd; }}\n</style>\n</head>\n<body>\n<h1>Directed locomotion: {title}</h1>\n<p>{status}</p>\n<h2>Summary</h2>\n{table}<p>Mean ± sample standard deviation over repeats, of each run's best individual; speed is distProjection over the evaluation's duration. Also as <a href=\"summary.csv\">CSV</a> and <a href=\"summary.md\">Markdown</a>.</p>\n<h2>Fig. 4, every robot</h2>\n<p><img src=\"fig4.png\" alt=\"Fig. 4, every robot\" width=\"1080\"></p>\n{sections}</body>\n</html>\n",
        title = html_escape(&suite_name(dir)),
        status = html_escape(&status_markdown(summary)),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn learners_are_compared_where_every_batch_has_ended() {
        assert_eq!(super::marks(1000, [20, 5, 20].into_iter()), [240, 500, 1000]);
        assert_eq!(super::marks(1000, [5].into_iter()), [250, 500, 1000]);
        assert_eq!(super::marks(40, [10, 5].into_iter()), [10, 20, 40]);
        assert_eq!(super::marks(1000, [20, 6].into_iter()), [240, 480, 960], "lcm(20, 6) = 60");
    }
}
