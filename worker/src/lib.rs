//! The dirloco simulator: one evaluation of a modular robot under a CPG controller.
pub mod body_view;
