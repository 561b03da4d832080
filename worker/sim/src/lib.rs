//! The dirloco simulator as a library: one evaluation of a modular robot under a CPG
//! controller, with no network and no command line. `worker` serves it over Zenoh and the
//! coordinator's in-process evaluator calls [`simulate`] directly.
//!
//! # Layout
//!
//! * [`evaluate`]: the evaluation loop (settle, walk, sample, score): start reading here.
//! * [`physics`]: the rapier3d world of one robot; the only module that knows rapier.
//! * [`cpg`]: the CPG network, integrated exactly between controller updates.
//! * [`servo`]: the velocity-servo law of a hinge.
//! * [`controller`]: random controllers and controller files.
//! * [`cpu`]: a thread's and the process's CPU time (what a job costs a worker, whatever
//!   else shares its cores; what the benchmarks time).
//! * [`oscillation`]: what a controller's CPG commands each hinge to do (`worker cpg`).
//! * [`fingerprint`]: what this build announces of itself; `build.rs` digests every source
//!   the simulator is built from (this crate's, the protocol's, the patched rapier's).
pub mod controller;
pub mod cpg;
pub mod cpu;
pub mod evaluate;
pub mod fingerprint;
pub mod oscillation;
pub mod physics;
pub mod servo;

use protocol::{EvaluationRequest, EvaluationResult, Validity};
use std::sync::Arc;

/// What a worker does with a request. The real one is [`simulate`]; benchmarks of the
/// dispatch path plug in one that does nothing.
pub type Simulator = Arc<dyn Fn(&EvaluationRequest) -> EvaluationResult + Send + Sync>;

/// The real simulation, with a request the simulator refuses (a bad body, say) answered as an
/// invalid result that says why, as the in-process evaluator does.
pub fn simulate(request: &EvaluationRequest) -> EvaluationResult {
    match evaluate::evaluate(request) {
        Ok(result) => result,
        Err(e) => EvaluationResult {
            trajectory: Vec::new(),
            fitness: None,
            validity: Validity::Invalid(format!("the request was refused: {e}")),
            sim_seconds: 0.0,
        },
    }
}

/// A simulation that does nothing, for measuring the dispatch path: it answers at once with
/// a result as large as a real one (a trajectory of the same length, all zeros).
pub fn noop(request: &EvaluationRequest) -> EvaluationResult {
    let t = &request.profile.timing;
    let samples =
        (t.duration_seconds * t.sample_hz as f64) as usize + 1 + request.profile.path_steps().len();
    let zero = protocol::Sample { t: 0.0, x: 0.0, y: 0.0, z: 0.0, heading: 0.0 };
    EvaluationResult {
        trajectory: vec![zero; samples],
        fitness: Some(protocol::Fitness {
            delta: 0.0,
            dist_projection: 0.0,
            penalty: 0.0,
            length_tra: 0.0,
            fitness: 0.0,
        }),
        validity: Validity::Valid,
        sim_seconds: t.duration_seconds,
    }
}

/// The simulator and the fingerprint that goes with it: the real physics and this build's
/// fingerprint, or with `no_op` [`noop`] and a fingerprint no real worker shows, so that its
/// results can never be mixed with real ones.
pub fn simulation(no_op: bool) -> (Simulator, protocol::Fingerprint) {
    if no_op {
        (Arc::new(noop), crate::fingerprint::of_noop())
    } else {
        (Arc::new(simulate), crate::fingerprint::of_build())
    }
}
