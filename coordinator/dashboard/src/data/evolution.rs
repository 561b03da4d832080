//! An evolution's row of the overview and its own page: generations, bodies, the best's
//! cells from above and its lineage, read from `bodies.csv`, `generations.csv` and
//! `evolution.bin`.

use super::*;

pub(super) fn evolution_row(folder: &Path, name: String) -> anyhow::Result<Value> {
    let config = runs::evolve::read_config(folder)?;
    let total = config.evolution.body_generations;
    let rows: Option<Vec<EvolutionRow>> = generations(folder)?;
    let (done, best, mean, evaluations) = match rows.as_deref() {
        Some(rows @ [.., last]) => (
            rows.len(),
            last.best_fitness.unwrap_or(f64::NAN),
            last.mean_fitness.unwrap_or(f64::NAN),
            last.evaluations as f64,
        ),
        _ => (0, f64::NAN, f64::NAN, 0.0),
    };
    let state = if done >= total as usize {
        "finished"
    } else if recently(modified(folder, &["generations.csv", "evolution.bin"]))
        || recently(newest_infancy(folder))
    {
        "running"
    } else {
        "stopped"
    };
    Ok(json!({
        "name": name,
        "learner": config.experiment.learner.name(),
        "inheritance": format!("{:?}", config.inheritance).to_lowercase(),
        "targets": config.targets,
        "state": state,
        "done": done,
        "planned": total,
        "best_fitness": number(best),
        "mean_fitness": number(mean),
        "evaluations": evaluations,
    }))
}

/// The infancies looked at for an evolution's progress: a generation's newborns and more.
pub(super) const NEWEST_INFANCIES: usize = 40;

/// When the newest infancy last wrote (the evolution's own files change once a generation).
fn newest_infancy(folder: &Path) -> Option<SystemTime> {
    let infancy = folder.join("infancy");
    let names = subfolders(&infancy, |_| true).ok()?;
    names
        .iter()
        .rev()
        .take(NEWEST_INFANCIES)
        .filter_map(|n| modified(&infancy.join(n), &["evaluations.csv", "generations.csv"]))
        .max()
}

/// A body evolution: its curves, the current population's bodies (their modules by grid
/// cell, for drawing from above), the lineage of the best, and its newborns' infancies.
pub fn evolution(folder: &Path) -> anyhow::Result<Value> {
    let (config, state) = runs::evolve::read(folder)?;
    let curves = curves::<EvolutionRow>(
        folder,
        &[
            ("generation", |r| r.generation as f64),
            ("best_fitness", |r| r.best_fitness.unwrap_or(f64::NAN)),
            ("mean_fitness", |r| r.mean_fitness.unwrap_or(f64::NAN)),
            ("evaluations", |r| r.evaluations as f64),
            ("wall_seconds", |r| r.wall_seconds),
        ],
    )?;
    let (mut bodies, mut lineage, mut newborns, mut replay) =
        (Vec::new(), Vec::new(), Vec::new(), None);
    if let Some(e) = &state {
        for &id in &e.population {
            let cells = report::evolution::cells(e, id, &config.profile.geometry)?;
            let cells: Vec<Value> =
                cells.iter().map(|(g, kind)| json!([g[0], g[1], format!("{kind:?}")])).collect();
            bodies.push(json!({ "id": id, "fitness": number(e.body(id).score()), "cells": cells }));
        }
        if let Some(&best) = e.population.first()
            && let Some(&target) = config.targets.first()
        {
            // The best body's first infancy, whose best gait the page can replay.
            let (name, run) = runs::evolve::infancy_folder(folder, best, target);
            if run.join("best/controller.json").is_file()
                || run.join(runs::run::CHECKPOINT).is_file()
            {
                replay = Some(json!({ "run": format!("infancy/{name}") }));
            }
        }
        if let Some(&best) = e.population.first() {
            lineage = report::evolution::lineage(e, best).into_iter().map(|(g, f, id, how)| json!({ "generation": g, "fitness": number(f), "id": id, "made": how })).collect();
        }
        for &id in &e.newborns {
            for &target in &config.targets {
                let (_, run) = runs::evolve::infancy_folder(folder, id, target);
                let rows: Option<Vec<GenerationRow>> = generations(&run).ok().flatten();
                let spent = rows.and_then(|r| r.last().map(|r| r.evaluations as f64));
                let spent = spent.unwrap_or(0.0);
                newborns.push(json!({ "id": id, "target": target, "evaluations": spent }));
            }
        }
    }
    Ok(json!({
        "generations": curves,
        "planned": config.evolution.body_generations,
        "infancy_evaluations": config.infancy_evaluations,
        "bodies": bodies,
        "lineage": lineage,
        "newborns": newborns,
        // The finished evolution's replay page, else its best body's infancy, if it can be
        // simulated again (a committed infancy keeps no controller).
        "replay": if folder.join("best/viewer.html").is_file() { json!({ "file": "best/viewer.html" }) } else { replay.unwrap_or(Value::Null) },
    }))
}
