//! The cost of one Bayesian-optimisation step (`learner::bo`): the wall time of proposing a
//! batch after 100, 500 and 1000 evaluations, on spider9's direct encoding (60 parameters),
//! with the default `[bo]` settings, on synthetic data: uniform points with a smooth fitness
//! of two parameters (the cost depends on the number of points, not their values).
//!
//! `cargo run --release -p dirloco-learn --example bo_cost [N ...]`
use learn::Learner;
use learn::config::ExperimentConfig;
use learn::direct::bo::{Bo, BoState};
use protocol::Layout;
use rand::{Rng, SeedableRng};
use std::time::Instant;

fn main() {
    let sizes: Vec<usize> =
        std::env::args().skip(1).map(|a| a.parse().expect("evaluation counts")).collect();
    let sizes = if sizes.is_empty() { vec![100, 500, 1000] } else { sizes };
    let body = protocol::robot_file::builtin("spider9").unwrap();
    let layout = Layout::for_profile(&body, &Default::default()).unwrap();
    let config = ExperimentConfig::default();
    let d = learn::direct::Encoding::new(&body, &layout, &config.direct).dimension();
    println!("spider9, {d} parameters, [bo] {:?}", config.bo);
    println!("| evaluations so far | proposal of {} points (s) |", config.bo.batch);
    println!("|---|---|");
    for n in sizes {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(n as u64);
        let points: Vec<Vec<f64>> =
            (0..n).map(|_| (0..d).map(|_| rng.random_range(-1.0..=1.0)).collect()).collect();
        let fitness: Vec<f64> =
            points.iter().map(|p| -(p[0] - 0.5).powi(2) - (p[1] + 0.5).powi(2)).collect();
        let mut bo = Bo::restore(BoState::with_data(1, points, fitness), &config, &body, &layout);
        let started = Instant::now();
        let batch = bo.ask(usize::MAX);
        println!("| {n} | {:.2} |", started.elapsed().as_secs_f64());
        assert_eq!(batch.len(), config.bo.batch);
    }
}
