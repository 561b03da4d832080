//! The one list of learners. A new learner is a room of its own (a type with `new` and
//! `restore`, its state, and its config section if it has one) and one line here; the macro
//! makes the rest: its name in configs and on the command line, its title in prose, its
//! variant of the checkpoint's [`LearnerState`], and its arms of [`start`] and [`restore`].
//!
//! **Order matters:** the checkpoint stores a [`LearnerState`] by its variant's place in this
//! list, so a new learner goes at the end and none is ever removed or moved.

use crate::Learner;
use crate::config::ExperimentConfig;
use crate::direct::{bo, cmaes, nsga2, random};
use crate::hyperneat;
use protocol::{Body, Layout};
use serde::{Deserialize, Serialize};

macro_rules! learners {
    ($(
        $(#[$doc:meta])*
        $name:ident = $word:literal, $title:literal: $learner:ty, state $state:ident($state_type:ty);
    )*) => {
        /// Which learner a run uses (`coordinator run --learner`).
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
        #[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
        pub enum LearnerName {
            $( $(#[$doc])* #[serde(rename = $word)] #[cfg_attr(feature = "clap", value(name = $word))] $name, )*
        }

        impl LearnerName {
            /// Every learner, in the list's order.
            pub const ALL: &'static [LearnerName] = &[$(LearnerName::$name),*];

            /// The learner's name in configs, on the command line and in folder names.
            pub fn name(self) -> &'static str {
                match self { $(LearnerName::$name => $word,)* }
            }

            /// The learner's name in prose and tables.
            pub fn title(self) -> &'static str {
                match self { $(LearnerName::$name => $title,)* }
            }
        }

        /// A learner's whole state between batches: what the checkpoint stores. One per run,
        /// moved once per batch, so the variants' sizes do not matter.
        #[allow(clippy::large_enum_variant)]
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub enum LearnerState {
            $( $state($state_type), )*
        }

        impl LearnerState {
            /// The learner whose state this is.
            pub fn name(&self) -> LearnerName {
                match self { $(LearnerState::$state(_) => LearnerName::$name,)* }
            }
        }

        /// The learner `config` names, for `body`, from `seed`.
        pub fn start(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> Box<dyn Learner> {
            match config.learner { $(LearnerName::$name => Box::new(<$learner>::new(config, body, layout, seed)),)* }
        }

        /// The learner of a stored state; refused if the state is of another learner than
        /// `config` names.
        pub fn restore(state: LearnerState, config: &ExperimentConfig, body: &Body, layout: &Layout) -> anyhow::Result<Box<dyn Learner>> {
            anyhow::ensure!(
                state.name() == config.learner,
                "the checkpoint holds the state of learner `{}`, but the config names `{}`",
                state.name().name(),
                config.learner.name()
            );
            Ok(match state { $(LearnerState::$state(state) => Box::new(<$learner>::restore(state, config, body, layout)),)* })
        }
    };
}

learners! {
    /// HyperNEAT: NEAT evolves CPPNs that are queried on the body's substrate (the paper's).
    #[default]
    Hyperneat = "hyperneat", "HyperNEAT": hyperneat::HyperNeat, state HyperNeat(hyperneat::population::Population);
    /// Uniform draws from the direct encoding's box: the baseline every learner must beat.
    Random = "random", "random search": random::RandomSearch, state Random(random::RandomState);
    /// CMA-ES on the direct encoding: a Gaussian search distribution adapted to the best half.
    Cmaes = "cmaes", "CMA-ES": cmaes::Cmaes, state Cmaes(cmaes::CmaState);
    /// NSGA-II on the direct encoding, with two objectives: distProjection and δ.
    Nsga2 = "nsga2", "NSGA-II": nsga2::Nsga2, state Nsga2(nsga2::Nsga2State);
    /// Bayesian optimisation on the direct encoding: a GP surrogate, q points per batch.
    Bo = "bo", "BO": bo::Bo, state Bo(bo::BoState);
}

impl LearnerName {
    /// The learner of a newborn body's infancy unless told otherwise (`coordinator evolve`):
    /// BO, which reached HyperNEAT's 1,000-evaluation quality in 42-85 evaluations
    /// (docs/results/learners).
    pub const INFANCY: LearnerName = LearnerName::Bo;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_configs_words_and_states_name_their_learner() {
        let words: Vec<&str> = LearnerName::ALL.iter().map(|l| l.name()).collect();
        assert_eq!(
            words,
            ["hyperneat", "random", "cmaes", "nsga2", "bo"],
            "the list's order is the checkpoint's: append only"
        );
        for &name in LearnerName::ALL {
            let text =
                toml::to_string(&ExperimentConfig { learner: name, ..Default::default() }).unwrap();
            assert!(text.contains(&format!("learner = \"{}\"", name.name())), "{text}");
            assert_eq!(toml::from_str::<ExperimentConfig>(&text).unwrap().learner, name);
        }
        assert_eq!(LearnerName::default(), LearnerName::Hyperneat);
    }
}
