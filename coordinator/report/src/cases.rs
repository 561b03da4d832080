//! The paper's grid across learners (`cases.md`, `cases.csv`): per robot × target each
//! learner's best side by side, with the evaluations each run needed to reach the reference
//! learner's final best; and the time to the paper's result, the CPU seconds a learner spends
//! until every case holds a controller at least as good as the reference's final one, with
//! what that becomes on more cores by a schedule model ([`makespan`]).

use super::folders::RunState;
use super::summary::{Best, COLUMNS, mean};
use super::table::Table;
use runs::config::LearnerName;
use runs::rows::{DispatchRow, GenerationRow};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The worker cores the time to the paper's result is modelled on, beside this machine's 2.
pub const CORES: [usize; 2] = [2, 32];

/// What one batch of a run cost: the CPU seconds of each simulation attempt it dispatched
/// (`dispatch.csv`: retries and failures count, results served by the cache cost none), and
/// the learner's own seconds for it (ask and tell, `generations.csv`'s `learner_seconds`;
/// None where the build that made the run did not record them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchCost {
    pub simulations: Vec<f64>,
    pub learner_seconds: Option<f64>,
}

impl BatchCost {
    fn seconds(&self) -> f64 {
        self.simulations.iter().sum::<f64>() + self.learner_seconds.unwrap_or(0.0)
    }
}

/// A run's batches' costs, from its folder; None without its `dispatch.csv` (nor `.gz`).
fn batch_costs(run: &Path, batches: usize) -> anyhow::Result<Option<Vec<BatchCost>>> {
    let Some(dispatch) = Table::read_either(&run.join("dispatch.csv"))? else { return Ok(None) };
    let mut costs = vec![BatchCost::default(); batches];
    for row in dispatch.rows::<DispatchRow>()? {
        // Rows of a batch after the checkpoint's last (a run stopped mid-batch) are left out.
        if let (Some(batch), Some(seconds)) =
            (costs.get_mut(row.generation as usize), row.cpu_seconds)
            && seconds > 0.0
        {
            batch.simulations.push(seconds);
        }
    }
    if let Some(generations) = Table::read_either(&run.join("generations.csv"))? {
        for row in generations.rows::<GenerationRow>()? {
            if let Some(batch) = costs.get_mut(row.generation as usize) {
                batch.learner_seconds = row.learner_seconds;
            }
        }
    }
    Ok(Some(costs))
}

/// Runs' batches scheduled on `cores` worker cores: what it costs and how long it takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    /// Every simulation's and learner's seconds, summed: the time on one core.
    pub work: f64,
    /// The longest run's chain of batches, each as long as its longest simulation, plus its
    /// learner's seconds: no number of cores makes the grid faster.
    pub critical_path: f64,
    /// The list schedule's end (see [`makespan`]).
    pub makespan: f64,
}

/// The model of a grid on `cores` cores. Each run's batches are sequential: a batch is
/// released when the previous one's last simulation ends and its learner has asked (its
/// `learner_seconds`, on the coordinator's own core, not a worker's). Released batches are
/// taken in order of release, each simulation by the core that is free first, for its measured
/// CPU seconds. Transfer and dispatch are left out (0.3-1 s simulations against milliseconds).
pub fn makespan(runs: &[Vec<BatchCost>], cores: usize) -> Schedule {
    let work = runs.iter().flatten().map(BatchCost::seconds).sum();
    let critical_path = runs
        .iter()
        .map(|batches| {
            batches
                .iter()
                .map(|b| {
                    b.learner_seconds.unwrap_or(0.0)
                        + b.simulations.iter().copied().fold(0.0, f64::max)
                })
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    let mut free = vec![0.0_f64; cores.max(1)];
    let mut next = vec![0usize; runs.len()];
    // When each run's next batch is released.
    let mut release: Vec<f64> =
        runs.iter().map(|b| b.first().map_or(0.0, |b| b.learner_seconds.unwrap_or(0.0))).collect();
    let mut end = 0.0_f64;
    while let Some(run) = (0..runs.len())
        .filter(|&r| next[r] < runs[r].len())
        .min_by(|&a, &b| release[a].total_cmp(&release[b]))
    {
        let batch = &runs[run][next[run]];
        let mut batch_end = release[run];
        for &seconds in &batch.simulations {
            let core = (0..free.len())
                .min_by(|&a, &b| free[a].total_cmp(&free[b]))
                .expect("at least one core");
            let finish = free[core].max(release[run]) + seconds;
            free[core] = finish;
            batch_end = batch_end.max(finish);
        }
        end = end.max(batch_end);
        next[run] += 1;
        release[run] =
            batch_end + runs[run].get(next[run]).map_or(0.0, |b| b.learner_seconds.unwrap_or(0.0));
    }
    Schedule { work, critical_path, makespan: end }
}

/// The first batch (index) after which a run's best so far is at least `fitness`.
fn reached_at(run: &RunState, fitness: f64) -> Option<usize> {
    run.checkpoint.as_ref()?.summaries.iter().position(|s| s.best_fitness >= fitness)
}

/// The evaluations after which a run's best so far is at least `fitness`.
fn evaluations_to(run: &RunState, fitness: f64) -> Option<usize> {
    reached_at(run, fitness)
        .map(|b| run.checkpoint.as_ref().expect("reached").summaries[b].evaluations)
}

/// One robot × target: each learner's runs (sorted by seed) and the reference's final best.
struct Case<'a> {
    robot: String,
    target: f64,
    by_learner: Vec<Vec<&'a RunState>>,
    /// The mean over the reference learner's runs of their best so far.
    reference_best: Option<f64>,
}

fn cases<'a>(
    runs: &'a [RunState],
    learners: &[LearnerName],
    reference: LearnerName,
) -> Vec<Case<'a>> {
    let mut grouped: BTreeMap<(usize, i64), Case<'a>> = BTreeMap::new();
    let mut robots: Vec<&str> = Vec::new();
    for r in runs {
        if !robots.contains(&r.robot.as_str()) {
            robots.push(&r.robot);
        }
        let key =
            (robots.iter().position(|&n| n == r.robot).expect("pushed above"), r.target_key());
        let case = grouped.entry(key).or_insert_with(|| Case {
            robot: r.robot.clone(),
            target: r.target_deg,
            by_learner: vec![Vec::new(); learners.len()],
            reference_best: None,
        });
        let l =
            learners.iter().position(|&l| l == r.learner).expect("every run's learner is listed");
        case.by_learner[l].push(r);
    }
    let reference = learners.iter().position(|&l| l == reference);
    grouped
        .into_values()
        .map(|mut case| {
            for runs in &mut case.by_learner {
                runs.sort_by_key(|r| r.seed);
            }
            case.reference_best =
                reference.and_then(|l| super::folders::mean_final_best(&case.by_learner[l]));
            case
        })
        .collect()
}

/// Writes `cases.md` and `cases.csv` into `out` for the runs of `dir`.
pub(super) fn write(
    dir: &Path,
    out: &Path,
    runs: &[RunState],
    learners: &[LearnerName],
    reference: LearnerName,
) -> anyhow::Result<()> {
    let cases = cases(runs, learners, reference);
    let mut costs: BTreeMap<&str, Vec<BatchCost>> = BTreeMap::new();
    for r in runs {
        let batches = r.checkpoint.as_ref().map_or(0, |c| c.summaries.len());
        if let Some(c) = batch_costs(&dir.join(&r.name), batches)? {
            costs.insert(&r.name, c);
        }
    }
    let markdown = cases_markdown(&cases, learners, reference)
        + "\n"
        + &time_markdown(&cases, learners, reference, &costs);
    super::write_file(&out.join("cases.md"), &markdown)?;
    super::write_file(&out.join("cases.csv"), &cases_csv(&cases, learners, reference))
}

/// Per run of the case's learner `l`: the evaluations after which it reached the reference's
/// final best, None for a run that did not.
fn to_reach(case: &Case, l: usize) -> Vec<Option<usize>> {
    let Some(best) = case.reference_best else { return Vec::new() };
    case.by_learner[l].iter().map(|r| evaluations_to(r, best)).collect()
}

fn bests(case: &Case, l: usize) -> Vec<Best> {
    case.by_learner[l]
        .iter()
        .filter_map(|r| {
            r.checkpoint.as_ref()?.champions.first().map(|c| Best::of(c, r.duration_seconds))
        })
        .collect()
}

fn cases_markdown(cases: &[Case], learners: &[LearnerName], reference: LearnerName) -> String {
    let others: Vec<usize> = (0..learners.len()).filter(|&l| learners[l] != reference).collect();
    let mut s =
        String::from("# The grid: each learner's best per robot and target\n\n| robot | target |");
    for l in learners {
        for (name, _, _) in COLUMNS {
            let _ = write!(s, " {}: {name} |", l.title());
        }
    }
    for &l in &others {
        let _ = write!(
            s,
            " {}: evaluations to {}'s final best |",
            learners[l].title(),
            reference.title()
        );
    }
    let _ =
        write!(s, "\n|---|---|{}\n", "---|".repeat(learners.len() * COLUMNS.len() + others.len()));
    for case in cases {
        let _ = write!(s, "| {} | {:+}° |", case.robot, case.target);
        for l in 0..learners.len() {
            let bests = bests(case, l);
            for (_, f, digits) in COLUMNS {
                let cell = if bests.is_empty() {
                    "–".to_string()
                } else {
                    format!("{:.digits$}", mean(bests.iter().map(f)))
                };
                let _ = write!(s, " {cell} |");
            }
        }
        for &l in &others {
            let runs = to_reach(case, l);
            let cell = if runs.is_empty() {
                "–".to_string()
            } else {
                runs.iter()
                    .map(|e| e.map_or("never".to_string(), |e| e.to_string()))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let _ = write!(s, " {cell} |");
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "\nEach learner's columns: its runs' best individuals, the mean over its runs (seeds) of the case. Evaluations to {r}'s final best: per run, in seed order, the evaluations after which its best so far first reached the mean of {r}'s runs' best on that case (\"never\": not within its budget).",
        r = reference.title()
    );
    s
}

fn cases_csv(cases: &[Case], learners: &[LearnerName], reference: LearnerName) -> String {
    let mut s = format!(
        "robot,target_deg,learner,seed,best_fitness,delta_deg,dist_projection_m,speed_m_per_s,length_tra_m,evaluations_to_{}_final_best\n",
        reference.name()
    );
    for case in cases {
        for (l, runs) in case.by_learner.iter().enumerate() {
            for r in runs {
                let best = r
                    .checkpoint
                    .as_ref()
                    .and_then(|c| c.champions.first())
                    .map(|c| Best::of(c, r.duration_seconds));
                let values = best.map_or(",,,,".to_string(), |b| {
                    COLUMNS.iter().map(|(_, f, _)| f(&b).to_string()).collect::<Vec<_>>().join(",")
                });
                let reach = case.reference_best.map_or(String::new(), |best| {
                    evaluations_to(r, best).map_or("never".to_string(), |e| e.to_string())
                });
                let _ = writeln!(
                    s,
                    "{},{},{},{},{values},{reach}",
                    case.robot,
                    case.target,
                    learners[l].name(),
                    r.seed
                );
            }
        }
    }
    s
}

/// What a case's `runs`, run side by side, spent until the first of them reached `best`:
/// whether one did, the evaluations, and each run's batches up to that one (all of them if
/// none did). None without every run's costs and checkpoint.
fn spent_on(
    runs: &[&RunState],
    best: f64,
    costs: &BTreeMap<&str, Vec<BatchCost>>,
) -> Option<(bool, usize, Vec<Vec<BatchCost>>)> {
    let reached = runs.iter().filter_map(|r| reached_at(r, best)).min();
    let (mut evaluations, mut chains) = (0, Vec::new());
    for r in runs {
        let (cost, summaries) = (costs.get(r.name.as_str())?, &r.checkpoint.as_ref()?.summaries);
        let upto = reached.map_or(summaries.len(), |b| (b + 1).min(summaries.len()));
        evaluations +=
            upto.checked_sub(1).and_then(|b| summaries.get(b)).map_or(0, |s| s.evaluations);
        chains.push(cost[..upto.min(cost.len())].to_vec());
    }
    Some((reached.is_some(), evaluations, chains))
}

/// The time to the paper's result, per learner and repeat (the k-th seed of every case), and
/// for a learner with several repeats, those run side by side until the first reaches it.
fn time_markdown(
    cases: &[Case],
    learners: &[LearnerName],
    reference: LearnerName,
    costs: &BTreeMap<&str, Vec<BatchCost>>,
) -> String {
    let r = reference.title();
    let mut s = format!(
        "# The time to the paper's result\n\nPer learner and repeat (one run per case: the first seed of each case, then the second), what it spent until every case held a controller at least as good as {r}'s final best on that case: each run's batches up to the one that reached it (all of them for a run that never did). \"Any of\": the repeats of a case run side by side, each stopped when the first of them reaches it. CPU seconds are the workers' (`dispatch.csv`) and the learner's own (`generations.csv`'s `learner_seconds`, where the build that made the run recorded them).\n\n| learner | repeat | cases reached | evaluations | simulations | CPU s, simulations | learner s |"
    );
    for p in CORES {
        let _ = write!(s, " on {p} cores (model) |");
    }
    let _ = write!(
        s,
        " critical path |\n|---|---|---|---|---|---|---|{}---|\n",
        "---|".repeat(CORES.len())
    );
    for (l, learner) in learners.iter().enumerate() {
        let repeats = cases.iter().map(|c| c.by_learner[l].len()).max().unwrap_or(0);
        let choices: Vec<(String, Vec<usize>)> = (0..repeats)
            .map(|k| ((k + 1).to_string(), vec![k]))
            .chain((repeats > 1).then(|| (format!("any of 1-{repeats}"), (0..repeats).collect())))
            .collect();
        for (name, picked) in choices {
            let (mut reached, mut of, mut evaluations) = (0, 0, 0);
            let mut chains: Vec<Vec<BatchCost>> = Vec::new();
            for case in cases {
                let runs: Vec<&RunState> =
                    picked.iter().filter_map(|&k| case.by_learner[l].get(k).copied()).collect();
                let Some((yes, e, mut c)) = case
                    .reference_best
                    .filter(|_| runs.len() == picked.len())
                    .and_then(|best| spent_on(&runs, best, costs))
                else {
                    continue;
                };
                of += 1;
                reached += usize::from(yes);
                evaluations += e;
                chains.append(&mut c);
            }
            if of == 0 {
                continue;
            }
            let simulations: usize = chains.iter().flatten().map(|b| b.simulations.len()).sum();
            let cpu: f64 = chains.iter().flatten().flat_map(|b| b.simulations.iter()).sum();
            let recorded = chains.iter().flatten().all(|b| b.learner_seconds.is_some());
            let learner_s = if recorded {
                format!(
                    "{:.1}",
                    chains.iter().flatten().filter_map(|b| b.learner_seconds).sum::<f64>()
                )
            } else {
                "not recorded".to_string()
            };
            let _ = write!(
                s,
                "| {} | {name} | {reached} of {of} | {evaluations} | {simulations} | {cpu:.1} | {learner_s} |",
                learner.title()
            );
            let schedules: Vec<Schedule> = CORES.iter().map(|&p| makespan(&chains, p)).collect();
            for schedule in &schedules {
                let _ = write!(s, " {} |", hours(schedule.makespan));
            }
            let _ = writeln!(s, " {} |", hours(schedules[0].critical_path));
        }
    }
    let _ = writeln!(
        s,
        "\nThe model (`report::cases::makespan`): the runs start together; each run's batches are sequential, a batch released when the previous one's last simulation has ended and the learner has asked (its recorded seconds, on the coordinator's own core); released batches are served in order of release, each simulation by the first free worker core, for the CPU seconds it took here. No number of cores beats the critical path, the longest run's chain of batches each as long as its slowest simulation. Dispatch and transfer are left out (milliseconds against 0.3-1 s simulations)."
    );
    s
}

fn hours(seconds: f64) -> String {
    match seconds {
        s if s >= 3600.0 => format!("{:.2} h", s / 3600.0),
        s if s >= 60.0 => format!("{:.1} min", s / 60.0),
        s => format!("{s:.1} s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch(simulations: &[f64], learner: Option<f64>) -> BatchCost {
        BatchCost { simulations: simulations.to_vec(), learner_seconds: learner }
    }

    #[test]
    fn one_run_is_its_chain_of_batches_however_many_cores() {
        let run = vec![batch(&[1.0, 2.0, 3.0], Some(0.5)), batch(&[1.0, 1.0], Some(0.25))];
        let one = makespan(std::slice::from_ref(&run), 1);
        assert_eq!((one.work, one.makespan), (8.75, 8.75), "one core: everything in a row");
        let many = makespan(&[run], 32);
        assert_eq!(
            many.makespan,
            0.5 + 3.0 + 0.25 + 1.0,
            "each batch as long as its slowest simulation"
        );
        assert_eq!(many.critical_path, many.makespan);
    }

    #[test]
    fn runs_share_the_cores_in_order_of_release() {
        // Two runs of two batches of two 1 s simulations, on 2 cores: run 0's first batch at
        // 0-1, run 1's at 1-2 (released at 0, but the cores are busy), run 0's second at 2-3
        // (released at 1, after run 1's first), run 1's second at 3-4.
        let run = vec![batch(&[1.0, 1.0], None), batch(&[1.0, 1.0], None)];
        let s = makespan(&[run.clone(), run.clone()], 2);
        assert_eq!((s.work, s.critical_path, s.makespan), (8.0, 2.0, 4.0));
        let s = makespan(&[run.clone(), run], 4);
        assert_eq!(s.makespan, 2.0, "enough cores: the critical path");
        assert_eq!(makespan(&[], 32).makespan, 0.0);
        assert_eq!(
            makespan(&[vec![batch(&[], Some(2.0))]], 2).makespan,
            2.0,
            "a batch served by the cache costs its learner's time"
        );
    }
}
