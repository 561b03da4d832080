//! Learners compared per evaluation: a run's best-so-far individual against the evaluations
//! it took, read from its generation summaries, and the evaluations a run needs to reach a
//! given fitness; and, for distance and direction as two objectives, the Pareto front of a
//! run's evaluations and its hypervolume.

use learn::direct::nsga2;
use runs::run::GenerationSummary;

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
        let here = Point {
            evaluations: s.evaluations,
            fitness: s.best_fitness,
            delta_deg: s.best_delta_deg,
            dist_projection: s.best_dist_projection,
        };
        let best = match curve.last() {
            Some(p)
                if here.fitness.partial_cmp(&p.fitness) != Some(std::cmp::Ordering::Greater) =>
            {
                Point { evaluations: s.evaluations, ..*p }
            }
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

/// The hypervolume's reference point: distProjection 0 m and δ 180°, the worst of each, so
/// that every evaluation that walks any distance towards the target counts.
pub const REFERENCE: (f64, f64) = (0.0, 180.0);

/// The non-dominated (distProjection, δ°) pairs of `points`, distProjection maximised and δ
/// minimised, sorted by distProjection, largest first; only those better than [`REFERENCE`]
/// in both.
pub fn front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    // NSGA-II's first front, so that the report and the learner agree on what dominates:
    // its objectives are minimised, so distProjection is negated.
    let inside: Vec<[f64; 2]> = points
        .iter()
        .filter(|&&(d, a)| d > REFERENCE.0 && a < REFERENCE.1)
        .map(|&(d, a)| [-d, a])
        .collect();
    let first = nsga2::fronts(&inside).into_iter().next().unwrap_or_default();
    let mut front: Vec<(f64, f64)> =
        first.into_iter().map(|i| (-inside[i][0], inside[i][1])).collect();
    front.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)));
    front.dedup();
    front
}

/// The front of `points` (distProjection, δ°, fitness), as [`front`], each pair with the best
/// fitness (Eq. 5) of the evaluations at it (equal pairs are rare).
pub fn front_with_fitness(points: &[(f64, f64, f64)]) -> Vec<(f64, f64, f64)> {
    let pairs: Vec<(f64, f64)> = points.iter().map(|&(d, a, _)| (d, a)).collect();
    front(&pairs)
        .into_iter()
        .map(|(d, a)| {
            (
                d,
                a,
                points
                    .iter()
                    .filter(|p| (p.0, p.1) == (d, a))
                    .map(|p| p.2)
                    .fold(f64::NEG_INFINITY, f64::max),
            )
        })
        .collect()
}

/// The best fitness on a [`front_with_fitness`]; None if it is empty. Eq. 5 also weighs the
/// path's length and the penalty, so the run's best fitness need not be on the front.
pub fn best_on_front(front: &[(f64, f64, f64)]) -> Option<f64> {
    front.iter().map(|p| p.2).filter(|f| f.is_finite()).reduce(f64::max)
}

/// The area (m·°) that the front dominates, up to [`REFERENCE`].
pub fn hypervolume(front: &[(f64, f64)]) -> f64 {
    // Largest distance first, δ falling: each point adds the strip between its δ and the
    // previous (larger) δ, as wide as its distance.
    let mut area = 0.0;
    let mut previous = REFERENCE.1;
    for &(d, a) in front {
        area += (d - REFERENCE.0) * (previous - a);
        previous = a;
    }
    area
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(evaluations: usize, best: f64) -> GenerationSummary {
        GenerationSummary {
            best_fitness: best,
            best_delta_deg: best * 10.0,
            best_dist_projection: best,
            evaluations,
            simulations: evaluations,
            ..Default::default()
        }
    }

    #[test]
    fn the_front_and_its_hypervolume_by_hand() {
        let points = [
            (1.0, 90.0),
            (2.0, 100.0),
            (0.5, 10.0),
            (1.5, 95.0),
            (0.4, 20.0),
            (-1.0, 5.0),
            (3.0, 180.0),
        ];
        let f = front(&points);
        assert_eq!(f, [(2.0, 100.0), (1.5, 95.0), (1.0, 90.0), (0.5, 10.0)]);
        // Strips: 2·(180−100) + 1.5·(100−95) + 1·(95−90) + 0.5·(90−10).
        assert_eq!(hypervolume(&f), 160.0 + 7.5 + 5.0 + 40.0);
        assert_eq!(hypervolume(&front(&[(-1.0, 0.0)])), 0.0);
    }

    #[test]
    fn the_best_on_the_front_is_a_front_member_not_the_best_overall() {
        // (1.0, 50°) is dominated by (1.2, 40°) yet has the best fitness: it is not counted.
        let points = [(1.2, 40.0, 0.5), (1.0, 50.0, 0.9), (0.3, 5.0, 0.2), (0.2, 6.0, 0.1)];
        let front = front_with_fitness(&points);
        assert_eq!(front, [(1.2, 40.0, 0.5), (0.3, 5.0, 0.2)]);
        assert_eq!(best_on_front(&front), Some(0.5));
        assert_eq!(
            best_on_front(&front_with_fitness(&[(-1.0, 10.0, 0.3)])),
            None,
            "behind the reference point"
        );
    }

    #[test]
    fn the_best_so_far_never_falls_and_keeps_its_own_components() {
        let s = [summary(20, f64::NAN), summary(40, 0.5), summary(60, 0.3), summary(80, 0.9)];
        let c = best_so_far(&s);
        assert_eq!(
            c.iter().map(|p| (p.evaluations, p.fitness)).collect::<Vec<_>>(),
            [(40, 0.5), (60, 0.5), (80, 0.9)]
        );
        assert_eq!(c[1].delta_deg, 5.0, "the components of the best, not of batch 60's best");
        assert_eq!(at(&c, 70).map(|p| p.fitness), Some(0.5));
        assert_eq!(at(&c, 80).map(|p| p.fitness), Some(0.9));
        assert_eq!(at(&c, 81), None);
        assert_eq!(to_reach(&c, 0.5), Some(40));
        assert_eq!(to_reach(&c, 0.6), Some(80));
        assert_eq!(to_reach(&c, 1.0), None);
    }
}
