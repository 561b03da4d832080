//! The checkpoint: everything a run needs to continue exactly where it stopped.

use crate::run::cache::ResultCache;
use crate::run::summary::GenerationSummaryV4;
use crate::run::{Champion, GenerationSummary};
use anyhow::{Context, bail};
use learn::LearnerState;
use learn::legacy::{GenotypeV3, StateV2, StateV3};
use protocol::{CpgParams, EvaluationResult};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file a run resumes from.
pub const CHECKPOINT: &str = "checkpoint.bin";
// /2: descent (origins) in the population and the new summary columns. /3: what each
// mutant's mutation changed (`Origin::mutation`). /4: any learner's state, and champions of
// any genotype. /5: the result cache, and the simulations in the summaries. /2 to /4 are
// still read.
const CHECKPOINT_MAGIC: &[u8] = b"dirloco-checkpoint/5\n";
const CHECKPOINT_MAGIC_V4: &[u8] = b"dirloco-checkpoint/4\n";
const CHECKPOINT_MAGIC_V3: &[u8] = b"dirloco-checkpoint/3\n";
const CHECKPOINT_MAGIC_V2: &[u8] = b"dirloco-checkpoint/2\n";

/// Everything a run needs to continue exactly where it stopped: written after every batch
/// (atomically: a temporary file, then a rename), postcard after a magic line, so every float
/// and the generator's state come back bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Batches (generations) evaluated and written to the CSVs.
    pub done: u32,
    /// The learner's state for batch `done`: its generator and whatever it learns from (for
    /// HyperNEAT its genomes, innovations and species; for BO every point it was told).
    pub learner: LearnerState,
    pub summaries: Vec<GenerationSummary>,
    pub champions: Vec<Champion>,
    /// Evaluations done: the rows of `evaluations.csv`.
    pub evaluations: usize,
    /// Wall seconds the run had taken when the checkpoint was written.
    pub wall_seconds: f64,
    /// What the run knows of every request it has simulated (empty with the cache off).
    pub cache: ResultCache,
}

/// Version 4: no cache, and summaries without simulations.
#[derive(Deserialize)]
struct CheckpointV4 {
    done: u32,
    learner: LearnerState,
    summaries: Vec<GenerationSummaryV4>,
    champions: Vec<Champion>,
    evaluations: usize,
    wall_seconds: f64,
}

impl From<CheckpointV4> for Checkpoint {
    fn from(c: CheckpointV4) -> Checkpoint {
        let summaries = c.summaries.into_iter().map(GenerationSummary::from).collect();
        // The cache starts empty: it fills again from the next batch, and serves only what it
        // holds, so the run goes on exactly as it would have.
        Checkpoint {
            done: c.done,
            learner: c.learner,
            summaries,
            champions: c.champions,
            evaluations: c.evaluations,
            wall_seconds: c.wall_seconds,
            cache: ResultCache::default(),
        }
    }
}

impl Checkpoint {
    pub(super) fn write(&self, path: &Path) -> anyhow::Result<()> {
        let mut bytes = CHECKPOINT_MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(self).context("encoding the checkpoint")?);
        protocol::files::write_atomic_bytes(path, &bytes)
            .with_context(|| format!("writing {}", path.display()))
    }

    /// Reads a checkpoint; None if there is none.
    pub fn read(path: &Path) -> anyhow::Result<Option<Checkpoint>> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        let damaged = || format!("{} is damaged", path.display());
        if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC) {
            return Ok(Some(postcard::from_bytes(body).with_context(damaged)?));
        }
        if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V4) {
            let old: CheckpointV4 = postcard::from_bytes(body).with_context(damaged)?;
            return Ok(Some(old.into()));
        }
        if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V3) {
            let old: LearnerV3Checkpoint<StateV3> =
                postcard::from_bytes(body).with_context(damaged)?;
            return Ok(Some(old.into()));
        }
        if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V2) {
            let old: LearnerV3Checkpoint<StateV2> =
                postcard::from_bytes(body).with_context(damaged)?;
            return Ok(Some(old.map_population(StateV3::from).into()));
        }
        bail!(
            "{} is not a dirloco checkpoint of a version this coordinator reads (2 to 5)",
            path.display()
        )
    }
}

/// Versions 2 and 3 of the checkpoint, when every run was HyperNEAT's: the learner's state in its
/// form of then, and champions with a genome.
#[derive(Deserialize)]
struct LearnerV3Checkpoint<P> {
    done: u32,
    population: P,
    summaries: Vec<GenerationSummaryV4>,
    champions: Vec<ChampionV3>,
    evaluations: usize,
    wall_seconds: f64,
}

impl<P> LearnerV3Checkpoint<P> {
    fn map_population<Q>(self, f: impl FnOnce(P) -> Q) -> LearnerV3Checkpoint<Q> {
        let population = f(self.population);
        LearnerV3Checkpoint {
            done: self.done,
            population,
            summaries: self.summaries,
            champions: self.champions,
            evaluations: self.evaluations,
            wall_seconds: self.wall_seconds,
        }
    }
}

impl From<LearnerV3Checkpoint<StateV3>> for Checkpoint {
    fn from(c: LearnerV3Checkpoint<StateV3>) -> Checkpoint {
        Checkpoint {
            done: c.done,
            learner: c.population.into(),
            summaries: c.summaries.into_iter().map(GenerationSummary::from).collect(),
            champions: c
                .champions
                .into_iter()
                .map(|g| Champion {
                    generation: g.generation,
                    individual: g.individual,
                    genotype: g.genome.into(),
                    controller: g.controller,
                    result: g.result,
                })
                .collect(),
            evaluations: c.evaluations,
            wall_seconds: c.wall_seconds,
            cache: ResultCache::default(),
        }
    }
}

/// A champion of versions 2 and 3: always a genome.
#[derive(Deserialize)]
struct ChampionV3 {
    generation: u32,
    individual: usize,
    genome: GenotypeV3,
    controller: CpgParams,
    result: EvaluationResult,
}
