//! The dirloco simulator: one evaluation of a modular robot under a CPG controller.
//!
//! # Layout
//!
//! * [`evaluate`]: the evaluation loop (settle, walk, sample, score): start reading here.
//! * [`physics`]: the rapier3d world of one robot; the only module that knows rapier.
//! * [`cpg`]: the CPG network, integrated exactly between controller updates.
//! * [`servo`]: the velocity-servo law of a hinge.
//! * [`controller`]: random controllers and controller files.
//! * [`oscillation`]: what a controller's CPG commands each hinge to do (`worker cpg`).
//! * [`serve`]: `worker serve`, the Zenoh evaluation server; [`fingerprint`]: what this build
//!   announces of itself.
//! * [`bench`]: the `worker bench` and `worker converge` measurements.
//! * [`body_view`], [`output`]: what the CLI prints and writes.
pub mod bench;
pub mod body_view;
pub mod controller;
pub mod cpg;
pub mod evaluate;
pub mod fingerprint;
pub mod oscillation;
pub mod output;
pub mod physics;
pub mod profile_edit;
pub mod serve;
pub mod servo;
