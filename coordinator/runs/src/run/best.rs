//! A run's best individuals: the champions kept while it learns, `best/` written from them,
//! and read back for `replay` and the viewer.

use super::folder::write;
use crate::run::{Batch, RunConfig};
use anyhow::{Context, bail};
use learn::Genotype;
use protocol::{CpgParams, EvaluationRequest, EvaluationResult, Sample};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// An individual worth keeping: one of the best seen so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Champion {
    pub generation: u32,
    pub individual: usize,
    pub genotype: Genotype,
    pub controller: CpgParams,
    pub result: EvaluationResult,
}

impl Champion {
    pub fn fitness(&self) -> f64 {
        self.result.score()
    }
}

/// Keeps the three fittest distinct genotypes seen so far (earlier ones win ties). Elites
/// come back every generation with the same result, so a genotype already kept is skipped.
pub(super) fn keep_champions(champions: &mut Vec<Champion>, g: &Batch) {
    for (i, candidate) in g.candidates.iter().enumerate() {
        if g.results[i].fitness.is_none()
            || champions.iter().any(|c| c.genotype == candidate.genotype)
        {
            continue;
        }
        champions.push(Champion {
            generation: g.number,
            individual: i,
            genotype: candidate.genotype.clone(),
            controller: candidate.controller.clone(),
            result: g.results[i].clone(),
        });
    }
    champions.sort_by(|a, b| {
        b.fitness()
            .total_cmp(&a.fitness())
            .then((a.generation, a.individual).cmp(&(b.generation, b.individual)))
    });
    champions.truncate(3);
}

/// `best/`: the genotype (`genome.json`: a CPPN's genome, or `{"encoding": "direct", "values":
/// [...]}` in `learner::direct`'s order), its controller (the JSON `worker simulate
/// --controller` reads), its trajectory and its result.
pub(super) fn write_best(dir: &Path, best: &Champion) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    let genotype = match &best.genotype {
        Genotype::Cppn(genome) => serde_json::to_string_pretty(genome)?,
        Genotype::Direct(values) => serde_json::to_string_pretty(
            &serde_json::json!({"encoding": "direct", "values": values}),
        )?,
    };
    write(&dir.join("genome.json"), &(genotype + "\n"))?;
    write(&dir.join("controller.json"), &(serde_json::to_string_pretty(&best.controller)? + "\n"))?;
    write(&dir.join("trajectory.csv"), &protocol::files::trajectory_csv(&best.result.trajectory))?;
    let f = best.result.fitness.expect("champions are valid");
    let result = serde_json::json!({
        "generation": best.generation,
        "individual": best.individual,
        "fitness": f.fitness,
        "delta": f.delta,
        "delta_deg": f.delta.to_degrees(),
        "dist_projection": f.dist_projection,
        "penalty": f.penalty,
        "length_tra": f.length_tra,
        "fitness_bits": format!("{:016x}", f.fitness.to_bits()),
    });
    write(&dir.join("result.json"), &(serde_json::to_string_pretty(&result)? + "\n"))
}

/// What `replay` found.
#[derive(Clone, Debug)]
pub struct Replay {
    pub stored_fitness: f64,
    pub replayed_fitness: f64,
    pub trajectory_identical: bool,
}

impl Replay {
    pub fn exact(&self) -> bool {
        self.stored_fitness.to_bits() == self.replayed_fitness.to_bits()
            && self.trajectory_identical
    }
}

/// A run's stored best individual, read back from its folder.
pub struct StoredBest {
    pub config: RunConfig,
    /// The best controller's evaluation, as the run asked for it.
    pub request: EvaluationRequest,
    /// `best/trajectory.csv` as written.
    pub trajectory_csv: String,
}

impl StoredBest {
    /// Reads `config.toml`, `body.json`, `best/controller.json` and `best/trajectory.csv` of
    /// the run in `dir`.
    pub fn read(dir: &Path) -> anyhow::Result<StoredBest> {
        let read = |name: &str| read_in(dir, name);
        let config: RunConfig = toml::from_str(&read("config.toml")?).context("config.toml")?;
        let body = protocol::robot_file::parse(&read("body.json")?, "body.json")?;
        let controller: CpgParams =
            serde_json::from_str(&read("best/controller.json")?).context("best/controller.json")?;
        let request = EvaluationRequest {
            body,
            controller,
            target_deg: config.target_deg,
            profile: config.profile.clone(),
        };
        Ok(StoredBest { config, request, trajectory_csv: read("best/trajectory.csv")? })
    }

    /// The best so far of a run still learning, from its checkpoint (its first champion).
    pub fn so_far(dir: &Path) -> anyhow::Result<StoredBest> {
        let config: RunConfig =
            toml::from_str(&read_in(dir, "config.toml")?).context("config.toml")?;
        let body = protocol::robot_file::parse(&read_in(dir, "body.json")?, "body.json")?;
        let checkpoint = super::Checkpoint::read(&dir.join(super::CHECKPOINT))?
            .with_context(|| format!("{}: no checkpoint yet", dir.display()))?;
        let best = checkpoint
            .champions
            .first()
            .with_context(|| format!("{}: no valid evaluation yet", dir.display()))?;
        let request = EvaluationRequest {
            body,
            controller: best.controller.clone(),
            target_deg: config.target_deg,
            profile: config.profile.clone(),
        };
        Ok(StoredBest {
            config,
            request,
            trajectory_csv: protocol::files::trajectory_csv(&best.result.trajectory),
        })
    }

    /// Whether `trajectory` is the stored one, bit for bit.
    pub fn matches(&self, trajectory: &[Sample]) -> bool {
        protocol::files::trajectory_csv(trajectory) == self.trajectory_csv
    }
}

fn read_in(dir: &Path, name: &str) -> anyhow::Result<String> {
    let p: PathBuf = dir.join(name);
    std::fs::read_to_string(&p)
        .with_context(|| format!("reading {} (is {} a run folder?)", p.display(), dir.display()))
}

/// Re-evaluates the stored best controller of the run in `dir`.
pub fn replay(dir: &Path) -> anyhow::Result<Replay> {
    let best = StoredBest::read(dir)?;
    let stored: serde_json::Value =
        serde_json::from_str(&read_in(dir, "best/result.json")?).context("best/result.json")?;
    let Some(bits) = stored["fitness_bits"].as_str().and_then(|b| u64::from_str_radix(b, 16).ok())
    else {
        bail!("best/result.json has no fitness_bits");
    };
    let result = best.config.experiment.fitness.apply(sim::evaluate::evaluate(&best.request)?);
    Ok(Replay {
        stored_fitness: f64::from_bits(bits),
        replayed_fitness: result.score(),
        trajectory_identical: best.matches(&result.trajectory),
    })
}

/// The core's trajectory from T0, for figures.
pub fn planar(trajectory: &[Sample]) -> Vec<(f64, f64)> {
    trajectory.iter().map(|s| (s.x, s.y)).collect()
}
