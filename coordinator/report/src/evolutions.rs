//! `coordinator report` on a folder of evolutions: their learned fitness against the
//! evaluations spent, side by side, and a table of each one's first and last generations.

use super::evolution::{Series, bounds};
use super::plots::{DrawResult, LINE_COLOURS, png_and_svg, register_font};
use super::summary::mean;
use super::table::Table;
use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use runs::rows::EvolutionRow;
use std::path::Path;

/// One evolution's `generations.csv`, read for the comparison.
struct Curve {
    name: String,
    inheritance: runs::evolve::Inheritance,
    seed: u64,
    /// Per generation: (evaluations spent by its end, best, mean of the population).
    points: Vec<(f64, f64, f64)>,
    wall_seconds: f64,
    best_body: Option<u32>,
    /// Newborns made, and those that learned the full infancy (all of them without rungs).
    born: usize,
    fully_learned: usize,
    simulated_seconds: f64,
}

fn read_curve(dir: &Path, name: &str) -> anyhow::Result<Curve> {
    let config = runs::evolve::read_config(dir)?;
    let generations: Vec<EvolutionRow> = Table::read(&dir.join("generations.csv"))?.rows()?;
    let mut points = Vec::new();
    let (mut wall_seconds, mut best_body, mut born, mut fully_learned, mut simulated_seconds) =
        (0.0, None, 0, 0, None);
    for (i, row) in generations.iter().enumerate() {
        if let (Some(b), Some(m)) = (row.best_fitness, row.mean_fitness) {
            points.push((row.evaluations as f64, b, m));
        }
        wall_seconds = row.wall_seconds;
        best_body = row.best_body;
        born += row.newborns;
        // Issue 43's columns, with rungs or a simulated-time budget only: the full infancy
        // is the last rung.
        fully_learned += match &row.rung_bodies {
            Some(_) => row
                .rung_counts()
                .and_then(|counts| counts.last().copied())
                .with_context(|| format!("{}: row {i}'s rung_bodies", dir.display()))?,
            None => row.newborns,
        };
        if let Some(s) = row.simulated_seconds {
            simulated_seconds = Some(s);
        }
    }
    let simulated_seconds = match simulated_seconds {
        Some(s) => s,
        None => simulated_by_infancies(dir, &config)?,
    };
    Ok(Curve {
        name: name.to_string(),
        inheritance: config.inheritance,
        seed: config.seed,
        points,
        wall_seconds,
        best_body,
        born,
        fully_learned,
        simulated_seconds,
    })
}

/// The seconds an evolution without issue 43's column simulated: each infancy run's
/// simulations (its generations.csv) times its evaluations' settling and duration.
fn simulated_by_infancies(dir: &Path, config: &runs::evolve::EvolveConfig) -> anyhow::Result<f64> {
    let seconds = config.evaluation_seconds(config.profile.timing.duration_seconds);
    let mut total = 0.0;
    for name in super::folders::subfolders(&dir.join("infancy"), |f| f.is_dir())? {
        let Some(t) = Table::read_either(&dir.join("infancy").join(&name).join("generations.csv"))?
        else {
            continue;
        };
        // A run of a build before the column counts none.
        let rows: Vec<runs::rows::GenerationRow> = t.rows()?;
        if let Some(n) = rows.last().and_then(|r| r.simulations) {
            total += n as f64 * seconds;
        }
    }
    Ok(total)
}

/// Whether `dir` holds evolution folders (each with its evolve.toml).
pub fn holds_evolutions(dir: &Path) -> bool {
    super::folders::subfolders(dir, runs::evolve::is_evolution).is_ok_and(|names| !names.is_empty())
}

/// On a folder of evolutions, writes `DIR/report/evolutions.{png,svg}` (best and mean learned
/// fitness of the population against the evaluations spent, one line per evolution, coloured
/// by inheritance) and `DIR/report/evolutions.md` (per evolution, the first 3 generations
/// against the last 3). Returns the report folder and how many evolutions it compared.
pub fn compare(dir: &Path) -> anyhow::Result<(std::path::PathBuf, usize)> {
    let names = super::folders::subfolders(dir, |f| {
        runs::evolve::is_evolution(f) && f.join("generations.csv").is_file()
    })?;
    anyhow::ensure!(
        !names.is_empty(),
        "{} holds no evolution with a finished generation",
        dir.display()
    );
    let curves: Vec<Curve> = names
        .iter()
        .map(|n| read_curve(&dir.join(n), n).with_context(|| format!("evolution {n}")))
        .collect::<anyhow::Result<_>>()?;
    let out = dir.join("report");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    png_and_svg!(out, "evolutions", (1400, 560), evolutions_chart(&curves));
    let mut md = String::from(
        "| evolution | inheritance | seed | generations | evaluations | simulated (h) | bodies born | fully learned | wall (h) | best, first 3 | best, last 3 | mean, first 3 | mean, last 3 | best body |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in &curves {
        let n = c.points.len();
        let first = &c.points[..n.min(3)];
        let last = &c.points[n.saturating_sub(3)..];
        md += &format!(
            "| {} | {:?} | {} | {} | {} | {:.1} | {} | {} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {} |\n",
            c.name,
            c.inheritance,
            c.seed,
            n,
            c.points.last().map_or(0.0, |p| p.0),
            c.simulated_seconds / 3600.0,
            c.born,
            c.fully_learned,
            c.wall_seconds / 3600.0,
            mean(first.iter().map(|p| p.1)),
            mean(last.iter().map(|p| p.1)),
            mean(first.iter().map(|p| p.2)),
            mean(last.iter().map(|p| p.2)),
            c.best_body.map_or_else(|| "-".to_string(), |b| format!("b{b:05}")),
        );
    }
    md += "\nFirst 3 and last 3: the mean over those generations of the population's best and mean learned fitness (`generations.csv`). Simulated: settling and duration of every evaluation simulated (a cache hit is none). Bodies born: every newborn; fully learned: those that learned the full infancy (with rungs, the rest stopped at a cheap rung).\n";
    protocol::files::write_atomic(&out.join("evolutions.md"), &md)
        .with_context(|| format!("writing {}", out.join("evolutions.md").display()))?;
    Ok((out, curves.len()))
}

fn evolutions_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    curves: &[Curve],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (left, right) = area.split_horizontally(area.dim_in_pixel().0 / 2);
    for (panel, (what, pick)) in
        [(&left, ("best of the population", 1)), (&right, ("mean of the population", 2))]
    {
        let lines: Vec<Series> = curves
            .iter()
            .map(|c| {
                (
                    format!("{:?} s{}", c.inheritance, c.seed).to_lowercase(),
                    c.points.iter().map(|p| (p.0, if pick == 1 { p.1 } else { p.2 })).collect(),
                )
            })
            .collect();
        let (x0, x1, y0, y1) = bounds(&lines);
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("Learned fitness, {what}"), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("evaluations spent")
            .y_desc("learned fitness")
            .label_style(("sans-serif", 14))
            .draw()?;
        for (c, (name, points)) in curves.iter().zip(lines) {
            // Colour by inheritance, so that the seeds of one kind read as a family.
            let colour = LINE_COLOURS[c.inheritance as usize % LINE_COLOURS.len()];
            let width = if c.seed % 2 == 1 { 3 } else { 1 };
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(width)))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(width))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE)
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    area.present()?;
    Ok(())
}
