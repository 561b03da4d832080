//! The body of a modular robot: a tree of modules rooted at the core (MODEL.md §1).
//!
//! A [`Body`] is stored flat, in depth-first order with children sorted by the parent's slot,
//! so that two bodies built from the same tree are equal field by field, and a module's index
//! is a stable name for it (the CPG numbers its oscillators in this order).

use serde::{Deserialize, Serialize};
use std::fmt;

/// The kind of a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ModuleKind {
    /// The core component: the root, holds the controller board. Slots 0-3.
    Core,
    /// A passive brick. Slots 0-3.
    FixedBrick,
    /// A servo-driven hinge. Slots 0 (frame side) and 1 (servo side).
    ActiveHinge,
}

impl ModuleKind {
    /// The number of slots a module of this kind has.
    pub fn slot_count(self) -> u8 {
        match self {
            ModuleKind::Core | ModuleKind::FixedBrick => 4,
            ModuleKind::ActiveHinge => 2,
        }
    }

    /// The name used in Revolve robot files.
    pub fn revolve_name(self) -> &'static str {
        match self {
            ModuleKind::Core => "Core",
            ModuleKind::FixedBrick => "FixedBrick",
            ModuleKind::ActiveHinge => "ActiveHinge",
        }
    }
}

impl fmt::Display for ModuleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.revolve_name())
    }
}

/// One module of a body, with how it attaches to its parent.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Module {
    /// The module's id, unique in the body.
    pub id: String,
    /// What the module is.
    pub kind: ModuleKind,
    /// The index of the parent module in [`Body::modules`]; `None` for the core.
    pub parent: Option<usize>,
    /// The slot on the parent this module attaches to (0 for the core).
    pub parent_slot: u8,
    /// The module's own slot used to attach (0 for the core).
    pub slot: u8,
    /// The rotation about the attachment normal, in degrees, a multiple of 90 in [0, 360).
    pub orientation_deg: u16,
}

/// A validated robot body: the core is `modules[0]`, the rest follow depth-first.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Body {
    /// The robot's name (`spider9`, or the file stem of a robot file).
    pub name: String,
    /// The modules, core first, depth-first, children in increasing parent-slot order.
    pub modules: Vec<Module>,
}

impl Body {
    /// The indices of the active hinges, in module order: the CPG's oscillator order.
    pub fn hinges(&self) -> Vec<usize> {
        (0..self.modules.len())
            .filter(|&i| self.modules[i].kind == ModuleKind::ActiveHinge)
            .collect()
    }

    /// The path of a module from the core, e.g. `Core/0:Leg00Joint/1:Leg00`. It does not
    /// trust the parent links (on an invalid body they may be what is wrong): a cycle ends in `…`.
    pub fn path_of(&self, index: usize) -> String {
        let mut parts = Vec::new();
        let mut at = Some(index);
        while let Some(i) = at.filter(|&i| i < self.modules.len()) {
            if parts.len() > self.modules.len() {
                parts.push("…".to_string());
                break;
            }
            let m = &self.modules[i];
            parts.push(match m.parent {
                Some(_) => format!("{}:{}", m.parent_slot, m.id),
                None => m.id.clone(),
            });
            at = m.parent;
        }
        parts.reverse();
        parts.join("/")
    }

    /// Checks the invariants every [`Body`] must hold, whatever its source (a file, a message).
    pub fn validate(&self) -> Result<(), BodyError> {
        let err = |index: usize, kind| BodyError {
            source_name: self.name.clone(),
            module: Some(self.modules[index].id.clone()),
            path: Some(self.path_of(index)),
            line: None,
            index: Some(index),
            kind,
        };
        if self.modules.is_empty() {
            return Err(BodyError::whole(&self.name, BodyErrorKind::NoCore));
        }
        let mut taken: Vec<Vec<bool>> =
            self.modules.iter().map(|m| vec![false; m.kind.slot_count() as usize]).collect();
        let mut ids = std::collections::HashSet::new();
        for (i, m) in self.modules.iter().enumerate() {
            if !ids.insert(m.id.as_str()) {
                return Err(err(i, BodyErrorKind::DuplicateId(m.id.clone())));
            }
            if m.orientation_deg % 90 != 0 || m.orientation_deg >= 360 {
                return Err(err(i, BodyErrorKind::BadOrientation(m.orientation_deg.to_string())));
            }
            match (i, m.parent, m.kind) {
                (0, None, ModuleKind::Core) => continue,
                (0, _, _) => return Err(err(i, BodyErrorKind::NoCore)),
                (_, _, ModuleKind::Core) => return Err(err(i, BodyErrorKind::SecondCore)),
                (_, None, _) => return Err(err(i, BodyErrorKind::NotATree)),
                // Depth-first order puts every parent before its children, which also rules out cycles.
                (_, Some(p), _) if p >= i => return Err(err(i, BodyErrorKind::NotATree)),
                _ => {}
            }
            let p = m.parent.expect("checked above");
            let parent_kind = self.modules[p].kind;
            if m.parent_slot >= parent_kind.slot_count() {
                return Err(err(
                    i,
                    BodyErrorKind::SlotOutOfRange { slot: m.parent_slot as i64, of: parent_kind },
                ));
            }
            if m.slot >= m.kind.slot_count() {
                return Err(err(
                    i,
                    BodyErrorKind::SlotOutOfRange { slot: m.slot as i64, of: m.kind },
                ));
            }
            if std::mem::replace(&mut taken[p][m.parent_slot as usize], true) {
                return Err(err(
                    i,
                    BodyErrorKind::SlotTaken {
                        slot: m.parent_slot,
                        parent: self.modules[p].id.clone(),
                    },
                ));
            }
            taken[i][m.slot as usize] = true;
        }
        Ok(())
    }
}

/// What is wrong with a body.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BodyErrorKind {
    #[error("the file is not valid YAML: {0}")]
    Yaml(String),
    #[error("the file is not a valid body: {0}")]
    Json(String),
    #[error("expected {expected} for `{field}`, found {found}")]
    BadField { field: String, expected: String, found: String },
    #[error("missing field `{0}`")]
    MissingField(String),
    #[error("unknown module type `{0}` (supported: Core, CoreComponent, FixedBrick, ActiveHinge)")]
    UnknownType(String),
    #[error("slot {slot} is out of range for a {of} (slots 0-{})", of.slot_count() - 1)]
    SlotOutOfRange { slot: i64, of: ModuleKind },
    #[error("slot {slot} of `{parent}` is already taken")]
    SlotTaken { slot: u8, parent: String },
    #[error("duplicate module id `{0}`")]
    DuplicateId(String),
    #[error("not a tree: every module but the core needs exactly one parent listed before it")]
    NotATree,
    #[error("the body must start with exactly one core module")]
    NoCore,
    #[error("a second core module; only the root may be a core")]
    SecondCore,
    #[error("bad orientation `{0}`: it must be a whole multiple of 90 degrees")]
    BadOrientation(String),
    #[error("the module's slot faces up or down; only planar bodies are supported")]
    NotPlanar,
    #[error("the module occupies grid cell ({}, {}), already taken by `{other}`", cell[0], cell[1])]
    Overlap { cell: [i32; 2], other: String },
    #[error("no built-in robot and no file named `{0}` (built-in robots: {1})")]
    UnknownRobot(String, String),
    #[error("cannot read the file: {0}")]
    Io(String),
}

/// An error in a body, saying where: the file or robot, and the module by id and path.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyError {
    /// The file or robot name the body came from.
    pub source_name: String,
    /// The id of the offending module, when one is to blame.
    pub module: Option<String>,
    /// The module's path from the core, e.g. `Core/0:Leg00Joint`.
    pub path: Option<String>,
    /// The line in the file, when the body came from a file.
    pub line: Option<usize>,
    /// The index of the offending module in [`Body::modules`], when one is to blame.
    pub index: Option<usize>,
    /// What is wrong.
    pub kind: BodyErrorKind,
}

impl BodyError {
    /// An error about the body as a whole.
    pub fn whole(source_name: &str, kind: BodyErrorKind) -> Self {
        BodyError {
            source_name: source_name.to_string(),
            module: None,
            path: None,
            line: None,
            index: None,
            kind,
        }
    }
}

impl fmt::Display for BodyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source_name)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        match (&self.module, &self.path) {
            (Some(id), Some(path)) => write!(f, ": module `{id}` (at {path})")?,
            (Some(id), None) => write!(f, ": module `{id}`")?,
            (None, Some(path)) => write!(f, ": at {path}")?,
            (None, None) => {}
        }
        write!(f, ": {}", self.kind)
    }
}

impl std::error::Error for BodyError {}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(id: &str, kind: ModuleKind, parent: Option<usize>, parent_slot: u8) -> Module {
        Module { id: id.into(), kind, parent, parent_slot, slot: 0, orientation_deg: 0 }
    }

    #[test]
    fn a_slot_cannot_be_used_twice() {
        let body = Body {
            name: "t".into(),
            modules: vec![
                m("Core", ModuleKind::Core, None, 0),
                m("A", ModuleKind::ActiveHinge, Some(0), 2),
                m("B", ModuleKind::ActiveHinge, Some(0), 2),
            ],
        };
        let e = body.validate().unwrap_err();
        assert_eq!(e.module.as_deref(), Some("B"));
        assert!(matches!(e.kind, BodyErrorKind::SlotTaken { slot: 2, .. }), "{e}");
    }

    #[test]
    fn broken_parent_links_are_not_a_tree() {
        for parent in [Some(2), Some(1), None, Some(99)] {
            let body = Body {
                name: "t".into(),
                modules: vec![
                    m("Core", ModuleKind::Core, None, 0),
                    m("A", ModuleKind::FixedBrick, parent, 1),
                    m("B", ModuleKind::FixedBrick, Some(0), 2),
                ],
            };
            let e = body.validate().unwrap_err();
            assert_eq!(e.kind, BodyErrorKind::NotATree, "{parent:?}: {e}");
            assert_eq!(e.module.as_deref(), Some("A"));
        }
        let empty = Body { name: "t".into(), modules: vec![] };
        assert_eq!(empty.validate().unwrap_err().kind, BodyErrorKind::NoCore);
        let headless =
            Body { name: "t".into(), modules: vec![m("B", ModuleKind::FixedBrick, None, 0)] };
        assert_eq!(headless.validate().unwrap_err().kind, BodyErrorKind::NoCore);
    }

    #[test]
    fn the_slot_facing_the_parent_is_taken() {
        let body = Body {
            name: "t".into(),
            modules: vec![
                m("Core", ModuleKind::Core, None, 0),
                m("H", ModuleKind::ActiveHinge, Some(0), 0),
                m("B", ModuleKind::FixedBrick, Some(1), 0),
            ],
        };
        let e = body.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "t: module `B` (at Core/0:H/0:B): slot 0 of `H` is already taken"
        );
    }
}
