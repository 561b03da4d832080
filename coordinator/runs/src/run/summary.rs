//! What a run records of each generation and each evaluation: `generations.csv`'s rows and
//! the facts beside each result.

use crate::rows::GenerationRow;
use crate::run::{Batch, RunConfig};
use protocol::{Body, CpgParams, EvaluationResult, Layout};
use serde::{Deserialize, Serialize};

/// The summary of one generation: a `generations.csv` row. (Its default, every figure 0, is
/// for tests that need a summary with a few figures set.)
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GenerationSummary {
    pub generation: u32,
    pub best_fitness: f64,
    pub mean_fitness: f64,
    pub median_fitness: f64,
    pub best_delta_deg: f64,
    /// The population's mean δ: the paper's Fig. 4 quantity.
    pub mean_delta_deg: f64,
    pub best_dist_projection: f64,
    pub best_length_tra: f64,
    /// The share of evaluations that are movers (see [`EvaluationFacts`]).
    pub mover_share: f64,
    /// The mean δ over movers only.
    pub mean_delta_deg_movers: f64,
    /// The mean of (child's fitness − its first parent's), over the children that are not
    /// elites and whose parent and own evaluations were valid: what breeding does to fitness.
    pub mean_child_minus_parent: f64,
    /// The mean number of oscillating hinges per individual.
    pub mean_oscillating_hinges: f64,
    /// The count of the groups the learner reports ([`learn::Groups`]: HyperNEAT's
    /// species, NSGA-II's fronts); 0 for a learner without groups. Named for the paper's learner.
    pub species: usize,
    /// Evaluations so far, as the learner counts them: the budget's unit.
    pub evaluations: usize,
    pub wall_seconds: f64,
    /// Simulations run so far: the evaluations less those served from the run's own results
    /// (`run::cache`).
    pub simulations: usize,
}

/// A summary of checkpoint version 4, before the cache: every evaluation was simulated.
#[derive(Deserialize)]
pub(super) struct GenerationSummaryV4 {
    generation: u32,
    best_fitness: f64,
    mean_fitness: f64,
    median_fitness: f64,
    best_delta_deg: f64,
    mean_delta_deg: f64,
    best_dist_projection: f64,
    best_length_tra: f64,
    mover_share: f64,
    mean_delta_deg_movers: f64,
    mean_child_minus_parent: f64,
    mean_oscillating_hinges: f64,
    species: usize,
    evaluations: usize,
    wall_seconds: f64,
}

impl From<GenerationSummaryV4> for GenerationSummary {
    fn from(s: GenerationSummaryV4) -> GenerationSummary {
        GenerationSummary {
            generation: s.generation,
            best_fitness: s.best_fitness,
            mean_fitness: s.mean_fitness,
            median_fitness: s.median_fitness,
            best_delta_deg: s.best_delta_deg,
            mean_delta_deg: s.mean_delta_deg,
            best_dist_projection: s.best_dist_projection,
            best_length_tra: s.best_length_tra,
            mover_share: s.mover_share,
            mean_delta_deg_movers: s.mean_delta_deg_movers,
            mean_child_minus_parent: s.mean_child_minus_parent,
            mean_oscillating_hinges: s.mean_oscillating_hinges,
            species: s.species,
            evaluations: s.evaluations,
            wall_seconds: s.wall_seconds,
            simulations: s.evaluations,
        }
    }
}

/// What is measured of one evaluation beyond its fitness, for the CSVs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationFacts {
    /// |T1 − T0| of the core on the ground plane (m); NaN for an invalid evaluation.
    pub displacement: f64,
    /// Whether the displacement reaches `diagnostics.mover_displacement_m`.
    pub mover: bool,
    /// Hinges whose commanded angle oscillates over the second half (`sim::oscillation`).
    pub oscillating_hinges: usize,
}

impl EvaluationFacts {
    /// The facts of a simulated evaluation of `params` (from its trajectory, so not of a
    /// result served from the cache, which has none).
    pub fn of(
        r: &EvaluationResult,
        params: &CpgParams,
        body: &Body,
        layout: &Layout,
        config: &RunConfig,
    ) -> EvaluationFacts {
        let threshold = config.experiment.diagnostics.mover_displacement_m;
        let displacement = match (r.fitness, r.trajectory.first(), r.trajectory.last()) {
            (Some(_), Some(a), Some(b)) => (b.x - a.x).hypot(b.y - a.y),
            _ => f64::NAN,
        };
        let oscillating_hinges =
            sim::oscillation::oscillating_hinges(body, layout, params, &config.profile);
        EvaluationFacts { displacement, mover: displacement >= threshold, oscillating_hinges }
    }
}

impl GenerationSummary {
    /// Summarises a generation. Means and the median are over valid evaluations; the best is
    /// the fittest individual (NaN figures if none was valid).
    pub fn of(
        g: &Batch,
        facts: &[EvaluationFacts],
        evaluations: usize,
        simulations: usize,
        wall_seconds: f64,
    ) -> Self {
        let valid: Vec<&protocol::Fitness> =
            g.results.iter().filter_map(|r| r.fitness.as_ref()).collect();
        let mut fit: Vec<f64> = valid.iter().map(|f| f.fitness).collect();
        fit.sort_by(f64::total_cmp);
        let median = protocol::stats::median(fit.clone());
        let best = g.results[g.best()].fitness;
        let movers: Vec<&protocol::Fitness> = g
            .results
            .iter()
            .zip(facts)
            .filter(|(_, f)| f.mover)
            .filter_map(|(r, _)| r.fitness.as_ref())
            .collect();
        let gains = g
            .results
            .iter()
            .zip(g.candidates.iter().map(|c| &c.origin))
            .filter(|(_, o)| !o.carried)
            .filter_map(|(r, o)| {
                let child = r.fitness?.fitness;
                o.parent_fitness.is_finite().then_some(child - o.parent_fitness)
            });
        GenerationSummary {
            generation: g.number,
            best_fitness: best.map_or(f64::NAN, |f| f.fitness),
            mean_fitness: mean(fit.iter().copied()),
            median_fitness: median,
            best_delta_deg: best.map_or(f64::NAN, |f| f.delta.to_degrees()),
            mean_delta_deg: mean(valid.iter().map(|f| f.delta.to_degrees())),
            best_dist_projection: best.map_or(f64::NAN, |f| f.dist_projection),
            best_length_tra: best.map_or(f64::NAN, |f| f.length_tra),
            mover_share: facts.iter().filter(|f| f.mover).count() as f64
                / facts.len().max(1) as f64,
            mean_delta_deg_movers: mean(movers.iter().map(|f| f.delta.to_degrees())),
            mean_child_minus_parent: mean(gains),
            mean_oscillating_hinges: mean(facts.iter().map(|f| f.oscillating_hinges as f64)),
            species: g.told.groups.map_or(0, |groups| groups.count),
            evaluations,
            wall_seconds,
            simulations,
        }
    }

    /// The row of `generations.csv`, with `learner_seconds`, the wall time the learner took
    /// to ask for and be told this batch (a measurement, like `wall_seconds`, so not part of
    /// the summary that the checkpoint keeps).
    /// The summary as its row of `generations.csv`, with the learner's own seconds.
    pub(super) fn row(&self, learner_seconds: f64) -> GenerationRow {
        GenerationRow {
            generation: self.generation,
            best_fitness: self.best_fitness,
            mean_fitness: self.mean_fitness,
            median_fitness: self.median_fitness,
            best_delta_deg: self.best_delta_deg,
            mean_delta_deg: self.mean_delta_deg,
            best_dist_projection_m: self.best_dist_projection,
            best_length_tra_m: self.best_length_tra,
            mover_share: self.mover_share,
            mean_delta_deg_movers: self.mean_delta_deg_movers,
            mean_child_minus_parent: self.mean_child_minus_parent,
            mean_oscillating_hinges: self.mean_oscillating_hinges,
            species: self.species,
            evaluations: self.evaluations,
            wall_seconds: self.wall_seconds,
            simulations: Some(self.simulations),
            learner_seconds: Some(learner_seconds),
        }
    }
}

/// The mean of some numbers; NaN for none.
fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}
