//! The body operators as properties: 10⁵ random bodies, each mutated and crossed with the one
//! before, are all valid and all the same when made again from the same seeds.

use learn::body::{BodyOperators, Node, Variation};
use protocol::{Geometry, Layout};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

const BODIES: u64 = 100_000;

/// From seed `seed`: a random body, a mutant of it, and its crossover with `other`.
fn made(
    ops: &BodyOperators,
    seed: u64,
    other: Option<&Node>,
) -> (Node, (Node, Variation), Option<Node>) {
    let geometry = Geometry::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let body = ops.random(&geometry, &mut rng).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    let mutant =
        ops.mutate(&body, &geometry, &mut rng).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    let child = other.map(|o| {
        ops.crossover(&body, o, &geometry, &mut rng).unwrap_or_else(|e| panic!("seed {seed}: {e}"))
    });
    (body, mutant, child)
}

/// What a body must be, checked from the outside: the protocol's own validation and layout,
/// and the limits.
fn assert_valid(tree: &Node, ops: &BodyOperators, what: &str) {
    let body = tree.to_body("property");
    body.validate().unwrap_or_else(|e| panic!("{what}: {e}"));
    Layout::new(&body, &Geometry::default(), Default::default())
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let hinges = body.hinges().len();
    assert!(hinges >= 1 && hinges <= ops.limits.max_hinges, "{what}: {hinges} hinges");
    assert!(body.modules.len() <= ops.limits.max_modules, "{what}: {} modules", body.modules.len());
    assert_eq!(&Node::of_body(&body), tree, "{what}: the body grows back into its tree");
}

#[test]
fn random_bodies_mutants_and_crossovers_are_valid_and_deterministic() {
    let ops = BodyOperators::default();
    let started = std::time::Instant::now();
    let mut previous: Option<Node> = None;
    let mut variations: HashMap<&str, usize> = HashMap::new();
    let mut sizes = 0usize;
    let mut unchanged = 0usize;
    for seed in 0..BODIES {
        let (body, (mutant, variation), child) = made(&ops, seed, previous.as_ref());
        assert_valid(&body, &ops, &format!("random body {seed}"));
        assert_valid(&mutant, &ops, &format!("mutant of {seed} ({})", variation.name()));
        unchanged += usize::from(mutant == body);
        if let Some(child) = &child {
            assert_valid(child, &ops, &format!("crossover of {seed}"));
        }
        // Made again from the same seed, the same, for one in a hundred.
        if seed % 100 == 0 {
            assert_eq!(
                made(&ops, seed, previous.as_ref()),
                (body.clone(), (mutant, variation), child),
                "seed {seed}"
            );
        }
        *variations.entry(variation.name()).or_default() += 1;
        sizes += body.size();
        previous = Some(body);
    }
    eprintln!(
        "{BODIES} bodies in {:.1} s, mean size {:.2}, mutations {variations:?}, {unchanged} unchanged",
        started.elapsed().as_secs_f64(),
        sizes as f64 / BODIES as f64
    );
    // Each of the four mutations is drawn.
    assert_eq!(variations.len(), 4, "{variations:?}");
    assert_eq!(unchanged, 0, "every mutation changes the body");
}
