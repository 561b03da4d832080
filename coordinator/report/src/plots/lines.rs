//! Figures of lines over generations or evaluations: a robot's mean δ per target (Fig. 4),
//! Fig. 4 of every robot in one grid, learners' best so far, and a run's front.

use super::{DrawResult, LINE_COLOURS, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One line of a [`delta_by_target`] figure: a label (a target, a variant) with its mean δ
/// and its share of movers per generation (or per evaluation count: see [`XAxis`]).
pub struct DeltaLine {
    pub label: String,
    pub points: Vec<(u32, f64)>,
    /// The share of movers (0-1) per generation; empty for runs that predate the column.
    pub movers: Vec<(u32, f64)>,
    /// Its colour's index (lines of one target share it across learners); None: its place.
    pub colour: Option<usize>,
    /// Drawn thin: a learner other than the reference beside it.
    pub thin: bool,
}

impl DeltaLine {
    fn colour(&self, place: usize) -> RGBColor {
        LINE_COLOURS[self.colour.unwrap_or(place) % LINE_COLOURS.len()]
    }

    fn width(&self) -> u32 {
        if self.thin { 1 } else { 2 }
    }
}

/// What a [`DeltaLine`]'s x is: the generation, or the evaluations so far, for lines of
/// learners whose batches differ in size (BO asks 5 at a time, the others 20).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum XAxis {
    Generation,
    Evaluations,
}

impl XAxis {
    fn description(self) -> &'static str {
        match self {
            XAxis::Generation => "generation",
            XAxis::Evaluations => "evaluations",
        }
    }
}

/// Writes `<name>.png` and `<name>.svg`: the population's mean δ against generation (or
/// evaluations), one line per label (the paper's Fig. 4), and below it the share of movers.
pub fn delta_by_target(
    dir: &Path,
    name: &str,
    lines: &[DeltaLine],
    x: XAxis,
    title: &str,
) -> anyhow::Result<()> {
    let size = (900, 800);
    png_and_svg!(dir, name, size, delta_lines(lines, x, title));
    Ok(())
}

fn delta_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[DeltaLine],
    x: XAxis,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (top, bottom) = area.split_vertically(540);
    let last = lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)).max().unwrap_or(1).max(1);
    let mut chart = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0u32..last, 0.0..180.0)?;
    chart
        .configure_mesh()
        .y_desc("mean δ of the population (degrees)")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, line) in lines.iter().enumerate() {
        let (colour, width) = (line.colour(k), line.width());
        chart
            .draw_series(LineSeries::new(
                line.points.iter().copied().filter(|p| p.1.is_finite()),
                colour.stroke_width(width),
            ))?
            .label(line.label.clone())
            .legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(width))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    let mut share = ChartBuilder::on(&bottom)
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0u32..last, 0.0..100.0)?;
    share
        .configure_mesh()
        .x_desc(x.description())
        .y_desc("movers (%)")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, line) in lines.iter().enumerate() {
        let colour = line.colour(k);
        share.draw_series(LineSeries::new(
            line.movers.iter().filter(|p| p.1.is_finite()).map(|&(g, m)| (g, 100.0 * m)),
            colour,
        ))?;
    }
    area.present()?;
    Ok(())
}

/// One learner's line on a best-so-far figure: (evaluations, fitness), the mean over its
/// repeats and their lowest and highest.
#[derive(Clone, Debug)]
pub struct CurveLine {
    pub label: String,
    pub mean: Vec<(f64, f64)>,
    pub low: Vec<(f64, f64)>,
    pub high: Vec<(f64, f64)>,
}

/// Writes `<name>.png` and `<name>.svg`: best-so-far fitness against evaluations, one line per
/// learner (the mean over repeats, thin lines their range).
pub fn best_so_far_figure(
    dir: &Path,
    name: &str,
    lines: &[CurveLine],
    title: &str,
) -> anyhow::Result<()> {
    let size = (900, 560);
    png_and_svg!(dir, name, size, curve_lines(lines, title));
    Ok(())
}

fn curve_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[CurveLine],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let all = || lines.iter().flat_map(|l| l.low.iter().chain(&l.high).chain(&l.mean));
    let last = all().map(|p| p.0).fold(1.0, f64::max);
    let (lo, hi) = all()
        .map(|p| p.1)
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.1f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..last, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("evaluations")
        .y_desc("best fitness so far")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, line) in lines.iter().enumerate() {
        let colour = LINE_COLOURS[k % LINE_COLOURS.len()];
        for range in [&line.low, &line.high] {
            chart.draw_series(LineSeries::new(
                range.iter().copied(),
                colour.mix(0.4).stroke_width(1),
            ))?;
        }
        chart
            .draw_series(LineSeries::new(line.mean.iter().copied(), colour.stroke_width(3)))?
            .label(line.label.clone())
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

/// Writes `<name>.png` and `<name>.svg`: a run's evaluations in the plane of the two
/// objectives (distProjection, to be maximised; δ, to be minimised), and their Pareto front.
pub fn front_figure(
    dir: &Path,
    name: &str,
    points: &[(f64, f64)],
    front: &[(f64, f64)],
    title: &str,
) -> anyhow::Result<()> {
    let size = (760, 560);
    png_and_svg!(dir, name, size, front_plane(points, front, title));
    Ok(())
}

fn front_plane<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    points: &[(f64, f64)],
    front: &[(f64, f64)],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let finite = || points.iter().chain(front).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (lo, hi) = finite().map(|p| p.0).fold((0.0f64, 0.1f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d((lo - pad)..(hi + pad), 0.0..180.0)?;
    chart
        .configure_mesh()
        .x_desc("distProjection (m), more is better")
        .y_desc("δ (degrees), less is better")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|&(d, a)| Circle::new((d, a), 2, RGBColor(150, 150, 150).mix(0.5).filled())),
        )?
        .label(format!("evaluations ({})", points.len()))
        .legend(|(x, y)| Circle::new((x + 10, y), 3, RGBColor(150, 150, 150).filled()));
    let colour = LINE_COLOURS[0];
    chart
        .draw_series(LineSeries::new(front.iter().copied(), colour.stroke_width(2)))?
        .label(format!("Pareto front ({} points)", front.len()))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    chart.draw_series(front.iter().map(|&(d, a)| Circle::new((d, a), 4, colour.filled())))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE)
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    area.present()?;
    Ok(())
}

/// Writes `<name>.png` and `<name>.svg`: one small Fig. 4 per robot (its mean δ per target
/// against generation or evaluations), three to a row, as the paper's Fig. 4 shows its nine
/// robots.
pub fn delta_grid(
    dir: &Path,
    name: &str,
    panels: &[(String, Vec<DeltaLine>)],
    x: XAxis,
    title: &str,
) -> anyhow::Result<()> {
    let rows = panels.len().div_ceil(3).max(1);
    let size = (1200, 60 + 330 * rows as u32);
    png_and_svg!(dir, name, size, delta_panels(panels, rows, x, title));
    Ok(())
}

fn delta_panels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panels: &[(String, Vec<DeltaLine>)],
    rows: usize,
    x: XAxis,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let area = area.titled(title, ("sans-serif", 24))?;
    for ((robot, lines), cell) in panels.iter().zip(area.split_evenly((rows, 3))) {
        let last =
            lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)).max().unwrap_or(1).max(1);
        let mut chart = ChartBuilder::on(&cell)
            .caption(robot, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(45)
            .build_cartesian_2d(0u32..last, 0.0..180.0)?;
        chart
            .configure_mesh()
            .x_desc(x.description())
            .y_desc("mean δ (°)")
            .label_style(("sans-serif", 12))
            .draw()?;
        for (k, line) in lines.iter().enumerate() {
            let (colour, width) = (line.colour(k), line.width());
            chart
                .draw_series(LineSeries::new(
                    line.points.iter().copied().filter(|p| p.1.is_finite()),
                    colour.stroke_width(width),
                ))?
                .label(line.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(width))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE)
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()?;
    }
    area.present()?;
    Ok(())
}
