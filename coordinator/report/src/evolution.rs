//! `coordinator report` on an evolution folder: the learned fitness over generations (best
//! and mean of the population), the body descriptors over generations, the diversity (distinct
//! layouts, infancies and their spread per survivor) over generations, the best bodies seen
//! from above, and the lineage of the best, from `bodies.csv` and the checkpoint. A folder of
//! evolutions is `evolutions.rs`'.

use super::plots::{DrawResult, LINE_COLOURS, png_and_svg, register_font};
use super::table::Table;
use anyhow::Context;
use learn::body::BodyEvolution;
use plotters::coord::Shift;
use plotters::prelude::*;
use protocol::{Geometry, Layout, ModuleKind};
use runs::rows::{BodyRow, EvolutionRow};
use std::path::Path;

/// A labelled line of a chart: its name and its (x, y) points.
pub(crate) type Series = (String, Vec<(f64, f64)>);

/// A body drawn from above: its label and its modules' grid cells.
type Drawn = (String, Vec<([i32; 2], ModuleKind)>);

/// Per generation, the mean of `value` over the bodies that survived it (where it has one).
pub(crate) fn per_generation(
    bodies: &[BodyRow],
    value: impl Fn(&BodyRow) -> Option<f64>,
) -> Vec<(f64, f64)> {
    let mut sums: std::collections::BTreeMap<u32, (f64, usize)> = Default::default();
    for body in bodies.iter().filter(|b| b.survived) {
        if let Some(v) = value(body) {
            let e = sums.entry(body.generation).or_default();
            *e = (e.0 + v, e.1 + 1);
        }
    }
    sums.into_iter().map(|(g, (s, n))| (g as f64, s / n as f64)).collect()
}

/// Writes `DIR/report/`: `fitness`, `descriptors`, `diversity`, `bodies` and `lineage`, each
/// PNG and SVG.
/// Returns the report folder.
pub fn write(dir: &Path) -> anyhow::Result<std::path::PathBuf> {
    let (config, state) = runs::evolve::read(dir)?;
    let state = state.with_context(|| {
        format!("{}: no generation has ended yet, so there is nothing to report", dir.display())
    })?;
    let out = dir.join("report");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let generations: Vec<EvolutionRow> = Table::read(&dir.join("generations.csv"))?.rows()?;
    let bodies: Vec<BodyRow> = Table::read(&dir.join("bodies.csv"))?.rows()?;
    let mut best_line = Vec::new();
    let mut mean_line = Vec::new();
    for row in &generations {
        if let (Some(b), Some(m)) = (row.best_fitness, row.mean_fitness) {
            best_line.push((row.generation as f64, b));
            mean_line.push((row.generation as f64, m));
        }
    }
    let title = format!(
        "{} bodies +{}, {} evaluations a body, seed {}",
        config.evolution.bodies,
        config.evolution.offspring,
        config.infancy_evaluations,
        config.seed
    );
    let lines = vec![
        ("best of the population".to_string(), best_line),
        ("mean of the population".to_string(), mean_line),
    ];
    png_and_svg!(
        out,
        "fitness",
        (900, 560),
        lines_chart(&lines, "body generation", "learned fitness", &title)
    );
    type Column = fn(&BodyRow) -> Option<f64>;
    let series = |columns: &[(&str, Column)]| -> Vec<Series> {
        columns.iter().map(|(label, c)| (label.to_string(), per_generation(&bodies, c))).collect()
    };
    let counts = series(&[
        ("modules", |b| Some(b.modules as f64)),
        ("hinges", |b| Some(b.hinges as f64)),
        ("limbs", |b| Some(b.limbs as f64)),
    ]);
    let shares = series(&[
        ("symmetry", |b| Some(b.symmetry)),
        ("coverage", |b| Some(b.coverage)),
        ("proportion", |b| Some(b.proportion)),
    ]);
    png_and_svg!(out, "descriptors", (1200, 480), two_charts(&counts, &shares, &title));
    let diversity = diversity(&bodies, &state, &config)?;
    png_and_svg!(out, "diversity", (1200, 480), diversity_charts(&diversity, &title));
    let best: Vec<u32> = state.population.iter().take(6).copied().collect();
    let drawn: Vec<Drawn> = best
        .iter()
        .map(|&id| Ok((label(&state, id), cells(&state, id, &config.profile.geometry)?)))
        .collect::<anyhow::Result<_>>()?;
    png_and_svg!(
        out,
        "bodies",
        (1200, 800),
        bodies_from_above(
            &drawn,
            "The best bodies, from above (core dark, bricks blue, hinges orange)"
        )
    );
    if let Some(&id) = state.population.first() {
        let chain = lineage(&state, id);
        png_and_svg!(
            out,
            "lineage",
            (900, 560),
            lineage_chart(&chain, &format!("The lineage of b{id:05}, by first parent"))
        );
    }
    Ok(out)
}

/// Per generation, from the survivors' rows of bodies.csv: (the distinct layouts, the mean
/// infancies a survivor learned) and the mean spread (greatest less least) of the infancies
/// selection reads, where bodies.csv has it (evolutions since issue 34).
fn diversity(
    bodies: &[BodyRow],
    state: &BodyEvolution,
    config: &runs::evolve::EvolveConfig,
) -> anyhow::Result<(Vec<Series>, Vec<Series>)> {
    let mut survivors: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    for body in bodies.iter().filter(|b| b.survived) {
        survivors.entry(body.generation).or_default().push(body.id);
    }
    let mut counts = vec![("distinct layouts of the survivors".to_string(), Vec::new())];
    for (generation, ids) in &survivors {
        if ids.iter().any(|&i| i as usize >= state.bodies.len()) {
            anyhow::bail!(
                "bodies.csv names a body the checkpoint does not hold in generation {generation}"
            );
        }
        counts[0].1.push((
            *generation as f64,
            state.distinct_among(ids, &config.evolution, &config.profile.geometry) as f64,
        ));
    }
    let mut spreads = Vec::new();
    if bodies.iter().any(|b| b.infancies.is_some()) {
        counts.push((
            "infancies a survivor learned (mean)".to_string(),
            per_generation(bodies, |b| b.infancies.map(|n| n as f64)),
        ));
        spreads.push((
            "spread of a survivor's infancies (mean)".to_string(),
            per_generation(bodies, |b| b.infancy_spread),
        ));
    }
    Ok((counts, spreads))
}

fn diversity_charts<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (counts, spreads): &(Vec<Series>, Vec<Series>),
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (left, right) = area.split_horizontally(area.dim_in_pixel().0 / 2);
    lines_chart(&left, counts, "body generation", "count", title)?;
    if spreads.is_empty() {
        right.fill(&WHITE)?;
        right.draw(&Text::new(
            "one infancy a body: no spread (an evolution before issue 34)",
            (40, 200),
            ("sans-serif", 16),
        ))?;
    } else {
        lines_chart(
            &right,
            spreads,
            "body generation",
            "learned fitness, greatest less least",
            "",
        )?;
    }
    area.present()?;
    Ok(())
}

fn label(e: &BodyEvolution, id: u32) -> String {
    format!("b{id:05}: {:.3}", e.body(id).score())
}

/// A body's modules by grid cell.
pub fn cells(
    e: &BodyEvolution,
    id: u32,
    geometry: &Geometry,
) -> anyhow::Result<Vec<([i32; 2], ModuleKind)>> {
    let body = e.body(id).tree.to_body("drawn");
    let layout = Layout::new(&body, geometry, Default::default())
        .with_context(|| format!("laying out body {id}"))?;
    Ok(layout.modules.iter().zip(&body.modules).map(|(l, m)| (l.grid, m.kind)).collect())
}

/// The first-parent chain of body `id`, oldest first: (generation born, fitness, id, how made).
pub fn lineage(e: &BodyEvolution, id: u32) -> Vec<(f64, f64, u32, &'static str)> {
    let mut chain = Vec::new();
    let mut at = Some(id);
    while let Some(id) = at {
        let b = e.body(id);
        chain.push((b.generation as f64, b.score(), id, b.variation.name()));
        at = b.parents[0];
    }
    chain.reverse();
    chain
}

pub(crate) fn bounds(lines: &[(String, Vec<(f64, f64)>)]) -> (f64, f64, f64, f64) {
    let points = || lines.iter().flat_map(|(_, l)| l.iter()).filter(|p| p.1.is_finite());
    let x1 = points().map(|p| p.0).fold(1.0, f64::max);
    let (lo, hi) = points()
        .map(|p| p.1)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let pad = 0.05 * (hi - lo).max(1e-6);
    (0.0, x1, lo - pad, hi + pad)
}

pub(crate) fn lines_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[(String, Vec<(f64, f64)>)],
    x: &str,
    y: &str,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (x0, x1, y0, y1) = bounds(lines);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().x_desc(x).y_desc(y).label_style(("sans-serif", 14)).draw()?;
    for (k, (name, points)) in lines.iter().enumerate() {
        let colour = LINE_COLOURS[k % LINE_COLOURS.len()];
        chart
            .draw_series(LineSeries::new(points.iter().copied(), colour.stroke_width(3)))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE)
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    area.present()?;
    Ok(())
}

fn two_charts<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    counts: &[(String, Vec<(f64, f64)>)],
    shares: &[(String, Vec<(f64, f64)>)],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (left, right) = area.split_horizontally(area.dim_in_pixel().0 / 2);
    lines_chart(&left, counts, "body generation", "mean over the population", title)?;
    lines_chart(&right, shares, "body generation", "mean over the population", "")?;
    area.present()?;
    Ok(())
}

fn bodies_from_above<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bodies: &[Drawn],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let area = area.titled(title, ("sans-serif", 20))?;
    let panels = area.split_evenly((2, 3));
    for (panel, (name, cells)) in panels.iter().zip(bodies) {
        let span = cells.iter().map(|(c, _)| c[0].abs().max(c[1].abs())).max().unwrap_or(1).max(1)
            as f64
            + 0.6;
        let mut chart = ChartBuilder::on(panel)
            .caption(name, ("sans-serif", 16))
            .margin(10)
            .build_cartesian_2d(-span..span, -span..span)?;
        chart.draw_series(cells.iter().map(|([x, y], kind)| {
            let colour = match kind {
                ModuleKind::Core => RGBColor(60, 60, 60),
                ModuleKind::FixedBrick => RGBColor(90, 140, 220),
                ModuleKind::ActiveHinge => RGBColor(240, 150, 40),
            };
            let (x, y) = (*x as f64, *y as f64);
            Rectangle::new([(x - 0.45, y - 0.45), (x + 0.45, y + 0.45)], colour.filled())
        }))?;
    }
    Ok(())
}

fn lineage_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chain: &[(f64, f64, u32, &'static str)],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let line = vec![(String::new(), chain.iter().map(|c| (c.0, c.1)).collect::<Vec<_>>())];
    let (x0, x1, y0, y1) = bounds(&line);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1 + 0.5, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("generation born")
        .y_desc("learned fitness")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart
        .draw_series(LineSeries::new(line[0].1.iter().copied(), LINE_COLOURS[0].stroke_width(2)))?;
    chart.draw_series(chain.iter().map(|&(x, y, id, how)| {
        EmptyElement::at((x, y))
            + Circle::new((0, 0), 4, LINE_COLOURS[0].filled())
            + Text::new(format!("b{id} {how}"), (6, -14), ("sans-serif", 12))
    }))?;
    area.present()?;
    Ok(())
}
