//! One robot's part of a suite's report: Fig. 4, Fig. 5 in the robot's frame and per target,
//! its table rows, and the learners per evaluation when a suite has several.

use crate::ReportOptions;
use crate::folders::RunState;
use crate::learners::{self, compare_learners, curve_line};
use crate::plots::{self, DeltaLine, XAxis};
use crate::summary::{Best, TableRow};
use runs::config::LearnerName;
use runs::run::Champion;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// What the robots' sections add up to: the table's rows, the learners compared, the HTML of
/// each robot's figures and of the learner comparison, and Fig. 4's lines for the grid.
#[derive(Default)]
pub(crate) struct Sections {
    pub(crate) rows: Vec<TableRow>,
    pub(crate) comparison: Vec<learners::LearnerRow>,
    pub(crate) html: String,
    pub(crate) html_learners: String,
    /// Per learner (its index in the report's list), a panel per robot.
    pub(crate) grid: BTreeMap<usize, Vec<(String, Vec<DeltaLine>)>>,
}

/// One robot's figures (Fig. 4, Fig. 5 per target, the learners per evaluation) and its rows.
pub(crate) fn robot_section(
    dir: &Path,
    out: &Path,
    robot: &str,
    runs: &[RunState],
    learners: &[LearnerName],
    options: &ReportOptions,
    acc: &mut Sections,
) -> anyhow::Result<()> {
    let section = Robot::of(robot, runs, learners, options.reference);
    let fig4 = section.fig4(out, acc)?;
    let fig5 = section.fig5_in_the_robots_frame(out)?;
    let width = 480 * learners.len();
    let _ = writeln!(
        acc.html,
        "<h2>{robot}</h2>\n<p><img src=\"{fig4}.png\" alt=\"Fig. 4, {robot}\" width=\"540\"> <img src=\"{fig5}.png\" alt=\"Fig. 5, {robot}, robot frame\" width=\"{width}\"></p>\n<p>Per target, the best three paths in the world frame (the robot starts facing −y):</p>\n<div class=\"row\">"
    );
    section.fig5_per_target(out, acc)?;
    acc.html.push_str("</div>\n");
    section.table_rows(acc);
    if section.several() {
        section.learners_per_evaluation(dir, out, acc)?;
    }
    Ok(())
}

/// A robot's runs, grouped by target and by (target, learner) cell.
struct Robot<'a> {
    robot: &'a str,
    learners: &'a [LearnerName],
    reference: LearnerName,
    by_target: BTreeMap<i64, Vec<&'a RunState>>,
    by_cell: BTreeMap<(i64, usize), Vec<&'a RunState>>,
    targets: Vec<i64>,
}

impl<'a> Robot<'a> {
    fn of(
        robot: &'a str,
        runs: &'a [RunState],
        learners: &'a [LearnerName],
        reference: LearnerName,
    ) -> Robot<'a> {
        let mut section = Robot {
            robot,
            learners,
            reference,
            by_target: BTreeMap::new(),
            by_cell: BTreeMap::new(),
            targets: Vec::new(),
        };
        for r in runs.iter().filter(|r| r.robot == robot) {
            let key = r.target_key();
            section.by_target.entry(key).or_default().push(r);
            section.by_cell.entry((key, section.learner_index(r.learner))).or_default().push(r);
        }
        section.targets = section.by_target.keys().copied().collect();
        section
    }

    fn several(&self) -> bool {
        self.learners.len() > 1
    }

    fn learner_index(&self, l: LearnerName) -> usize {
        self.learners.iter().position(|&m| m == l).expect("listed by write")
    }

    fn label(&self, group: &[&RunState]) -> String {
        if self.several() {
            format!("{:+}° {}", group[0].target_deg, group[0].learner.name())
        } else {
            format!("{:+}°", group[0].target_deg)
        }
    }

    /// A cell's line of Fig. 4: the mean over the repeats that reached each generation.
    fn delta_line(&self, group: &[&RunState], x: XAxis, label: String) -> DeltaLine {
        let longest = group
            .iter()
            .filter_map(|r| r.checkpoint.as_ref())
            .map(|c| c.summaries.len())
            .max()
            .unwrap_or(0);
        let summary_at =
            |g: usize| group.iter().find_map(|r| r.checkpoint.as_ref()?.summaries.get(g));
        let x_at = |g: usize| match x {
            XAxis::Generation => g as u32,
            XAxis::Evaluations => summary_at(g).map_or(0, |s| s.evaluations as u32),
        };
        let mean_at = |g: usize, figure: fn(&runs::run::GenerationSummary) -> f64| {
            let values: Vec<f64> = group
                .iter()
                .filter_map(|r| r.checkpoint.as_ref()?.summaries.get(g).map(figure))
                .filter(|v| v.is_finite())
                .collect();
            (!values.is_empty())
                .then(|| (x_at(g), values.iter().sum::<f64>() / values.len() as f64))
        };
        // Several targets: a target's colour is the same for every learner, the reference
        // learner's line thick. One target: a colour per learner.
        let target = if self.targets.len() > 1 {
            self.targets.iter().position(|&t| t == group[0].target_key())
        } else {
            Some(self.learner_index(group[0].learner))
        };
        DeltaLine {
            label,
            points: (0..longest).filter_map(|g| mean_at(g, |s| s.mean_delta_deg)).collect(),
            movers: (0..longest).filter_map(|g| mean_at(g, |s| s.mover_share)).collect(),
            colour: target,
            thin: x == XAxis::Evaluations
                && self.targets.len() > 1
                && group[0].learner != self.reference,
        }
    }

    /// Fig. 4, per learner and target; beside other learners, against evaluations (their
    /// batches differ in size). Its panels of the grid of every robot go into `acc`, per
    /// learner against its own generations. Returns the figure's name.
    fn fig4(&self, out: &Path, acc: &mut Sections) -> anyhow::Result<String> {
        let robot = self.robot;
        let x = if self.several() { XAxis::Evaluations } else { XAxis::Generation };
        let lines: Vec<DeltaLine> = self
            .by_cell
            .values()
            .map(|group| self.delta_line(group, x, self.label(group)))
            .collect();
        let fig4 = format!("fig4_{robot}");
        let repeats = self.by_cell.values().map(|g| g.len()).max().unwrap_or(0);
        plots::delta_by_target(
            out,
            &fig4,
            &lines,
            x,
            &format!("{robot}: mean δ of the population, averaged over up to {repeats} repeats"),
        )?;
        for (&(_, l), group) in &self.by_cell {
            let panels = acc.grid.entry(l).or_default();
            if panels.last().is_none_or(|(r, _)| r != robot) {
                panels.push((robot.to_string(), Vec::new()));
            }
            let line =
                self.delta_line(group, XAxis::Generation, format!("{:+}°", group[0].target_deg));
            panels.last_mut().expect("pushed above").1.push(line);
        }
        Ok(fig4)
    }

    /// Fig. 5 as the paper draws it: the best path per target in the robot's frame, a panel
    /// per learner side by side. Returns the figure's name.
    fn fig5_in_the_robots_frame(&self, out: &Path) -> anyhow::Result<String> {
        let robot = self.robot;
        let panels: Vec<(String, Vec<plots::FramedPath>)> = self
            .learners
            .iter()
            .enumerate()
            .map(|(l, learner)| {
                let paths = self
                    .by_cell
                    .iter()
                    .filter(|((_, m), _)| *m == l)
                    .filter_map(|(_, group)| {
                        let best = group
                            .iter()
                            .filter_map(|r| r.checkpoint.as_ref()?.champions.first())
                            .max_by(|a, b| a.fitness().total_cmp(&b.fitness()))?;
                        Some(plots::FramedPath {
                            target_deg: group[0].target_deg,
                            champion: best.clone(),
                        })
                    })
                    .collect();
                let title = if self.several() {
                    format!("{robot}, {}: the best path per target", learner.title())
                } else {
                    format!("{robot}: the best path per target")
                };
                (title, paths)
            })
            .collect();
        let fig5 = format!("fig5_{robot}");
        plots::robot_frame_figure(out, &fig5, &panels)?;
        Ok(fig5)
    }

    /// Per target, the best three paths of all its runs in the world frame.
    fn fig5_per_target(&self, out: &Path, acc: &mut Sections) -> anyhow::Result<()> {
        let robot = self.robot;
        for group in self.by_target.values() {
            let target = group[0].target_deg;
            let mut champions: Vec<&Champion> = group
                .iter()
                .filter_map(|r| r.checkpoint.as_ref())
                .flat_map(|c| c.champions.iter())
                .collect();
            champions.sort_by(|a, b| b.fitness().total_cmp(&a.fitness()));
            let best3: Vec<Champion> = champions.iter().take(3).map(|c| (*c).clone()).collect();
            let fig5 = format!("fig5_{}", runs::run::pool::key_safe(&format!("{robot}_t{target}")));
            let with_data = group.iter().filter(|r| r.checkpoint.is_some()).count();
            plots::trajectories_figure(
                out,
                &fig5,
                &best3,
                target,
                &format!("{robot}, target {target:+}°: best 3 of {with_data} run(s)"),
            )?;
            let _ = writeln!(
                acc.html,
                "<img src=\"{fig5}.png\" alt=\"Fig. 5, {robot} {target:+}\" width=\"360\">"
            );
        }
        Ok(())
    }

    /// The table's rows, per target (and learner).
    fn table_rows(&self, acc: &mut Sections) {
        for group in self.by_cell.values() {
            let bests: Vec<(&Champion, f64)> = group
                .iter()
                .filter_map(|r| {
                    r.checkpoint
                        .as_ref()
                        .and_then(|c| c.champions.first())
                        .map(|c| (c, r.duration_seconds))
                })
                .collect();
            let name = if self.several() {
                format!("{} · {}", self.robot, group[0].learner.name())
            } else {
                self.robot.to_string()
            };
            acc.rows.push(TableRow {
                robot: name,
                target: group[0].target_deg,
                bests: bests.iter().map(|(c, d)| Best::of(c, *d)).collect(),
                of: group.len(),
            });
        }
    }

    /// The learners per evaluation, a figure and the comparison's rows per target.
    fn learners_per_evaluation(
        &self,
        dir: &Path,
        out: &Path,
        acc: &mut Sections,
    ) -> anyhow::Result<()> {
        let robot = self.robot;
        for (&key, group) in &self.by_target {
            let target = group[0].target_deg;
            let cells: Vec<&Vec<&RunState>> =
                self.by_cell.iter().filter(|((k, _), _)| *k == key).map(|(_, g)| g).collect();
            let name =
                format!("learners_{}", runs::run::pool::key_safe(&format!("{robot}_t{target}")));
            let lines: Vec<plots::CurveLine> = cells.iter().map(|g| curve_line(g)).collect();
            plots::best_so_far_figure(
                out,
                &name,
                &lines,
                &format!(
                    "{robot}, target {target:+}°: best fitness so far, mean and range over repeats"
                ),
            )?;
            let _ = writeln!(
                acc.html_learners,
                "<img src=\"{name}.png\" alt=\"learners, {robot} {target:+}\" width=\"540\">"
            );
            acc.comparison.extend(compare_learners(
                dir,
                out,
                robot,
                target,
                &cells,
                self.reference,
            )?);
        }
        Ok(())
    }
}
