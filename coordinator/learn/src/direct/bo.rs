//! Bayesian optimisation on the direct encoding, as in the group's follow-up (Lan et al.,
//! Applied Soft Computing 2021): a Gaussian-process surrogate of fitness over the box scaled to
//! [−1, 1], and each batch the q points of highest expected improvement, chosen one after the
//! other by the constant liar (Ginsbourger et al. 2010): a chosen point is added to the data
//! with the worst fitness seen as its value, so the next one is sought elsewhere.
//!
//! The GP is `egobox-gp`'s ordinary kriging (constant mean, squared-exponential correlation),
//! with KPLS reducing the length scales to `bo.kpls_dim`, fitted by maximum likelihood on
//! every batch to the `bo.max_points` fittest evaluations so far; the lies reuse the fitted length scales. (`egobox-ego`, the same authors'
//! optimiser, is not used: it depends on `bincode`, docs/learners.md.) The expected
//! improvement is maximised over `bo.candidates` points: uniform draws from the box and, for a
//! quarter of them, Gaussian steps (σ 0.1) from the best points seen. The first batch is
//! uniform draws. An invalid evaluation enters the data with the worst valid fitness.
//!
//! Cost: the fit is O(n³) in the n points it is fitted to (a Cholesky factorisation per
//! likelihood evaluation), each lie another factorisation, and each candidate's prediction
//! O(n²) (its variance); so n is capped at `bo.max_points`, and past that a step costs the
//! same however long the run. `coordinator/examples/bo_cost.rs` measures a step.

use super::Encoding;
use crate::config::ExperimentConfig;
use crate::{
    Candidate, Evaluated, Inherited, Learner, LearnerState, Origin, Told, gaussian, in_batch_order,
};
use egobox_gp::correlation_models::SquaredExponentialCorr;
use egobox_gp::mean_models::ConstantMean;
use egobox_gp::{GaussianProcess, ThetaTuning};
use linfa::prelude::{Dataset, Fit};
use ndarray::{Array1, Array2};
use protocol::{Body, Layout};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

type Kriging = GaussianProcess<f64, ConstantMean, SquaredExponentialCorr>;

/// BO's state: the data (points in [−1, 1] units and their fitness) and the generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoState {
    rng: ChaCha8Rng,
    points: Vec<Vec<f64>>,
    /// Eq. 5 per point; −∞ for an invalid evaluation.
    fitness: Vec<f64>,
    asked: Vec<Vec<f64>>,
}

impl BoState {
    /// A state that has seen `points` (in [−1, 1] units) with `fitness`: for measuring a
    /// step's cost at a given size (`examples/bo_cost.rs`).
    pub fn with_data(seed: u64, points: Vec<Vec<f64>>, fitness: Vec<f64>) -> BoState {
        BoState { rng: ChaCha8Rng::seed_from_u64(seed), points, fitness, asked: Vec::new() }
    }
}

pub struct Bo {
    state: BoState,
    encoding: Encoding,
    batch: usize,
    kpls_dim: usize,
    candidates: usize,
    max_points: usize,
    gp_starts: usize,
    /// What `ask` had to fall back on, for the run loop to log.
    warnings: Vec<String>,
    /// Points to evaluate first (unit box), all in the first batch.
    first: Vec<Vec<f64>>,
}

/// The standard normal density and distribution function.
fn phi(z: f64) -> f64 {
    libm::exp(-0.5 * z * z) / (2.0 * std::f64::consts::PI).sqrt()
}

fn cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// Expected improvement over `best` of a Gaussian prediction (mean, variance), maximising.
pub fn expected_improvement(mean: f64, variance: f64, best: f64) -> f64 {
    let s = variance.max(0.0).sqrt();
    if s < 1e-12 {
        return (mean - best).max(0.0);
    }
    let z = (mean - best) / s;
    (mean - best) * cdf(z) + s * phi(z)
}

impl Bo {
    pub fn new(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> Bo {
        Bo::restore(
            BoState {
                rng: ChaCha8Rng::seed_from_u64(seed),
                points: Vec::new(),
                fitness: Vec::new(),
                asked: Vec::new(),
            },
            config,
            body,
            layout,
        )
    }

    pub fn restore(state: BoState, config: &ExperimentConfig, body: &Body, layout: &Layout) -> Bo {
        let encoding = Encoding::new(body, layout, &config.direct);
        Bo {
            state,
            encoding,
            batch: config.bo.batch,
            kpls_dim: config.bo.kpls_dim,
            candidates: config.bo.candidates,
            max_points: config.bo.max_points,
            gp_starts: config.bo.gp_starts,
            first: Vec::new(),
            warnings: Vec::new(),
        }
    }

    fn uniform(&mut self) -> Vec<f64> {
        self.encoding.sample_unit(&mut self.state.rng)
    }

    /// The data as the GP sees it: the `max_points` fittest evaluations (the earlier of
    /// equals), invalid ones at the worst valid fitness.
    fn data(&self) -> (Array2<f64>, Array1<f64>) {
        let worst = self
            .state
            .fitness
            .iter()
            .copied()
            .filter(|f| f.is_finite())
            .fold(f64::INFINITY, f64::min);
        let worst = if worst.is_finite() { worst } else { 0.0 };
        let mut kept: Vec<usize> = (0..self.state.points.len()).collect();
        kept.sort_by(|&a, &b| {
            self.state.fitness[b].total_cmp(&self.state.fitness[a]).then(a.cmp(&b))
        });
        kept.truncate(self.max_points);
        kept.sort_unstable();
        let x = Array2::from_shape_fn((kept.len(), self.encoding.dimension()), |(i, j)| {
            self.state.points[kept[i]][j]
        });
        let y = Array1::from_iter(
            kept.iter()
                .map(|&i| self.state.fitness[i])
                .map(|f| if f.is_finite() { f } else { worst }),
        );
        (x, y)
    }

    fn fit(
        &self,
        x: &Array2<f64>,
        y: &Array1<f64>,
        theta: Option<&Array1<f64>>,
    ) -> anyhow::Result<Kriging> {
        let kpls = self.kpls_dim.min(self.encoding.dimension());
        let mut params =
            Kriging::params(ConstantMean::default(), SquaredExponentialCorr::default())
                .kpls_dim(Some(kpls))
                .n_start(self.gp_starts);
        if let Some(theta) = theta {
            params = params.theta_tuning(ThetaTuning::Fixed(theta.clone()));
        }
        params
            .fit(&Dataset::new(x.clone(), y.clone()))
            .map_err(|e| anyhow::anyhow!("fitting the GP to {} points: {e}", x.nrows()))
    }

    /// The point of highest expected improvement under `gp` among fresh candidates.
    fn best_candidate(
        &mut self,
        gp: &Kriging,
        x: &Array2<f64>,
        y: &Array1<f64>,
    ) -> anyhow::Result<Vec<f64>> {
        let d = self.encoding.dimension();
        let best = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // Local steps from the five best points seen, then uniform draws.
        let mut order: Vec<usize> = (0..y.len()).collect();
        order.sort_by(|&a, &b| y[b].total_cmp(&y[a]).then(a.cmp(&b)));
        let local = self.candidates / 4;
        let mut pool: Vec<Vec<f64>> = Vec::with_capacity(self.candidates);
        for k in 0..local {
            let centre = x.row(order[k % order.len().min(5)]);
            pool.push(
                (0..d)
                    .map(|j| (centre[j] + gaussian(&mut self.state.rng, 0.1)).clamp(-1.0, 1.0))
                    .collect(),
            );
        }
        while pool.len() < self.candidates {
            let u = self.uniform();
            pool.push(u);
        }
        let grid = Array2::from_shape_fn((pool.len(), d), |(i, j)| pool[i][j]);
        let (mean, variance) =
            gp.predict_valvar(&grid).map_err(|e| anyhow::anyhow!("the GP's prediction: {e}"))?;
        let mut chosen = 0;
        let mut top = f64::NEG_INFINITY;
        for i in 0..pool.len() {
            let ei = expected_improvement(mean[i], variance[i], best);
            if ei > top {
                top = ei;
                chosen = i;
            }
        }
        Ok(pool.swap_remove(chosen))
    }

    fn propose(&mut self, q: usize) -> anyhow::Result<Vec<Vec<f64>>> {
        if self.state.points.is_empty() {
            return Ok((0..q).map(|_| self.uniform()).collect());
        }
        let (mut x, mut y) = self.data();
        let gp = self.fit(&x, &y, None)?;
        let theta = gp.theta().clone();
        let lie = y.iter().copied().fold(f64::INFINITY, f64::min);
        let mut chosen = Vec::with_capacity(q);
        let mut model = gp;
        for k in 0..q {
            let point = self.best_candidate(&model, &x, &y)?;
            chosen.push(point.clone());
            if k + 1 < q {
                x.push_row(ndarray::ArrayView1::from(&point)).expect("same width");
                y = ndarray::concatenate![ndarray::Axis(0), y, ndarray::array![lie]];
                model = self.fit(&x, &y, Some(&theta))?;
            }
        }
        Ok(chosen)
    }
}

impl Learner for Bo {
    fn ask(&mut self, limit: usize) -> Vec<Candidate> {
        let q = self.batch.min(limit);
        let first = std::mem::take(&mut self.first);
        let inherited = first.len();
        let points: Vec<Vec<f64>> = if inherited > 0 {
            // The inherited points, then the uniform draws of an empty model for the rest.
            let rest: Vec<Vec<f64>> = (inherited..q).map(|_| self.uniform()).collect();
            first.into_iter().chain(rest).collect()
        } else {
            // A surrogate that cannot be fitted (e.g. every fitness equal) falls back to
            // uniform draws for this batch, from the same generator, so the run stays
            // reproducible.
            match self.propose(q) {
                Ok(p) => p,
                Err(e) => {
                    self.warnings.push(format!(
                        "Bayesian optimisation proposes uniform draws this batch: {e:#}"
                    ));
                    (0..q).map(|_| self.uniform()).collect()
                }
            }
        };
        let candidates = self.encoding.unit_candidates(&points, inherited, &Origin::SAMPLED);
        self.state.asked = points;
        candidates
    }

    fn tell(&mut self, told: &[Evaluated<'_>]) -> anyhow::Result<Told> {
        let asked = std::mem::take(&mut self.state.asked);
        anyhow::ensure!(
            !asked.is_empty(),
            "Bayesian optimisation was told {} results without being asked",
            told.len()
        );
        let results = in_batch_order(told, asked.len(), "Bayesian optimisation")?;
        for (point, r) in asked.into_iter().zip(results) {
            self.state.points.push(point);
            self.state.fitness.push(r.score());
        }
        Ok(Told::default())
    }

    fn state(&self) -> LearnerState {
        LearnerState::Bo(self.state.clone())
    }

    fn inherit(&mut self, inherited: &Inherited) -> anyhow::Result<()> {
        self.first = self.encoding.first_points(
            inherited.controllers("Bayesian optimisation")?,
            self.batch,
            "Bayesian optimisation",
        )?;
        Ok(())
    }

    fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Genotype;
    use protocol::{EvaluationResult, Fitness, Validity};

    #[test]
    fn expected_improvement_is_that_of_the_formula() {
        assert_eq!(expected_improvement(1.0, 0.0, 0.5), 0.5);
        assert_eq!(expected_improvement(0.0, 0.0, 0.5), 0.0);
        // At the incumbent with unit variance: σ·φ(0) = 0.3989...
        assert!((expected_improvement(0.5, 1.0, 0.5) - 0.398_942_280_401_432_7).abs() < 1e-12);
        assert!(expected_improvement(2.0, 1.0, 0.0) > expected_improvement(1.0, 1.0, 0.0));
    }

    /// A surrogate that cannot be fitted (here: to one point) gives uniform draws, and says
    /// so for the run loop to log.
    #[test]
    fn an_unfittable_surrogate_falls_back_to_uniform_draws_and_says_so() {
        let body = protocol::robot_file::builtin("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let mut config = ExperimentConfig::default();
        config.bo.batch = 1;
        let mut bo = Bo::new(&config, &body, &layout, 3);
        let first = bo.ask(usize::MAX);
        assert!(bo.take_warnings().is_empty(), "the first batch is uniform by design");
        let invalid = EvaluationResult {
            trajectory: vec![],
            fitness: None,
            validity: Validity::Invalid("test".into()),
            sim_seconds: 0.0,
        };
        bo.tell(&Evaluated::all(&vec![invalid; first.len()])).unwrap();
        let second = bo.ask(usize::MAX);
        assert_eq!(second.len(), first.len());
        let warnings = bo.take_warnings();
        assert!(warnings.len() == 1 && warnings[0].contains("uniform draws"), "{warnings:?}");
        assert!(bo.take_warnings().is_empty(), "taken once");
    }

    /// On a smooth landscape BO must beat its own first (uniform) batch by far, and a restored
    /// state must propose the same points.
    #[test]
    fn it_improves_on_a_smooth_landscape_and_restores_exactly() {
        let body = protocol::robot_file::builtin("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let mut config = ExperimentConfig::default();
        config.bo.batch = 5;
        config.bo.candidates = 400;
        let mut a = Bo::new(&config, &body, &layout, 2);
        let score = |c: &Candidate, limits: &[f64]| {
            let Genotype::Direct(p) = &c.genotype else { unreachable!() };
            // Depends on the first three parameters only: −‖(x0, x1, x2) − 0.3‖².
            -p.iter().zip(limits).take(3).map(|(v, l)| (v / l - 0.3).powi(2)).sum::<f64>()
        };
        let result = |f: f64| {
            let fit = Fitness {
                delta: 0.0,
                dist_projection: f,
                penalty: 0.0,
                length_tra: 1.0,
                fitness: f,
            };
            EvaluationResult {
                trajectory: vec![],
                fitness: Some(fit),
                validity: Validity::Valid,
                sim_seconds: 0.0,
            }
        };
        let mut first = f64::NEG_INFINITY;
        let mut best = f64::NEG_INFINITY;
        for step in 0..8 {
            let batch = a.ask(usize::MAX);
            assert_eq!(batch.len(), 5);
            let limits = a.encoding.limits();
            let scores: Vec<f64> = batch.iter().map(|c| score(c, &limits)).collect();
            if step == 0 {
                first = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            }
            best = scores.iter().copied().fold(best, f64::max);
            a.tell(&Evaluated::all(&scores.iter().map(|&s| result(s)).collect::<Vec<_>>()))
                .unwrap();
            if step == 4 {
                let bytes = postcard::to_stdvec(&a.state()).unwrap();
                let LearnerState::Bo(state) = postcard::from_bytes(&bytes).unwrap() else {
                    panic!("a BO state")
                };
                let mut b = Bo::restore(state, &config, &body, &layout);
                let mut c = Bo::restore(
                    match a.state() {
                        LearnerState::Bo(s) => s,
                        _ => unreachable!(),
                    },
                    &config,
                    &body,
                    &layout,
                );
                let (x, y) = (b.ask(usize::MAX), c.ask(usize::MAX));
                assert!(
                    x.iter().map(|c| &c.genotype).eq(y.iter().map(|c| &c.genotype)),
                    "a restored BO proposes other points"
                );
            }
        }
        assert!(
            best > first + 0.2 && best > -0.15,
            "first batch's best {first}, best after 40 evaluations {best}"
        );
    }
}
