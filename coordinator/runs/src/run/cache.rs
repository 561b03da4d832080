//! The run's own results, served again: a request equal to one the run has already evaluated
//! (an elite, an unmutated clone, a mutation that left the controller as it was) gets that
//! evaluation's facts without a simulation. Evaluations are deterministic on one build, so
//! they are exactly what the simulation would give again.

use crate::run::EvaluationFacts;
use protocol::{EvaluationRequest, EvaluationResult, Fitness, Validity};
use serde::{Deserialize, Serialize};
use sha3::{Digest, Sha3_256};
use std::collections::BTreeMap;

/// A request's key: SHA3-256 of its postcard encoding (body, controller bits, target and
/// profile). Keeping the whole encoding instead would put kilobytes per evaluation in every
/// checkpoint; two different requests share a key with a chance of about 2^-128.
pub type Key = [u8; 32];

/// What the run keeps of an evaluation: everything but the trajectory's samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Known {
    pub fitness: Option<Fitness>,
    pub validity: Validity,
    pub sim_seconds: f64,
    pub facts: EvaluationFacts,
}

impl Known {
    /// The result as the learner and the CSVs see it, without the trajectory.
    pub fn result(&self) -> EvaluationResult {
        EvaluationResult {
            trajectory: Vec::new(),
            fitness: self.fitness,
            validity: self.validity.clone(),
            sim_seconds: self.sim_seconds,
        }
    }
}

/// Every evaluation a run has simulated, by its request's [`Key`]. Part of the checkpoint,
/// so that a resumed run serves exactly what the uninterrupted one would.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ResultCache {
    known: BTreeMap<Key, Known>,
}

impl ResultCache {
    pub fn key(request: &EvaluationRequest) -> Key {
        // Encoding a request cannot fail (no maps with non-string keys, no unsized data).
        let bytes = postcard::to_stdvec(request).expect("an evaluation request encodes");
        Sha3_256::digest(&bytes).into()
    }

    pub fn get(&self, key: &Key) -> Option<&Known> {
        self.known.get(key)
    }

    pub fn insert(&mut self, key: Key, result: &EvaluationResult, facts: EvaluationFacts) {
        let known = Known {
            fitness: result.fitness,
            validity: result.validity.clone(),
            sim_seconds: result.sim_seconds,
            facts,
        };
        self.known.insert(key, known);
    }

    pub fn is_empty(&self) -> bool {
        self.known.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_tells_apart_one_bit_of_the_controller_and_the_target() {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = protocol::Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let request = EvaluationRequest {
            body: body.clone(),
            controller: sim::controller::random(&body, &layout, 3),
            target_deg: 20.0,
            profile: Default::default(),
        };
        let key = ResultCache::key(&request);
        assert_eq!(key, ResultCache::key(&request.clone()));
        let mut other = request.clone();
        other.controller.oscillators[0].bias_x = other.controller.oscillators[0].bias_x.next_up();
        assert_ne!(key, ResultCache::key(&other));
        let mut zero = request.clone();
        zero.target_deg = 20.0f64.next_down();
        assert_ne!(key, ResultCache::key(&zero));
    }
}
