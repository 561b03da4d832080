//! The table and figure of a relearning (`coordinator relearn`, [`runs::relearn`]): each
//! body's best fitness per seed, its mean and a 95% interval; each group's mean over its
//! bodies, and a two-sided Mann-Whitney test between every two groups. A body is the unit:
//! its seeds are repeated measurements of one body, not independent bodies, so the groups
//! are compared on per-body means.

use super::plots::{DrawResult, png_and_svg, register_font};
use super::ranks::mann_whitney;
use super::table::Table;
use plotters::coord::Shift;
use plotters::prelude::*;
use runs::relearn::{RelearnConfig, read_config, run_folder};
use runs::rows::{GenerationRow, RelearnRow};
use std::fmt::Write as _;
use std::path::Path;

/// One body's runs.
#[derive(Clone, Debug)]
pub struct BodyResult {
    pub group: String,
    pub name: String,
    pub evolved_fitness: Option<f64>,
    /// (seed, best fitness) of each finished run.
    pub fitness: Vec<(u64, f64)>,
}

/// Student's t 0.975 quantiles for 1-30 degrees of freedom (beyond, the normal's 1.96): a
/// 95% interval is all this needs, and a table of 30 numbers is smaller than a statistics
/// dependency.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// The mean and the half-width of its 95% t interval (NaN with fewer than two values).
pub fn mean_interval(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, f64::NAN);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let t = T975.get(n - 2).copied().unwrap_or(1.96);
    (mean, t * (var / n as f64).sqrt())
}

/// The best fitness of a finished run (its generations.csv, or the committed .gz): None if
/// the run has not spent its budget yet.
fn best_of(run: &Path, budget: usize) -> anyhow::Result<Option<f64>> {
    let Some(table) = Table::read_either(&run.join("generations.csv"))? else { return Ok(None) };
    let rows: Vec<GenerationRow> = table.rows()?;
    if rows.last().is_none_or(|r| r.evaluations < budget) {
        return Ok(None);
    }
    let top = rows
        .iter()
        .map(|r| r.best_fitness)
        .filter(|f| f.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Some(top).filter(|f| f.is_finite()))
}

/// Every body's finished runs.
pub fn results(dir: &Path, config: &RelearnConfig) -> anyhow::Result<Vec<BodyResult>> {
    let mut out = Vec::with_capacity(config.bodies.len());
    for body in &config.bodies {
        let mut fitness = Vec::new();
        for &seed in &config.seeds {
            if let Some(f) =
                best_of(&run_folder(dir, &body.name, seed), config.infancy_evaluations)?
            {
                fitness.push((seed, f));
            }
        }
        out.push(BodyResult {
            group: body.group.clone(),
            name: body.name.clone(),
            evolved_fitness: body.evolved_fitness,
            fitness,
        });
    }
    Ok(out)
}

fn mean(values: &[f64]) -> f64 {
    mean_interval(values).0
}

/// The groups in the order they first appear, each with its bodies' means (bodies with no
/// finished run left out).
pub fn groups(results: &[BodyResult]) -> Vec<(String, Vec<f64>)> {
    let mut groups: Vec<(String, Vec<f64>)> = Vec::new();
    for r in results.iter().filter(|r| !r.fitness.is_empty()) {
        let m = mean(&r.fitness.iter().map(|f| f.1).collect::<Vec<_>>());
        match groups.iter_mut().find(|(g, _)| *g == r.group) {
            Some((_, v)) => v.push(m),
            None => groups.push((r.group.clone(), vec![m])),
        }
    }
    groups
}

fn number(x: f64) -> String {
    if x.is_finite() { format!("{x:.3}") } else { "–".into() }
}

/// Writes `relearn.md`, `relearn.csv` and `relearn.png`/`.svg` into `dir`; returns the runs
/// finished and planned.
pub fn write(dir: &Path) -> anyhow::Result<(usize, usize)> {
    let config = read_config(dir)?;
    let results = results(dir, &config)?;
    let done: usize = results.iter().map(|r| r.fitness.len()).sum();
    let planned = config.bodies.len() * config.seeds.len();
    let seeds = config.seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
    let mut md = format!(
        "# Bodies learned again from scratch\n\nTarget {:+}°, {} learning {} evaluations a run, seeds {seeds}; {done} of {planned} runs finished. \
         A body's value is its mean over its seeds (the best fitness of each run); groups are compared on those means, a body being the unit, \
         with a two-sided Mann-Whitney U test (normal approximation, ties corrected).\n\n",
        config.target,
        config.experiment.learner.title(),
        config.infancy_evaluations
    );
    md.push_str("## Groups\n\n| group | bodies | mean of the bodies | 95% interval | median | least | greatest |\n|---|---|---|---|---|---|---|\n");
    let groups = groups(&results);
    for (g, v) in &groups {
        let (m, h) = mean_interval(v);
        let median = protocol::stats::median(v.clone());
        let (lo, hi) =
            v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        writeln!(
            md,
            "| {g} | {} | {} | {} – {} | {} | {} | {} |",
            v.len(),
            number(m),
            number(m - h),
            number(m + h),
            number(median),
            number(lo),
            number(hi)
        )?;
    }
    if groups.len() > 1 {
        md.push_str(
            "\n## Between groups\n\n| group | against | U | p (two-sided) |\n|---|---|---|---|\n",
        );
        for (i, (a, va)) in groups.iter().enumerate() {
            for (b, vb) in &groups[i + 1..] {
                match mann_whitney(va, vb) {
                    Some(t) => writeln!(md, "| {a} | {b} | {} | {:.2e} |", t.statistic, t.p)?,
                    None => writeln!(md, "| {a} | {b} | – | – (too few bodies or no spread) |")?,
                }
            }
        }
    }
    md.push_str("\n## Bodies\n\n| group | body | in its evolution | per seed | mean | 95% interval |\n|---|---|---|---|---|---|\n");
    let mut csv = format!("{}\n", RelearnRow::HEADER);
    for r in &results {
        let values: Vec<f64> = r.fitness.iter().map(|f| f.1).collect();
        let (m, h) = mean_interval(&values);
        let per_seed =
            r.fitness.iter().map(|(s, f)| format!("{f:.3} (s{s})")).collect::<Vec<_>>().join(", ");
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} – {} |",
            r.group,
            r.name,
            r.evolved_fitness.map_or("–".into(), number),
            per_seed,
            number(m),
            number(m - h),
            number(m + h)
        )?;
        for &(seed, best_fitness) in &r.fitness {
            csv += &runs::rows::line(&RelearnRow {
                group: r.group.clone(),
                body: r.name.clone(),
                seed,
                best_fitness,
                evolved_fitness: r.evolved_fitness,
            })?;
        }
    }
    super::write_file(&dir.join("relearn.md"), &md)?;
    super::write_file(&dir.join("relearn.csv"), &csv)?;
    let title = format!(
        "learned again from scratch, target {:+}°, {} evaluations",
        config.target, config.infancy_evaluations
    );
    png_and_svg!(dir, "relearn", (900, 560), figure(&results, &groups, &title));
    Ok((done, planned))
}

/// Per group, each body's seeds (small, pale) and its mean (large), and the group's mean.
fn figure<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    results: &[BodyResult],
    groups: &[(String, Vec<f64>)],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let all = results.iter().flat_map(|r| r.fitness.iter().map(|f| f.1));
    let hi = all.fold(0.1f64, f64::max) * 1.05;
    let names: Vec<String> = groups.iter().map(|g| g.0.clone()).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..(names.len() as f64 - 0.5), 0.0..hi)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(names.len().max(1))
        .x_label_formatter(&|x| {
            names
                .get(x.round() as usize)
                .filter(|_| (x - x.round()).abs() < 1e-6)
                .cloned()
                .unwrap_or_default()
        })
        .y_desc("best fitness")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (g, (group, means)) in groups.iter().enumerate() {
        let colour = super::plots::LINE_COLOURS[g % super::plots::LINE_COLOURS.len()];
        let bodies: Vec<&BodyResult> =
            results.iter().filter(|r| r.group == *group && !r.fitness.is_empty()).collect();
        for (k, r) in bodies.iter().enumerate() {
            // Bodies spread across their group's column, so that each can be told apart.
            let x = g as f64 + 0.6 * ((k as f64 + 0.5) / bodies.len() as f64 - 0.5);
            chart.draw_series(
                r.fitness.iter().map(|f| Circle::new((x, f.1), 2, colour.mix(0.35).filled())),
            )?;
            chart.draw_series(std::iter::once(Circle::new(
                (x, mean(&r.fitness.iter().map(|f| f.1).collect::<Vec<_>>())),
                5,
                colour.filled(),
            )))?;
        }
        let m = mean(means);
        chart.draw_series(std::iter::once(PathElement::new(
            [(g as f64 - 0.35, m), (g as f64 + 0.35, m)],
            BLACK.stroke_width(2),
        )))?;
    }
    area.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_is_students() {
        let (m, h) = mean_interval(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        // s = √2.5, t(4) = 2.776: 2.776 · √(2.5/5).
        assert_eq!(m, 3.0);
        assert!((h - 2.776 * 0.5f64.sqrt()).abs() < 1e-12, "{h}");
        assert!(mean_interval(&[2.0]).1.is_nan());
        assert!(mean_interval(&[]).0.is_nan());
    }

    #[test]
    fn groups_are_of_body_means_in_order_of_appearance() {
        let r = |group: &str, name: &str, f: &[f64]| BodyResult {
            group: group.into(),
            name: name.into(),
            evolved_fitness: None,
            fitness: f.iter().enumerate().map(|(i, &v)| (i as u64, v)).collect(),
        };
        let results =
            [r("b", "x", &[1.0, 3.0]), r("a", "y", &[0.5]), r("b", "z", &[4.0]), r("a", "w", &[])];
        assert_eq!(
            groups(&results),
            vec![("b".to_string(), vec![2.0, 4.0]), ("a".to_string(), vec![0.5])]
        );
    }
}
