//! Bodies that evolve (issue 26): the body genotype, the paper's module tree ([`Node`]), its
//! variation ([`BodyOperators`]: a random body, mutation, crossover), its descriptors, and
//! the outer loop's state ([`BodyEvolution`]: (μ + λ) selection, tournaments, newborns).
//! Like every learner, this room does no IO and draws only from the generator it is given.

mod descriptors;
mod evolution;
mod inherit;
mod operators;
mod tree;

pub use descriptors::Descriptors;
pub use evolution::{BodyEvolution, BodyRecord, EvolutionSettings, Learned};
pub use inherit::{Carried, Inherited, inheritance, map_controller};
pub use operators::{BodyOperators, CannotVary, Variation};
pub use tree::{BodyLimits, Node, Path, Unfit};
