use super::*;
use rand::SeedableRng;

fn conn(innovation: u32, from: u32, to: u32, weight: f64) -> ConnectionGene {
    ConnectionGene { innovation, from, to, weight, enabled: true }
}

fn bare(connections: Vec<ConnectionGene>) -> Genome {
    let mut g = Genome::initial(&mut ChaCha8Rng::seed_from_u64(0), &MutationConfig::default());
    g.connections = connections;
    g
}

#[test]
fn the_initial_genome_is_fully_connected_with_shared_innovations() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let a = Genome::initial(&mut rng, &MutationConfig::default());
    let b = Genome::initial(&mut rng, &MutationConfig::default());
    assert_eq!(a.nodes.len(), 10);
    assert_eq!(a.connections.len() as u32, INITIAL_CONNECTIONS);
    let inn =
        |g: &Genome| g.connections.iter().map(|c| (c.innovation, c.from, c.to)).collect::<Vec<_>>();
    assert_eq!(inn(&a), inn(&b));
    assert_ne!(a.connections[0].weight, b.connections[0].weight);
}

#[test]
fn compatibility_distance_on_a_hand_example() {
    // a: innovations 1 2 3 5 (max 5); b: 1 2 4 6 7 (max 7).
    let a =
        bare(vec![conn(1, 0, 7, 1.0), conn(2, 1, 7, 2.0), conn(3, 2, 7, 0.0), conn(5, 3, 7, 0.0)]);
    let b = bare(vec![
        conn(1, 0, 7, 1.5),
        conn(2, 1, 7, 1.0),
        conn(4, 2, 8, 0.0),
        conn(6, 3, 8, 0.0),
        conn(7, 4, 8, 0.0),
    ]);
    // Matching 1, 2 (mean |Δw| = (0.5 + 1.0) / 2 = 0.75); disjoint 3, 4, 5; excess 6, 7; N = 5.
    let s = SpeciesConfig {
        excess_coefficient: 1.0,
        disjoint_coefficient: 2.0,
        weight_coefficient: 0.4,
        ..Default::default()
    };
    let expected = 1.0 * 2.0 / 5.0 + 2.0 * 3.0 / 5.0 + 0.4 * 0.75;
    assert!((a.distance(&b, &s) - expected).abs() < 1e-12);
    assert!((b.distance(&a, &s) - expected).abs() < 1e-12);
    assert_eq!(a.distance(&a, &s), 0.0);
}

#[test]
fn crossover_aligns_by_innovation_and_takes_the_fitter_parents_extra_genes() {
    let fitter =
        bare(vec![conn(1, 0, 7, 1.0), conn(2, 1, 7, 1.0), conn(5, 3, 7, 1.0), conn(9, 4, 7, 1.0)]);
    let other = bare(vec![
        conn(1, 0, 7, -1.0),
        conn(3, 2, 7, -1.0),
        conn(5, 3, 7, -1.0),
        conn(12, 5, 7, -1.0),
    ]);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut from_other = 0;
    for _ in 0..200 {
        let child = Genome::crossover(&fitter, &other, &mut rng);
        let inn: Vec<u32> = child.connections.iter().map(|c| c.innovation).collect();
        assert_eq!(inn, vec![1, 2, 5, 9], "the fitter parent's genes, in order");
        assert_eq!(child.connections[1].weight, 1.0, "disjoint from the fitter");
        assert_eq!(child.connections[3].weight, 1.0, "excess from the fitter");
        from_other += child.connections.iter().filter(|c| c.weight == -1.0).count();
    }
    // Matching genes (1 and 5) come from either parent.
    assert!(from_other > 100 && from_other < 300, "{from_other}");
}

#[test]
fn add_connection_never_closes_a_cycle() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (m, c) = (MutationConfig::default(), CppnConfig::default());
    let mut inn = Innovations::new(INITIAL_CONNECTIONS, FIRST_HIDDEN);
    let mut g = Genome::initial(&mut rng, &m);
    for _ in 0..60 {
        g.add_node(&mut rng, &mut inn, &c);
        g.add_connection(&mut rng, &mut inn, &m, &c);
    }
    assert!(g.nodes.len() > 30);
    // Acyclic: no connection's destination reaches its source.
    for conn in &g.connections {
        assert!(!g.reaches(conn.to, conn.from), "{} -> {} closes a cycle", conn.from, conn.to);
        assert!(!matches!(g.node(conn.to).unwrap().kind, NodeKind::Input | NodeKind::Bias));
    }
    let mut pairs: Vec<(u32, u32)> = g.connections.iter().map(|c| (c.from, c.to)).collect();
    pairs.sort();
    let n = pairs.len();
    pairs.dedup();
    assert_eq!(pairs.len(), n, "no duplicate connections");
    assert!(g.connections.windows(2).all(|w| w[0].innovation < w[1].innovation));
}

#[test]
fn add_node_splits_a_connection() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut inn = Innovations::new(INITIAL_CONNECTIONS, FIRST_HIDDEN);
    let mut g = Genome::initial(&mut rng, &MutationConfig::default());
    assert!(g.add_node(&mut rng, &mut inn, &CppnConfig::default()));
    let disabled: Vec<&ConnectionGene> = g.connections.iter().filter(|c| !c.enabled).collect();
    assert_eq!(disabled.len(), 1);
    let old = disabled[0].clone();
    let into = g.connections.iter().find(|c| c.to == FIRST_HIDDEN).unwrap();
    let out = g.connections.iter().find(|c| c.from == FIRST_HIDDEN).unwrap();
    assert_eq!((into.from, into.weight, out.to, out.weight), (old.from, 1.0, old.to, old.weight));
    assert_eq!((into.innovation, out.innovation), (INITIAL_CONNECTIONS, INITIAL_CONNECTIONS + 1));
}
