//! The learner's parts of checkpoints written before every run had a [`LearnerState`]
//! (checkpoint versions 2 and 3, when every run was HyperNEAT's), so that a run folder of then
//! still resumes. The run's checkpoint reads them through these names and does not look inside.

use crate::hyperneat::genome::Genome;
use crate::hyperneat::population::legacy::{PopulationV2, PopulationV3};
use crate::{Genotype, LearnerState};
use serde::Deserialize;

/// The learner's state in a version 3 checkpoint.
#[derive(Deserialize)]
#[serde(transparent)]
pub struct StateV3(PopulationV3);

/// The learner's state in a version 2 checkpoint.
#[derive(Deserialize)]
#[serde(transparent)]
pub struct StateV2(PopulationV2);

impl From<StateV2> for StateV3 {
    fn from(s: StateV2) -> StateV3 {
        StateV3(s.0.into())
    }
}

impl From<StateV3> for LearnerState {
    fn from(s: StateV3) -> LearnerState {
        s.0.into()
    }
}

/// A champion's genotype in versions 2 and 3: always a CPPN's genome.
#[derive(Deserialize)]
#[serde(transparent)]
pub struct GenotypeV3(Genome);

impl From<GenotypeV3> for Genotype {
    fn from(g: GenotypeV3) -> Genotype {
        Genotype::Cppn(g.0)
    }
}
