//! `coordinator relearn`: bodies learned again from scratch, several fresh seeds each, with
//! one infancy, so that neither a lucky infancy nor an inherited gait decides how well a body
//! learns (issue 34). The bodies come in groups (an evolution's top bodies, robot files, the
//! nine hand-made robots, random bodies); the table ([`crate::report::relearn`]) sets the
//! groups side by side with a body as the unit.
//!
//! The folder: `relearn.toml` (what is learned; a resume must match it), `bodies/<body>.json`
//! (each body as a robot file), `runs/<body>_s<seed>/` (an ordinary run folder each), and
//! `relearn.md`, `relearn.csv`, `relearn.png` from the report.

use crate::config::{EvaluationConfig, ExperimentConfig};
use crate::run::RunConfig;
use crate::run::pool::{PlannedRun, key_safe};
use anyhow::{Context, bail};
use learn::body::{BodyOperators, LayoutKey};
use protocol::{Body, SimProfile};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub const CONFIG: &str = "relearn.toml";

/// One body to learn again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelearnBody {
    /// The group it is compared in.
    pub group: String,
    /// Its name: the run folders' prefix and `bodies/<name>.json`.
    pub name: String,
    /// Where it came from (an evolution folder, relative to the relearning's, and body id; a
    /// robot file; a seed). Folders written before issue 43 hold an absolute path, which a
    /// resume still takes.
    pub source: String,
    /// Its fitness in the evolution it came from, if any.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub evolved_fitness: Option<f64>,
}

/// Everything a relearning uses: written as `relearn.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelearnConfig {
    pub target: f64,
    /// Each body learns once per seed.
    pub seeds: Vec<u64>,
    pub infancy_evaluations: usize,
    /// The learner's config of every run (sized to `infancy_evaluations`).
    pub experiment: ExperimentConfig,
    pub profile: SimProfile,
    #[serde(default)]
    pub evaluation: EvaluationConfig,
    pub bodies: Vec<RelearnBody>,
}

/// Where a group of bodies comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// The `top` fittest distinct bodies (one layout counted once) of an evolution's final
    /// population.
    Evolution { group: String, dir: PathBuf, top: usize },
    /// A robot file or a built-in robot's name.
    Robot { group: String, robot: String },
    /// `count` random bodies (distinct layouts) from `operators`, drawn from `seed`.
    Random { group: String, count: usize, seed: u64, operators: BodyOperators },
}

/// The bodies of `sources`, in order, with their trees: an evolution's must have been
/// learned with `profile` (its geometry decides the body), and no two names may repeat. An
/// evolution's source is recorded relative to `out`, the relearning's folder.
pub fn gather(
    sources: &[Source],
    profile: &SimProfile,
    folder: &Path,
) -> anyhow::Result<Vec<(RelearnBody, Body)>> {
    let mut out: Vec<(RelearnBody, Body)> = Vec::new();
    for source in sources {
        match source {
            Source::Evolution { group, dir, top } => {
                out.extend(evolved(group, dir, *top, profile, folder)?);
            }
            Source::Robot { group, robot } => {
                let mut body =
                    protocol::robot_file::load(robot).with_context(|| format!("robot {robot}"))?;
                body.name = key_safe(&body.name);
                out.push((
                    RelearnBody {
                        group: group.clone(),
                        name: body.name.clone(),
                        source: robot.clone(),
                        evolved_fitness: None,
                    },
                    body,
                ));
            }
            Source::Random { group, count, seed, operators } => {
                out.extend(random(group, *count, *seed, operators, profile)?);
            }
        }
    }
    let mut names = std::collections::HashSet::new();
    if let Some((b, _)) = out.iter().find(|(b, _)| !names.insert(b.name.clone())) {
        bail!(
            "the body name {} comes twice ({}): give the robots distinct names",
            b.name,
            b.source
        );
    }
    Ok(out)
}

/// The `top` distinct bodies of the final population of the evolution in `dir`.
fn evolved(
    group: &str,
    dir: &Path,
    top: usize,
    profile: &SimProfile,
    folder: &Path,
) -> anyhow::Result<Vec<(RelearnBody, Body)>> {
    let mut out = Vec::new();
    let (config, state) = crate::evolve::read(dir)?;
    let state = state
        .with_context(|| format!("{}: the evolution has no finished generation", dir.display()))?;
    // The duration may differ (a cheap rung's fidelity, issue 43): it changes how
    // long a body walks, not the body.
    let mut evolved = config.profile.clone();
    evolved.timing.duration_seconds = profile.timing.duration_seconds;
    if let Some(difference) = crate::run::config_difference(&evolved, profile)? {
        bail!(
            "{}: its sim profile differs from this relearning's ({difference}): bodies are compared under one profile",
            dir.display()
        );
    }
    let stem = dir.file_name().map_or("evolution".into(), |n| n.to_string_lossy().into_owned());
    let from = relative(dir, folder);
    let mut seen = std::collections::HashSet::new();
    for &id in &state.population {
        if seen.len() >= top {
            break;
        }
        let record = state.body(id);
        let layout = record
            .tree
            .check(&config.evolution.operators.limits, &config.profile.geometry)
            .map_err(|e| anyhow::anyhow!("{}: body {id}: {e}", dir.display()))?;
        if !seen.insert(LayoutKey::of(&record.tree, &layout)) {
            continue;
        }
        let name = key_safe(&format!("{stem}_b{id:05}"));
        let body = record.tree.to_body(&name);
        let evolved_fitness = Some(record.score()).filter(|f| f.is_finite());
        out.push((
            RelearnBody {
                group: group.to_string(),
                name,
                source: format!("{}:b{id:05}", from.display()),
                evolved_fitness,
            },
            body,
        ));
    }
    Ok(out)
}

/// `count` random bodies of distinct layouts from `operators`, drawn from `seed`.
fn random(
    group: &str,
    count: usize,
    seed: u64,
    operators: &BodyOperators,
    profile: &SimProfile,
) -> anyhow::Result<Vec<(RelearnBody, Body)>> {
    let mut out = Vec::new();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
    let mut seen = std::collections::HashSet::new();
    let (mut made, mut tries) = (0, 0);
    while made < count {
        tries += 1;
        if tries > 1000 * count {
            bail!(
                "{tries} random bodies gave only {made} distinct layouts, not {count}: the body limits leave too few"
            );
        }
        let tree = operators.random(&profile.geometry, &mut rng)?;
        let layout = tree
            .check(&operators.limits, &profile.geometry)
            .map_err(|e| anyhow::anyhow!("a random body: {e}"))?;
        if !seen.insert(LayoutKey::of(&tree, &layout)) {
            continue;
        }
        let name = format!("random{seed}_{made:02}");
        out.push((
            RelearnBody {
                group: group.to_string(),
                name: name.clone(),
                source: format!("random body {made} of seed {seed}"),
                evolved_fitness: None,
            },
            tree.to_body(&name),
        ));
        made += 1;
    }
    Ok(out)
}

/// `dir` as a path from `base` (both made absolute against the working directory; `dir`
/// itself if they share no root).
fn relative(dir: &Path, base: &Path) -> PathBuf {
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (dir, base) = (absolute(dir), absolute(base));
    pathdiff::diff_paths(&dir, &base).unwrap_or(dir)
}

/// The run name of `body` learned with `seed`.
pub fn run_name(body: &str, seed: u64) -> String {
    key_safe(&format!("{body}_s{seed}"))
}

/// The folder of `body`'s run with `seed`.
pub fn run_folder(out: &Path, body: &str, seed: u64) -> PathBuf {
    out.join("runs").join(run_name(body, seed))
}

/// Writes `relearn.toml` and the bodies (on a resume, refuses a config or a body that
/// differs from the stored one; without it, a folder that holds a relearning), and plans a
/// run per body and seed, each resumed where its folder has one.
pub fn prepare(
    config: &RelearnConfig,
    bodies: &[Body],
    out: &Path,
    resume: bool,
) -> anyhow::Result<Vec<PlannedRun>> {
    let path = out.join(CONFIG);
    if path.is_file() {
        if !resume {
            bail!(
                "{} already holds a relearning; add --resume to continue it, or choose another --out",
                out.display()
            );
        }
        let stored = read_config(out)?;
        // A source is where a body came from, not what is learned (bodies/ holds that, and is
        // compared below): one recorded as an absolute path before issue 43, or from another
        // clone's place, still resumes, and the stored text stays.
        let mut same_sources = config.clone();
        if stored.bodies.len() == config.bodies.len() {
            for (b, s) in same_sources.bodies.iter_mut().zip(&stored.bodies) {
                b.source.clone_from(&s.source);
            }
        }
        if let Some(difference) = crate::run::config_difference(&stored, &same_sources)? {
            bail!(
                "cannot resume {}: the relearning differs from the stored one: {difference}",
                out.display()
            );
        }
    }
    std::fs::create_dir_all(out.join("bodies"))
        .with_context(|| format!("creating {}", out.join("bodies").display()))?;
    for body in bodies {
        let file = out.join("bodies").join(format!("{}.json", body.name));
        let json = protocol::robot_file::to_json(body);
        if resume
            && file.is_file()
            && std::fs::read_to_string(&file)
                .with_context(|| format!("reading {}", file.display()))?
                != json
        {
            bail!(
                "cannot resume {}: {} differs from the body this relearning would learn",
                out.display(),
                file.display()
            );
        }
        crate::run::folder::write(&file, &json)?;
    }
    if !(resume && path.is_file()) {
        crate::run::folder::write(&path, &toml::to_string(config)?)?;
    }
    let mut runs = Vec::with_capacity(bodies.len() * config.seeds.len());
    for body in bodies {
        for &seed in &config.seeds {
            let run = RunConfig {
                robot: body.name.clone(),
                target_deg: config.target,
                seed,
                experiment: config.experiment.clone(),
                profile: config.profile.clone(),
                evaluation: config.evaluation.clone(),
                inherited: Default::default(),
            };
            runs.push(PlannedRun {
                name: run_name(&body.name, seed),
                config: run,
                body: body.clone(),
                out: run_folder(out, &body.name, seed),
                resume: true,
            });
        }
    }
    Ok(runs)
}

/// A relearning folder's `relearn.toml`.
pub fn read_config(out: &Path) -> anyhow::Result<RelearnConfig> {
    let path = out.join(CONFIG);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| {
        format!("{} is not a relearn config this coordinator reads", path.display())
    })
}

/// Whether `dir` holds a relearning.
pub fn is_relearning(dir: &Path) -> bool {
    dir.join(CONFIG).is_file()
}

/// Seeds as `101-105`, `1,2,7` or both (`1-3,9`).
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let mut seeds = Vec::new();
    for part in text.split(',') {
        let number =
            |s: &str| s.trim().parse::<u64>().map_err(|e| format!("seed `{s}` in `{text}`: {e}"));
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (number(a)?, number(b)?);
                if a > b {
                    return Err(format!("seed range `{part}` runs backwards"));
                }
                seeds.extend(a..=b);
            }
            None => seeds.push(number(part)?),
        }
    }
    let mut seen = std::collections::HashSet::new();
    if let Some(s) = seeds.iter().find(|s| !seen.insert(**s)) {
        return Err(format!("seed {s} comes twice in `{text}`"));
    }
    Ok(seeds)
}

#[cfg(test)]
mod tests {
    use super::*;
    use learn::body::Node;

    #[test]
    fn seeds_are_ranges_and_lists() {
        assert_eq!(parse_seeds("101-105").unwrap(), vec![101, 102, 103, 104, 105]);
        assert_eq!(parse_seeds("1-2,9").unwrap(), vec![1, 2, 9]);
        assert!(parse_seeds("3-1").unwrap_err().contains("backwards"));
        assert!(parse_seeds("1,x").unwrap_err().contains("seed `x`"));
        assert!(parse_seeds("1-3,2").unwrap_err().contains("seed 2 comes twice"));
    }

    #[test]
    fn the_handmade_robots_and_random_bodies_gather_with_distinct_names() {
        let profile = SimProfile::default();
        let mut sources: Vec<Source> = protocol::robot_file::builtin_names()
            .iter()
            .map(|n| Source::Robot { group: "handmade".into(), robot: n.to_string() })
            .collect();
        sources.push(Source::Random {
            group: "random".into(),
            count: 20,
            seed: 1,
            operators: BodyOperators::default(),
        });
        let bodies = gather(&sources, &profile, Path::new(".")).unwrap();
        assert_eq!(bodies.len(), 29);
        let random: Vec<&Body> =
            bodies.iter().filter(|(b, _)| b.group == "random").map(|(_, b)| b).collect();
        assert!(
            random
                .iter()
                .all(|b| Node::of_body(b).check(&Default::default(), &profile.geometry).is_ok())
        );
        assert_eq!(
            gather(&sources, &profile, Path::new(".")).unwrap(),
            bodies,
            "the same from the same seed"
        );
        sources.push(Source::Robot { group: "again".into(), robot: "spider9".into() });
        assert!(
            gather(&sources, &profile, Path::new("."))
                .unwrap_err()
                .to_string()
                .contains("spider9 comes twice")
        );
    }
}
