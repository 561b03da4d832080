//! How HyperNEAT made each genome of a generation: its own words for the seam's
//! [`crate::Origin`], stored in its population (and so in the checkpoint).

use super::genome::Mutation;
use crate::Origin;
use serde::{Deserialize, Serialize};

/// How a genome was made.
// The checkpoint stores the variant's index: add variants only at the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Making {
    /// A genome of the first generation.
    Initial,
    /// One of the previous generation's best, copied unchanged.
    Elite,
    /// A tournament winner copied without mutation.
    Clone,
    /// A tournament winner, mutated.
    Mutant,
    /// The crossover of two tournament winners, not mutated.
    Crossover,
    /// The crossover of two tournament winners, mutated.
    CrossoverMutant,
    /// A CPPN of the first generation inherited from a parent body's learner (Lamarckian).
    Inherited,
}

impl Making {
    pub fn name(self) -> &'static str {
        match self {
            Making::Initial => "initial",
            Making::Elite => "elite",
            Making::Clone => "clone",
            Making::Mutant => "mutant",
            Making::Crossover => "crossover",
            Making::CrossoverMutant => "crossover_mutant",
            Making::Inherited => "inherited",
        }
    }
}

/// A genome's descent: how it was made, from which genomes of the previous generation (the
/// fitter parent first), that parent's fitness, and what its mutation changed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Descent {
    pub making: Making,
    pub parents: [Option<u32>; 2],
    /// The first parent's fitness (−∞ if its evaluation was invalid; NaN without a parent).
    pub parent_fitness: f64,
    /// What the mutation changed, for `Mutant` and `CrossoverMutant`; None for the others, and
    /// for mutants bred before it was recorded (a run resumed from a version-2 checkpoint).
    pub mutation: Option<Mutation>,
}

impl Descent {
    pub const INITIAL: Descent = Descent {
        making: Making::Initial,
        parents: [None, None],
        parent_fitness: f64::NAN,
        mutation: None,
    };
    pub const INHERITED: Descent = Descent { making: Making::Inherited, ..Descent::INITIAL };

    /// The seam's origin: a mutant whose mutation was not recorded says `unrecorded`.
    pub fn origin(&self) -> Origin {
        let mutation = match (self.mutation, self.making) {
            (Some(m), _) => Some(m.name()),
            (None, Making::Mutant | Making::CrossoverMutant) => Some("unrecorded".to_string()),
            (None, _) => None,
        };
        Origin {
            making: self.making.name(),
            parents: self.parents,
            parent_fitness: self.parent_fitness,
            carried: self.making == Making::Elite,
            mutation,
        }
    }
}
