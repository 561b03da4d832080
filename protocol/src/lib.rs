//! The shared vocabulary of dirloco, the API boundary between the learner and the simulator.
//!
//! # Brief overview
//!
//! * [`body`]: a robot's module tree ([`Body`]), validated; [`revolve`] reads the original
//!   robot files and [`robot_file`] this project's format and the nine built-in robots.
//! * [`layout`]: where each module sits at rest, each hinge's joint, the module grid and the
//!   coupled hinge pairs.
//! * [`controller`]: the CPG's parameters ([`CpgParams`]), also the controller file format.
//! * [`profile`]: every simulation setting ([`SimProfile`]), versioned; [`settings`]: `--set
//!   key=value` on it or any settings struct.
//! * [`fitness`]: the directed-locomotion fitness, Eq. 1-5 of the paper.
//! * [`evaluation`]: what a worker is asked ([`EvaluationRequest`]) and answers
//!   ([`EvaluationResult`]).
//! * [`wire`]: those as postcard messages with a protocol version ([`wire::Job`],
//!   [`wire::JobResult`]); [`keys`]: the Zenoh key space they travel on; [`fingerprint`]:
//!   what a build announces of itself, so that mixed builds are refused.
//!
//! This crate knows nothing of rapier or zenoh: it is data and pure functions.

pub mod body;
pub mod controller;
pub mod evaluation;
pub mod files;
pub mod fingerprint;
pub mod fitness;
pub mod fnv;
pub mod keys;
pub mod layout;
pub mod profile;
pub mod revolve;
pub mod robot_file;
pub mod settings;
pub mod stats;
pub mod wire;

pub use body::{Body, BodyError, BodyErrorKind, Module, ModuleKind};
pub use controller::{ControllerError, Coupling, CpgParams, Oscillator};
pub use evaluation::{EvaluationRequest, EvaluationResult, Sample, Validity};
pub use fingerprint::Fingerprint;
pub use fitness::{Fitness, FitnessSettings};
pub use layout::{CouplingRule, Geometry, Layout};
pub use profile::{JointModel, SimProfile};
