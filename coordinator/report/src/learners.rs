//! The learners compared per evaluation, when a suite has several: best-so-far curves (mean
//! and range over repeats), the evaluations each needs to reach a share of the reference
//! learner's final best, and each run's Pareto front and hypervolume (`learners.md`/`.csv`).

use super::folders::RunState;
use super::summary::mean;
use super::{curves, plots, run_front};
use runs::config::LearnerName;
use std::fmt::Write as _;
use std::path::Path;

/// The mean fitness, δ and distProjection of the best so far.
type Mark = (f64, f64, f64);

/// The best-so-far curve of each run of `group` that has a checkpoint.
fn curves_of(group: &[&RunState]) -> Vec<Vec<curves::Point>> {
    group
        .iter()
        .filter_map(|r| r.checkpoint.as_ref())
        .map(|c| curves::best_so_far(&c.summaries))
        .collect()
}

/// The runs' best-so-far curves as one line: the mean and range over the runs that reached
/// each batch's evaluation count.
pub(super) fn curve_line(group: &[&RunState]) -> plots::CurveLine {
    let curves = curves_of(group);
    let mut marks: Vec<usize> = curves.iter().flatten().map(|p| p.evaluations).collect();
    marks.sort_unstable();
    marks.dedup();
    let mut line = plots::CurveLine {
        label: group[0].learner.name().to_string(),
        mean: vec![],
        low: vec![],
        high: vec![],
    };
    for e in marks {
        let values: Vec<f64> =
            curves.iter().filter_map(|c| curves::at(c, e)).map(|p| p.fitness).collect();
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
pub(super) struct LearnerRow {
    robot: String,
    target: f64,
    learner: String,
    runs: usize,
    /// At a quarter, half and all of the budget: (evaluations, mean fitness, δ, distProjection
    /// of the best so far), None where no run has got that far.
    marks: Vec<(usize, Option<Mark>)>,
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
        (!self.hypervolumes.is_empty()).then(|| mean(self.hypervolumes.iter().copied()))
    }

    /// The mean over runs of the front's best fitness; None without any run's evaluations.
    fn mean_front_best(&self) -> Option<f64> {
        (!self.front_best.is_empty()).then(|| mean(self.front_best.iter().copied()))
    }
}

/// The evaluation counts a learner comparison is read at: about a quarter, a half and all of
/// the largest budget, and all of each smaller one (the paper grid's BO has 200 evaluations
/// beside HyperNEAT's 1,000), each where every learner's batch has ended (BO asks 5 at a time,
/// the others 20), so that every learner is read after the same number of evaluations.
fn marks(budgets: impl Iterator<Item = usize>, batches: impl Iterator<Item = usize>) -> Vec<usize> {
    let step = batches.fold(1, lcm);
    let mut budgets: Vec<usize> = budgets.collect();
    let largest = budgets.iter().copied().max().unwrap_or(0);
    budgets.extend([largest / 4, largest / 2]);
    let mut marks: Vec<usize> = budgets.into_iter().map(|e| e / step * step).collect();
    marks.sort_unstable();
    marks.dedup();
    marks
}

fn lcm(a: usize, b: usize) -> usize {
    fn gcd(a: usize, b: usize) -> usize {
        if b == 0 { a } else { gcd(b, a % b) }
    }
    if a == 0 || b == 0 { a.max(b) } else { a / gcd(a, b) * b }
}

pub(super) fn compare_learners(
    dir: &Path,
    out: &Path,
    robot: &str,
    target: f64,
    cells: &[&Vec<&RunState>],
    reference: LearnerName,
) -> anyhow::Result<Vec<LearnerRow>> {
    let reference: Option<f64> = cells
        .iter()
        .find(|g| g[0].learner == reference)
        .and_then(|g| super::folders::mean_final_best(g));
    let batches = cells
        .iter()
        .flat_map(|g| g.iter())
        .filter_map(|r| r.checkpoint.as_ref()?.summaries.first().map(|s| s.evaluations));
    let marks = marks(cells.iter().flat_map(|g| g.iter()).map(|r| r.budget), batches);
    cells
        .iter()
        .map(|g| {
            let curves = curves_of(g);
            let marks = marks
                .iter()
                .map(|&e| {
                    let at: Vec<curves::Point> =
                        curves.iter().filter_map(|c| curves::at(c, e)).collect();
                    let mean = |f: fn(&curves::Point) -> f64| {
                        at.iter().map(f).sum::<f64>() / at.len() as f64
                    };
                    (
                        e,
                        (!at.is_empty()).then(|| {
                            (
                                mean(|p| p.fitness),
                                mean(|p| p.delta_deg),
                                mean(|p| p.dist_projection),
                            )
                        }),
                    )
                })
                .collect();
            let to_reach = reference.map(|best| {
                [0.5, 0.9]
                    .map(|share| curves.iter().map(|c| curves::to_reach(c, share * best)).collect())
            });
            // Each run's front of its evaluations, as a CSV beside the report's figures.
            let (mut hypervolumes, mut front_best) = (Vec::new(), Vec::new());
            for r in g.iter() {
                let Some((hypervolume, best)) = run_front(
                    &dir.join(&r.name),
                    out,
                    &format!("front_{}", r.name.replace('/', "_")),
                    &r.name,
                )?
                else {
                    continue;
                };
                hypervolumes.push(hypervolume);
                front_best.extend(best);
            }
            Ok(LearnerRow {
                robot: robot.to_string(),
                target,
                learner: g[0].learner.name().to_string(),
                runs: curves.len(),
                marks,
                to_reach,
                hypervolumes,
                front_best,
            })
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

pub(super) fn learners_markdown(rows: &[LearnerRow], reference: LearnerName) -> String {
    let reference = reference.title();
    let mut s = String::from("| robot | target | learner | runs |");
    let marks: Vec<usize> = rows.first().map_or(vec![], |r| r.marks.iter().map(|m| m.0).collect());
    for e in &marks {
        let _ = write!(s, " best at {e}: fitness, δ (°), distProjection (m) |");
    }
    let _ = write!(
        s,
        " evaluations to 50% of {reference}'s final best | to 90% | hypervolume (m·°) | best fitness on the front |\n|---|---|---|---|"
    );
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
        for value in [
            r.mean_hypervolume().map(|h| format!("{h:.1}")),
            r.mean_front_best().map(|f| format!("{f:.4}")),
        ] {
            let _ = write!(s, " {} |", value.as_deref().unwrap_or("–"));
        }
        s.push('\n');
    }
    let _ = write!(
        s,
        "\nThe best individual so far after that many evaluations (of the batch that ended by then), the mean over runs; {reference}'s final best is the mean of its runs' last best so far. Hypervolume: of the Pareto front of all of a run's evaluations, with distProjection maximised and δ minimised, up to the reference point distProjection 0 m, δ 180° (the mean over the runs whose evaluations.csv is there; each front is in front_<run>.csv, and drawn with all of the run's evaluations in front_<run>.png). Best fitness on the front: the best Eq. 5 fitness of a front member, the mean over the same runs; for NSGA-II, the member to set against the other learners' best at the full budget (Eq. 5 also weighs the path's length and the penalty, so a run's best need not be on its front).\n"
    );
    s
}

pub(super) fn learners_csv(rows: &[LearnerRow], reference: LearnerName) -> String {
    let r = reference.name();
    let mut s = format!(
        "robot,target_deg,learner,runs,evaluations,best_fitness,best_delta_deg,best_dist_projection_m,evaluations_to_50pct_of_{r},evaluations_to_90pct_of_{r},hypervolume_m_deg,front_best_fitness\n"
    );
    for r in rows {
        let mean_or_empty = |runs: &[Option<usize>]| {
            let reached: Vec<usize> = runs.iter().flatten().copied().collect();
            if reached.len() == runs.len() && !runs.is_empty() {
                format!("{}", reached.iter().sum::<usize>() as f64 / runs.len() as f64)
            } else {
                "inf".into()
            }
        };
        let reach = match &r.to_reach {
            Some([half, most]) => format!("{},{}", mean_or_empty(half), mean_or_empty(most)),
            None => ",".into(),
        };
        let hypervolume = r.mean_hypervolume().map_or(String::new(), |h| h.to_string());
        let front_best = r.mean_front_best().map_or(String::new(), |f| f.to_string());
        for (e, m) in &r.marks {
            let values = m.map_or(",,".to_string(), |(f, d, p)| format!("{f},{d},{p}"));
            let _ = writeln!(
                s,
                "{},{},{},{},{e},{values},{reach},{hypervolume},{front_best}",
                r.robot, r.target, r.learner, r.runs
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn learners_are_compared_where_every_batch_has_ended() {
        let marks = |budgets: &[usize], batches: &[usize]| {
            super::marks(budgets.iter().copied(), batches.iter().copied())
        };
        assert_eq!(marks(&[1000, 1000], &[20, 5, 20]), [240, 500, 1000]);
        assert_eq!(marks(&[1000], &[5]), [250, 500, 1000]);
        assert_eq!(marks(&[40], &[10, 5]), [10, 20, 40]);
        assert_eq!(marks(&[1000], &[20, 6]), [240, 480, 960], "lcm(20, 6) = 60");
        assert_eq!(
            marks(&[1000, 200], &[20, 5]),
            [200, 240, 500, 1000],
            "the smaller budget's end too"
        );
        assert!(marks(&[], &[]).iter().all(|&m| m == 0));
    }
}
