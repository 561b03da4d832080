//! Learners compared per evaluation: a run's best-so-far individual against the evaluations
//! it took, read from its generation summaries, and the evaluations a run needs to reach a
//! given fitness.

use crate::run::GenerationSummary;

/// The best individual seen after some evaluations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub evaluations: usize,
    pub fitness: f64,
    pub delta_deg: f64,
    pub dist_projection: f64,
}

/// The best-so-far individual after each batch (the earlier of equals kept); batches without
/// a valid evaluation before the first that has one are left out.
pub fn best_so_far(summaries: &[GenerationSummary]) -> Vec<Point> {
    let mut curve: Vec<Point> = Vec::with_capacity(summaries.len());
    for s in summaries {
        let here = Point { evaluations: s.evaluations, fitness: s.best_fitness, delta_deg: s.best_delta_deg, dist_projection: s.best_dist_projection };
        let best = match curve.last() {
            Some(p) if !(here.fitness > p.fitness) => Point { evaluations: s.evaluations, ..*p },
            _ if here.fitness.is_finite() => here,
            _ => continue,
        };
        curve.push(best);
    }
    curve
}

/// The best so far after `evaluations` (the last batch that ended by then); None if the run
/// has not got that far.
pub fn at(curve: &[Point], evaluations: usize) -> Option<Point> {
    if curve.last().is_none_or(|p| p.evaluations < evaluations) {
        return None;
    }
    curve.iter().take_while(|p| p.evaluations <= evaluations).last().copied()
}

/// The evaluations after which the best so far first reaches `fitness`; None if it never does.
pub fn to_reach(curve: &[Point], fitness: f64) -> Option<usize> {
    curve.iter().find(|p| p.fitness >= fitness).map(|p| p.evaluations)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(evaluations: usize, best: f64) -> GenerationSummary {
        GenerationSummary {
            generation: 0,
            best_fitness: best,
            mean_fitness: 0.0,
            median_fitness: 0.0,
            best_delta_deg: best * 10.0,
            mean_delta_deg: 0.0,
            best_dist_projection: best,
            best_length_tra: 0.0,
            mover_share: 0.0,
            mean_delta_deg_movers: 0.0,
            mean_child_minus_parent: 0.0,
            mean_oscillating_hinges: 0.0,
            species: 0,
            evaluations,
            wall_seconds: 0.0,
        }
    }

    #[test]
    fn the_best_so_far_never_falls_and_keeps_its_own_components() {
        let s = [summary(20, f64::NAN), summary(40, 0.5), summary(60, 0.3), summary(80, 0.9)];
        let c = best_so_far(&s);
        assert_eq!(c.iter().map(|p| (p.evaluations, p.fitness)).collect::<Vec<_>>(), [(40, 0.5), (60, 0.5), (80, 0.9)]);
        assert_eq!(c[1].delta_deg, 5.0, "the components of the best, not of batch 60's best");
        assert_eq!(at(&c, 70).map(|p| p.fitness), Some(0.5));
        assert_eq!(at(&c, 80).map(|p| p.fitness), Some(0.9));
        assert_eq!(at(&c, 81), None);
        assert_eq!(to_reach(&c, 0.5), Some(40));
        assert_eq!(to_reach(&c, 0.6), Some(80));
        assert_eq!(to_reach(&c, 1.0), None);
    }
}
