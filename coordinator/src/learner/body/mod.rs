//! Bodies that evolve (issue 26): the body genotype, the paper's module tree ([`Node`]), its
//! variation ([`BodyOperators`]: a random body, mutation, crossover) and its descriptors.
//! Like every learner, this room does no IO and draws only from the generator it is given.

mod descriptors;
mod operators;
mod tree;

pub use descriptors::Descriptors;
pub use operators::{BodyOperators, CannotVary, Variation};
pub use tree::{BodyLimits, Node, Path, Unfit};
