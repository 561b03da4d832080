//! `coordinator view RUN/best`: one self-contained HTML file (no network) that animates the
//! best individual's robot from above, with a time slider, the core's path and the target
//! direction. The poses come from the worker's simulation of the stored controller, which is
//! checked to reproduce the stored trajectory bit for bit.

use anyhow::{Context, bail};
use runs::run::StoredBest;
use std::path::{Path, PathBuf};

const TEMPLATE: &str = include_str!("viewer.html");

/// Where the viewer was written and what it shows.
#[derive(Clone, Debug)]
pub struct View {
    pub file: PathBuf,
    pub frames: usize,
    pub parts: usize,
}

/// A viewer page made in memory: its HTML, the `best/` folder it shows, what it holds.
#[derive(Clone, Debug)]
pub struct Page {
    pub html: String,
    pub best: PathBuf,
    pub frames: usize,
    pub parts: usize,
}

/// Writes the viewer of the run whose `best/` folder is `best` (see [`page`]) to `out`, or to
/// `best/viewer.html`.
pub fn write(best: &Path, out: Option<&Path>) -> anyhow::Result<View> {
    let page = page(best)?;
    let file = out.map_or_else(|| page.best.join("viewer.html"), Path::to_path_buf);
    protocol::files::write_atomic(&file, &page.html)
        .with_context(|| format!("writing {}", file.display()))?;
    Ok(View { file, frames: page.frames, parts: page.parts })
}

/// The viewer of the run whose `best/` folder is `best` (a run folder is accepted too; one
/// still learning, without `best/` yet, shows the best so far from its checkpoint), made in
/// memory: the dashboard serves it without writing anything.
pub fn page(best: &Path) -> anyhow::Result<Page> {
    let (best, stored) = if best.join("controller.json").is_file() {
        (best.to_path_buf(), StoredBest::read(best.parent().unwrap_or(Path::new(".")))?)
    } else if best.join("best/controller.json").is_file() {
        (best.join("best"), StoredBest::read(best)?)
    } else if best.join(runs::run::CHECKPOINT).is_file() {
        (best.join("best"), StoredBest::so_far(best)?)
    } else {
        bail!(
            "{} is neither a run's best/ folder nor a run folder (no controller.json, no checkpoint)",
            best.display()
        );
    };
    let config = &stored.config;
    let (result, recording) = sim::evaluate::evaluate_recording(&stored.request)?;
    if !stored.matches(&result.trajectory) {
        bail!(
            "re-simulating best/controller.json does not reproduce best/trajectory.csv: was the run made by another build?"
        );
    }
    let Some(f) = result.fitness else {
        bail!("the stored best controller gives an invalid result")
    };
    let heading = result.trajectory.first().map_or(0.0, |s| s.heading);
    let round = |v: f64| (v * 1e5).round() / 1e5;
    let frames: Vec<serde_json::Value> = recording
        .frames
        .iter()
        .map(|fr| serde_json::json!({ "t": round(fr.t), "poses": fr.poses.iter().map(|p| p.map(round)).collect::<Vec<_>>() }))
        .collect();
    let data = serde_json::json!({
        "title": format!("{}, target {:+}°, seed {}", config.robot, config.target_deg, config.seed),
        "facts": format!(
            "Best individual: fitness {:.4}, δ {:.1}°, distProjection {:.3} m, lengthTra {:.3} m, over {:.0} s.",
            f.fitness, f.delta.to_degrees(), f.dist_projection, f.length_tra, result.sim_seconds
        ),
        "target_rad": heading + config.target_deg.to_radians(),
        "path": result.trajectory.iter().map(|s| [round(s.x), round(s.y)]).collect::<Vec<_>>(),
        "path_t": result.trajectory.iter().map(|s| round(s.t)).collect::<Vec<_>>(),
        "parts": recording.parts,
        "frames": frames,
    });
    // `</` cannot end the script early: JSON has no other way to contain it.
    let json = data.to_string().replace("</", "<\\/");
    let html = TEMPLATE.replace("/*DATA*/null", &json);
    Ok(Page { html, best, frames: recording.frames.len(), parts: recording.parts.len() })
}
