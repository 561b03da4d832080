//! A robot's best path per target in the robot's own frame (Fig. 5 as the paper draws it).

use super::{DrawResult, LINE_COLOURS, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use runs::run::{Champion, planar};
use std::path::Path;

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
