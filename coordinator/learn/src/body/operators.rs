//! The variation of bodies: a random body grown from the core, mutation, and subtree
//! crossover (the paper's babies). Every operator returns a body that passes
//! [`Node::check`], drawing only from the generator it is given; one whose every try within
//! the bound fails says so instead.

use super::tree::{BodyLimits, Node, Path};
use protocol::{Geometry, ModuleKind};
use rand::Rng;
use rand::seq::IndexedRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How bodies are varied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyOperators {
    pub limits: BodyLimits,
    /// The chance that a module added by growth or mutation is a hinge rather than a brick.
    pub hinge_share: f64,
    /// A random body has at least this many modules, the core included (and at most
    /// `limits.max_modules`).
    pub min_modules: usize,
    /// The most modules one add-mutation attaches (a small subtree).
    pub max_added: usize,
    /// Tries an operator makes before it says it cannot.
    pub attempts: usize,
}

impl Default for BodyOperators {
    fn default() -> Self {
        BodyOperators {
            limits: BodyLimits::default(),
            hinge_share: 0.5,
            min_modules: 4,
            max_added: 3,
            attempts: 100,
        }
    }
}

/// What an operator did, for the CSV of bodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Variation {
    Random,
    /// A module or small subtree attached to a free slot.
    AddSubtree,
    /// A subtree (not the core) removed.
    RemoveSubtree,
    /// A brick become a hinge, or a hinge a brick.
    SwapKind,
    /// A module turned by 90° about its attachment.
    Rotate,
    /// A subtree of the first parent replaced by one of the second's.
    Crossover,
}

impl Variation {
    pub const MUTATIONS: [Variation; 4] =
        [Variation::AddSubtree, Variation::RemoveSubtree, Variation::SwapKind, Variation::Rotate];

    pub fn name(self) -> &'static str {
        match self {
            Variation::Random => "random",
            Variation::AddSubtree => "add_subtree",
            Variation::RemoveSubtree => "remove_subtree",
            Variation::SwapKind => "swap_kind",
            Variation::Rotate => "rotate",
            Variation::Crossover => "crossover",
        }
    }
}

/// An operator that found no valid body within its tries.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{operator}: no valid body in {attempts} tries (the last: {last})")]
pub struct CannotVary {
    pub operator: &'static str,
    pub attempts: usize,
    pub last: String,
}

const ORIENTATIONS: [u16; 4] = [0, 90, 180, 270];

impl BodyOperators {
    pub fn validate(&self) -> Result<(), String> {
        let l = &self.limits;
        if l.max_modules < 2 || l.max_hinges < 1 {
            return Err(format!(
                "a body needs room for the core and a hinge: max_modules {} (at least 2), max_hinges {} (at least 1)",
                l.max_modules, l.max_hinges
            ));
        }
        l.validate()?;
        if !(self.min_modules >= 2 && self.min_modules <= l.max_modules) {
            return Err(format!(
                "min_modules {} must be in [2, max_modules = {}]",
                self.min_modules, l.max_modules
            ));
        }
        if !(self.hinge_share > 0.0 && self.hinge_share <= 1.0) {
            return Err(format!("hinge_share {} must be in (0, 1]", self.hinge_share));
        }
        if self.max_added < 1 || self.attempts < 1 {
            return Err(format!(
                "max_added ({}) and attempts ({}) must be at least 1",
                self.max_added, self.attempts
            ));
        }
        Ok(())
    }

    fn module(&self, rng: &mut ChaCha8Rng) -> Node {
        let kind = if rng.random_bool(self.hinge_share) {
            ModuleKind::ActiveHinge
        } else {
            ModuleKind::FixedBrick
        };
        Node::leaf(kind, *ORIENTATIONS.choose(rng).expect("four"))
    }

    /// Tries `attempt` until it gives a body that passes the check.
    fn retry(
        &self,
        operator: &'static str,
        geometry: &Geometry,
        rng: &mut ChaCha8Rng,
        mut attempt: impl FnMut(&mut ChaCha8Rng) -> Option<Node>,
    ) -> Result<Node, CannotVary> {
        let mut last = "no candidate".to_string();
        for _ in 0..self.attempts {
            match attempt(rng) {
                None => last = "nothing to change".to_string(),
                Some(tree) => match tree.check(&self.limits, geometry) {
                    Ok(_) => return Ok(tree),
                    Err(why) => last = why.to_string(),
                },
            }
        }
        Err(CannotVary { operator, attempts: self.attempts, last })
    }

    /// Attaches up to `count` random modules, one at a time, each at a random free slot where
    /// it keeps the tree flat and its cells apart; a module that does not fit is not kept.
    fn grow(&self, tree: &mut Node, count: usize, geometry: &Geometry, rng: &mut ChaCha8Rng) {
        let mut added = 0;
        for _ in 0..count * 8 {
            if added == count {
                break;
            }
            let free = tree.all_free_slots();
            let Some((path, slot)) = free.choose(rng).cloned() else { break };
            let module = self.module(rng);
            tree.attach(&path, slot, module);
            let fits = match tree.check(&self.limits, geometry) {
                Ok(_) | Err(super::tree::Unfit::NoHinge) => true,
                Err(_) => false,
            };
            if fits {
                added += 1;
            } else {
                let mut at = path.clone();
                at.push(slot);
                tree.detach(&at);
            }
        }
    }

    /// A random body: from the core, a random number of modules in
    /// [`min_modules`, `max_modules`] attached at random free slots.
    pub fn random(&self, geometry: &Geometry, rng: &mut ChaCha8Rng) -> Result<Node, CannotVary> {
        self.retry("random body", geometry, rng, |rng| {
            let size = rng.random_range(self.min_modules..=self.limits.max_modules);
            let mut tree = Node::leaf(ModuleKind::Core, 0);
            self.grow(&mut tree, size - 1, geometry, rng);
            Some(tree)
        })
    }

    /// One mutation of `parent`, of a kind drawn uniformly: what it made, and which kind.
    pub fn mutate(
        &self,
        parent: &Node,
        geometry: &Geometry,
        rng: &mut ChaCha8Rng,
    ) -> Result<(Node, Variation), CannotVary> {
        let mut kind = Variation::Random;
        let child = self.retry("mutation", geometry, rng, |rng| {
            kind = *Variation::MUTATIONS.choose(rng).expect("four");
            let mut tree = parent.clone();
            let modules: Vec<Path> = tree.paths().into_iter().skip(1).collect();
            match kind {
                Variation::AddSubtree => {
                    let before = tree.size();
                    let count = rng.random_range(1..=self.max_added);
                    self.grow(&mut tree, count, geometry, rng);
                    (tree.size() > before).then_some(tree)
                }
                Variation::RemoveSubtree => {
                    let path = modules.choose(rng)?;
                    tree.detach(path);
                    Some(tree)
                }
                Variation::SwapKind => {
                    // A brick becomes a hinge only if no child would lose its slot (a hinge
                    // has slots 0 and 1 only).
                    let swappable: Vec<&Path> = modules
                        .iter()
                        .filter(|p| {
                            let n = tree.get(p).expect("a path of the tree");
                            n.kind == ModuleKind::ActiveHinge
                                || n.children.iter().all(|(s, _)| *s < 2 && *s != n.slot)
                        })
                        .collect();
                    let node = tree.get_mut(swappable.choose(rng)?).expect("a path of the tree");
                    node.kind = if node.kind == ModuleKind::ActiveHinge {
                        ModuleKind::FixedBrick
                    } else {
                        ModuleKind::ActiveHinge
                    };
                    Some(tree)
                }
                Variation::Rotate => {
                    let node = tree.get_mut(modules.choose(rng)?).expect("a path of the tree");
                    let turn = *[90, 180, 270].choose(rng).expect("three");
                    node.orientation_deg = (node.orientation_deg + turn) % 360;
                    Some(tree)
                }
                Variation::Random | Variation::Crossover => unreachable!("not a mutation"),
            }
        })?;
        Ok((child, kind))
    }

    /// The first parent with one of its subtrees (not the core) replaced by one of the
    /// second's, attached at the same slot.
    pub fn crossover(
        &self,
        first: &Node,
        second: &Node,
        geometry: &Geometry,
        rng: &mut ChaCha8Rng,
    ) -> Result<Node, CannotVary> {
        let here: Vec<Path> = first.paths().into_iter().skip(1).collect();
        let there: Vec<Path> = second.paths().into_iter().skip(1).collect();
        self.retry("crossover", geometry, rng, |rng| {
            let (at, from) = (here.choose(rng)?, there.choose(rng)?);
            let mut child = first.clone();
            let graft = second.get(from).expect("a path of the tree").clone();
            *child.get_mut(at).expect("a path of the tree") = graft;
            Some(child)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_random_body_keeps_its_limits_and_has_a_hinge() {
        let ops = BodyOperators::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..200 {
            let tree = ops.random(&Geometry::default(), &mut rng).unwrap();
            assert!(
                tree.size() >= 2
                    && tree.size() <= ops.limits.max_modules
                    && tree.hinges() >= 1
                    && tree.hinges() <= ops.limits.max_hinges
            );
        }
    }

    #[test]
    fn an_operator_that_cannot_says_so() {
        // Room for the core and one module, which is nearly never a hinge: no body has one.
        let ops = BodyOperators {
            min_modules: 2,
            limits: BodyLimits { max_modules: 2, max_hinges: 1 },
            hinge_share: 1e-9,
            attempts: 5,
            ..Default::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let e = ops.random(&Geometry::default(), &mut rng).unwrap_err();
        assert_eq!(e.operator, "random body");
        assert!(
            e.to_string().contains("no valid body in 5 tries (the last: no active hinge"),
            "{e}"
        );
    }
}
