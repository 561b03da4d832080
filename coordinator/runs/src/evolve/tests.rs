use super::config::*;
use super::plan::*;
use super::*;
use crate::run::{Champion, GenerationSummary};
use learn::Genotype;
use protocol::{CpgParams, EvaluationResult, Fitness, Validity};

fn outcome(fitness: Option<f64>, first_batch_best: f64) -> RunOutcome {
    let result = EvaluationResult {
        trajectory: vec![],
        fitness: fitness.map(|f| Fitness {
            fitness: f,
            delta: 0.5,
            dist_projection: 2.0 * f,
            penalty: 0.0,
            length_tra: 1.0,
        }),
        validity: if fitness.is_some() {
            Validity::Valid
        } else {
            Validity::Invalid("physics out of bounds".into())
        },
        sim_seconds: 1.0,
    };
    let champion = Champion {
        generation: 0,
        individual: 0,
        genotype: Genotype::Direct(vec![]),
        controller: CpgParams { oscillators: vec![], couplings: vec![] },
        result,
    };
    let summary = |best_fitness: f64, evaluations| GenerationSummary {
        best_fitness,
        evaluations,
        simulations: evaluations,
        ..Default::default()
    };
    RunOutcome {
        summaries: vec![summary(first_batch_best, 5), summary(0.0, 10)],
        champions: vec![champion],
        interrupted: false,
        learner_stopped: None,
    }
}

#[test]
fn a_body_learns_the_mean_over_its_targets_and_nothing_if_one_target_never_was_valid() {
    let l = learned_of(&[outcome(Some(0.4), 0.1), outcome(Some(0.2), 0.2)]);
    assert_eq!(l.fitness, Some(0.30000000000000004));
    assert_eq!((l.gain, l.evaluations), (0.15000000000000002, 20));
    assert_eq!(l.delta_deg, 0.5f64.to_degrees());
    let l = learned_of(&[outcome(Some(0.4), 0.1), outcome(None, f64::NAN)]);
    assert_eq!(
        l.fitness, None,
        "a target with no valid evaluation leaves the body without fitness"
    );
    assert!(l.gain.is_nan() && l.delta_deg.is_nan());
}

/// A Darwinian evolution of 50-evaluation infancies on `targets`, the rest defaults.
fn config(targets: &[f64]) -> EvolveConfig {
    EvolveConfig {
        seed: 1,
        targets: targets.to_vec(),
        infancy_evaluations: 50,
        inheritance: Inheritance::Darwinian,
        inherited_samples: 3,
        evolution: Default::default(),
        experiment: Default::default(),
        profile: Default::default(),
        evaluation: Default::default(),
    }
}

#[test]
fn the_infancy_budget_is_exact() {
    let mut config = config(&[20.0]);
    let e = config.infancy_experiment();
    assert_eq!((e.evolution.population, e.evolution.generations, e.budget()), (10, 5, 50));
    config.infancy_evaluations = 60;
    assert_eq!(config.infancy_experiment().evolution.population, 20);
    assert_ne!(config.infancy_seed(1, 0), config.infancy_seed(2, 0));
    assert_ne!(config.infancy_seed(1, 0), config.infancy_seed(1, 1));
}

/// The committed issue-26 evolutions: evolve.toml without issue 34's keys means what it
/// did (one infancy, plain selection, the old limits), and evolution.bin of version 1 is
/// read, each body's learned fitness its infancy 0.
#[test]
fn a_committed_evolution_of_version_1_still_reads() {
    let dir =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results/evolution/lamarckian_s1");
    let config = read_config(&dir).unwrap();
    assert_eq!(
        config.evolution.operators.limits,
        learn::body::BodyLimits { max_modules: 20, max_hinges: 10 }
    );
    assert_eq!(
        (config.evolution.infancies, config.evolution.remeasure_cap, config.evolution.selection),
        (1, 0, learn::body::Selection::Plus)
    );
    let at = folder::Checkpoint::read(&dir).unwrap().unwrap();
    assert!(at.finished);
    assert_eq!((at.state.generation, at.evaluations), (14, 8000));
    assert_eq!(at.state.population.len(), 20);
    for &id in &at.state.population {
        let body = at.state.body(id);
        assert_eq!(body.infancies.len(), 1);
        assert_eq!((body.infancies[0].index, body.infancies[0].scratch), (0, false));
        assert_eq!(body.learned.unwrap().fitness, body.infancies[0].learned.fitness);
    }
    // The first of the final population is the best body RESULTS.md names (b00159, 1.274).
    let best = at.state.population[0];
    assert_eq!(best, 159);
    assert!((at.state.body(best).score() - 1.274).abs() < 5e-4, "{}", at.state.body(best).score());
}

/// Issue 34's committed evolutions: evolution.bin of version 2 reads (no rungs, nothing
/// simulated counted), and evolve.toml, read and written again, is the same text, so a
/// resume leaves it as it was.
#[test]
fn a_committed_evolution_of_version_2_still_reads_and_its_config_writes_the_same() {
    let dir =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results/evolution_robust/robust_s1");
    let at = folder::Checkpoint::read(&dir).unwrap().unwrap();
    assert!(at.finished);
    assert_eq!((at.state.generation, at.evaluations, at.simulated_seconds), (10, 7500, 0.0));
    assert!(at.state.bodies.iter().all(|b| b.rungs.is_empty()));
    assert!(
        at.state.population.iter().any(|&id| at.state.body(id).infancies.len() > 1),
        "re-measured survivors keep their infancies"
    );
    let text = std::fs::read_to_string(dir.join("evolve.toml")).unwrap();
    let config = read_config(&dir).unwrap();
    assert!(!config.evolution.screened());
    assert_eq!(toml::to_string(&config).unwrap(), text);
}

#[test]
fn a_generation_costs_its_rungs_and_full_infancies_at_most() {
    let mut config = config(&[20.0, -20.0]);
    assert_eq!(config.evaluation_seconds(60.0), 61.0, "settling (1 s) and the duration");
    // Plain: 20 bodies, then 10 newborns and 3 re-measured survivors, on two targets.
    assert_eq!(config.cost(0, 0), Cost { evaluations: 2000, simulated_seconds: 2000.0 * 61.0 });
    assert_eq!(config.next_cost(3).evaluations, 13 * 2 * 50);
    config.evolution.rungs = vec![learn::body::Rung { evaluations: 10, duration_seconds: 20.0 }];
    config.evolution.promote = Some(learn::body::Promote { numerator: 1, denominator: 3 });
    config.validate().unwrap();
    // Screened: 30 newborns learn 10 evaluations of 21 s, 10 of them the full 50 of 61 s.
    assert_eq!(
        config.next_cost(0),
        Cost {
            evaluations: 2 * (300 + 500),
            simulated_seconds: 2.0 * (300.0 * 21.0 + 500.0 * 61.0)
        }
    );
    assert_ne!(config.rung_seed(3, 0, 0), config.infancy_seed(3, 0));
    assert_ne!(config.rung_seed(3, 0, 0), config.rung_seed(3, 0, 1));
    config.evolution.rungs[0].duration_seconds = 0.5;
    assert!(
        format!("{:#}", config.validate().unwrap_err()).contains("under the settling time (1 s)")
    );
    config.evolution.rungs[0].duration_seconds = 20.0;
    config.inheritance = Inheritance::Lamarckian;
    assert!(
        format!("{:#}", config.validate().unwrap_err())
            .contains("rungs are for Darwinian evolutions")
    );
}
