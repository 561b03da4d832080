//! The paper's claims about its grid (Lan et al. 2018, section 5), measured on the runs of a
//! report (`claims.md`): whether the population's δ falls, and how gradually; fitness, δ and
//! speed by robot size with rank tests; how closely the best follow their targets; spider9.
//! The numbers only: RESULTS.md says whether each claim holds.
//!
//! Robot sizes are the paper's three classes, found from the bodies: the robots sorted by
//! module count and cut into thirds (on the nine robots: gecko7, babyA, spider9 small;
//! babyB, gecko12, spider13 medium; babyC, gecko17, spider17 large, as the paper has them).

use super::folders::RunState;
use super::ranks::{Test, kruskal_wallis, mann_whitney};
use runs::config::LearnerName;

/// A claim's measure: its name and its value per run.
type Measure = (&'static str, fn(&RunFacts) -> f64);
use anyhow::Context;
use protocol::stats::median;
use std::fmt::Write as _;
use std::path::Path;

const SIZES: [&str; 3] = ["small", "medium", "large"];
/// Generations averaged at each end of a δ curve (one generation's mean δ is noisy).
const WINDOW: usize = 5;

/// What a claim reads of one run.
struct RunFacts {
    robot: String,
    learner: LearnerName,
    target_deg: f64,
    /// 0 small, 1 medium, 2 large.
    size: usize,
    best_fitness: f64,
    best_delta_deg: f64,
    speed: f64,
    /// The population's mean δ per generation.
    deltas: Vec<f64>,
}

/// The robots of `runs` with their module counts, smallest first, and each one's size class.
fn size_classes(dir: &Path, runs: &[RunState]) -> anyhow::Result<Vec<(String, usize, usize)>> {
    let mut robots: Vec<(String, usize)> = Vec::new();
    for r in runs {
        if robots.iter().any(|(n, _)| *n == r.robot) {
            continue;
        }
        let path = dir.join(&r.name).join("body.json");
        let body = match std::fs::read_to_string(&path) {
            Ok(text) => protocol::robot_file::parse(&text, &path.display().to_string())?,
            Err(_) => protocol::robot_file::load(&r.robot)
                .with_context(|| format!("the body of {}", r.name))?,
        };
        robots.push((r.robot.clone(), body.modules.len()));
    }
    robots.sort_by(|a, b| a.1.cmp(&b.1).then_with(|| a.0.cmp(&b.0)));
    let n = robots.len();
    Ok(robots
        .into_iter()
        .enumerate()
        .map(|(k, (name, modules))| (name, modules, k * 3 / n.max(1)))
        .collect())
}

fn facts(runs: &[RunState], classes: &[(String, usize, usize)]) -> Vec<RunFacts> {
    runs.iter()
        .filter_map(|run| {
            let checkpoint = run.checkpoint.as_ref()?;
            let best = checkpoint.champions.first()?.result.fitness?;
            let size = classes.iter().find(|(n, _, _)| *n == run.robot)?.2;
            Some(RunFacts {
                robot: run.robot.clone(),
                learner: run.learner,
                target_deg: run.target_deg,
                size,
                best_fitness: best.fitness,
                best_delta_deg: best.delta.to_degrees(),
                speed: best.dist_projection / run.duration_seconds,
                deltas: checkpoint.summaries.iter().map(|s| s.mean_delta_deg).collect(),
            })
        })
        .collect()
}

/// The mean of `values[from..from + WINDOW]` that are finite; NaN if none.
fn window_mean(values: &[f64], from: usize) -> f64 {
    super::summary::mean(values.iter().skip(from).take(WINDOW).copied().filter(|v| v.is_finite()))
}

/// Writes `claims.md` into `out`, when the runs span at least three robots.
pub(super) fn write(
    dir: &Path,
    out: &Path,
    runs: &[RunState],
    learners: &[LearnerName],
) -> anyhow::Result<bool> {
    let classes = size_classes(dir, runs)?;
    if classes.len() < 3 {
        return Ok(false);
    }
    let facts = facts(runs, &classes);
    let mut s =
        String::from("# The paper's claims, measured\n\nSize classes, by module count in thirds:");
    for (k, size) in SIZES.iter().enumerate() {
        let members: Vec<String> =
            classes.iter().filter(|c| c.2 == k).map(|(n, m, _)| format!("{n} ({m})")).collect();
        let _ = write!(s, " {size}: {};", members.join(", "));
    }
    s.pop();
    s.push_str(".\n\n");
    s += &delta_fall(&facts, learners);
    s += &by_size(&facts, learners);
    s += &following(&facts, learners, &classes);
    super::write_file(&out.join("claims.md"), &s)?;
    Ok(true)
}

/// The mean over a case's runs of their population's mean δ at each generation they all have.
fn case_curve(runs: &[&RunFacts]) -> Vec<f64> {
    let generations = runs.iter().map(|f| f.deltas.len()).min().unwrap_or(0);
    (0..generations).map(|g| super::summary::mean(runs.iter().map(|f| f.deltas[g]))).collect()
}

/// "In all cases δ gradually decreases": per learner, over its cases.
fn delta_fall(facts: &[RunFacts], learners: &[LearnerName]) -> String {
    let mut s = format!(
        "## \"In all cases δ gradually decreases\"\n\nPer case (robot × target), the population's mean δ per generation (the mean over the case's runs; BO's \"population\" is its batch of 5), averaged over {WINDOW} generations: the first {WINDOW} (A), the {WINDOW} that end at the middle generation (M) and the last {WINDOW} (Z).\n\n| learner | cases | generations | δ fell (Z < A) | median A (°) | median Z (°) | median share of the fall done by the middle, (A − M)/(A − Z) | still falling in the second half (Z < M) | first generation g whose window g..g+4 had fallen half way (median, range) |\n|---|---|---|---|---|---|---|---|---|\n"
    );
    for learner in learners {
        let mut cases: Vec<Vec<&RunFacts>> = Vec::new();
        for f in facts.iter().filter(|f| f.learner == *learner) {
            match cases
                .iter_mut()
                .find(|c| c[0].robot == f.robot && c[0].target_deg == f.target_deg)
            {
                Some(c) => c.push(f),
                None => cases.push(vec![f]),
            }
        }
        let curves: Vec<Vec<f64>> =
            cases.iter().map(|c| case_curve(c)).filter(|c| c.len() >= 2 * WINDOW).collect();
        if curves.is_empty() {
            continue;
        }
        let (mut fell, mut still, mut firsts, mut lasts, mut shares, mut halves) =
            (0, 0, vec![], vec![], vec![], vec![]);
        for c in &curves {
            let (a, m, z) = (
                window_mean(c, 0),
                window_mean(c, c.len() / 2 - WINDOW),
                window_mean(c, c.len() - WINDOW),
            );
            firsts.push(a);
            lasts.push(z);
            still += usize::from(z < m);
            if z < a {
                fell += 1;
                shares.push((a - m) / (a - z));
                let target = a - (a - z) / 2.0;
                halves.extend(
                    (0..=c.len() - WINDOW).find(|&g| window_mean(c, g) <= target).map(|g| g as f64),
                );
            }
        }
        let generations = (
            curves.iter().map(Vec::len).min().unwrap_or(0),
            curves.iter().map(Vec::len).max().unwrap_or(0),
        );
        let span = if generations.0 == generations.1 {
            generations.0.to_string()
        } else {
            format!("{}-{}", generations.0, generations.1)
        };
        let range = |v: &[f64]| {
            v.iter()
                .copied()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let (lo, hi) = range(&halves);
        let _ = writeln!(
            s,
            "| {} | {} | {span} | {fell} of {} | {:.1} | {:.1} | {:.2} | {still} of {} | {} ({lo}-{hi}) |",
            learner.title(),
            curves.len(),
            curves.len(),
            median(firsts),
            median(lasts),
            median(shares),
            curves.len(),
            median(halves.clone()),
        );
    }
    s.push('\n');
    s
}

fn test_cells(test: Option<Test>) -> String {
    test.map_or("–".to_string(), |t| format!("{:.1}, p = {}", t.statistic, p_value(t.p)))
}

fn p_value(p: f64) -> String {
    if p < 0.001 { format!("{p:.1e}") } else { format!("{p:.3}") }
}

/// Fitness, δ and speed by size class, per learner, with the rank tests.
fn by_size(facts: &[RunFacts], learners: &[LearnerName]) -> String {
    let mut s = String::from(
        "## By robot size: \"small robots have the highest fitness\", \"the medium and large reach significantly lower values\", \"small robots have higher δ\", \"larger robots control their direction more precisely\", \"small robots have the better trajectories, especially in terms of speed\"\n\nPer run (the five targets, and for BO its two seeds): its best individual's fitness, δ and speed (distProjection over the evaluation's duration), and the population's mean δ over its last 5 generations. The median per size class; the Kruskal-Wallis H test across the three classes, and the two-sided Mann-Whitney U test (normal approximation, ties and continuity corrected) of small against medium and against large (U is small's: of its pairs with the other class, those small wins).\n\nThe unit of each row is said: *run* counts every run as a replicate, *robot* each robot once (the mean of its runs). A robot's runs share its body, and in suites made before issue 34 their seeds as well (its targets start from the same generation 0), so they are not independent: the per-run p-values are too small. The per-robot rows count what is independent, but with 3 robots a class they have little power: 3 against 3 cannot give a two-sided p below 0.08, so a per-robot row that misses 0.05 does not refute the claim.\n\n| learner | measure | unit | per class | small | medium | large | Kruskal-Wallis H | small vs medium: U | small vs large: U |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let measures: [Measure; 4] = [
        ("best fitness", |f| f.best_fitness),
        ("best's δ (°)", |f| f.best_delta_deg),
        ("population's mean δ, last 5 generations (°)", |f| {
            window_mean(&f.deltas, f.deltas.len().saturating_sub(WINDOW))
        }),
        ("best's speed (m/s)", |f| f.speed),
    ];
    for learner in learners {
        for (name, measure) in measures {
            let of = |k: usize| {
                facts
                    .iter()
                    .filter(move |f| f.learner == *learner && f.size == k)
                    .filter(move |f| measure(f).is_finite())
            };
            let per_run: Vec<Vec<f64>> = (0..3).map(|k| of(k).map(measure).collect()).collect();
            if per_run.iter().all(Vec::is_empty) {
                continue;
            }
            let per_robot: Vec<Vec<f64>> = (0..3)
                .map(|k| {
                    let mut robots: Vec<&str> = of(k).map(|f| f.robot.as_str()).collect();
                    robots.sort_unstable();
                    robots.dedup();
                    robots
                        .iter()
                        .map(|r| super::summary::mean(of(k).filter(|f| f.robot == *r).map(measure)))
                        .collect()
                })
                .collect();
            let digits = if name.contains("δ") { 1 } else { 4 };
            for (unit, groups) in [("run", &per_run), ("robot", &per_robot)] {
                let counts: Vec<String> = groups.iter().map(|g| g.len().to_string()).collect();
                let medians: Vec<String> =
                    groups.iter().map(|g| format!("{:.digits$}", median(g.clone()))).collect();
                let _ = writeln!(
                    s,
                    "| {} | {name} | {unit} | {} | {} | {} | {} | {} | {} | {} |",
                    learner.title(),
                    counts.join(", "),
                    medians[0],
                    medians[1],
                    medians[2],
                    test_cells(kruskal_wallis(groups)),
                    test_cells(mann_whitney(&groups[0], &groups[1])),
                    test_cells(mann_whitney(&groups[0], &groups[2])),
                );
            }
        }
    }
    s.push('\n');
    s
}

/// "The trajectories follow the target directions well"; "spider9 is almost exactly on the
/// target directions and faster than the other robots".
fn following(
    facts: &[RunFacts],
    learners: &[LearnerName],
    classes: &[(String, usize, usize)],
) -> String {
    let mut s = String::from(
        "## \"The trajectories follow the target directions well\"; \"spider9's are almost exactly on the target directions and faster than the other robots'\"\n\nEach run's best individual: its δ, and its speed. Per robot, the median δ and the mean speed over its runs; a robot's rank is by that mean speed (1: the fastest).\n\n| learner | runs | best's δ < 10° | < 20° | median δ (°) | robots by mean speed, fastest first (m/s) | spider9: median δ (°), rank by speed |\n|---|---|---|---|---|---|---|\n",
    );
    for learner in learners {
        let mine: Vec<&RunFacts> = facts.iter().filter(|f| f.learner == *learner).collect();
        if mine.is_empty() {
            continue;
        }
        let under = |limit: f64| mine.iter().filter(|f| f.best_delta_deg < limit).count();
        let mut speeds: Vec<(String, f64, f64)> = classes
            .iter()
            .filter_map(|(robot, _, _)| {
                let runs: Vec<&&RunFacts> = mine.iter().filter(|f| f.robot == *robot).collect();
                (!runs.is_empty()).then(|| {
                    (
                        robot.clone(),
                        super::summary::mean(runs.iter().map(|f| f.speed)),
                        median(runs.iter().map(|f| f.best_delta_deg).collect()),
                    )
                })
            })
            .collect();
        speeds.sort_by(|a, b| b.1.total_cmp(&a.1));
        let list: Vec<String> = speeds.iter().map(|(r, v, _)| format!("{r} {v:.4}")).collect();
        let spider9 =
            speeds.iter().position(|(r, _, _)| r == "spider9").map_or("–".to_string(), |k| {
                format!("{:.1}, {} of {}", speeds[k].2, k + 1, speeds.len())
            });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.1} | {} | {spider9} |",
            learner.title(),
            mine.len(),
            under(10.0),
            under(20.0),
            median(mine.iter().map(|f| f.best_delta_deg).collect()),
            list.join(", "),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        robot: &str,
        size: usize,
        target_deg: f64,
        fitness: f64,
        speed: f64,
        deltas: Vec<f64>,
    ) -> RunFacts {
        RunFacts {
            robot: robot.into(),
            learner: LearnerName::Hyperneat,
            target_deg,
            size,
            best_fitness: fitness,
            best_delta_deg: fitness * 10.0,
            speed,
            deltas,
        }
    }

    #[test]
    fn the_fall_of_delta_is_read_from_both_ends_and_the_middle() {
        let gradual: Vec<f64> = (0..20).map(|g| 90.0 - 3.0 * g as f64).collect();
        let at_once: Vec<f64> = (0..20).map(|g| if g == 0 { 90.0 } else { 30.0 }).collect();
        let rising: Vec<f64> = (0..20).map(|g| 20.0 + g as f64).collect();
        let facts = [
            run("a", 0, 0.0, 1.0, 0.1, gradual),
            run("b", 1, 0.0, 1.0, 0.1, at_once),
            run("c", 2, 0.0, 1.0, 0.1, rising),
        ];
        let text = delta_fall(&facts, &[LearnerName::Hyperneat]);
        let row = text.lines().find(|l| l.starts_with("| HyperNEAT")).unwrap();
        // Gradual: A = 84, M (gens 5-9) = 69, Z (15-19) = 39: share 1/3, still falling,
        // half way (61.5) first reached by the window at g = 8 (mean 84 − 24 = 60).
        // At once: A = 42, M = Z = 30: share 1, not still falling, half way (36) at g = 1.
        assert!(row.contains("| 3 | 20 | 2 of 3 |"), "{row}");
        assert!(row.contains("| 0.67 | 1 of 3 | 4.5 (1-8) |"), "median share of 1/3 and 1; {row}");
    }

    #[test]
    fn sizes_are_compared_with_rank_tests_and_robots_ranked_by_speed() {
        let mut facts = Vec::new();
        for (k, robot) in ["spider9", "gecko12", "babyC"].iter().enumerate() {
            for t in 0..5 {
                let fitness = 3.0 - k as f64 + 0.1 * t as f64;
                facts.push(run(robot, k, t as f64, fitness, 0.01 * (3 - k) as f64, vec![10.0; 10]));
            }
        }
        let text = by_size(&facts, &[LearnerName::Hyperneat]);
        let row = text.lines().find(|l| l.contains("| best fitness | run |")).unwrap();
        let groups: Vec<Vec<f64>> = (0..3)
            .map(|k| facts.iter().filter(|f| f.size == k).map(|f| f.best_fitness).collect())
            .collect();
        let h = kruskal_wallis(&groups).unwrap();
        assert!(row.contains("| 5, 5, 5 | 3.2000 | 2.2000 | 1.2000 |"), "{row}");
        assert!(row.contains(&format!("| {:.1}, p = {} |", h.statistic, p_value(h.p))), "{row}");
        assert!(
            row.contains("| 25.0, p = 0.012 |"),
            "small wins all 25 pairs against medium: {row}"
        );
        // One value per robot: 3.2, 2.2 and 1.2, one robot a class, too few to test.
        let robots = text.lines().find(|l| l.contains("| best fitness | robot |")).unwrap();
        assert!(robots.contains("| 1, 1, 1 | 3.2000 | 2.2000 | 1.2000 |"), "{robots}");
        let classes: Vec<(String, usize, usize)> = ["spider9", "gecko12", "babyC"]
            .iter()
            .enumerate()
            .map(|(k, r)| (r.to_string(), 10 * (k + 1), k))
            .collect();
        let text = following(&facts, &[LearnerName::Hyperneat], &classes);
        let row = text.lines().find(|l| l.starts_with("| HyperNEAT")).unwrap();
        assert!(
            row.contains("| spider9 0.0300, gecko12 0.0200, babyC 0.0100 | 32.0, 1 of 3 |"),
            "{row}"
        );
    }
}
