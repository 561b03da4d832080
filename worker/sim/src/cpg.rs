//! The CPG network of differential oscillators (paper §3.2, MODEL.md §4), integrated exactly.
//!
//! The network is linear: with s = (x_1..x_n, y_1..y_n), ds/dt = A·s + b. Between controller
//! updates it is advanced by the exact affine map s ← Φ·s + γ, with Φ = e^{A·h} and
//! γ = ∫₀ʰ e^{A·τ} dτ · b, both read off the exponential of the augmented matrix [[A, b], [0, 0]].
//! That is exact at any frequency, where explicit Euler at 8 Hz (the original) distorts and
//! amplifies fast oscillators. A stiff network is split into substeps that each grow the state
//! by at most e^8, and the state is clipped to ± the saturation after every substep, so a
//! diverging network (same-sign weights) saturates instead of overflowing.

use nalgebra::DMatrix;
use protocol::layout::Layout;
use protocol::profile::CpgSettings;
use protocol::{Body, CpgParams};

/// The augmented system matrix [[A, b], [0, 0]] of ds/dt = A·s + b, s = (x_1..x_n, y_1..y_n):
/// (2n + 1) × (2n + 1), the biases in the last column.
pub fn system_matrix(body: &Body, params: &CpgParams) -> DMatrix<f64> {
    let hinges = body.hinges();
    let n = params.oscillators.len();
    let index_of = |id: &str| hinges.iter().position(|&h| body.modules[h].id == id);
    let mut a = DMatrix::<f64>::zeros(2 * n + 1, 2 * n + 1);
    for (i, o) in params.oscillators.iter().enumerate() {
        a[(i, n + i)] = o.w_yx; // dx_i/dt ∋ w_yx·y_i
        a[(n + i, i)] = o.w_xy; // dy_i/dt ∋ w_xy·x_i
        a[(i, 2 * n)] = o.bias_x;
        a[(n + i, 2 * n)] = o.bias_y;
    }
    for c in &params.couplings {
        if let (Some(from), Some(to)) = (index_of(&c.from), index_of(&c.to)) {
            a[(to, from)] += c.weight; // dx_to/dt ∋ w·x_from
        }
    }
    a
}

/// The eigenvalues of A (the system matrix without the biases), as (re, im), sorted by real
/// part, largest first. A positive real part is a growing mode: the states run into the
/// saturation.
pub fn eigenvalues(body: &Body, params: &CpgParams) -> Vec<(f64, f64)> {
    let n = params.oscillators.len();
    let a = system_matrix(body, params).view((0, 0), (2 * n, 2 * n)).into_owned();
    let mut values: Vec<(f64, f64)> =
        a.complex_eigenvalues().iter().map(|z| (z.re, z.im)).collect();
    values.sort_by(|p, q| q.0.total_cmp(&p.0).then(q.1.total_cmp(&p.1)));
    values
}

/// A CPG network ready to run.
#[derive(Clone, Debug)]
pub struct Cpg {
    n: usize,
    /// e^{A·h} and γ for one substep h.
    phi: DMatrix<f64>,
    gamma: Vec<f64>,
    substeps: usize,
    state: Vec<f64>,
    scratch: Vec<f64>,
    saturation: f64,
    /// Per oscillator: (w_xo, bias_o, gain).
    outputs: Vec<(f64, f64, f64)>,
}

impl Cpg {
    /// Builds the network of `params` (already validated against `body`) for a controller
    /// step of `dt` seconds.
    pub fn new(
        body: &Body,
        layout: &Layout,
        params: &CpgParams,
        settings: &CpgSettings,
        dt: f64,
    ) -> Cpg {
        let n = params.oscillators.len();
        let a = system_matrix(body, params);
        debug_assert!(params.validate(body, layout).is_ok());
        // ‖A‖₁·h ≤ 8 per substep keeps e^{A·h} finite for any valid parameters.
        let norm = (0..2 * n + 1)
            .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let substeps = ((norm * dt / 8.0).ceil() as usize).max(1);
        let h = dt / substeps as f64;
        let m = (a * h).exp();
        let phi = m.view((0, 0), (2 * n, 2 * n)).into_owned();
        let gamma = (0..2 * n).map(|r| m[(r, 2 * n)]).collect();
        let mut state = vec![settings.initial_x; n];
        state.extend(std::iter::repeat_n(settings.initial_y, n));
        Cpg {
            n,
            phi,
            gamma,
            substeps,
            scratch: vec![0.0; 2 * n],
            state,
            saturation: settings.saturation,
            outputs: params.oscillators.iter().map(|o| (o.w_xo, o.bias_o, o.gain)).collect(),
        }
    }

    /// Advances the network by one controller step.
    pub fn step(&mut self) {
        for _ in 0..self.substeps {
            for r in 0..2 * self.n {
                let mut v = self.gamma[r];
                for c in 0..2 * self.n {
                    v += self.phi[(r, c)] * self.state[c];
                }
                // Clipping also maps a NaN to the bound's sign-less value rather than letting it out.
                self.scratch[r] =
                    if v.is_nan() { 0.0 } else { v.clamp(-self.saturation, self.saturation) };
            }
            std::mem::swap(&mut self.state, &mut self.scratch);
        }
    }

    /// Oscillator `i`'s (x, y).
    pub fn oscillator(&self, i: usize) -> (f64, f64) {
        (self.state[i], self.state[self.n + i])
    }

    /// Output `i`, o_i = gain·(w_xo·x_i + bias_o), clamped to [−1, 1].
    pub fn output(&self, i: usize) -> f64 {
        let (w_xo, bias_o, gain) = self.outputs[i];
        (gain * (w_xo * self.state[i] + bias_o)).clamp(-1.0, 1.0)
    }

    /// The number of oscillators.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the network has no oscillators (a body without hinges).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{Coupling, Oscillator};

    fn single(w_xy: f64, w_yx: f64) -> (Body, Layout, CpgParams) {
        let body = protocol::revolve::parse(
            "body: {id: Core, type: Core, children: {0: {id: H, type: ActiveHinge}}}",
            "t.yaml",
            "t",
        )
        .unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let params = CpgParams {
            oscillators: vec![Oscillator {
                hinge: "H".into(),
                w_xy,
                w_yx,
                w_xo: 1.0,
                bias_x: 0.0,
                bias_y: 0.0,
                bias_o: 0.0,
                gain: 1.0,
            }],
            couplings: vec![],
        };
        (body, layout, params)
    }

    /// The mean period from upward zero crossings of x, interpolated linearly.
    fn measured_angular_frequency(w_xy: f64, w_yx: f64, dt: f64, seconds: f64) -> f64 {
        let (body, layout, params) = single(w_xy, w_yx);
        let mut cpg = Cpg::new(&body, &layout, &params, &protocol::SimProfile::default().cpg, dt);
        let mut crossings = Vec::new();
        let mut prev = cpg.oscillator(0).0;
        for k in 1..=(seconds / dt) as usize {
            cpg.step();
            let x = cpg.oscillator(0).0;
            if prev < 0.0 && x >= 0.0 {
                crossings.push(dt * ((k - 1) as f64 + prev / (prev - x)));
            }
            prev = x;
        }
        let periods = (crossings.len() - 1) as f64;
        2.0 * std::f64::consts::PI * periods / (crossings.last().unwrap() - crossings[0])
    }

    #[test]
    fn opposite_signs_oscillate_at_the_analytic_frequency() {
        for (w_xy, w_yx) in [(1.0_f64, -1.0_f64), (2.5, -0.4), (-3.0, 3.0), (0.7, -6.0)] {
            let expected = (w_xy * w_yx).abs().sqrt();
            // At the original's 8 Hz controller rate, and finer.
            for dt in [0.125, 0.01] {
                let got = measured_angular_frequency(w_xy, w_yx, dt, 300.0);
                assert!(
                    (got / expected - 1.0).abs() < 0.01,
                    "w=({w_xy},{w_yx}) dt={dt}: {got} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn oscillation_is_bounded_and_keeps_its_amplitude() {
        let (body, layout, params) = single(1.0, -1.0);
        let mut cpg =
            Cpg::new(&body, &layout, &params, &protocol::SimProfile::default().cpg, 0.125);
        for _ in 0..8 * 600 {
            cpg.step();
        }
        let (x, y) = cpg.oscillator(0);
        assert!(((x * x + y * y).sqrt() - 1.0).abs() < 1e-9, "radius {}", (x * x + y * y).sqrt());
    }

    #[test]
    fn same_signs_saturate_without_nan() {
        // Equal weights would decay: the default start (√2/2, −√2/2) is their decaying eigenvector.
        for (w_xy, w_yx) in [(1.0, 2.0), (-2.0, -3.0), (1e4, 5e3)] {
            let (body, layout, params) = single(w_xy, w_yx);
            let mut cpg =
                Cpg::new(&body, &layout, &params, &protocol::SimProfile::default().cpg, 0.125);
            for _ in 0..8 * 60 {
                cpg.step();
                let (x, y) = cpg.oscillator(0);
                assert!(x.is_finite() && y.is_finite());
                assert!(x.abs() <= 1e4 && y.abs() <= 1e4);
                assert!((-1.0..=1.0).contains(&cpg.output(0)));
            }
            let (x, _) = cpg.oscillator(0);
            assert_eq!(x.abs(), 1e4, "w=({w_xy},{w_yx}) should saturate");
        }
    }

    #[test]
    fn couplings_enter_the_destination_only() {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let hinges = body.hinges();
        let id = |k: usize| body.modules[hinges[k]].id.clone();
        let (a, b) = layout.couplings[0];
        let (ka, kb) = (
            hinges.iter().position(|&h| h == a).unwrap(),
            hinges.iter().position(|&h| h == b).unwrap(),
        );
        let oscillators = (0..hinges.len())
            .map(|k| Oscillator {
                hinge: id(k),
                w_xy: 0.0,
                w_yx: 0.0,
                w_xo: 1.0,
                bias_x: 0.0,
                bias_y: 0.0,
                bias_o: 0.0,
                gain: 1.0,
            })
            .collect();
        let params = CpgParams {
            oscillators,
            couplings: vec![Coupling { from: id(ka), to: id(kb), weight: 1.0 }],
        };
        params.validate(&body, &layout).unwrap();
        let mut cpg =
            Cpg::new(&body, &layout, &params, &protocol::SimProfile::default().cpg, 0.125);
        let x0 = cpg.oscillator(kb).0;
        cpg.step();
        // dx_b/dt = x_a = √2/2 held constant: x_b grows by √2/2 · 0.125; x_a is unchanged.
        assert!(
            (cpg.oscillator(kb).0 - x0 - std::f64::consts::FRAC_1_SQRT_2 * 0.125).abs() < 1e-12
        );
        assert_eq!(cpg.oscillator(ka).0, x0);
    }
}
