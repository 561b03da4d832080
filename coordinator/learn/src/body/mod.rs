//! Bodies that evolve (issue 26): the body genotype, the paper's module tree ([`Node`]), its
//! variation ([`BodyOperators`]: a random body, mutation, crossover), its descriptors, and
//! the outer loop's state ([`BodyEvolution`]: survivor selection, tournaments, newborns,
//! which survivors learn again), a body's fitness from its infancies (`infancy.rs`) and the
//! survivor selections (`selection.rs`; issue 34). `legacy.rs` reads older checkpoints.
//! Like every learner, this room does no IO and draws only from the generator it is given.

mod descriptors;
mod evolution;
mod infancy;
mod inherit;
pub mod legacy;
mod operators;
mod selection;
mod settings;
mod tree;

pub use descriptors::Descriptors;
pub use evolution::{BodyEvolution, BodyRecord};
pub use infancy::{Aggregate, Infancy, Learned, Reads, by_name, quantile};
pub use inherit::{Carried, inheritance, map_controller};
pub use operators::{BodyOperators, CannotVary, Variation};
pub use selection::Selection;
pub use settings::{EvolutionSettings, Promote, Rung};
pub use tree::{BodyLimits, LayoutKey, Node, Path, Unfit};
