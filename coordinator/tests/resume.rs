//! Stopping and resuming a run: what a stop keeps, a resume equal to an uninterrupted run,
//! and runs checkpointed by older versions that still read back and resume exactly.

mod common;
use common::*;
use runs::evaluator::LocalEvaluator;
use runs::run::{RunConfig, replay, resume, run};
use std::path::Path;
use std::sync::atomic::AtomicBool;

#[test]
fn a_stopped_run_keeps_what_is_done() {
    let dir = scratch("stop");
    let outcome =
        run(&small(2), &body(), &dir, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(true))
            .unwrap();
    assert!(outcome.interrupted);
    assert!(outcome.summaries.is_empty());
    assert!(dir.join("config.toml").is_file() && dir.join("generations.csv").is_file());

    /// Stops after the first generation, as Ctrl-C would.
    struct StopAfterOne<'a>(&'a AtomicBool);
    impl runs::run::Progress for StopAfterOne<'_> {
        fn generation(&mut self, _: &runs::run::GenerationSummary, _: f64) {
            self.0.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }
    let dir2 = scratch("stop2");
    let stop = AtomicBool::new(false);
    let outcome = run(
        &small(2),
        &body(),
        &dir2,
        &mut LocalEvaluator::new(2),
        &mut StopAfterOne(&stop),
        &stop,
    )
    .unwrap();
    assert!(outcome.interrupted);
    assert_eq!(outcome.summaries.len(), 1);
    assert!(dir2.join("best/controller.json").is_file(), "the best so far is kept");
    assert!(replay(&dir2).unwrap().exact());
    std::fs::remove_dir_all(dir).unwrap();
    std::fs::remove_dir_all(dir2).unwrap();
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    let mut config = small(6);
    config.experiment.evolution.generations = 5;
    let whole = scratch("whole");
    run(&config, &body(), &whole, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();

    let cut = scratch("cut");
    let stop = AtomicBool::new(false);
    let first =
        run(&config, &body(), &cut, &mut LocalEvaluator::new(2), &mut StopAfter(&stop, 2), &stop)
            .unwrap();
    assert!(first.interrupted && first.summaries.len() == 2);
    // A crash after the CSVs were written but before the checkpoint: rows of a third
    // generation that the checkpoint does not know of.
    let rows = std::fs::read_to_string(cut.join("evaluations.csv")).unwrap();
    let extra: String = rows.lines().skip(1).take(3).map(|l| format!("{l}\n")).collect();
    std::fs::write(cut.join("evaluations.csv"), rows + &extra).unwrap();
    let outcome = resume(
        &config,
        &body(),
        &cut,
        &mut LocalEvaluator::new(1),
        &mut (),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(!outcome.interrupted);
    assert_eq!(outcome.summaries.len(), 5, "the summaries of all generations, resumed or not");
    for file in [
        "evaluations.csv",
        "config.toml",
        "best/genome.json",
        "best/controller.json",
        "best/trajectory.csv",
        "best/result.json",
    ] {
        assert_eq!(read(&whole, file), read(&cut, file), "{file}");
    }
    assert_eq!(generations_without_time(&whole), generations_without_time(&cut));
    // A finished run resumes to itself.
    resume(&config, &body(), &cut, &mut LocalEvaluator::new(1), &mut (), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(read(&whole, "evaluations.csv"), read(&cut, "evaluations.csv"));

    // Another config is refused, by name.
    let mut other = config.clone();
    other.experiment.mutation.weight_sigma = 0.5;
    let err = resume(
        &other,
        &body(),
        &cut,
        &mut LocalEvaluator::new(1),
        &mut (),
        &AtomicBool::new(false),
    )
    .unwrap_err();
    let stored = format!(
        "experiment.mutation.weight_sigma: stored {:?}, now 0.5",
        config.experiment.mutation.weight_sigma
    );
    assert!(format!("{err:#}").contains(&stored), "{err:#}");
    for dir in [whole, cut] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn a_run_stopped_under_checkpoint_version_2_resumes_exactly() {
    // The fixture's README says how it was made: 3 of 6 generations, by the code before the
    // `mutation` column.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/checkpoint-v2");
    let config: RunConfig = toml::from_str(&read(&fixture, "config.toml")).unwrap();
    let cut = scratch("v2");
    std::fs::create_dir_all(&cut).unwrap();
    for f in ["body.json", "checkpoint.bin", "config.toml", "evaluations.csv", "generations.csv"] {
        std::fs::copy(fixture.join(f), cut.join(f)).unwrap();
    }
    let outcome = resume(
        &config,
        &body(),
        &cut,
        &mut LocalEvaluator::new(2),
        &mut (),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(outcome.summaries.len(), 6);
    let whole = scratch("v2-whole");
    run(&config, &body(), &whole, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();
    // The resumed run's cache starts empty (version 2 had none), so it simulates more.
    assert_eq!(
        generations_without(&whole, &["wall_seconds", "simulations", "learner_seconds"]),
        generations_without(&cut, &["wall_seconds", "simulations", "learner_seconds"])
    );
    for f in ["best/genome.json", "best/trajectory.csv", "best/result.json"] {
        assert_eq!(read(&whole, f), read(&cut, f), "{f}");
    }
    // Every column but `mutation` is the same; it is empty for the rows written before the
    // stop, `unrecorded` for the mutants of generation 3 (bred before the stop), and recorded after.
    let (whole_rows, cut_rows) = (read(&whole, "evaluations.csv"), read(&cut, "evaluations.csv"));
    assert_eq!(whole_rows.lines().next(), cut_rows.lines().next(), "the current header");
    let population = config.experiment.evolution.population;
    let mut unrecorded = 0;
    for (k, (w, c)) in whole_rows.lines().zip(cut_rows.lines()).enumerate().skip(1) {
        let ((w_rest, w_mutation), (c_rest, c_mutation)) =
            (w.rsplit_once(',').unwrap(), c.rsplit_once(',').unwrap());
        assert_eq!(w_rest, c_rest, "row {k}");
        match (k - 1) / population {
            0..=2 => assert_eq!(c_mutation, "", "row {k}"),
            3 if !w_mutation.is_empty() => {
                assert_eq!(c_mutation, "unrecorded", "row {k}");
                unrecorded += 1;
            }
            _ => assert_eq!(c_mutation, w_mutation, "row {k}"),
        }
    }
    assert!(unrecorded > 0, "generation 3 has mutants");
    assert_eq!(whole_rows.lines().count(), cut_rows.lines().count());
    // The resumed run now has a checkpoint of today's version.
    let checkpoint = std::fs::read(cut.join("checkpoint.bin")).unwrap();
    assert!(checkpoint.starts_with(b"dirloco-checkpoint/5\n"));
    for dir in [whole, cut] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// The grid's and the learner comparison's runs were checkpointed at version 4: they read
/// back, every evaluation of them counted as simulated (there was no cache).
#[test]
fn committed_checkpoints_of_version_4_read_back() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../docs/results/learners/spider9_t20_s1_hyperneat");
    let bytes = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    assert!(bytes.starts_with(b"dirloco-checkpoint/4\n"));
    let c = runs::run::Checkpoint::read(&dir.join("checkpoint.bin")).unwrap().unwrap();
    assert_eq!(c.summaries.len(), c.done as usize);
    assert!(c.summaries.iter().all(|s| s.simulations == s.evaluations) && c.cache.is_empty());
    assert_eq!(c.summaries.last().unwrap().evaluations, c.evaluations);
}

#[test]
fn a_run_stopped_under_checkpoint_version_3_resumes_exactly() {
    // Made by the code before the learner seam (the fixture's README): its config.toml has no
    // `learner` or [direct], and its checkpoint holds a population and genome champions.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/checkpoint-v3");
    let config: RunConfig = toml::from_str(&read(&fixture, "config.toml")).unwrap();
    assert!(!read(&fixture, "config.toml").contains("learner"));
    let cut = scratch("v3");
    std::fs::create_dir_all(&cut).unwrap();
    for f in ["body.json", "checkpoint.bin", "config.toml", "evaluations.csv", "generations.csv"] {
        std::fs::copy(fixture.join(f), cut.join(f)).unwrap();
    }
    let outcome = resume(
        &config,
        &body(),
        &cut,
        &mut LocalEvaluator::new(2),
        &mut (),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(outcome.summaries.len(), 6);
    let whole = scratch("v3-whole");
    run(&config, &body(), &whole, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(
        generations_without(&whole, &["wall_seconds", "simulations", "learner_seconds"]),
        generations_without(&cut, &["wall_seconds", "simulations", "learner_seconds"])
    );
    for f in [
        "evaluations.csv",
        "best/genome.json",
        "best/controller.json",
        "best/trajectory.csv",
        "best/result.json",
    ] {
        assert_eq!(read(&whole, f), read(&cut, f), "{f}");
    }
    assert!(
        std::fs::read(cut.join("checkpoint.bin")).unwrap().starts_with(b"dirloco-checkpoint/5\n")
    );
    for dir in [whole, cut] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}
