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

/// The colours of lines, one per target or learner (matplotlib's first six).
pub(crate) const LINE_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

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

mod frame;
mod lines;

pub use frame::{FramedPath, in_robot_frame, robot_frame_figure};
pub use lines::{
    CurveLine, DeltaLine, XAxis, best_so_far_figure, delta_by_target, delta_grid, front_figure,
};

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
