use super::*;
use crate::evaluator::LocalEvaluator;
use learn::{Genotype, LearnerState, Origin};

/// Asks two random controllers a batch and stops after two batches.
struct Tiring {
    body: Body,
    layout: Layout,
    told: u32,
    /// What the checkpoint gets: a random search's state, as good as any.
    state: LearnerState,
}

impl Learner for Tiring {
    fn ask(&mut self, _limit: usize) -> Vec<Candidate> {
        (0..2)
            .map(|i| Candidate {
                genotype: Genotype::Direct(vec![]),
                controller: sim::controller::random(
                    &self.body,
                    &self.layout,
                    u64::from(self.told * 2 + i),
                ),
                origin: Origin::SAMPLED,
            })
            .collect()
    }
    fn tell(&mut self, results: &[Evaluated<'_>]) -> anyhow::Result<Told> {
        learn::in_batch_order(results, 2, "tiring")?;
        self.told += 1;
        Ok(Told::default())
    }
    fn state(&self) -> LearnerState {
        self.state.clone()
    }
    fn stopped(&self) -> Option<String> {
        (self.told == 2).then(|| "tired after two batches".to_string())
    }
}

#[test]
fn a_learner_that_stops_ends_the_run_before_its_budget() {
    let body = protocol::robot_file::builtin("gecko7").unwrap();
    let mut config = RunConfig {
        robot: "gecko7".into(),
        target_deg: 0.0,
        seed: 1,
        experiment: ExperimentConfig::default(),
        profile: SimProfile::default(),
        evaluation: Default::default(),
        inherited: Inherited::default(),
    };
    config.profile.timing.duration_seconds = 1.0;
    let layout = Layout::for_profile(&body, &config.profile).unwrap();
    let out = std::env::temp_dir().join(format!("dirloco-tiring-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let random = ExperimentConfig {
        learner: crate::config::LearnerName::Random,
        ..ExperimentConfig::default()
    };
    let state = learn::start(&random, &body, &layout, 1).state();
    let learner = Box::new(Tiring { body: body.clone(), layout: layout.clone(), told: 0, state });
    let done = Done {
        learner,
        summaries: Vec::new(),
        champions: Vec::new(),
        evaluations: 0,
        first: 0,
        wall_before: 0.0,
        cache: ResultCache::default(),
    };
    let job = Job {
        config: &config,
        body: &body,
        out: &out,
        evaluator: &mut LocalEvaluator::new(1),
        progress: &mut (),
        stop: &AtomicBool::new(false),
    };
    let outcome = learn(job, &layout, done).unwrap();
    assert_eq!(outcome.summaries.len(), 2, "two batches, then the learner stopped");
    assert_eq!(outcome.learner_stopped.as_deref(), Some("tired after two batches"));
    assert!(!outcome.interrupted);
    assert_eq!(
        std::fs::read_to_string(out.join("evaluations.csv")).unwrap().lines().count(),
        1 + 4
    );
    assert!(out.join("best").join("controller.json").exists(), "the champion is written");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_run_seeded_beyond_i64_resumes() {
    // An infancy's seed is a hash, any u64; TOML integers are i64, and the resume check once
    // refused half the infancies of an evolution with "u64 value was too large".
    let body = protocol::robot_file::builtin("gecko7").unwrap();
    let mut config = RunConfig {
        robot: "gecko7".into(),
        target_deg: 0.0,
        seed: u64::MAX,
        experiment: ExperimentConfig::default(),
        profile: SimProfile::default(),
        evaluation: Default::default(),
        inherited: Inherited::default(),
    };
    config.experiment.learner = crate::config::LearnerName::Random;
    config.experiment.evolution.population = 3;
    config.experiment.evolution.generations = 1;
    config.profile.timing.duration_seconds = 0.5;
    let out = std::env::temp_dir().join(format!("dirloco-big-seed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let first =
        run(&config, &body, &out, &mut LocalEvaluator::new(1), &mut (), &AtomicBool::new(false))
            .unwrap();
    let again =
        resume(&config, &body, &out, &mut LocalEvaluator::new(1), &mut (), &AtomicBool::new(false))
            .unwrap();
    assert_eq!(first.summaries.len(), again.summaries.len());
    let stored: RunConfig =
        toml::from_str(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap();
    assert_eq!(stored.seed, u64::MAX);
    let other = RunConfig { seed: 1, ..config.clone() };
    let err =
        resume(&other, &body, &out, &mut LocalEvaluator::new(1), &mut (), &AtomicBool::new(false))
            .unwrap_err();
    assert!(format!("{err:#}").contains("seed: stored 18446744073709551615, now 1"), "{err:#}");
    std::fs::remove_dir_all(&out).unwrap();
}

/// The inheritance is one value in the run, but its keys are the ones committed configs
/// hold, and an unknown key is still refused beside it.
#[test]
fn the_inheritance_keeps_its_keys_and_unknown_keys_are_refused() {
    let base = RunConfig {
        robot: "gecko7".into(),
        target_deg: 20.0,
        seed: 3,
        experiment: ExperimentConfig::default(),
        profile: SimProfile::default(),
        evaluation: Default::default(),
        inherited: Inherited::default(),
    };
    let text = toml::to_string(&base).unwrap();
    assert!(!text.contains("inherited"), "an empty inheritance is not written");
    assert_eq!(toml::from_str::<RunConfig>(&text).unwrap(), base);
    let err = toml::from_str::<RunConfig>(&format!("colour = 1\n{text}")).unwrap_err().to_string();
    assert!(err.contains("colour"), "{err}");
    // A Lamarckian newborn's config, as evolutions before the seam wrote it.
    let body = protocol::robot_file::builtin("gecko7").unwrap();
    let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
    let controller = sim::controller::random(&body, &layout, 5);
    let mut old = toml::Value::try_from(&base).unwrap();
    old.as_table_mut()
        .unwrap()
        .insert("inherited".into(), toml::Value::try_from(vec![controller.clone()]).unwrap());
    let read: RunConfig = toml::from_str(&toml::to_string(&old).unwrap()).unwrap();
    assert!(!read.inherited.is_empty());
    let again = toml::to_string(&read).unwrap();
    assert_eq!(
        toml::from_str::<toml::Value>(&again).unwrap(),
        old,
        "written back with the same keys"
    );
}
