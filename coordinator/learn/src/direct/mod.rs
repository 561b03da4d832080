//! The direct encoding: a body's CPG parameters as one vector in a box, the search space of
//! the learners that do not use a CPPN.
//!
//! Per hinge, in the body's hinge order: w_xy, then w_yx if `oscillator_weights` is
//! independent (else w_yx = −w_xy, the default's form), w_xo, bias_x, bias_y, bias_o. Per
//! coupled pair (a, b), in the layout's order: x_a → x_b, then x_b → x_a if
//! `coupling_weights` is independent (else its negative). The output gain is 1: it only
//! scales w_xo and bias_o (o = gain·(w_xo·x + bias_o)), so a free gain would add a dimension
//! along which nothing changes. Each parameter lies in [−limit, limit] with the limits of
//! [`DirectConfig`].

pub mod bo;
pub mod cmaes;
pub mod config;
pub mod nsga2;
pub mod random;

use crate::config::{CouplingWeights, DirectConfig, OscillatorWeights};
use crate::{Candidate, Genotype, Origin};
use protocol::layout::Layout;
use protocol::{Body, Coupling, CpgParams, Oscillator};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A body's direct encoding.
#[derive(Clone, Debug)]
pub struct Encoding {
    /// The hinges' ids, in body hinge order.
    hinges: Vec<String>,
    /// Coupled pairs as hinge indices, in the layout's order.
    couplings: Vec<(usize, usize)>,
    config: DirectConfig,
}

impl Encoding {
    pub fn new(body: &Body, layout: &Layout, config: &DirectConfig) -> Encoding {
        let hinges = body.hinges();
        let index =
            |m: usize| hinges.iter().position(|&h| h == m).expect("couplings are between hinges");
        Encoding {
            hinges: hinges.iter().map(|&h| body.modules[h].id.clone()).collect(),
            couplings: layout.couplings.iter().map(|&(a, b)| (index(a), index(b))).collect(),
            config: config.clone(),
        }
    }

    fn free_w_yx(&self) -> bool {
        self.config.oscillator_weights == OscillatorWeights::Independent
    }

    fn free_backward(&self) -> bool {
        self.config.coupling_weights == CouplingWeights::Independent
    }

    /// Parameters per hinge.
    fn per_hinge(&self) -> usize {
        if self.free_w_yx() { 6 } else { 5 }
    }

    /// The number of parameters.
    pub fn dimension(&self) -> usize {
        self.hinges.len() * self.per_hinge()
            + self.couplings.len() * if self.free_backward() { 2 } else { 1 }
    }

    /// Each parameter's name, `HINGE.w_xy` or `FROM->TO`, in vector order.
    pub fn names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(self.dimension());
        for h in &self.hinges {
            let fields: &[&str] = if self.free_w_yx() {
                &["w_xy", "w_yx", "w_xo", "bias_x", "bias_y", "bias_o"]
            } else {
                &["w_xy", "w_xo", "bias_x", "bias_y", "bias_o"]
            };
            names.extend(fields.iter().map(|f| format!("{h}.{f}")));
        }
        for &(a, b) in &self.couplings {
            names.push(format!("{}->{}", self.hinges[a], self.hinges[b]));
            if self.free_backward() {
                names.push(format!("{}->{}", self.hinges[b], self.hinges[a]));
            }
        }
        names
    }

    /// Each parameter's limit: it lies in [−limit, limit].
    pub fn limits(&self) -> Vec<f64> {
        let c = &self.config;
        let hinge: Vec<f64> = if self.free_w_yx() {
            vec![
                c.oscillator_weight_limit,
                c.oscillator_weight_limit,
                c.output_weight_limit,
                c.bias_limit,
                c.bias_limit,
                c.bias_limit,
            ]
        } else {
            vec![
                c.oscillator_weight_limit,
                c.output_weight_limit,
                c.bias_limit,
                c.bias_limit,
                c.bias_limit,
            ]
        };
        let mut limits: Vec<f64> = self.hinges.iter().flat_map(|_| hinge.iter().copied()).collect();
        limits.resize(self.dimension(), c.coupling_limit);
        limits
    }

    /// A point drawn uniformly from [−1, 1] per parameter: the box in the units CMA-ES,
    /// NSGA-II and BO search it in.
    pub fn sample_unit(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        (0..self.dimension()).map(|_| rng.random_range(-1.0..=1.0)).collect()
    }

    /// The point in parameter units that `unit` (in [−1, 1] per parameter, clamped into it)
    /// stands for.
    pub fn from_unit(&self, unit: &[f64]) -> Vec<f64> {
        unit.iter().zip(self.limits()).map(|(v, l)| v.clamp(-1.0, 1.0) * l).collect()
    }

    /// The candidate of a point in parameter units: its genotype and its CPG.
    pub fn candidate(&self, point: Vec<f64>, origin: Origin) -> Candidate {
        Candidate { controller: self.decode(&point), genotype: Genotype::Direct(point), origin }
    }

    /// The candidates of unit-box `points`: the first `inherited` of them inherited controllers
    /// ([`Origin::INHERITED`]), the rest made as `origin` says.
    pub fn unit_candidates(
        &self,
        points: &[Vec<f64>],
        inherited: usize,
        origin: &Origin,
    ) -> Vec<Candidate> {
        points
            .iter()
            .enumerate()
            .map(|(i, y)| {
                self.candidate(
                    self.from_unit(y),
                    if i < inherited { Origin::INHERITED } else { origin.clone() },
                )
            })
            .collect()
    }

    /// A point drawn uniformly from the box.
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.limits()
            .into_iter()
            .map(|l| if l > 0.0 { rng.random_range(-l..=l) } else { 0.0 })
            .collect()
    }

    /// The point of `controller` in the unit box, each parameter found by name (the hinge's
    /// id, the coupling's ends), clamped into the box: how an inherited controller is
    /// evaluated by a learner of this encoding. An error if the controller lacks one.
    pub fn unit_of(&self, controller: &CpgParams) -> anyhow::Result<Vec<f64>> {
        let mut point = Vec::with_capacity(self.dimension());
        for h in &self.hinges {
            let o = controller.oscillators.iter().find(|o| &o.hinge == h).ok_or_else(|| {
                anyhow::anyhow!("the controller has no oscillator for hinge `{h}`")
            })?;
            point.push(o.w_xy);
            if self.free_w_yx() {
                point.push(o.w_yx);
            }
            point.extend([o.w_xo, o.bias_x, o.bias_y, o.bias_o]);
        }
        for &(a, b) in &self.couplings {
            let weight = |from: usize, to: usize| {
                let (from, to) = (&self.hinges[from], &self.hinges[to]);
                controller
                    .couplings
                    .iter()
                    .find(|c| &c.from == from && &c.to == to)
                    .map(|c| c.weight)
                    .ok_or_else(|| anyhow::anyhow!("the controller has no coupling {from} -> {to}"))
            };
            point.push(weight(a, b)?);
            if self.free_backward() {
                point.push(weight(b, a)?);
            }
        }
        Ok(point
            .iter()
            .zip(self.limits())
            .map(|(v, l)| if l > 0.0 { (v / l).clamp(-1.0, 1.0) } else { 0.0 })
            .collect())
    }

    /// The unit-box points of controllers to evaluate first, refused if more than `batch`
    /// (the learner's first batch must hold them all, so that a checkpoint never has to).
    pub fn first_points(
        &self,
        controllers: &[CpgParams],
        batch: usize,
        who: &str,
    ) -> anyhow::Result<Vec<Vec<f64>>> {
        anyhow::ensure!(
            controllers.len() <= batch,
            "{who} takes at most its first batch, {batch}, of controllers to evaluate first, not {}",
            controllers.len()
        );
        controllers.iter().map(|c| self.unit_of(c)).collect()
    }

    /// The CPG parameters of `point` (clamped into the box first).
    ///
    /// # Panics
    /// If `point` does not have [`Encoding::dimension`] values: learners make their points.
    pub fn decode(&self, point: &[f64]) -> CpgParams {
        assert_eq!(point.len(), self.dimension(), "a point of the direct encoding");
        let clamped: Vec<f64> =
            point.iter().zip(self.limits()).map(|(v, l)| v.clamp(-l, l)).collect();
        let mut values = clamped.into_iter();
        let mut next = || values.next().expect("as many values as the dimension");
        let oscillators = self
            .hinges
            .iter()
            .map(|h| {
                let w_xy = next();
                let w_yx = if self.free_w_yx() { next() } else { -w_xy };
                Oscillator {
                    hinge: h.clone(),
                    w_xy,
                    w_yx,
                    w_xo: next(),
                    bias_x: next(),
                    bias_y: next(),
                    bias_o: next(),
                    gain: 1.0,
                }
            })
            .collect();
        let mut couplings = Vec::with_capacity(2 * self.couplings.len());
        for &(a, b) in &self.couplings {
            let forward = next();
            let backward = if self.free_backward() { next() } else { -forward };
            for (from, to, weight) in [(a, b, forward), (b, a, backward)] {
                couplings.push(Coupling {
                    from: self.hinges[from].clone(),
                    to: self.hinges[to].clone(),
                    weight,
                });
            }
        }
        CpgParams { oscillators, couplings }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn every_point_of_the_box_is_a_valid_controller_with_its_values_in_place() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for name in protocol::robot_file::builtin_names() {
            let body = protocol::robot_file::builtin(name).unwrap();
            let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
            for config in [
                DirectConfig::default(),
                DirectConfig {
                    oscillator_weights: OscillatorWeights::Independent,
                    coupling_weights: CouplingWeights::Antisymmetric,
                    ..Default::default()
                },
            ] {
                let e = Encoding::new(&body, &layout, &config);
                assert_eq!(e.names().len(), e.dimension());
                assert_eq!(e.limits().len(), e.dimension());
                let point = e.sample(&mut rng);
                assert!(point.iter().zip(e.limits()).all(|(v, l)| v.abs() <= l), "{name}");
                let params = e.decode(&point);
                params.validate(&body, &layout).unwrap();
                assert_eq!(params.oscillators.len(), body.hinges().len());
                assert_eq!(params.couplings.len(), 2 * layout.couplings.len());
                assert!(params.oscillators.iter().all(|o| o.gain == 1.0));
                // The first hinge's values, in the documented order.
                let o = &params.oscillators[0];
                let first: Vec<f64> = if config.oscillator_weights == OscillatorWeights::Independent
                {
                    vec![o.w_xy, o.w_yx, o.w_xo, o.bias_x, o.bias_y, o.bias_o]
                } else {
                    assert_eq!(o.w_yx, -o.w_xy);
                    vec![o.w_xy, o.w_xo, o.bias_x, o.bias_y, o.bias_o]
                };
                assert_eq!(first, point[..first.len()]);
                if config.coupling_weights == CouplingWeights::Antisymmetric {
                    assert!(params.couplings.chunks(2).all(|p| p[1].weight == -p[0].weight));
                }
            }
        }
    }

    #[test]
    fn points_outside_the_box_are_clamped_into_it() {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let e = Encoding::new(&body, &layout, &DirectConfig::default());
        let params = e.decode(&vec![1e9; e.dimension()]);
        assert_eq!(
            (params.oscillators[0].w_xy, params.oscillators[0].w_xo, params.couplings[0].weight),
            (4.0, 2.0, 1.0)
        );
        // spider9: 8 hinges × 5 + 10 pairs × 2.
        assert_eq!(e.dimension(), 60);
    }
}
