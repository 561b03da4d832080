//! The body genotype: the paper's module tree, each child at a slot of its parent, and the
//! [`Body`] it grows into. A module is named by its slot path from the core, which operators
//! keep wherever they do not move a subtree, so a child's hinge can be matched with its
//! parent's by place.

use protocol::{Body, Geometry, Layout, Module, ModuleKind};
use serde::{Deserialize, Serialize};

/// A module and the subtrees attached to its slots.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Node {
    pub kind: ModuleKind,
    /// The module's own slot it attaches with (0 for the core, and for every grown module).
    pub slot: u8,
    /// The rotation about the attachment normal, a multiple of 90 in [0, 360).
    pub orientation_deg: u16,
    /// `(slot of this module, child)`, in increasing slot order.
    pub children: Vec<(u8, Node)>,
}

/// A module's place: the parent slots on the way from the core (empty for the core).
pub type Path = Vec<u8>;

impl Node {
    /// A module without children, attached with its slot 0.
    pub fn leaf(kind: ModuleKind, orientation_deg: u16) -> Node {
        Node { kind, slot: 0, orientation_deg, children: Vec::new() }
    }

    /// The number of modules in this subtree.
    pub fn size(&self) -> usize {
        1 + self.children.iter().map(|(_, c)| c.size()).sum::<usize>()
    }

    /// The number of hinges in this subtree.
    pub fn hinges(&self) -> usize {
        usize::from(self.kind == ModuleKind::ActiveHinge)
            + self.children.iter().map(|(_, c)| c.hinges()).sum::<usize>()
    }

    /// Every module's path, depth first, children in slot order: the body's module order.
    pub fn paths(&self) -> Vec<Path> {
        let mut out = Vec::new();
        self.collect_paths(&mut Vec::new(), &mut out);
        out
    }

    fn collect_paths(&self, here: &mut Path, out: &mut Vec<Path>) {
        out.push(here.clone());
        for (slot, child) in &self.children {
            here.push(*slot);
            child.collect_paths(here, out);
            here.pop();
        }
    }

    pub fn get(&self, path: &[u8]) -> Option<&Node> {
        match path.split_first() {
            None => Some(self),
            Some((slot, rest)) => {
                self.children.iter().find(|(s, _)| s == slot).and_then(|(_, c)| c.get(rest))
            }
        }
    }

    pub fn get_mut(&mut self, path: &[u8]) -> Option<&mut Node> {
        match path.split_first() {
            None => Some(self),
            Some((slot, rest)) => {
                self.children.iter_mut().find(|(s, _)| s == slot).and_then(|(_, c)| c.get_mut(rest))
            }
        }
    }

    /// The slots of this module a child may take: not the one it attaches with, not taken.
    pub fn free_slots(&self, is_core: bool) -> Vec<u8> {
        (0..self.kind.slot_count())
            .filter(|&s| (is_core || s != self.slot) && self.children.iter().all(|(t, _)| *t != s))
            .collect()
    }

    /// Every free slot of the tree, as (module path, slot), in module order.
    pub fn all_free_slots(&self) -> Vec<(Path, u8)> {
        self.paths()
            .into_iter()
            .flat_map(|p| {
                self.get(&p)
                    .expect("a path of the tree")
                    .free_slots(p.is_empty())
                    .into_iter()
                    .map(move |s| (p.clone(), s))
            })
            .collect()
    }

    /// Attaches `child` at `slot` of the module at `path`, keeping the slot order.
    pub fn attach(&mut self, path: &[u8], slot: u8, child: Node) {
        let parent = self.get_mut(path).expect("a path of the tree");
        let at = parent.children.partition_point(|(s, _)| *s < slot);
        parent.children.insert(at, (slot, child));
    }

    /// Detaches the subtree at `path` (not the core) and returns it.
    pub fn detach(&mut self, path: &[u8]) -> Node {
        let (slot, parent) = path.split_last().expect("not the core");
        let parent = self.get_mut(parent).expect("a path of the tree");
        let at = parent.children.iter().position(|(s, _)| s == slot).expect("a path of the tree");
        parent.children.remove(at).1
    }

    /// The tree of a body (whose module order is depth first with children in slot order).
    pub fn of_body(body: &Body) -> Node {
        fn build(body: &Body, i: usize) -> Node {
            let m = &body.modules[i];
            let mut children: Vec<(u8, Node)> = (i + 1..body.modules.len())
                .filter(|&j| body.modules[j].parent == Some(i))
                .map(|j| (body.modules[j].parent_slot, build(body, j)))
                .collect();
            children.sort_by_key(|(s, _)| *s);
            Node { kind: m.kind, slot: m.slot, orientation_deg: m.orientation_deg, children }
        }
        build(body, 0)
    }

    /// The body this tree grows into, named `name`. Module ids are the kind's letter and the
    /// slot path: `Core`, `H0`, `B0_1` …
    pub fn to_body(&self, name: &str) -> Body {
        let mut modules = Vec::with_capacity(self.size());
        self.push_modules(None, 0, &mut String::new(), &mut modules);
        Body { name: name.to_string(), modules }
    }

    fn push_modules(
        &self,
        parent: Option<usize>,
        parent_slot: u8,
        path: &mut String,
        out: &mut Vec<Module>,
    ) {
        let id = match (parent, self.kind) {
            (None, _) => "Core".to_string(),
            (Some(_), ModuleKind::ActiveHinge) => format!("H{path}"),
            (Some(_), _) => format!("B{path}"),
        };
        let index = out.len();
        out.push(Module {
            id,
            kind: self.kind,
            parent,
            parent_slot,
            slot: self.slot,
            orientation_deg: self.orientation_deg,
        });
        for (slot, child) in &self.children {
            let before = path.len();
            if !path.is_empty() {
                path.push('_');
            }
            path.push_str(&slot.to_string());
            child.push_modules(Some(index), *slot, path, out);
            path.truncate(before);
        }
    }
}

/// The bounds a body must keep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyLimits {
    /// At most this many modules, the core included. The defaults (33, 16) are the least
    /// that admit all nine hand-made robots (gecko17 and spider17 have 33 modules, babyC,
    /// gecko17 and spider17 16 hinges), so evolved bodies are compared with them like for
    /// like; evolutions before issue 34 wrote 20 and 10 into their evolve.toml.
    pub max_modules: usize,
    /// At most this many active hinges (each is one oscillator, so it sets the learner's
    /// dimension).
    pub max_hinges: usize,
}

impl Default for BodyLimits {
    fn default() -> Self {
        BodyLimits { max_modules: 33, max_hinges: 16 }
    }
}

impl BodyLimits {
    /// The most modules a body may be allowed: three times the largest hand-made robot (33).
    /// The simulator and the learners are meant for the paper's modular robots; past this a
    /// body's growth alone takes seconds (551 modules: 0.37 s, 2,557: 23 s, issue 43) and
    /// each hinge is a dimension of the learner.
    pub const MOST_MODULES: usize = 100;
    /// The most hinges a body may be allowed: three times the most of a hand-made robot (16).
    pub const MOST_HINGES: usize = 48;

    /// Refuses limits beyond what the simulator is meant for, naming the bound.
    pub fn validate(&self) -> Result<(), String> {
        if self.max_modules > Self::MOST_MODULES || self.max_hinges > Self::MOST_HINGES {
            return Err(format!(
                "max_modules {} and max_hinges {}: the simulator is meant for bodies of at most {} modules and {} hinges (three times the largest hand-made robot)",
                self.max_modules,
                self.max_hinges,
                Self::MOST_MODULES,
                Self::MOST_HINGES
            ));
        }
        Ok(())
    }
}

/// Why a tree is not a body evolution may keep.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Unfit {
    #[error("{0}")]
    Body(String),
    #[error("{0} modules, more than the limit of {1}")]
    TooManyModules(usize, usize),
    #[error("{0} hinges, more than the limit of {1}")]
    TooManyHinges(usize, usize),
    #[error("no active hinge: nothing to learn")]
    NoHinge,
}

impl Node {
    /// Whether the tree is a body evolution may keep: a valid tree, within `limits`, with a
    /// hinge, that lays out flat with no two modules in one grid cell of `geometry`.
    pub fn check(&self, limits: &BodyLimits, geometry: &Geometry) -> Result<Layout, Unfit> {
        let (size, hinges) = (self.size(), self.hinges());
        if size > limits.max_modules {
            return Err(Unfit::TooManyModules(size, limits.max_modules));
        }
        if hinges > limits.max_hinges {
            return Err(Unfit::TooManyHinges(hinges, limits.max_hinges));
        }
        if hinges == 0 {
            return Err(Unfit::NoHinge);
        }
        let body = self.to_body("check");
        body.validate().map_err(|e| Unfit::Body(e.to_string()))?;
        // The coupling rule does not change where modules sit.
        Layout::new(&body, geometry, Default::default()).map_err(|e| Unfit::Body(e.to_string()))
    }
}

/// What makes two bodies the same robot: every module's kind, grid cell and its parent's
/// cell, and each hinge's axis, as laid out (a brick's turn, which moves nothing, is not in
/// it; a mirrored or rotated body is another robot, since targets are relative to the
/// starting heading). Two trees with equal keys are one body to selection.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LayoutKey(Vec<KeyModule>);

/// A module in a [`LayoutKey`]: its kind, its grid cell, its parent's cell and its hinge axis.
type KeyModule = (u8, [i32; 2], [i32; 2], [i8; 3]);

impl LayoutKey {
    pub fn of(tree: &Node, layout: &Layout) -> LayoutKey {
        let body = tree.to_body("key");
        let mut key: Vec<_> = body
            .modules
            .iter()
            .zip(&layout.modules)
            .map(|(m, l)| {
                let parent = m.parent.map_or([i32::MIN; 2], |p| layout.modules[p].grid);
                // Axes are along x, y or z (quarter turns): rounding is exact.
                let axis = l.joint.as_ref().map_or([0; 3], |j| j.axis.map(|a| a.round() as i8));
                (m.kind as u8, l.grid, parent, axis)
            })
            .collect();
        key.sort();
        LayoutKey(key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_robot_file_is_its_own_tree() {
        for name in protocol::robot_file::builtin_names() {
            let body = protocol::robot_file::builtin(name).unwrap();
            let tree = Node::of_body(&body);
            let grown = tree.to_body(name);
            assert_eq!(grown.modules.len(), body.modules.len(), "{name}");
            for (a, b) in grown.modules.iter().zip(&body.modules) {
                assert_eq!(
                    (a.kind, a.parent, a.parent_slot, a.slot, a.orientation_deg),
                    (b.kind, b.parent, b.parent_slot, b.slot, b.orientation_deg),
                    "{name}"
                );
            }
            assert_eq!(Node::of_body(&grown), tree);
            let layout = Layout::new(&body, &Geometry::default(), Default::default()).unwrap();
            assert_eq!(
                Layout::new(&grown, &Geometry::default(), Default::default()).unwrap().modules,
                layout.modules,
                "{name}"
            );
        }
    }

    #[test]
    fn ids_are_slot_paths_and_paths_are_module_order() {
        let mut tree = Node::leaf(ModuleKind::Core, 0);
        tree.attach(&[], 2, Node::leaf(ModuleKind::ActiveHinge, 90));
        tree.attach(&[2], 1, Node::leaf(ModuleKind::FixedBrick, 0));
        tree.attach(&[], 0, Node::leaf(ModuleKind::FixedBrick, 0));
        let body = tree.to_body("t");
        let ids: Vec<&str> = body.modules.iter().map(|m| m.id.as_str()).collect();
        assert_eq!(ids, ["Core", "B0", "H2", "B2_1"]);
        assert_eq!(tree.paths(), vec![vec![], vec![0], vec![2], vec![2, 1]]);
        assert!(
            tree.get(&[2]).unwrap().free_slots(false).is_empty(),
            "a hinge has one slot for a child"
        );
        assert_eq!(tree.get(&[]).unwrap().free_slots(true), vec![1, 3]);
        assert_eq!(tree.detach(&[2]).size(), 2);
        assert_eq!(
            tree.check(&BodyLimits::default(), &Geometry::default()).unwrap_err(),
            Unfit::NoHinge
        );
    }

    #[test]
    fn the_default_limits_admit_every_hand_made_robot() {
        for name in protocol::robot_file::builtin_names() {
            let tree = Node::of_body(&protocol::robot_file::builtin(name).unwrap());
            if let Err(why) = tree.check(&BodyLimits::default(), &Geometry::default()) {
                panic!("{name} does not fit the default limits: {why}");
            }
        }
        let smaller = BodyLimits { max_modules: 32, ..Default::default() };
        assert!(
            protocol::robot_file::builtin_names().iter().any(|n| Node::of_body(
                &protocol::robot_file::builtin(n).unwrap()
            )
            .check(&smaller, &Geometry::default())
            .is_err()),
            "the limits are the least that admit all nine"
        );
    }

    #[test]
    fn a_layout_key_ignores_a_leaf_bricks_turn_but_not_a_hinges_or_a_mirror() {
        let key = |t: &Node| {
            LayoutKey::of(t, &t.check(&BodyLimits::default(), &Geometry::default()).unwrap())
        };
        let mut a = Node::leaf(ModuleKind::Core, 0);
        a.attach(&[], 2, Node::leaf(ModuleKind::ActiveHinge, 0));
        a.attach(&[2], 1, Node::leaf(ModuleKind::FixedBrick, 0));
        let mut turned_brick = a.clone();
        turned_brick.get_mut(&[2, 1]).unwrap().orientation_deg = 90;
        assert_ne!(turned_brick, a);
        assert_eq!(key(&turned_brick), key(&a));
        let mut turned_hinge = a.clone();
        turned_hinge.get_mut(&[2]).unwrap().orientation_deg = 90;
        assert_ne!(key(&turned_hinge), key(&a));
        let mut mirrored = Node::leaf(ModuleKind::Core, 0);
        mirrored.attach(&[], 3, Node::leaf(ModuleKind::ActiveHinge, 0));
        mirrored.attach(&[3], 1, Node::leaf(ModuleKind::FixedBrick, 0));
        assert_ne!(key(&mirrored), key(&a));
    }
}
