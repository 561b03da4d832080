//! The body evolution's state as older evolutions checkpointed it, read so that they still
//! resume: version 1, before issue 34 (one infancy a body, no infancy records), and version
//! 2, before issue 43 (no rungs).

use super::evolution::{BodyEvolution, BodyRecord};
use super::infancy::Infancy;
use super::infancy::Learned;
use super::operators::Variation;
use super::tree::Node;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// [`BodyRecord`] of version 1, field for field.
#[derive(Deserialize)]
pub struct BodyRecordV1 {
    id: u32,
    generation: u32,
    parents: [Option<u32>; 2],
    variation: Variation,
    tree: Node,
    learned: Option<Learned>,
}

/// [`BodyEvolution`] of version 1, field for field.
#[derive(Deserialize)]
pub struct BodyEvolutionV1 {
    generation: u32,
    bodies: Vec<BodyRecordV1>,
    population: Vec<u32>,
    newborns: Vec<u32>,
    rng: ChaCha8Rng,
}

impl From<BodyEvolutionV1> for BodyEvolution {
    /// A body's one learned fitness becomes its infancy 0, learned in its birth generation.
    fn from(v1: BodyEvolutionV1) -> BodyEvolution {
        let bodies = v1
            .bodies
            .into_iter()
            .map(|b| BodyRecord {
                infancies: b
                    .learned
                    .iter()
                    .map(|&learned| Infancy {
                        index: 0,
                        scratch: false,
                        generation: b.generation,
                        learned,
                    })
                    .collect(),
                id: b.id,
                generation: b.generation,
                parents: b.parents,
                variation: b.variation,
                tree: b.tree,
                learned: b.learned,
                rungs: Vec::new(),
            })
            .collect();
        BodyEvolution::from_parts(v1.generation, bodies, v1.population, v1.newborns, v1.rng)
    }
}

/// [`BodyRecord`] of version 2, field for field.
#[derive(Deserialize)]
pub struct BodyRecordV2 {
    id: u32,
    generation: u32,
    parents: [Option<u32>; 2],
    variation: Variation,
    tree: Node,
    learned: Option<Learned>,
    infancies: Vec<Infancy>,
}

/// [`BodyEvolution`] of version 2, field for field.
#[derive(Deserialize)]
pub struct BodyEvolutionV2 {
    generation: u32,
    bodies: Vec<BodyRecordV2>,
    population: Vec<u32>,
    newborns: Vec<u32>,
    rng: ChaCha8Rng,
}

impl From<BodyEvolutionV2> for BodyEvolution {
    /// A body of version 2 learned no rungs.
    fn from(v2: BodyEvolutionV2) -> BodyEvolution {
        let bodies = v2
            .bodies
            .into_iter()
            .map(|b| BodyRecord {
                id: b.id,
                generation: b.generation,
                parents: b.parents,
                variation: b.variation,
                tree: b.tree,
                learned: b.learned,
                infancies: b.infancies,
                rungs: Vec::new(),
            })
            .collect();
        BodyEvolution::from_parts(v2.generation, bodies, v2.population, v2.newborns, v2.rng)
    }
}
