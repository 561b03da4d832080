//! The run's figures, as PNG and SVG: fitness and the population's mean δ against
//! generation (the paper's Fig. 4), and the best three trajectories seen from above with the
//! target direction (Fig. 5, in the world frame). For a suite's report: Fig. 4 of every robot
//! in one grid, and a robot's best path per target in the robot's own frame (Fig. 5 as the
//! paper draws it).

use plotters::coord::Shift;
use plotters::prelude::*;
use runs::run::{Champion, GenerationSummary, RunConfig, planar};
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

pub(super) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| ())
            .expect("the embedded font is valid");
    });
}

pub(super) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Draws one figure twice, as `DIR/NAME.png` and `DIR/NAME.svg`: `draw(area, args...)`.
/// plotters' backends are distinct types, so the drawing function is instantiated for each
/// (a closure cannot be generic); this writes the pair once for every figure.
macro_rules! png_and_svg {
    ($dir:expr, $name:expr, $size:expr, $draw:ident($($arg:expr),* $(,)?)) => {{
        register_font();
        let err = |what: &Path, e: Box<dyn std::error::Error>| anyhow::anyhow!("drawing {}: {e}", what.display());
        let png = $dir.join(format!("{}.png", $name));
        let svg = $dir.join(format!("{}.svg", $name));
        $draw(&BitMapBackend::new(&png, $size).into_drawing_area(), $($arg),*).map_err(|e| err(&png, e))?;
        $draw(&SVGBackend::new(&svg, $size).into_drawing_area(), $($arg),*).map_err(|e| err(&svg, e))?;
    }};
}
pub(super) use png_and_svg;

/// Writes `fitness`, `delta` and `trajectories`, each as `.png` and `.svg`, into `dir`.
pub fn draw_all(
    dir: &Path,
    summaries: &[GenerationSummary],
    champions: &[Champion],
    config: &RunConfig,
) -> anyhow::Result<()> {
    let size = (900, 600);
    let title = format!("{}, target {:+}°, seed {}", config.robot, config.target_deg, config.seed);
    png_and_svg!(dir, "fitness", size, fitness(summaries, &title));
    png_and_svg!(dir, "delta", size, delta(summaries, &title));
    trajectories_figure(dir, "trajectories", champions, config.target_deg, &title)
}

/// Writes `<name>.png` and `<name>.svg` into `dir`: the champions' trajectories from their
/// starts, seen from above, with the target direction (the paper's Fig. 5).
pub fn trajectories_figure(
    dir: &Path,
    name: &str,
    champions: &[Champion],
    target_deg: f64,
    title: &str,
) -> anyhow::Result<()> {
    let square = (800, 800);
    png_and_svg!(dir, name, square, trajectories(champions, target_deg, title));
    Ok(())
}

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

pub(super) const LINE_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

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

/// A robot's best trajectory per target, in the robot's frame (the paper's Fig. 5): every
/// path from the robot's start, turned so that the robot's initial heading points up, and
/// each target's arrow at its angle from that heading (+ to the left).
pub struct FramedPath {
    pub target_deg: f64,
    pub champion: Champion,
}

/// Writes `<name>.png` and `<name>.svg`: per panel (a learner), its paths in the robot's
/// frame with the target arrows fanned out from one start, the panels side by side on one
/// scale.
pub fn robot_frame_figure(
    dir: &Path,
    name: &str,
    panels: &[(String, Vec<FramedPath>)],
) -> anyhow::Result<()> {
    let size = (800 * panels.len().max(1) as u32, 800);
    png_and_svg!(dir, name, size, robot_frame_panels(panels));
    Ok(())
}

fn robot_frame_panels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panels: &[(String, Vec<FramedPath>)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let framed: Vec<Vec<Vec<(f64, f64)>>> =
        panels.iter().map(|(_, paths)| paths.iter().map(framed_path).collect()).collect();
    let extent =
        framed.iter().flatten().flatten().map(|(x, y)| x.abs().max(y.abs())).fold(0.1, f64::max)
            * 1.15;
    for (((title, paths), framed), cell) in
        panels.iter().zip(&framed).zip(area.split_evenly((1, panels.len().max(1))))
    {
        robot_frame(&cell, paths, framed, extent, title)?;
    }
    area.present()?;
    Ok(())
}

fn framed_path(p: &FramedPath) -> Vec<(f64, f64)> {
    let t = &p.champion.result.trajectory;
    in_robot_frame(&planar(t), t.first().map_or(0.0, |s| s.heading))
}

/// A world path from its start in the robot's frame, as (right, forward) in metres, for a
/// robot whose initial heading is `heading` (radians, world frame).
pub fn in_robot_frame(path: &[(f64, f64)], heading: f64) -> Vec<(f64, f64)> {
    let (x0, y0) = path.first().copied().unwrap_or((0.0, 0.0));
    let (c, s) = (libm::cos(heading), libm::sin(heading));
    path.iter()
        .map(|&(x, y)| {
            let (dx, dy) = (x - x0, y - y0);
            let (forward, left) = (dx * c + dy * s, -dx * s + dy * c);
            (-left, forward)
        })
        .collect()
}

fn robot_frame<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    paths: &[FramedPath],
    framed: &[Vec<(f64, f64)>],
    extent: f64,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{title} (robot frame: heading up, + to the left)"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-extent..extent, -extent..extent)?;
    chart
        .configure_mesh()
        .x_desc("to the robot's right (m)")
        .y_desc("forward (m)")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, (p, path)) in paths.iter().zip(framed).enumerate() {
        let colour = LINE_COLOURS[k % LINE_COLOURS.len()];
        let t = p.target_deg.to_radians();
        let arrow = (-extent * 0.9 * libm::sin(t), extent * 0.9 * libm::cos(t));
        let direction = (arrow.0 / (extent * 0.9), arrow.1 / (extent * 0.9));
        let back = |turn: f64| {
            let (c, s) = (libm::cos(turn), libm::sin(turn));
            let d = (direction.0 * c - direction.1 * s, direction.0 * s + direction.1 * c);
            (arrow.0 - extent * 0.05 * d.0, arrow.1 - extent * 0.05 * d.1)
        };
        chart.draw_series(LineSeries::new([(0.0, 0.0), arrow], colour.mix(0.5).stroke_width(1)))?;
        chart.draw_series(LineSeries::new(
            [back(0.4), arrow, back(-0.4)],
            colour.mix(0.5).stroke_width(1),
        ))?;
        let f = p.champion.result.fitness.expect("champions are valid");
        chart
            .draw_series(LineSeries::new(path.iter().copied(), colour.stroke_width(2)))?
            .label(format!(
                "target {:+}°: fitness {:.3}, δ {:.1}°",
                p.target_deg,
                f.fitness,
                f.delta.to_degrees()
            ))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour));
    }
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 4, BLACK.filled())))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE)
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// One column of the summaries per generation, its non-finite values left out (a generation
/// without movers has no movers' δ).
fn series(
    s: &[GenerationSummary],
    f: fn(&GenerationSummary) -> f64,
) -> impl Iterator<Item = (u32, f64)> + '_ {
    s.iter().filter(move |g| f(g).is_finite()).map(move |g| (g.generation, f(g)))
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

fn fitness<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &[GenerationSummary],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let last = s.last().map_or(1, |g| g.generation.max(1));
    let (lo, hi) = range(s.iter().flat_map(|g| [g.best_fitness, g.mean_fitness]));
    let mut chart = ChartBuilder::on(area)
        .caption(format!("Fitness: {title}"), ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0u32..last, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("generation")
        .y_desc("fitness (Eq. 5)")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart
        .draw_series(LineSeries::new(series(s, |g| g.best_fitness), BLUE.stroke_width(2)))?
        .label("best")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(LineSeries::new(series(s, |g| g.mean_fitness), RED))?
        .label("mean")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED));
    chart
        .configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    area.present()?;
    Ok(())
}

/// The population's mean δ (Fig. 4) beside the movers' own and the share of movers: a mean δ
/// near 90° can be a population that walks anywhere, or one that barely moves.
fn delta<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &[GenerationSummary],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let last = s.last().map_or(1, |g| g.generation.max(1));
    let mut chart = ChartBuilder::on(area)
        .caption(format!("Mean deviation δ of the population: {title}"), ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0u32..last, 0.0..180.0)?
        .set_secondary_coord(0u32..last, 0.0..100.0);
    chart
        .configure_mesh()
        .x_desc("generation")
        .y_desc("mean δ (degrees)")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("movers (% of the population)")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart
        .draw_series(LineSeries::new(series(s, |g| g.mean_delta_deg), BLUE.stroke_width(2)))?
        .label("mean δ, all")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE));
    let movers = RGBColor(230, 120, 0);
    chart
        .draw_series(LineSeries::new(series(s, |g| g.mean_delta_deg_movers), movers))?
        .label("mean δ, movers")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], movers));
    let share = RGBColor(120, 120, 120);
    chart
        .draw_secondary_series(LineSeries::new(series(s, |g| 100.0 * g.mover_share), share))?
        .label("movers (%, right axis)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], share));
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

fn trajectories<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    champions: &[Champion],
    target_deg: f64,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    // Relative to each trajectory's start, so they share an origin.
    let paths: Vec<Vec<(f64, f64)>> = champions
        .iter()
        .map(|c| {
            let p = planar(&c.result.trajectory);
            let (x0, y0) = p.first().copied().unwrap_or((0.0, 0.0));
            p.into_iter().map(|(x, y)| (x - x0, y - y0)).collect()
        })
        .collect();
    let heading = champions
        .first()
        .and_then(|c| c.result.trajectory.first())
        .map_or(-std::f64::consts::FRAC_PI_2, |s| s.heading);
    let extent =
        paths.iter().flatten().map(|(x, y)| x.abs().max(y.abs())).fold(0.1, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("Best trajectories (world frame, from above): {title}"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-extent..extent, -extent..extent)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 14))
        .draw()?;
    let target = heading + target_deg.to_radians();
    let arrow = (extent * 0.9 * libm::cos(target), extent * 0.9 * libm::sin(target));
    chart
        .draw_series(LineSeries::new([(0.0, 0.0), arrow], BLACK.stroke_width(2)))?
        .label(format!("target {target_deg:+}°"))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    // The arrow head.
    let back = |turn: f64| {
        (
            arrow.0 - extent * 0.06 * libm::cos(target + turn),
            arrow.1 - extent * 0.06 * libm::sin(target + turn),
        )
    };
    chart.draw_series(LineSeries::new([back(0.4), arrow, back(-0.4)], BLACK.stroke_width(2)))?;
    let colours = [BLUE, RED, GREEN];
    for (k, (c, p)) in champions.iter().zip(&paths).enumerate() {
        let colour = colours[k % 3];
        let f = c.result.fitness.expect("champions are valid");
        chart
            .draw_series(LineSeries::new(p.iter().copied(), colour.stroke_width(2)))?
            .label(format!(
                "#{} gen {} fitness {:.4} δ {:.1}°",
                k + 1,
                c.generation,
                f.fitness,
                f.delta.to_degrees()
            ))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour));
    }
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 4, BLACK.filled())))?;
    chart
        .configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    area.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_robot_frame_has_the_heading_up_and_the_left_on_the_left() {
        // Facing −y (the robots' start): walking along −y is forward, along +x is to the left.
        let heading = -std::f64::consts::FRAC_PI_2;
        let framed = in_robot_frame(&[(1.0, 2.0), (1.0, 1.0), (2.0, 1.0)], heading);
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert!(close(framed[0], (0.0, 0.0)), "from the start");
        assert!(close(framed[1], (0.0, 1.0)), "1 m forward: {:?}", framed[1]);
        assert!(close(framed[2], (-1.0, 1.0)), "then 1 m to its left, drawn left: {:?}", framed[2]);
    }
}
