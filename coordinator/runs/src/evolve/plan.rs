//! A generation's runs: which bodies learn (the newborns, the re-measured survivors, a
//! rung's cohort), each run's folder, seed and budget, what a Lamarckian child inherits, and
//! what a body learned over its targets' runs.

use super::*;
use crate::run::pool::PlannedRun;
use crate::run::{RunConfig, RunOutcome};
use anyhow::Context;
use learn::Inherited;
use learn::body::{BodyEvolution, Learned};
use std::path::Path;

/// This generation's infancies as (body, index, from scratch): each newborn's, then each
/// re-measured survivor's.
pub(super) fn planned(config: &EvolveConfig, e: &BodyEvolution) -> Vec<(u32, u32, bool)> {
    let settings = &config.evolution;
    let bodies =
        e.finalists(settings).iter().chain(&e.remeasured(settings)).copied().collect::<Vec<u32>>();
    bodies
        .into_iter()
        .flat_map(|id| {
            e.planned(id, settings, config.lamarckian())
                .into_iter()
                .map(move |(index, scratch)| (id, index, scratch))
        })
        .collect()
}

/// One run per body of `cohort` and target for cheap rung `rung`: from scratch, with the
/// rung's budget and duration, its own seed and folder ([`rung_folder`]).
pub(super) fn plan_rung(
    config: &EvolveConfig,
    out: &Path,
    e: &BodyEvolution,
    rung: usize,
    cohort: &[u32],
) -> Vec<PlannedRun> {
    let r = config.evolution.rungs[rung];
    let experiment = infancy_experiment(&config.experiment, r.evaluations);
    let mut profile = config.profile.clone();
    profile.timing.duration_seconds = r.duration_seconds;
    let mut runs = Vec::with_capacity(cohort.len() * config.targets.len());
    for &id in cohort {
        let body = e.body(id).tree.to_body(&format!("b{id:05}"));
        for (t, &target) in config.targets.iter().enumerate() {
            let (name, folder) = rung_folder(out, id, target, rung);
            let run = RunConfig {
                robot: body.name.clone(),
                target_deg: target,
                seed: config.rung_seed(id, t, rung),
                experiment: experiment.clone(),
                profile: profile.clone(),
                evaluation: config.evaluation.clone(),
                inherited: Inherited::default(),
            };
            runs.push(PlannedRun {
                name,
                config: run,
                body: body.clone(),
                out: folder,
                resume: true,
            });
        }
    }
    runs
}

/// One run per infancy and target, resumed where its folder has one.
pub(super) fn plan(
    config: &EvolveConfig,
    out: &Path,
    e: &BodyEvolution,
    infancies: &[(u32, u32, bool)],
) -> anyhow::Result<Vec<PlannedRun>> {
    let experiment = config.infancy_experiment();
    let mut runs = Vec::with_capacity(infancies.len() * config.targets.len());
    for &(id, index, scratch) in infancies {
        let body = e.body(id).tree.to_body(&format!("b{id:05}"));
        for (t, &target) in config.targets.iter().enumerate() {
            let (name, folder) = infancy_folder_of(out, id, target, index);
            let seed = config.infancy_seed_of(id, t, index);
            let inherited = match (config.inheritance, e.body(id).parents[0], scratch) {
                (Inheritance::Lamarckian, Some(parent), false) => {
                    inherit(config, out, e, parent, &body, seed, t)?
                }
                _ => Inherited::default(),
            };
            let run = RunConfig {
                robot: body.name.clone(),
                target_deg: target,
                seed,
                experiment: experiment.clone(),
                profile: config.profile.clone(),
                evaluation: config.evaluation.clone(),
                inherited,
            };
            // A run never started resumes as a fresh one.
            runs.push(PlannedRun {
                name,
                config: run,
                body: body.clone(),
                out: folder,
                resume: true,
            });
        }
    }
    Ok(runs)
}

/// What a child's infancy seeded `seed` inherits from `parent`'s on target `t`
/// ([`learn::body::inheritance`]: `inherited_samples` of the parent's champions;
/// the fresh values of a mapped controller are drawn from a generator seeded from the
/// child's infancy seed). Of a parent's inherited infancies, the one that learned the most
/// (the first of equals; infancy 0 when there is one).
pub(super) fn inherit(
    config: &EvolveConfig,
    out: &Path,
    e: &BodyEvolution,
    parent: u32,
    body: &protocol::Body,
    seed: u64,
    t: usize,
) -> anyhow::Result<Inherited> {
    let fitness = |i: &learn::body::Infancy| i.learned.fitness.unwrap_or(f64::NEG_INFINITY);
    let best = e.body(parent).infancies.iter().filter(|i| !i.scratch).fold(
        None,
        |b: Option<&learn::body::Infancy>, i| match b {
            Some(b) if fitness(b) >= fitness(i) => Some(b),
            _ => Some(i),
        },
    );
    let index = best.map_or(0, |i| i.index);
    let (_, folder) = infancy_folder_of(out, parent, config.targets[t], index);
    let checkpoint = crate::run::Checkpoint::read(&folder.join(crate::run::CHECKPOINT))?
        .with_context(|| {
            format!("{}: the parent's infancy has no checkpoint to inherit from", folder.display())
        })?;
    let best: Vec<_> = checkpoint
        .champions
        .iter()
        .take(config.inherited_samples)
        .map(|c| (&c.genotype, &c.controller))
        .collect();
    let layout = protocol::Layout::for_profile(body, &config.profile)?;
    let mut rng =
        <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed.rotate_left(17));
    learn::body::inheritance(
        &checkpoint.learner,
        &best,
        body,
        &layout,
        &config.experiment.direct,
        &mut rng,
    )
    .map_err(|why| anyhow::anyhow!("{}: {why}", folder.display()))
}

/// What a body learned over its targets' runs: the means of the best valid fitness, its δ
/// and distProjection, and the gain over the first batch; no fitness if a target had no
/// valid evaluation.
pub(super) fn learned_of(runs: &[RunOutcome]) -> Learned {
    let mut sum = Learned {
        fitness: Some(0.0),
        delta_deg: 0.0,
        dist_projection: 0.0,
        gain: 0.0,
        evaluations: 0,
    };
    for run in runs {
        sum.evaluations += run.summaries.last().map_or(0, |s| s.evaluations);
        match run.champions.first().and_then(|c| c.result.fitness) {
            None => sum.fitness = None,
            Some(f) => {
                sum.fitness = sum.fitness.map(|s| s + f.fitness);
                sum.delta_deg += f.delta.to_degrees();
                sum.dist_projection += f.dist_projection;
                sum.gain += f.fitness - run.summaries.first().map_or(f64::NAN, |s| s.best_fitness);
            }
        }
    }
    let n = runs.len() as f64;
    match sum.fitness {
        None => Learned {
            fitness: None,
            delta_deg: f64::NAN,
            dist_projection: f64::NAN,
            gain: f64::NAN,
            evaluations: sum.evaluations,
        },
        Some(f) => Learned {
            fitness: Some(f / n),
            delta_deg: sum.delta_deg / n,
            dist_projection: sum.dist_projection / n,
            gain: sum.gain / n,
            evaluations: sum.evaluations,
        },
    }
}
