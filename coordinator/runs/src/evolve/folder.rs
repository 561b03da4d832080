//! An evolution's files: its config, checkpoint, CSVs and best body.

use super::{EvolveConfig, descriptors, infancy_folder};
use crate::rows::{self, BodyRow, BodyRungs, EvolutionRow};
use crate::run::folder::{open, write};
use anyhow::{Context, bail};
use learn::body::{BodyEvolution, EvolutionSettings};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

pub(super) const CONFIG: &str = "evolve.toml";
const CHECKPOINT: &str = "evolution.bin";
/// Version 3 (issue 43) keeps every body's rungs and the simulated seconds; version 2
/// (issue 34) kept every body's infancies; versions 1 and 2 are still read.
const MAGIC: &[u8] = b"dirloco-evolution/3\n";
const MAGIC_V2: &[u8] = b"dirloco-evolution/2\n";
const MAGIC_V1: &[u8] = b"dirloco-evolution/1\n";
/// An evolution folder's `evolve.toml`, without decoding its checkpoint.
pub fn read_config(out: &Path) -> anyhow::Result<EvolveConfig> {
    let path = out.join(CONFIG);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| {
        format!("{} is not an evolve config this coordinator reads", path.display())
    })
}

/// Writes `evolve.toml`; on a resume, refuses a config that differs from the stored one, and
/// without one, refuses a folder that holds an evolution.
pub(super) fn config(out: &Path, config: &EvolveConfig, resume: bool) -> anyhow::Result<()> {
    let path = out.join(CONFIG);
    if path.is_file() {
        if !resume {
            bail!(
                "{} already holds an evolution; add --resume to continue it, or choose another --out",
                out.display()
            );
        }
        let stored = read_config(out)?;
        if let Some(difference) = crate::run::config_difference(&stored, config)? {
            bail!(
                "cannot resume {}: the config differs from the stored one: {difference}",
                out.display()
            );
        }
        // The same config: the stored text stays (an older evolve.toml keeps its form).
        return Ok(());
    }
    write(&path, &toml::to_string(config)?)
}

/// What an evolution continues from.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct Checkpoint {
    pub state: BodyEvolution,
    /// Rows of `bodies.csv` and `generations.csv` the state covers.
    pub rows: (usize, usize),
    pub evaluations: usize,
    pub wall_seconds: f64,
    /// The last generation is done.
    pub finished: bool,
    /// Seconds simulated (settling and duration of every evaluation not served by the
    /// cache); an evolution of version 2 or before starts from 0.
    pub simulated_seconds: f64,
}

/// [`Checkpoint`] of version 2, field for field.
#[derive(Deserialize)]
struct CheckpointV2 {
    state: learn::body::legacy::BodyEvolutionV2,
    rows: (usize, usize),
    evaluations: usize,
    wall_seconds: f64,
    finished: bool,
}

/// [`Checkpoint`] of version 1, field for field.
#[derive(Deserialize)]
struct CheckpointV1 {
    state: learn::body::legacy::BodyEvolutionV1,
    rows: (usize, usize),
    evaluations: usize,
    wall_seconds: f64,
    finished: bool,
}

impl Checkpoint {
    pub fn new(state: BodyEvolution) -> Checkpoint {
        Checkpoint {
            state,
            rows: (0, 0),
            evaluations: 0,
            wall_seconds: 0.0,
            finished: false,
            simulated_seconds: 0.0,
        }
    }

    pub fn read(out: &Path) -> anyhow::Result<Option<Checkpoint>> {
        let path = out.join(CHECKPOINT);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        let damaged = || format!("{} is damaged", path.display());
        if let Some(body) = bytes.strip_prefix(MAGIC) {
            return Ok(Some(postcard::from_bytes(body).with_context(damaged)?));
        }
        if let Some(body) = bytes.strip_prefix(MAGIC_V2) {
            let v2: CheckpointV2 = postcard::from_bytes(body).with_context(damaged)?;
            return Ok(Some(Checkpoint {
                state: v2.state.into(),
                rows: v2.rows,
                evaluations: v2.evaluations,
                wall_seconds: v2.wall_seconds,
                finished: v2.finished,
                simulated_seconds: 0.0,
            }));
        }
        let body = bytes.strip_prefix(MAGIC_V1).with_context(|| {
            format!(
                "{} is not an evolution checkpoint this coordinator reads (version 1, 2 or 3)",
                path.display()
            )
        })?;
        let v1: CheckpointV1 = postcard::from_bytes(body).with_context(damaged)?;
        Ok(Some(Checkpoint {
            state: v1.state.into(),
            rows: v1.rows,
            evaluations: v1.evaluations,
            wall_seconds: v1.wall_seconds,
            finished: v1.finished,
            simulated_seconds: 0.0,
        }))
    }

    pub fn write(&self, out: &Path) -> anyhow::Result<()> {
        let mut bytes = MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(self).context("encoding the evolution checkpoint")?);
        let path = out.join(CHECKPOINT);
        protocol::files::write_atomic_bytes(&path, &bytes)
            .with_context(|| format!("writing {}", path.display()))
    }
}

/// What an evolution has spent when a generation ends.
#[derive(Clone, Copy, Debug)]
pub(super) struct Spent {
    pub evaluations: usize,
    pub wall_seconds: f64,
    pub simulated_seconds: f64,
}

pub(super) struct Csvs {
    bodies: std::io::BufWriter<std::fs::File>,
    generations: std::io::BufWriter<std::fs::File>,
    rows: (usize, usize),
    out: std::path::PathBuf,
    /// Whether the issue-43 columns are written.
    rungs: bool,
    simulated: bool,
}

impl Csvs {
    /// Opens both CSVs after the rows the checkpoint covers (rows written after it go).
    /// With rungs or a simulated-time budget, the issue-43 columns are appended.
    pub fn open(out: &Path, at: &Checkpoint, settings: &EvolutionSettings) -> anyhow::Result<Csvs> {
        let rungs = settings.screened();
        let simulated = rungs || settings.max_simulated_seconds > 0.0;
        let bodies = format!("{}{}", BodyRow::HEADER, if rungs { BodyRow::RUNGS } else { "" });
        let generations =
            format!("{}{}", EvolutionRow::HEADER, if simulated { EvolutionRow::SPENT } else { "" });
        Ok(Csvs {
            bodies: open(&out.join("bodies.csv"), &bodies, at.rows.0)?,
            generations: open(&out.join("generations.csv"), &generations, at.rows.1)?,
            rows: at.rows,
            out: out.to_path_buf(),
            rungs,
            simulated,
        })
    }

    pub fn rows(&self) -> (usize, usize) {
        self.rows
    }

    /// The rows of a generation just selected: every body of the population before it (`before`)
    /// and every newborn, whether it survived; and the generation's summary.
    pub fn generation(
        &mut self,
        e: &BodyEvolution,
        before: &[u32],
        spent: Spent,
        geometry: &protocol::Geometry,
        settings: &EvolutionSettings,
        (infancies, remeasured): (usize, usize),
    ) -> anyhow::Result<EvolutionRow> {
        let writing = |file: &str| format!("writing {}", self.out.join(file).display());
        for &id in before.iter().chain(&e.newborns) {
            let (row, rungs) = self.body_row(e, id, geometry, settings)?;
            let line = rows::line_with(&row, rungs.as_ref())?;
            self.bodies.write_all(line.as_bytes()).with_context(|| writing("bodies.csv"))?;
            self.rows.0 += 1;
        }
        self.bodies.flush().with_context(|| writing("bodies.csv"))?;
        let fitness: Vec<f64> = e.population.iter().map(|&id| e.body(id).score()).collect();
        let row = EvolutionRow {
            generation: e.generation,
            best_fitness: fitness.first().copied().and_then(rows::finite),
            mean_fitness: match fitness.is_empty() {
                true => None,
                false => rows::finite(fitness.iter().sum::<f64>() / fitness.len() as f64),
            },
            best_body: e.population.first().copied(),
            population: e.population.len(),
            newborns: e.newborns.len(),
            newborns_without_fitness: e
                .newborns
                .iter()
                .filter(|&&id| e.body(id).learned.is_some_and(|l| l.fitness.is_none()))
                .count(),
            evaluations: spent.evaluations,
            wall_seconds: spent.wall_seconds,
            distinct_layouts: Some(e.distinct_layouts(settings, geometry)),
            infancies: Some(infancies),
            remeasured: Some(remeasured),
            simulated_seconds: Some(spent.simulated_seconds),
            rung_bodies: Some(
                (0..=settings.rungs.len())
                    .map(|k| e.cohort(k, settings).len().to_string())
                    .collect::<Vec<_>>()
                    .join(";"),
            ),
        };
        let spent = row.spent().filter(|_| self.simulated);
        let line = rows::line_with(&row, spent.as_ref())?;
        self.generations
            .write_all(line.as_bytes())
            .and_then(|()| self.generations.flush())
            .with_context(|| writing("generations.csv"))?;
        self.rows.1 += 1;
        Ok(row)
    }

    /// Body `id`'s row of `bodies.csv` in generation `e.generation`, with issue 43's columns
    /// when the evolution has rungs.
    fn body_row(
        &self,
        e: &BodyEvolution,
        id: u32,
        geometry: &protocol::Geometry,
        settings: &EvolutionSettings,
    ) -> anyhow::Result<(BodyRow, Option<BodyRungs>)> {
        let b = e.body(id);
        let d = descriptors(e, id, geometry, settings)?;
        // A newborn that stopped at a cheap rung has no infancy: its row has no fitness.
        let unlearned = learn::body::Learned {
            fitness: None,
            delta_deg: f64::NAN,
            dist_projection: f64::NAN,
            gain: f64::NAN,
            evaluations: 0,
        };
        let l = match b.learned {
            Some(l) => l,
            None if self.rungs => unlearned,
            None => bail!("body {id} of generation {} has not learned", e.generation),
        };
        let list = |scratch: bool| {
            b.infancies
                .iter()
                .filter(|i| i.scratch == scratch)
                .map(|i| i.learned.fitness.map_or(String::new(), |f| f.to_string()))
                .collect::<Vec<_>>()
                .join(";")
        };
        let read: Vec<f64> = b
            .infancies
            .iter()
            .filter(|i| settings.selection_reads.reads(i))
            .filter_map(|i| i.learned.fitness)
            .collect();
        let spread = read.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - read.iter().copied().fold(f64::INFINITY, f64::min);
        let row = BodyRow {
            generation: e.generation,
            id,
            born: b.generation,
            parent1: b.parents[0],
            parent2: b.parents[1],
            operator: b.variation.name().to_string(),
            modules: d.modules,
            hinges: d.hinges,
            limbs: d.limbs,
            extremities: d.extremities,
            symmetry: d.symmetry,
            coverage: d.coverage,
            proportion: d.proportion,
            fitness: l.fitness,
            delta_deg: rows::finite(l.delta_deg),
            dist_projection_m: rows::finite(l.dist_projection),
            learning_gain: rows::finite(l.gain),
            evaluations: l.evaluations,
            survived: e.population.contains(&id),
            age: Some(e.generation - b.generation),
            infancies: Some(b.infancies.len()),
            infancy_fitness: list(false),
            scratch_fitness: list(true),
            infancy_spread: rows::finite(spread),
            rung: None,
            rung_fitness: None,
            rung_evaluations: None,
        };
        let rungs = self.rungs.then(|| BodyRungs {
            rung: match b.learned.is_some() {
                true => settings.rungs.len(),
                false => b.rungs.len().saturating_sub(1),
            },
            rung_fitness: b
                .rungs
                .iter()
                .map(|r| r.fitness.map_or(String::new(), |f| f.to_string()))
                .collect::<Vec<_>>()
                .join(";"),
            rung_evaluations: b.rungs.iter().map(|r| r.evaluations).sum(),
        });
        Ok((row, rungs))
    }
}

/// `best/`: the best body as a robot file (`body.json`); the folder of its infancy's champion
/// on the first target, if it has one (the replay page is drawn from it).
pub(super) fn write_best(
    out: &Path,
    config: &EvolveConfig,
    e: &BodyEvolution,
    id: u32,
) -> anyhow::Result<Option<std::path::PathBuf>> {
    let dir = out.join("best");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let body = e.body(id).tree.to_body(&format!("b{id:05}"));
    write(&dir.join("body.json"), &protocol::robot_file::to_json(&body))?;
    let (_, run) = infancy_folder(out, id, config.targets[0]);
    Ok(run.join("best/controller.json").is_file().then(|| run.join("best")))
}
