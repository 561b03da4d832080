use super::*;
use crate::body::{Promote, Rung};

fn learned(fitness: Option<f64>) -> Learned {
    Learned { fitness, delta_deg: 0.0, dist_projection: 0.0, gain: 0.0, evaluations: 1 }
}

#[test]
fn the_fittest_survive_and_bodies_without_fitness_never() {
    let settings = EvolutionSettings { bodies: 3, offspring: 2, ..Default::default() };
    let geometry = Geometry::default();
    let mut e = BodyEvolution::new(&settings, &geometry, 5).unwrap();
    for (id, f) in [(0, Some(1.0)), (1, None), (2, Some(0.5))] {
        e.learned(id, 0, false, learned(f), &settings);
    }
    assert!(e.all_learned(&settings));
    e.select(&settings);
    assert_eq!(e.population, vec![0, 2], "the body with no fitness is left out");
    e.breed(&settings, &geometry).unwrap();
    assert_eq!((e.generation, e.newborns.clone()), (1, vec![3, 4]));
    assert!(e.newborns.iter().all(|&id| e.body(id).parents[0].is_some_and(|p| p == 0 || p == 2)));
    e.learned(3, 0, false, learned(Some(2.0)), &settings);
    e.learned(4, 0, false, learned(Some(0.5)), &settings);
    e.select(&settings);
    assert_eq!(e.population, vec![3, 0, 2], "of equals (2 and 4 at 0.5), the older");
}

#[test]
fn a_population_with_no_fitness_cannot_breed() {
    let settings = EvolutionSettings { bodies: 2, ..Default::default() };
    let mut e = BodyEvolution::new(&settings, &Geometry::default(), 5).unwrap();
    e.learned(0, 0, false, learned(None), &settings);
    e.learned(1, 0, false, learned(None), &settings);
    e.select(&settings);
    assert!(
        e.breed(&settings, &Geometry::default())
            .unwrap_err()
            .contains("every evaluation was invalid")
    );
}

#[test]
fn survivors_learn_again_up_to_the_cap_the_fittest_first() {
    let settings = EvolutionSettings {
        bodies: 3,
        offspring: 2,
        remeasure_cap: 2,
        remeasure_best: 2,
        ..Default::default()
    };
    let geometry = Geometry::default();
    let mut e = BodyEvolution::new(&settings, &geometry, 5).unwrap();
    assert!(e.remeasured(&settings).is_empty(), "generation 0 has no survivors");
    assert_eq!(e.infancy_runs(&settings, false), 3);
    for (id, f) in [(0, 0.2), (1, 0.9), (2, 0.5)] {
        e.learned(id, 0, false, learned(Some(f)), &settings);
    }
    e.select(&settings);
    e.breed(&settings, &geometry).unwrap();
    assert_eq!(e.remeasured(&settings), vec![1, 2]);
    assert_eq!(e.planned(1, &settings, false), vec![(1, false)]);
    assert_eq!(e.infancy_runs(&settings, false), 4);
    e.learned(1, 1, false, learned(Some(0.1)), &settings);
    assert_eq!(e.body(1).score(), 0.5, "the mean of 0.9 and 0.1");
    assert_eq!(e.body(1).learned.unwrap().evaluations, 2);
    e.learned(2, 1, false, learned(Some(0.5)), &settings);
    e.learned(3, 0, false, learned(Some(0.0)), &settings);
    e.learned(4, 0, false, learned(Some(0.0)), &settings);
    e.select(&settings);
    assert_eq!(e.population, vec![1, 2, 0]);
    e.breed(&settings, &geometry).unwrap();
    assert_eq!(e.remeasured(&settings), vec![0], "1 and 2 are at the cap");
    let lamarckian = EvolutionSettings { scratch_infancy: true, infancies: 2, ..settings.clone() };
    assert_eq!(
        e.planned(e.newborns[0], &lamarckian, true),
        vec![(0, false), (1, false), (2, true)]
    );
    assert_eq!(e.planned(e.newborns[0], &lamarckian, false), vec![(0, false), (1, false)]);
}

#[test]
fn with_distinct_no_newborn_repeats_a_living_layout() {
    // Tiny bodies of at most 3 modules: few layouts, so duplicates are common.
    let mut settings = EvolutionSettings { bodies: 6, offspring: 12, ..Default::default() };
    settings.operators.limits = super::super::BodyLimits { max_modules: 4, max_hinges: 2 };
    let geometry = Geometry::default();
    let count = |distinct: bool| {
        let settings = EvolutionSettings { distinct, ..settings.clone() };
        let mut e = BodyEvolution::new(&settings, &geometry, 3).unwrap();
        for id in 0..6 {
            e.learned(id, 0, false, learned(Some(id as f64)), &settings);
        }
        e.select(&settings);
        e.breed(&settings, &geometry).unwrap();
        let mut living: std::collections::HashSet<LayoutKey> =
            e.population.iter().map(|&id| e.key(id, &settings, &geometry)).collect();
        let first: std::collections::HashSet<LayoutKey> =
            (0..6).map(|id| e.key(id, &settings, &geometry)).collect();
        let repeats = e
            .newborns
            .iter()
            .filter(|&&id| !living.insert(e.key(id, &settings, &geometry)))
            .count();
        (first.len(), repeats)
    };
    assert!(count(false).1 > 0, "without the check some newborn repeats a living layout");
    assert_eq!(
        count(true),
        (6, 0),
        "each random body and each of the 12 newborns is unlike every living one"
    );
}

#[test]
fn rungs_promote_an_exact_fraction_the_fittest_first() {
    assert_eq!(
        Promote::parse("1/3").unwrap().cohort(10),
        30,
        "not 31, as 10 / (1.0 / 3.0) would round up to"
    );
    assert_eq!(Promote::parse("1/2").unwrap().cohort(3), 6);
    assert_eq!(Promote::parse("2/3").unwrap().cohort(5), 8);
    assert_eq!(Promote::parse("1").unwrap().cohort(7), 7);
    for bad in ["0", "3/2", "1/0", "a/3", "0.5"] {
        assert!(Promote::parse(bad).is_err(), "{bad}");
    }
    assert_eq!(Rung::parse("10x20").unwrap(), Rung { evaluations: 10, duration_seconds: 20.0 });
    assert!(Rung::parse("10").unwrap_err().contains("EVALUATIONSxSECONDS"));

    let rungs = vec![
        Rung { evaluations: 2, duration_seconds: 5.0 },
        Rung { evaluations: 4, duration_seconds: 10.0 },
    ];
    let settings = EvolutionSettings {
        bodies: 2,
        offspring: 2,
        rungs,
        promote: Some(Promote::parse("1/2").unwrap()),
        ..Default::default()
    };
    settings.validate().unwrap();
    assert_eq!(settings.cohorts(2), vec![8, 4, 2]);
    let geometry = Geometry::default();
    let mut e = BodyEvolution::new(&settings, &geometry, 5).unwrap();
    assert_eq!(e.newborns, (0..8).collect::<Vec<u32>>(), "enough random bodies that μ finish");
    assert_eq!(e.cohort(0, &settings), e.newborns);
    // Rung 0: body 6 has no fitness; 3 and 5 tie.
    for (id, f) in [
        (0, Some(0.1)),
        (1, Some(0.5)),
        (2, Some(0.2)),
        (3, Some(0.4)),
        (4, Some(0.0)),
        (5, Some(0.4)),
        (6, None),
        (7, Some(0.3)),
    ] {
        e.rung_learned(id, 0, learned(f));
    }
    assert_eq!(e.cohort(1, &settings), vec![1, 3, 5, 7], "the fittest half, of equals the older");
    for (id, f) in [(1, Some(0.1)), (3, None), (5, None), (7, Some(0.2))] {
        e.rung_learned(id, 1, learned(f));
    }
    assert_eq!(e.finalists(&settings), vec![1, 7]);
    assert_eq!(e.infancy_runs(&settings, false), 2);
    assert!(!e.all_learned(&settings));
    e.learned(1, 0, false, learned(Some(0.9)), &settings);
    e.learned(7, 0, false, learned(Some(0.8)), &settings);
    assert!(e.all_learned(&settings));
    e.select(&settings);
    assert_eq!(e.population, vec![1, 7], "only bodies that finished the last rung survive");
    e.breed(&settings, &geometry).unwrap();
    assert_eq!(e.newborns.len(), 8, "enough newborns that λ finish");

    // Refused by name.
    let mut bad = settings.clone();
    bad.rungs[1].evaluations = 0;
    assert!(
        bad.validate().unwrap_err().contains("rung 2 (0x10): a rung needs at least 1 evaluation")
    );
    let mut bad = settings.clone();
    bad.promote = None;
    assert!(bad.validate().unwrap_err().contains("rungs need promote"));
    let bad =
        EvolutionSettings { promote: Some(Promote::parse("1/3").unwrap()), ..Default::default() };
    assert!(bad.validate().unwrap_err().contains("promote 1/3 needs rungs"));
}

#[test]
fn without_rungs_the_newborns_are_as_before() {
    let settings = EvolutionSettings { bodies: 5, offspring: 3, ..Default::default() };
    assert_eq!(settings.cohorts(3), vec![3]);
    assert_eq!((settings.newborns(0), settings.newborns(4)), (5, 3));
    let e = BodyEvolution::new(&settings, &Geometry::default(), 2).unwrap();
    assert_eq!(e.finalists(&settings), e.newborns);
}
