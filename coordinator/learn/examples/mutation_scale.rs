//! How far one weight mutation of a CPPN moves the CPG it sets: the median relative change
//! |Δp| / |p| of spider9's CPG parameter vector, over 200 minimal genomes, per weight σ (weight
//! perturbations only, on the normalised, antisymmetric substrate of the ablation's combined
//! variant). `cargo run --profile ci -p dirloco-learn --example mutation_scale`
use learn::config::*;
use learn::hyperneat::cppn::Cppn;
use learn::hyperneat::genome::{FIRST_HIDDEN, Genome, INITIAL_CONNECTIONS};
use learn::hyperneat::innovation::Innovations;
use learn::hyperneat::substrate::Substrate;
use rand::SeedableRng;
fn main() {
    let body = protocol::robot_file::builtin("spider9").unwrap();
    let layout = protocol::Layout::new(&body, &Default::default(), Default::default()).unwrap();
    let sub = SubstrateConfig {
        coordinates: Coordinates::Normalised,
        oscillator_weights: OscillatorWeights::Antisymmetric,
        ..SubstrateConfig::default()
    };
    let s = Substrate::new(&body, &layout, &sub);
    for sigma in [0.8, 0.2, 0.05, 0.02] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let m = MutationConfig {
            weight_sigma: sigma,
            weight_replace_probability: 0.0,
            add_connection_probability: 0.0,
            add_node_probability: 0.0,
            activation_probability: 0.0,
            ..MutationConfig::default()
        };
        let mut rel = Vec::new();
        for _ in 0..200 {
            let g = Genome::initial(&mut rng, &m);
            let mut c = g.clone();
            let mut inn = Innovations::new(INITIAL_CONNECTIONS, FIRST_HIDDEN);
            c.mutate(&mut rng, &mut inn, &m, &CppnConfig::default());
            let (a, b) = (s.cpg_params(&Cppn::new(&g, 1)), s.cpg_params(&Cppn::new(&c, 1)));
            let flat = |p: &protocol::CpgParams| {
                p.oscillators
                    .iter()
                    .flat_map(|o| [o.w_xy, o.w_xo, o.bias_x, o.bias_y, o.bias_o, o.gain])
                    .chain(p.couplings.iter().map(|c| c.weight))
                    .collect::<Vec<f64>>()
            };
            let (x, y) = (flat(&a), flat(&b));
            let num: f64 = x.iter().zip(&y).map(|(p, q)| (p - q).powi(2)).sum::<f64>().sqrt();
            let den: f64 = x.iter().map(|p| p * p).sum::<f64>().sqrt();
            rel.push(num / den);
        }
        rel.sort_by(f64::total_cmp);
        println!(
            "sigma {sigma}: median relative change of the CPG parameter vector {:.3}, quartiles {:.3}-{:.3}",
            rel[100], rel[50], rel[150]
        );
    }
}
