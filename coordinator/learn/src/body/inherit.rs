//! Lamarckian inheritance for the direct encodings: a parent's learned controllers mapped
//! onto its child's body by the places of the hinges in the tree.
//!
//! A module's id is its slot path from the core and its kind ([`super::Node::to_body`]), so
//! a child's hinge has a counterpart exactly when the parent has a hinge at the same place.
//! What is mapped:
//! - each child hinge with a counterpart takes the counterpart's whole oscillator (w_xy,
//!   w_yx, w_xo, the three biases, the gain);
//! - each coupling between two child hinges takes the parent's coupling between the same two
//!   places, if the parent's hinges there were coupled;
//! - a hinge or coupling without a counterpart gets the values of one uniform draw from the
//!   child's direct encoding (its box, `[direct]`), as the learner's own first samples do.
//!
//! HyperNEAT's CPPN works on any body, so nothing is mapped: the child starts from the
//! parent's CPPNs ([`inheritance`]).

use crate::config::DirectConfig;
use crate::direct::Encoding;
use crate::{Genotype, Inherited, LearnerState};
use protocol::{Body, CpgParams, Layout};
use rand_chacha::ChaCha8Rng;

/// How much of a parent's controller carried over to its child.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Carried {
    pub hinges: usize,
    pub fresh_hinges: usize,
    /// Directed couplings (each pair has two).
    pub couplings: usize,
    pub fresh_couplings: usize,
}

/// `parent` mapped onto the child's `body`; the fresh values are drawn from `rng`.
pub fn map_controller(
    parent: &CpgParams,
    body: &Body,
    layout: &Layout,
    direct: &DirectConfig,
    rng: &mut ChaCha8Rng,
) -> (CpgParams, Carried) {
    let encoding = Encoding::new(body, layout, direct);
    let mut child = encoding.decode(&encoding.sample(rng));
    let mut carried = Carried::default();
    for o in &mut child.oscillators {
        match parent.oscillators.iter().find(|p| p.hinge == o.hinge) {
            Some(p) => {
                *o = p.clone();
                carried.hinges += 1;
            }
            None => carried.fresh_hinges += 1,
        }
    }
    for c in &mut child.couplings {
        match parent.couplings.iter().find(|p| p.from == c.from && p.to == c.to) {
            Some(p) => {
                c.weight = p.weight;
                carried.couplings += 1;
            }
            None => carried.fresh_couplings += 1,
        }
    }
    (child, carried)
}

/// What a child with `body` inherits from its parent's learner, as it was at the end of the
/// parent's infancy (`parent`) with its `best` (genotype, controller), fittest first: on the
/// direct encoding, those controllers mapped onto the child ([`map_controller`], fresh
/// values from `rng`); for HyperNEAT, the best's CPPNs, then the generation the parent's
/// learner had bred next.
pub fn inheritance(
    parent: &LearnerState,
    best: &[(&Genotype, &CpgParams)],
    body: &Body,
    layout: &Layout,
    direct: &DirectConfig,
    rng: &mut ChaCha8Rng,
) -> Result<Inherited, String> {
    if let LearnerState::HyperNeat(population) = parent {
        let mut cppns = Vec::with_capacity(best.len() + population.genomes.len());
        for (genotype, _) in best {
            match genotype {
                Genotype::Cppn(g) => cppns.push(g.clone()),
                Genotype::Direct(_) => return Err("a HyperNEAT run's champion has no CPPN".into()),
            }
        }
        cppns.extend(population.genomes.iter().cloned());
        return Ok(Inherited { controllers: Vec::new(), cppns });
    }
    let controllers =
        best.iter().map(|(_, c)| map_controller(c, body, layout, direct, rng).0).collect();
    Ok(Inherited { controllers, cppns: Vec::new() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Node;
    use protocol::{Geometry, ModuleKind};
    use rand::SeedableRng;

    /// A parent with two legs of a hinge each; its child lost the left leg, kept the right
    /// one, and grew a hinge at the front.
    #[test]
    fn a_child_keeps_the_oscillators_of_the_hinges_in_the_same_places() {
        let mut parent = Node::leaf(ModuleKind::Core, 0);
        parent.attach(&[], 2, Node::leaf(ModuleKind::ActiveHinge, 0));
        parent.attach(&[], 3, Node::leaf(ModuleKind::ActiveHinge, 0));
        let mut child = parent.clone();
        child.detach(&[3]);
        child.attach(&[], 1, Node::leaf(ModuleKind::ActiveHinge, 0));
        let (pb, cb) = (parent.to_body("parent"), child.to_body("child"));
        let layout = |b: &Body| Layout::new(b, &Geometry::default(), Default::default()).unwrap();
        let direct = DirectConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let parent_encoding = Encoding::new(&pb, &layout(&pb), &direct);
        let learned = parent_encoding.decode(&parent_encoding.sample(&mut rng));
        let (mapped, carried) = map_controller(&learned, &cb, &layout(&cb), &direct, &mut rng);
        // The child's hinges in body order: H1 (front, new), H2 (right, kept).
        let ids: Vec<&str> = mapped.oscillators.iter().map(|o| o.hinge.as_str()).collect();
        assert_eq!(ids, ["H1", "H2"]);
        assert_eq!(mapped.oscillators[1], learned.oscillators[0], "H2 is the parent's H2");
        assert_ne!(
            mapped.oscillators[0].w_xy, learned.oscillators[1].w_xy,
            "H1 is new: drawn, not the parent's H3"
        );
        assert_eq!((carried.hinges, carried.fresh_hinges), (1, 1));
        // The parent's H2-H3 coupling has no counterpart; the child's H1-H2 pair is new.
        assert_eq!(carried.couplings, 0);
        assert_eq!(carried.fresh_couplings, mapped.couplings.len());
        // And the child's encoding takes the mapped controller back (up to the rounding of
        // the box's units).
        let child_encoding = Encoding::new(&cb, &layout(&cb), &direct);
        let back = child_encoding
            .decode(&child_encoding.from_unit(&child_encoding.unit_of(&mapped).unwrap()));
        let values = |c: &CpgParams| -> Vec<f64> {
            c.oscillators
                .iter()
                .flat_map(|o| [o.w_xy, o.w_yx, o.w_xo, o.bias_x, o.bias_y, o.bias_o])
                .chain(c.couplings.iter().map(|c| c.weight))
                .collect()
        };
        assert!(
            values(&back)
                .iter()
                .zip(values(&mapped))
                .all(|(a, b)| (a - b).abs() <= 1e-12 * b.abs().max(1.0))
        );
    }
}
