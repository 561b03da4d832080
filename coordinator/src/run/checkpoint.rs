//! The checkpoint: everything a run needs to continue exactly where it stopped.

use crate::population::Population;
use crate::run::{Champion, GenerationSummary};
use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file a run resumes from.
pub const CHECKPOINT: &str = "checkpoint.bin";
// /2: descent (origins) in the population and the new summary columns. /3: what each
// mutant's mutation changed (`Origin::mutation`); /2 is still read.
const CHECKPOINT_MAGIC: &[u8] = b"dirloco-checkpoint/3\n";
const CHECKPOINT_MAGIC_V2: &[u8] = b"dirloco-checkpoint/2\n";

/// Everything a run needs to continue exactly where it stopped: written after every
/// generation (atomically: a temporary file, then a rename), postcard after a magic line, so
/// every float and the generator's state come back bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Generations evaluated and written to the CSVs.
    pub done: u32,
    /// The learner's state for generation `done`: genomes, RNG, innovations, species.
    pub population: Population,
    pub summaries: Vec<GenerationSummary>,
    pub champions: Vec<Champion>,
    pub evaluations: usize,
    /// Wall seconds the run had taken when the checkpoint was written.
    pub wall_seconds: f64,
}

impl Checkpoint {
    pub(super) fn write(&self, path: &Path) -> anyhow::Result<()> {
        let mut bytes = CHECKPOINT_MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(self).context("encoding the checkpoint")?);
        worker::output::write_atomic_bytes(path, &bytes).with_context(|| format!("writing {}", path.display()))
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
        if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V2) {
            let old: CheckpointV2 = postcard::from_bytes(body).with_context(damaged)?;
            return Ok(Some(Checkpoint {
                done: old.done,
                population: old.population.into(),
                summaries: old.summaries,
                champions: old.champions,
                evaluations: old.evaluations,
                wall_seconds: old.wall_seconds,
            }));
        }
        bail!("{} is not a dirloco checkpoint of a version this coordinator reads (2 or 3)", path.display())
    }
}

/// Version 2 of the checkpoint: the same but for the population's origins.
#[derive(Deserialize)]
struct CheckpointV2 {
    done: u32,
    population: crate::population::legacy::PopulationV2,
    summaries: Vec<GenerationSummary>,
    champions: Vec<Champion>,
    evaluations: usize,
    wall_seconds: f64,
}
