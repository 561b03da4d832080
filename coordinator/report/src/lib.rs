//! `coordinator report DIR`: the paper's figures and table from a suite folder (or any
//! folder of run folders), finished, running or interrupted: it uses what the runs'
//! checkpoints hold and says what is missing.
//!
//! * Fig. 4: per robot, the population's mean δ against generation, one line per target,
//!   averaged over the repeats that reached that generation, with the share of movers below;
//!   and all robots in a 3 × 3 grid, one per learner. Where learners share a figure, its x
//!   axis is evaluations (their batches differ in size).
//! * Fig. 5: per robot, the best path per target in the robot's frame, a panel per learner;
//!   and per robot and target, the best three trajectories over all repeats.
//! * A table per robot × target: the best individual's fitness, δ, distProjection, speed
//!   (distProjection over the evaluation's duration) and lengthTra, mean ± sd over repeats.
//! * With three robots or more, the paper's claims measured (`claims.rs`, `claims.md`).
//! * With several learners: the learners per evaluation, and the cases side by side with the
//!   time to the paper's result (`cases.rs`), measured against a reference learner that is a
//!   setting ([`ReportOptions::reference`]).
//!
//! `folders.rs` finds the runs, `robot.rs` draws each robot's figures, `summary.rs` makes the table, `learners.rs` compares learners per
//! evaluation, `cases.rs` sets them side by side per case, `plots.rs` and `curves.rs` draw and compute, `evolution.rs` reports body
//! evolutions, `compare.rs` (`coordinator compare`) and `viewer.rs` (`coordinator view`) stand
//! alone.

pub mod cases;
mod claims;
pub mod compare;
pub mod curves;
pub mod evolution;
pub mod evolutions;
pub mod folders;
mod learners;
pub mod plots;
mod ranks;
pub mod relearn;
mod robot;
mod summary;
pub mod table;
pub mod viewer;

pub use folders::RunState;

use anyhow::Context;
use folders::find_runs;
use learners::{learners_csv, learners_markdown};
use plots::XAxis;
use robot::{Sections, robot_section};
use runs::config::LearnerName;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use summary::{COLUMNS, TableRow, formatted, table_csv, table_markdown};

/// What is drawn in a run's folder when it ends (the command line's observers call it): its
/// figures, and the Pareto front of its evaluations in (distProjection, δ), the objectives
/// NSGA-II searches and a view of any run's trade-off.
pub fn draw_run(
    run: &runs::run::PlannedRun,
    outcome: &runs::run::RunOutcome,
) -> anyhow::Result<()> {
    plots::draw_all(&run.out, &outcome.summaries, &outcome.champions, &run.config)
        .with_context(|| format!("the figures of run {}", run.name))?;
    run_front(&run.out, &run.out, "front", &run.name)
        .with_context(|| format!("the Pareto front of run {}", run.name))?;
    Ok(())
}

/// The Pareto front of a run's evaluations in (distProjection, δ): `NAME.csv` and the figure
/// `NAME.png`/`.svg` (all evaluations and the front) in `out`; its hypervolume and the best
/// Eq. 5 fitness of a front member. None if the run has no `evaluations.csv` (nor `.gz`).
pub fn run_front(
    run: &Path,
    out: &Path,
    name: &str,
    title: &str,
) -> anyhow::Result<Option<(f64, Option<f64>)>> {
    let Some(evaluations) = objectives_of(run).with_context(|| format!("run {}", run.display()))?
    else {
        return Ok(None);
    };
    let points: Vec<(f64, f64)> = evaluations.iter().map(|&(d, a, _)| (d, a)).collect();
    let front_fitness = curves::front_with_fitness(&evaluations);
    let front: Vec<(f64, f64)> = front_fitness.iter().map(|&(d, a, _)| (d, a)).collect();
    let mut csv = String::from("dist_projection_m,delta_deg,fitness\n");
    for (d, a, f) in &front_fitness {
        let _ = writeln!(csv, "{d},{a},{f}");
    }
    write_file(&out.join(format!("{name}.csv")), &csv)?;
    plots::front_figure(
        out,
        name,
        &points,
        &front,
        &format!("{title}: {} evaluations and their Pareto front", points.len()),
    )?;
    Ok(Some((curves::hypervolume(&front), curves::best_on_front(&front_fitness))))
}

/// The (distProjection, δ°, fitness) of every valid evaluation of a run, from its
/// `evaluations.csv` (or its compressed `.gz`); None if neither is there.
pub fn objectives_of(run: &Path) -> anyhow::Result<Option<Vec<(f64, f64, f64)>>> {
    let Some(table) = self::table::Table::read_either(&run.join("evaluations.csv"))? else {
        return Ok(None);
    };
    let points = table
        .rows::<runs::rows::EvaluationRow>()?
        .into_iter()
        .filter_map(|r| Some((r.dist_projection_m?, r.delta_deg?, r.fitness?)))
        .collect();
    Ok(Some(points))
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

/// How a report is drawn.
#[derive(Clone, Copy, Debug)]
pub struct ReportOptions {
    /// The learner whose final best the others are measured against (evaluations to reach
    /// 50% and 90% of it), when a suite compares learners.
    pub reference: LearnerName,
}

/// What [`write_folder`] wrote, by the kind of folder it found.
#[derive(Clone, Debug)]
pub enum Written {
    /// A relearning's relearn.md, relearn.csv and relearn.png in its folder: runs finished
    /// of runs planned.
    Relearning { dir: PathBuf, done: usize, planned: usize },
    /// An evolution's figures, in this folder.
    Evolution(PathBuf),
    /// A folder of evolutions compared, in this folder.
    Evolutions { dir: PathBuf, count: usize },
    /// Runs or suites: `dir/report/`.
    Runs(ReportSummary),
}

impl Written {
    /// The folder the report went into.
    pub fn folder(&self) -> &Path {
        match self {
            Written::Relearning { dir, .. } | Written::Evolution(dir) => dir,
            Written::Evolutions { dir, .. } => dir,
            Written::Runs(summary) => &summary.dir,
        }
    }
}

/// The report of whatever `dir` holds: a relearning, an evolution, a folder of evolutions,
/// or runs and suites ([`write`]).
pub fn write_folder(dir: &Path, options: &ReportOptions) -> anyhow::Result<Written> {
    if runs::relearn::is_relearning(dir) {
        let (done, planned) = relearn::write(dir)?;
        return Ok(Written::Relearning { dir: dir.to_path_buf(), done, planned });
    }
    if runs::evolve::is_evolution(dir) {
        return Ok(Written::Evolution(evolution::write(dir)?));
    }
    if evolutions::holds_evolutions(dir) {
        let (dir, count) = evolutions::compare(dir)?;
        return Ok(Written::Evolutions { dir, count });
    }
    Ok(Written::Runs(write(dir, options)?))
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
    // The reference learner first: its Fig. 4 grid is fig4, its panel of Fig. 5 the left one.
    if let Some(k) = learners.iter().position(|&l| l == options.reference) {
        learners[..=k].rotate_right(1);
    }
    let several = learners.len() > 1;
    let mut acc = Sections::default();
    for robot in &robots {
        robot_section(dir, &out, robot, &runs, &learners, options, &mut acc)?;
    }
    let Sections { rows, comparison, html: mut html_sections, html_learners, grid } = acc;
    // Fig. 4's grid: fig4 is the first learner's (the reference, when it is there),
    // fig4_<learner> each other's.
    for (l, panels) in &grid {
        let (name, title) = match (several, *l == 0) {
            (false, _) => (
                "fig4".to_string(),
                "Fig. 4: the population's mean δ per target, averaged over the repeats".to_string(),
            ),
            (true, true) => (
                "fig4".to_string(),
                format!(
                    "Fig. 4, {}: the population's mean δ per target, averaged over the repeats",
                    learners[*l].title()
                ),
            ),
            (true, false) => (
                format!("fig4_{}", learners[*l].name()),
                format!(
                    "Fig. 4, {}: the population's mean δ per target, averaged over the repeats",
                    learners[*l].title()
                ),
            ),
        };
        plots::delta_grid(&out, &name, panels, XAxis::Generation, &title)?;
    }
    let complete = runs.iter().filter(|r| r.progress.is_some_and(|(d, g)| d >= g)).count();
    let partial: Vec<(String, u32, u32)> = runs
        .iter()
        .filter_map(|r| r.progress.filter(|(d, g)| d < g).map(|(d, g)| (r.name.clone(), d, g)))
        .collect();
    let missing: Vec<String> =
        runs.iter().filter(|r| r.progress.is_none()).map(|r| r.name.clone()).collect();
    let summary = ReportSummary { dir: out.clone(), runs: runs.len(), complete, partial, missing };

    if claims::write(dir, &out, &runs, &learners)? {
        html_sections.insert_str(0, "<h2>The paper's claims</h2>\n<p>Measured on these runs: the fall of δ, fitness, δ and speed by robot size with rank tests, how closely the best follow their targets: <a href=\"claims.md\">claims.md</a>.</p>\n");
    }
    if several {
        cases::write(dir, &out, &runs, &learners, options.reference)?;
        let others: String = learners
            .iter()
            .skip(1)
            .map(|l| {
                format!(
                    "<p><img src=\"fig4_{}.png\" alt=\"Fig. 4, {}\" width=\"1080\"></p>\n",
                    l.name(),
                    l.title()
                )
            })
            .collect();
        html_sections.insert_str(0, &format!("{others}<h2>The learners side by side</h2>\n<p>Each learner's best per robot and target, the evaluations each run needed to reach {}'s final best, and the time to the paper's result: <a href=\"cases.md\">cases.md</a> (<a href=\"cases.csv\">CSV</a>).</p>\n", options.reference.title()));
        write_file(&out.join("learners.csv"), &learners_csv(&comparison, options.reference))?;
        write_file(&out.join("learners.md"), &learners_markdown(&comparison, options.reference))?;
        let _ = write!(
            html_sections,
            "<h2>Learners per evaluation</h2>\n<p>Best fitness so far against evaluations (<a href=\"learners.md\">table</a>, <a href=\"learners.csv\">CSV</a>):</p>\n<div class=\"row\">\n{html_learners}</div>\n"
        );
    }
    write_file(&out.join("summary.csv"), &table_csv(&rows))?;
    write_file(
        &out.join("summary.md"),
        &(status_markdown(&summary) + "\n" + &table_markdown(&rows)),
    )?;
    write_file(&out.join("index.html"), &index_html(dir, &summary, &rows, &html_sections))?;
    Ok(summary)
}

/// Writes `text` to `path` atomically, the error naming the file.
fn write_file(path: &Path, text: &str) -> anyhow::Result<()> {
    protocol::files::write_atomic(path, text).with_context(|| format!("writing {}", path.display()))
}

fn status_markdown(s: &ReportSummary) -> String {
    let mut text = format!("{} of {} runs complete.", s.complete, s.runs);
    if !s.partial.is_empty() {
        let list: Vec<String> =
            s.partial.iter().map(|(n, d, g)| format!("{n} ({d}/{g} generations)")).collect();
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
        let _ = write!(
            table,
            "<tr><td>{}</td><td>{:+}°</td><td>{}/{}</td>",
            html_escape(&r.robot),
            r.target,
            r.bests.len(),
            r.of
        );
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
