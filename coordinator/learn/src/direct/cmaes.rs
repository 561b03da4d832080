//! CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016: the (μ/μ_w, λ) strategy
//! with rank-one and rank-μ updates and cumulative step-size adaptation) on the direct
//! encoding, in its box scaled to [−1, 1] per parameter.
//!
//! Written here because no CMA-ES crate fits the seam (docs/learners.md): `cmaes` calls the
//! objective itself and cannot be checkpointed; `haru_cmaes` draws from a global generator in
//! f32. This one is driven by ask/tell, draws only from its own ChaCha8 generator, and its
//! whole state is plain data for the checkpoint.
//!
//! λ is the population; the mean starts at the box's centre (every parameter 0) with step
//! `cmaes.initial_sigma`. A sample outside the box is evaluated clamped into it, and ranked by
//! its fitness less `cmaes.boundary_penalty` × its squared distance from the box, so that the
//! distribution is pulled back inside rather than piling up at a clamp. Selection uses ranks
//! only: negative fitness needs no shift and an invalid evaluation (−∞) ranks last.

use super::Encoding;
use crate::config::ExperimentConfig;
use crate::{
    Candidate, Evaluated, Inherited, Learner, LearnerState, Origin, Told, gaussian, in_batch_order,
};
use nalgebra::{DMatrix, DVector};
use protocol::{Body, Layout};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// CMA-ES's state between generations: the distribution, its evolution paths, the generator,
/// and the samples of the generation in flight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CmaState {
    rng: ChaCha8Rng,
    mean: Vec<f64>,
    sigma: f64,
    /// The covariance matrix, n × n, row by row.
    covariance: Vec<f64>,
    /// The evolution paths of the covariance and of σ.
    path_c: Vec<f64>,
    path_sigma: Vec<f64>,
    /// Generations told so far.
    generation: u32,
    /// The samples asked for and not told yet, in [−1, 1] units, before clamping.
    asked: Vec<Vec<f64>>,
}

/// The strategy's constants, from n and λ (the tutorial's defaults).
#[derive(Clone, Debug)]
struct Constants {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    /// E‖N(0, I)‖.
    chi_n: f64,
}

impl Constants {
    fn new(n: usize, lambda: usize) -> Constants {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| libm::log((lambda as f64 + 1.0) / 2.0) - libm::log(i as f64))
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Constants { n, lambda, weights, mu_eff, c_sigma, d_sigma, c_c, c_1, c_mu, chi_n }
    }
}

pub struct Cmaes {
    state: CmaState,
    encoding: Encoding,
    constants: Constants,
    boundary_penalty: f64,
    /// Points to evaluate first (unit box), in place of the first samples of the first generation.
    first: Vec<Vec<f64>>,
}

impl Cmaes {
    pub fn new(config: &ExperimentConfig, body: &Body, layout: &Layout, seed: u64) -> Cmaes {
        let n = Encoding::new(body, layout, &config.direct).dimension();
        let mut identity = vec![0.0; n * n];
        for i in 0..n {
            identity[i * n + i] = 1.0;
        }
        let state = CmaState {
            rng: ChaCha8Rng::seed_from_u64(seed),
            mean: vec![0.0; n],
            sigma: config.cmaes.initial_sigma,
            covariance: identity,
            path_c: vec![0.0; n],
            path_sigma: vec![0.0; n],
            generation: 0,
            asked: Vec::new(),
        };
        Cmaes::restore(state, config, body, layout)
    }

    pub fn restore(
        state: CmaState,
        config: &ExperimentConfig,
        body: &Body,
        layout: &Layout,
    ) -> Cmaes {
        let encoding = Encoding::new(body, layout, &config.direct);
        let constants = Constants::new(encoding.dimension(), config.evolution.population);
        Cmaes {
            state,
            encoding,
            constants,
            boundary_penalty: config.cmaes.boundary_penalty,
            first: Vec::new(),
        }
    }

    fn covariance(&self) -> DMatrix<f64> {
        let n = self.constants.n;
        DMatrix::from_row_slice(n, n, &self.state.covariance)
    }
}

/// B and D of C = B·D²·Bᵀ (eigenvalues floored at 0: rounding can make one slightly negative).
fn decompose(c: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let eigen = nalgebra::SymmetricEigen::new(c.clone());
    (eigen.eigenvectors, eigen.eigenvalues.map(|v| v.max(0.0).sqrt()))
}

impl Learner for Cmaes {
    /// One generation of λ samples, whatever `limit`: the budget is whole generations.
    fn ask(&mut self, _limit: usize) -> Vec<Candidate> {
        let n = self.constants.n;
        let (b, d) = decompose(&self.covariance());
        let mean = DVector::from_column_slice(&self.state.mean);
        let mut asked = Vec::with_capacity(self.constants.lambda);
        for _ in 0..self.constants.lambda {
            let z = DVector::from_iterator(n, (0..n).map(|_| gaussian(&mut self.state.rng, 1.0)));
            let y = &mean + &b * d.component_mul(&z) * self.state.sigma;
            asked.push(y.as_slice().to_vec());
        }
        // Inherited points take the places of the first samples (as pycma's injection does).
        let first = std::mem::take(&mut self.first);
        let inherited = first.len();
        for (slot, point) in asked.iter_mut().zip(first) {
            *slot = point;
        }
        let candidates = self.encoding.unit_candidates(&asked, inherited, &Origin::SAMPLED);
        self.state.asked = asked;
        candidates
    }

    fn tell(&mut self, told: &[Evaluated<'_>]) -> anyhow::Result<Told> {
        let k = &self.constants;
        let n = k.n;
        let asked = std::mem::take(&mut self.state.asked);
        anyhow::ensure!(
            !asked.is_empty(),
            "CMA-ES was told {} results without being asked",
            told.len()
        );
        let results = in_batch_order(told, asked.len(), "CMA-ES")?;
        // Rank by fitness less the distance outside the box; the earlier of equals first.
        let ranked: Vec<f64> = results
            .iter()
            .zip(&asked)
            .map(|(r, y)| {
                r.score()
                    - self.boundary_penalty
                        * y.iter().map(|v| (v - v.clamp(-1.0, 1.0)).powi(2)).sum::<f64>()
            })
            .collect();
        let mut order: Vec<usize> = (0..asked.len()).collect();
        order.sort_by(|&a, &b| ranked[b].total_cmp(&ranked[a]).then(a.cmp(&b)));

        let old_mean = DVector::from_column_slice(&self.state.mean);
        let sigma = self.state.sigma;
        let steps: Vec<DVector<f64>> = order
            .iter()
            .take(k.weights.len())
            .map(|&i| (DVector::from_column_slice(&asked[i]) - &old_mean) / sigma)
            .collect();
        let step = steps.iter().zip(&k.weights).fold(DVector::zeros(n), |acc, (s, w)| acc + s * *w);
        let mean = &old_mean + &step * sigma;

        let c = self.covariance();
        let (b, d) = decompose(&c);
        let d_inv = d.map(|v| if v > 0.0 { 1.0 / v } else { 0.0 });
        let c_inv_sqrt = &b * DMatrix::from_diagonal(&d_inv) * b.transpose();
        let path_sigma = DVector::from_column_slice(&self.state.path_sigma) * (1.0 - k.c_sigma)
            + &c_inv_sqrt * &step * (k.c_sigma * (2.0 - k.c_sigma) * k.mu_eff).sqrt();
        let generation = self.state.generation + 1;
        let norm = path_sigma.norm();
        let h_sigma = norm / (1.0 - (1.0 - k.c_sigma).powi(2 * generation as i32)).sqrt()
            < (1.4 + 2.0 / (n as f64 + 1.0)) * k.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        let path_c = DVector::from_column_slice(&self.state.path_c) * (1.0 - k.c_c)
            + &step * (h * (k.c_c * (2.0 - k.c_c) * k.mu_eff).sqrt());
        let rank_mu = steps
            .iter()
            .zip(&k.weights)
            .fold(DMatrix::zeros(n, n), |acc, (s, w)| acc + s * s.transpose() * *w);
        let covariance = &c * (1.0 - k.c_1 - k.c_mu)
            + (&path_c * path_c.transpose() + &c * ((1.0 - h) * k.c_c * (2.0 - k.c_c))) * k.c_1
            + rank_mu * k.c_mu;
        // Symmetric by construction, up to rounding: keep it exactly so.
        let covariance = (&covariance + covariance.transpose()) * 0.5;
        let sigma = sigma * libm::exp((k.c_sigma / k.d_sigma) * (norm / k.chi_n - 1.0));

        let s = &mut self.state;
        s.mean = mean.as_slice().to_vec();
        s.sigma = sigma;
        s.covariance = covariance.transpose().as_slice().to_vec(); // column-major of Cᵀ = row-major of C
        s.path_c = path_c.as_slice().to_vec();
        s.path_sigma = path_sigma.as_slice().to_vec();
        s.generation = generation;
        Ok(Told::default())
    }

    fn state(&self) -> LearnerState {
        LearnerState::Cmaes(self.state.clone())
    }

    fn inherit(&mut self, inherited: &Inherited) -> anyhow::Result<()> {
        self.first = self.encoding.first_points(
            inherited.controllers("CMA-ES")?,
            self.constants.lambda,
            "CMA-ES",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Genotype;
    use protocol::{EvaluationResult, Fitness, Validity};

    fn result(fitness: f64) -> EvaluationResult {
        let f = Fitness {
            delta: 0.0,
            dist_projection: fitness,
            penalty: 0.0,
            length_tra: 1.0,
            fitness,
        };
        EvaluationResult {
            trajectory: vec![],
            fitness: Some(f),
            validity: Validity::Valid,
            sim_seconds: 0.0,
        }
    }

    /// On a smooth landscape, CMA-ES must converge, as a check of the updates: fitness is
    /// −‖point/limits − target‖² with a target inside the box.
    #[test]
    fn it_finds_the_optimum_of_a_quadratic_inside_the_box() {
        let body = protocol::robot_file::builtin("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let config = ExperimentConfig::default();
        let mut cmaes = Cmaes::new(&config, &body, &layout, 3);
        let n = cmaes.constants.n;
        let target: Vec<f64> = (0..n).map(|i| 0.5 * ((i as f64) * 0.7).sin()).collect();
        let score = |c: &Candidate, limits: &[f64]| {
            let Genotype::Direct(p) = &c.genotype else { unreachable!() };
            -p.iter().zip(limits).zip(&target).map(|((v, l), t)| (v / l - t).powi(2)).sum::<f64>()
        };
        let mut best = f64::NEG_INFINITY;
        for _ in 0..400 {
            let batch = cmaes.ask(usize::MAX);
            assert_eq!(batch.len(), 20);
            let limits = cmaes.encoding.limits();
            let scores: Vec<f64> = batch.iter().map(|c| score(c, &limits)).collect();
            best = scores.iter().copied().fold(best, f64::max);
            cmaes
                .tell(&Evaluated::all(&scores.iter().map(|&s| result(s)).collect::<Vec<_>>()))
                .unwrap();
        }
        assert!(best > -1e-6, "best {best} after 8000 evaluations in {n} dimensions");
        assert!(cmaes.state.sigma < 0.01, "σ {}", cmaes.state.sigma);
    }

    #[test]
    fn a_restored_state_continues_exactly_and_samples_stay_in_the_box() {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let mut config = ExperimentConfig::default();
        config.cmaes.initial_sigma = 2.0; // most samples fall outside the box
        let mut a = Cmaes::new(&config, &body, &layout, 9);
        let told = |c: &[Candidate]| {
            c.iter().map(|c| result(c.controller.oscillators[0].w_xo)).collect::<Vec<_>>()
        };
        for _ in 0..3 {
            let batch = a.ask(usize::MAX);
            a.tell(&Evaluated::all(&told(&batch))).unwrap();
        }
        let bytes = postcard::to_stdvec(&a.state()).unwrap();
        let LearnerState::Cmaes(state) = postcard::from_bytes(&bytes).unwrap() else {
            panic!("a CMA-ES state")
        };
        let mut b = Cmaes::restore(state, &config, &body, &layout);
        for _ in 0..3 {
            let (x, y) = (a.ask(usize::MAX), b.ask(usize::MAX));
            // (Candidates hold a NaN parent fitness, so they are compared by genotype.)
            assert!(
                x.iter().map(|c| &c.genotype).eq(y.iter().map(|c| &c.genotype)),
                "the restored learner asks for other samples"
            );
            for c in &x {
                let Genotype::Direct(p) = &c.genotype else { unreachable!() };
                assert!(p.iter().zip(a.encoding.limits()).all(|(v, l)| v.abs() <= l));
            }
            a.tell(&Evaluated::all(&told(&x))).unwrap();
            b.tell(&Evaluated::all(&told(&y))).unwrap();
        }
        assert!(a.state() == b.state(), "the states differ");
        assert!(a.tell(&[]).is_err(), "told without being asked");
    }
}
