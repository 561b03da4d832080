//! NSGA-II (Deb et al. 2002) on the direct encoding, with two objectives: walk far in the
//! target direction (maximise distProjection) and straight at it (minimise δ), instead of
//! Eq. 5's one number that weighs them.
//!
//! Each generation: offspring of the parent population by binary tournaments on (front,
//! crowding distance), simulated binary crossover and polynomial mutation (η 15 and 20, the
//! paper's), in the box scaled to [−1, 1] per parameter, where they stay; told their results,
//! parents and offspring are sorted into non-dominated fronts and the best `population`, by
//! front and then crowding distance, become the next parents. The first generation is uniform
//! draws. An invalid evaluation is dominated by every valid one.

use super::Encoding;
use crate::config::ExperimentConfig;
use crate::fitness::FitnessName;
use crate::{
    Candidate, Evaluated, Groups, Inherited, Learner, LearnerState, Origin, Told, in_batch_order,
};
use protocol::{Body, Layout};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A point and its two objectives, both to be minimised: (−distProjection, δ in degrees).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Member {
    /// In [−1, 1] units.
    pub point: Vec<f64>,
    pub objectives: [f64; 2],
}

/// NSGA-II's state between generations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Nsga2State {
    rng: ChaCha8Rng,
    parents: Vec<Member>,
    /// The points asked for and not told yet.
    asked: Vec<Vec<f64>>,
}

pub struct Nsga2 {
    state: Nsga2State,
    encoding: Encoding,
    population: usize,
    crossover_probability: f64,
    crossover_eta: f64,
    mutation_eta: f64,
    /// Points to evaluate first (unit box), in the initial population.
    first: Vec<Vec<f64>>,
    /// The run's fitness, which names the two objectives.
    fitness: FitnessName,
}

/// Whether `a` dominates `b`: no worse in both objectives, better in one.
pub fn dominates(a: &[f64; 2], b: &[f64; 2]) -> bool {
    a[0] <= b[0] && a[1] <= b[1] && (a[0] < b[0] || a[1] < b[1])
}

/// The fronts of `points` (indices), best first (fast non-dominated sort).
pub fn fronts(points: &[[f64; 2]]) -> Vec<Vec<usize>> {
    let n = points.len();
    let mut dominated_by: Vec<usize> = vec![0; n];
    let mut dominating: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if dominates(&points[i], &points[j]) {
                dominating[i].push(j);
            } else if dominates(&points[j], &points[i]) {
                dominated_by[i] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominating[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        fronts.push(current);
        current = next;
    }
    fronts
}

/// Each front member's crowding distance (∞ at the ends of each objective's range).
fn crowding(points: &[[f64; 2]], front: &[usize]) -> Vec<f64> {
    let mut distance = vec![0.0; front.len()];
    // m is the objective, an index inside each point.
    for m in [0, 1] {
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&a, &b| points[front[a]][m].total_cmp(&points[front[b]][m]).then(a.cmp(&b)));
        let (lo, hi) = (
            points[front[order[0]]][m],
            points[front[*order.last().expect("a front has a member")]][m],
        );
        distance[order[0]] = f64::INFINITY;
        distance[*order.last().expect("a front has a member")] = f64::INFINITY;
        let span = hi - lo;
        if !(span.is_finite() && span > 0.0) {
            continue;
        }
        for k in 1..order.len().saturating_sub(1) {
            distance[order[k]] +=
                (points[front[order[k + 1]]][m] - points[front[order[k - 1]]][m]) / span;
        }
    }
    distance
}

impl Nsga2 {
    pub fn new(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> Nsga2 {
        Nsga2::restore(
            Nsga2State {
                rng: ChaCha8Rng::seed_from_u64(seed),
                parents: Vec::new(),
                asked: Vec::new(),
            },
            config,
            body,
            layout,
        )
    }

    pub fn restore(
        state: Nsga2State,
        config: &ExperimentConfig,
        body: &Body,
        layout: &Layout,
    ) -> Nsga2 {
        let encoding = Encoding::new(body, layout, &config.direct);
        let c = &config.nsga2;
        Nsga2 {
            state,
            encoding,
            population: config.evolution.population,
            crossover_probability: c.crossover_probability,
            crossover_eta: c.crossover_eta,
            mutation_eta: c.mutation_eta,
            first: Vec::new(),
            fitness: config.fitness,
        }
    }

    /// Each parent's (front, crowding distance), for the tournaments.
    fn ranks(&self) -> Vec<(usize, f64)> {
        let points: Vec<[f64; 2]> = self.state.parents.iter().map(|m| m.objectives).collect();
        let mut ranks = vec![(0, 0.0); points.len()];
        for (f, front) in fronts(&points).iter().enumerate() {
            for (k, d) in crowding(&points, front).into_iter().enumerate() {
                ranks[front[k]] = (f, d);
            }
        }
        ranks
    }

    fn tournament(&mut self, ranks: &[(usize, f64)]) -> usize {
        let n = ranks.len();
        let (a, b) = (self.state.rng.random_range(0..n), self.state.rng.random_range(0..n));
        let better = |x: usize, y: usize| {
            ranks[x].0 < ranks[y].0 || (ranks[x].0 == ranks[y].0 && ranks[x].1 > ranks[y].1)
        };
        if better(b, a) { b } else { a }
    }

    /// Simulated binary crossover of two points, per coordinate with probability ½, in [−1, 1].
    fn crossover(&mut self, a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (mut x, mut y) = (a.to_vec(), b.to_vec());
        if !self.state.rng.random_bool(self.crossover_probability) {
            return (x, y);
        }
        let eta = self.crossover_eta;
        for i in 0..x.len() {
            if !self.state.rng.random_bool(0.5) {
                continue;
            }
            let u: f64 = self.state.rng.random();
            let beta = if u <= 0.5 {
                libm::pow(2.0 * u, 1.0 / (eta + 1.0))
            } else {
                libm::pow(1.0 / (2.0 * (1.0 - u)), 1.0 / (eta + 1.0))
            };
            let (p, q) = (x[i], y[i]);
            x[i] = (0.5 * ((1.0 + beta) * p + (1.0 - beta) * q)).clamp(-1.0, 1.0);
            y[i] = (0.5 * ((1.0 - beta) * p + (1.0 + beta) * q)).clamp(-1.0, 1.0);
        }
        (x, y)
    }

    /// Polynomial mutation, each coordinate with probability 1/n, in [−1, 1].
    fn mutate(&mut self, x: &mut [f64]) {
        let n = x.len();
        let eta = self.mutation_eta;
        for v in x.iter_mut() {
            if !self.state.rng.random_bool(1.0 / n as f64) {
                continue;
            }
            let u: f64 = self.state.rng.random();
            let delta = if u < 0.5 {
                libm::pow(2.0 * u, 1.0 / (eta + 1.0)) - 1.0
            } else {
                1.0 - libm::pow(2.0 * (1.0 - u), 1.0 / (eta + 1.0))
            };
            *v = (*v + 2.0 * delta).clamp(-1.0, 1.0);
        }
    }
}

impl Learner for Nsga2 {
    /// One generation of `population` candidates, whatever `limit`.
    fn ask(&mut self, _limit: usize) -> Vec<Candidate> {
        let n = self.population;
        let inherited = self.first.len();
        let (points, origin) = if self.state.parents.is_empty() {
            let first = std::mem::take(&mut self.first);
            let drawn: Vec<Vec<f64>> =
                (first.len()..n).map(|_| self.encoding.sample_unit(&mut self.state.rng)).collect();
            (first.into_iter().chain(drawn).collect(), Origin::SAMPLED)
        } else {
            let ranks = self.ranks();
            let mut points: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
            while points.len() < n {
                let (a, b) = (self.tournament(&ranks), self.tournament(&ranks));
                let (pa, pb) =
                    (self.state.parents[a].point.clone(), self.state.parents[b].point.clone());
                let (mut x, mut y) = self.crossover(&pa, &pb);
                self.mutate(&mut x);
                self.mutate(&mut y);
                points.push(x);
                points.push(y);
            }
            points.truncate(n);
            (points, Origin::without_parents("bred"))
        };
        let candidates = self.encoding.unit_candidates(&points, inherited, &origin);
        self.state.asked = points;
        candidates
    }

    fn tell(&mut self, told: &[Evaluated<'_>]) -> anyhow::Result<Told> {
        let asked = std::mem::take(&mut self.state.asked);
        anyhow::ensure!(
            !asked.is_empty(),
            "NSGA-II was told {} results without being asked",
            told.len()
        );
        let results = in_batch_order(told, asked.len(), "NSGA-II")?;
        let mut all = std::mem::take(&mut self.state.parents);
        all.extend(
            asked
                .into_iter()
                .zip(results)
                .map(|(point, r)| Member { point, objectives: self.fitness.objectives(r) }),
        );
        let points: Vec<[f64; 2]> = all.iter().map(|m| m.objectives).collect();
        let mut keep: Vec<usize> = Vec::with_capacity(self.population);
        let sorted = fronts(&points);
        let count = sorted.len();
        for front in sorted {
            if keep.len() + front.len() <= self.population {
                keep.extend(&front);
                continue;
            }
            let distance = crowding(&points, &front);
            let mut order: Vec<usize> = (0..front.len()).collect();
            order.sort_by(|&a, &b| {
                distance[b].total_cmp(&distance[a]).then(front[a].cmp(&front[b]))
            });
            keep.extend(order.into_iter().take(self.population - keep.len()).map(|k| front[k]));
            break;
        }
        self.state.parents = keep.into_iter().map(|i| all[i].clone()).collect();
        // The fronts of parents and offspring together.
        Ok(Told { groups: Some(Groups { name: "fronts", count }) })
    }

    fn state(&self) -> LearnerState {
        LearnerState::Nsga2(self.state.clone())
    }

    fn inherit(&mut self, inherited: &Inherited) -> anyhow::Result<()> {
        self.first = self.encoding.first_points(
            inherited.controllers("NSGA-II")?,
            self.population,
            "NSGA-II",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Genotype;
    use protocol::{EvaluationResult, Fitness, Validity};

    #[test]
    fn fronts_and_crowding_are_those_of_the_definition() {
        let p = [
            [0.0, 3.0],
            [1.0, 1.0],
            [3.0, 0.0],
            [2.0, 2.0],
            [4.0, 4.0],
            [f64::INFINITY, f64::INFINITY],
        ];
        assert_eq!(fronts(&p), vec![vec![0, 1, 2], vec![3], vec![4], vec![5]]);
        let d = crowding(&p, &[0, 1, 2]);
        assert_eq!((d[0], d[2]), (f64::INFINITY, f64::INFINITY));
        assert_eq!(d[1], (3.0 - 0.0) / 3.0 + (3.0 - 0.0) / 3.0);
        assert!(dominates(&[0.0, 0.0], &[0.0, 1.0]) && !dominates(&[0.0, 1.0], &[0.0, 1.0]));
    }

    /// On a known two-objective problem the front must spread and improve: objectives are
    /// (−x0, x0² + x1²), so the front is x1 = 0 with x0 from 0 to 1.
    #[test]
    fn it_approaches_the_front_of_a_simple_problem_and_restores_exactly() {
        let body = protocol::robot_file::builtin("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let config = ExperimentConfig::default();
        let mut a = Nsga2::new(&config, &body, &layout, 5);
        let result = |c: &Candidate, limits: &[f64]| {
            let Genotype::Direct(p) = &c.genotype else { unreachable!() };
            let (x0, x1) = (p[0] / limits[0], p[1] / limits[1]);
            let f = Fitness {
                delta: (x0 * x0 + x1 * x1).to_radians(),
                dist_projection: x0,
                penalty: 0.0,
                length_tra: 1.0,
                fitness: 0.0,
            };
            EvaluationResult {
                trajectory: vec![],
                fitness: Some(f),
                validity: Validity::Valid,
                sim_seconds: 0.0,
            }
        };
        for g in 0..100 {
            let batch = a.ask(usize::MAX);
            assert_eq!(batch.len(), 20);
            assert!(
                batch.iter().all(|c| c.origin.making == if g == 0 { "sampled" } else { "bred" })
            );
            let limits = a.encoding.limits();
            for c in &batch {
                let Genotype::Direct(p) = &c.genotype else { unreachable!() };
                assert!(
                    p.iter().zip(&limits).all(|(v, l)| v.abs() <= *l),
                    "a candidate outside the box"
                );
            }
            a.tell(&Evaluated::all(&batch.iter().map(|c| result(c, &limits)).collect::<Vec<_>>()))
                .unwrap();
            if g == 30 {
                let bytes = postcard::to_stdvec(&a.state()).unwrap();
                let LearnerState::Nsga2(state) = postcard::from_bytes(&bytes).unwrap() else {
                    panic!("an NSGA-II state")
                };
                let mut b = Nsga2::restore(state, &config, &body, &layout);
                let (x, y) = (a.ask(usize::MAX), b.ask(usize::MAX));
                assert!(x.iter().map(|c| &c.genotype).eq(y.iter().map(|c| &c.genotype)));
                a.tell(&Evaluated::all(&x.iter().map(|c| result(c, &limits)).collect::<Vec<_>>()))
                    .unwrap();
            }
        }
        let x0: Vec<f64> = a.state.parents.iter().map(|m| m.point[0]).collect();
        let x1 = a.state.parents.iter().map(|m| m.point[1].abs()).sum::<f64>() / 20.0;
        let (lo, hi) = (
            x0.iter().copied().fold(f64::INFINITY, f64::min),
            x0.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        assert!(hi > 0.98, "the front's far end: x0 {hi}");
        assert!(lo < 0.1, "the front spreads back to x0 = 0: {lo}");
        // Uniform draws have a mean |x1| of 0.5.
        assert!(x1 < 0.1, "the parents near x1 = 0: mean |x1| {x1}");
    }
}
