//! The HyperNEAT substrate (paper §3.2, MODEL.md §5): the CPG's nodes placed in 3-D, and the
//! CPPN queried for every CPG connection and node.
//!
//! A hinge on grid cell (i, j) has its x neuron at (i, j, 1), its y neuron at (i, j, −1) and its
//! output at (i, j, 0). A connection src → dst is queried with (pos(src), pos(dst)) and takes
//! output 0 as its weight; a node with (pos(node), 0, 0, 0), taking output 1 as its bias and
//! output 2 as its gain (only the output neuron has a gain).
//!
//! Three settings ([`SubstrateConfig`]) depart from that on request: cells scaled into [−1, 1],
//! w_yx = −w_xy (one query fewer per hinge), and x_b → x_a = −(x_a → x_b) (one query fewer
//! per coupled pair).

use super::cppn::Cppn;
use crate::config::{Coordinates, CouplingWeights, OscillatorWeights, SubstrateConfig};
use protocol::controller::MAX_PARAMETER;
use protocol::layout::Layout;
use protocol::{Body, Coupling, CpgParams, Oscillator};

/// A body's CPG nodes and connections, in substrate coordinates.
#[derive(Clone, Debug)]
pub struct Substrate {
    /// Per hinge, in body hinge order: (id, grid cell).
    hinges: Vec<(String, [f64; 2])>,
    /// Coupled hinge pairs as hinge indices (a < b).
    couplings: Vec<(usize, usize)>,
    oscillator_weights: OscillatorWeights,
    coupling_weights: CouplingWeights,
}

impl Substrate {
    /// The substrate of a laid-out body.
    pub fn new(body: &Body, layout: &Layout, config: &SubstrateConfig) -> Substrate {
        let hinges = body.hinges();
        let index =
            |m: usize| hinges.iter().position(|&h| h == m).expect("couplings are between hinges");
        // One scale for both axes, so the body keeps its shape; a body of one cell stays put.
        let scale = match config.coordinates {
            Coordinates::Grid => 1.0,
            Coordinates::Normalised => layout
                .modules
                .iter()
                .flat_map(|m| m.grid)
                .map(|c| f64::from(c.abs()))
                .fold(1.0, f64::max),
        };
        Substrate {
            hinges: hinges
                .iter()
                .map(|&h| {
                    (
                        body.modules[h].id.clone(),
                        layout.modules[h].grid.map(|c| f64::from(c) / scale),
                    )
                })
                .collect(),
            couplings: layout.couplings.iter().map(|&(a, b)| (index(a), index(b))).collect(),
            oscillator_weights: config.oscillator_weights,
            coupling_weights: config.coupling_weights,
        }
    }

    /// How many CPPN queries [`Substrate::cpg_params`] makes: one per CPG connection
    /// (x→y, y→x, x→o per hinge, and both directions of each coupling) plus one per node.
    pub fn query_count(&self) -> usize {
        self.connection_count() + self.node_count()
    }

    /// CPG connections queried: 3 per hinge (2 with antisymmetric weights), 2 per coupled pair
    /// (1 with antisymmetric coupling weights).
    pub fn connection_count(&self) -> usize {
        let couplings = match self.coupling_weights {
            CouplingWeights::Independent => 2 * self.couplings.len(),
            CouplingWeights::Antisymmetric => self.couplings.len(),
        };
        couplings
            + match self.oscillator_weights {
                OscillatorWeights::Independent => 3 * self.hinges.len(),
                OscillatorWeights::Antisymmetric => 2 * self.hinges.len(),
                // x→o per hinge, and the body's one x→y.
                OscillatorWeights::Shared => self.hinges.len() + 1,
            }
    }

    /// CPG nodes: x, y and output per hinge.
    pub fn node_count(&self) -> usize {
        3 * self.hinges.len()
    }

    /// Queries `cppn` for every parameter of the CPG, once per connection and once per node.
    /// Values are clamped into the range a controller may hold (±`MAX_PARAMETER`), so any CPPN
    /// gives a valid controller.
    pub fn cpg_params(&self, cppn: &Cppn) -> CpgParams {
        let clamp = |v: f64| v.clamp(-MAX_PARAMETER, MAX_PARAMETER);
        let weight =
            |a: [f64; 3], b: [f64; 3]| clamp(cppn.query([a[0], a[1], a[2], b[0], b[1], b[2]])[0]);
        let node = |a: [f64; 3]| cppn.query([a[0], a[1], a[2], 0.0, 0.0, 0.0]).map(clamp);
        let x_of = |g: [f64; 2]| [g[0], g[1], 1.0];
        let y_of = |g: [f64; 2]| [g[0], g[1], -1.0];
        let o_of = |g: [f64; 2]| [g[0], g[1], 0.0];
        let shared = (self.oscillator_weights == OscillatorWeights::Shared)
            .then(|| weight(x_of([0.0, 0.0]), y_of([0.0, 0.0])));
        let oscillators = self
            .hinges
            .iter()
            .map(|(id, g)| {
                let (x, y, o) = (x_of(*g), y_of(*g), o_of(*g));
                let output = node(o);
                let w_xy = shared.unwrap_or_else(|| weight(x, y));
                let w_yx = match self.oscillator_weights {
                    OscillatorWeights::Independent => weight(y, x),
                    OscillatorWeights::Antisymmetric | OscillatorWeights::Shared => -w_xy,
                };
                Oscillator {
                    hinge: id.clone(),
                    w_xy,
                    w_yx,
                    w_xo: weight(x, o),
                    bias_x: node(x)[1],
                    bias_y: node(y)[1],
                    bias_o: output[1],
                    gain: output[2],
                }
            })
            .collect();
        let mut couplings = Vec::with_capacity(2 * self.couplings.len());
        let coupling =
            |from: usize, to: usize| weight(x_of(self.hinges[from].1), x_of(self.hinges[to].1));
        for &(a, b) in &self.couplings {
            let forward = coupling(a, b);
            let backward = match self.coupling_weights {
                CouplingWeights::Independent => coupling(b, a),
                CouplingWeights::Antisymmetric => -forward,
            };
            for (from, to, weight) in [(a, b, forward), (b, a, backward)] {
                couplings.push(Coupling {
                    from: self.hinges[from].0.clone(),
                    to: self.hinges[to].0.clone(),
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
    use crate::config::MutationConfig;
    use crate::hyperneat::genome::Genome;
    use rand::SeedableRng;

    #[test]
    fn one_query_per_cpg_connection_and_node_on_every_robot() {
        let genome = Genome::initial(
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
            &MutationConfig::default(),
        );
        for name in protocol::robot_file::builtin_names() {
            let body = protocol::robot_file::builtin(name).unwrap();
            let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
            let substrate = Substrate::new(&body, &layout, &SubstrateConfig::PAPER);
            let cppn = Cppn::new(&genome, 1);
            let params = substrate.cpg_params(&cppn);
            let hinges = body.hinges().len();
            let connections = 3 * hinges + params.couplings.len();
            assert_eq!(cppn.queries(), connections + 3 * hinges, "{name}");
            assert_eq!(substrate.query_count(), cppn.queries(), "{name}");
            assert_eq!(params.couplings.len(), 2 * layout.couplings.len());
            params.validate(&body, &layout).unwrap();
        }
    }

    #[test]
    fn a_connection_is_queried_with_source_then_destination() {
        // A CPPN whose weight output is input 2 − input 5: z(src) − z(dst).
        let mut genome = Genome::initial(
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
            &MutationConfig::default(),
        );
        for c in &mut genome.connections {
            c.weight = match (c.from, c.to) {
                (2, 7) => 1.0,
                (5, 7) => -1.0,
                (6, 8) => 0.25, // every bias 0.25
                (6, 9) => 2.0,  // every gain 2
                _ => 0.0,
            };
        }
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let params = Substrate::new(&body, &layout, &SubstrateConfig::PAPER)
            .cpg_params(&Cppn::new(&genome, 1));
        let o = &params.oscillators[0];
        assert_eq!((o.w_xy, o.w_yx, o.w_xo), (2.0, -2.0, 1.0)); // x at z=1, y at z=−1, o at z=0
        assert_eq!((o.bias_x, o.bias_y, o.bias_o, o.gain), (0.25, 0.25, 0.25, 2.0));
        assert!(params.couplings.iter().all(|c| c.weight == 0.0), "x → x: z(src) − z(dst) = 0");
    }

    /// A CPPN whose weight output is input 0 (the source's x coordinate) + input 2 (its z).
    fn x_plus_z() -> Genome {
        let mut genome = Genome::initial(
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
            &MutationConfig::default(),
        );
        for c in &mut genome.connections {
            c.weight = if (c.from, c.to) == (0, 7) || (c.from, c.to) == (2, 7) { 1.0 } else { 0.0 };
        }
        genome
    }

    #[test]
    fn normalised_coordinates_span_minus_one_to_one() {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let largest = layout.modules.iter().flat_map(|m| m.grid).map(i32::abs).max().unwrap();
        assert!(largest > 1, "spider9's legs reach beyond cell 1");
        let config =
            SubstrateConfig { coordinates: Coordinates::Normalised, ..SubstrateConfig::PAPER };
        let cppn = Cppn::new(&x_plus_z(), 1);
        let grid = Substrate::new(&body, &layout, &SubstrateConfig::PAPER).cpg_params(&cppn);
        let normalised = Substrate::new(&body, &layout, &config).cpg_params(&cppn);
        for (g, n) in grid.oscillators.iter().zip(&normalised.oscillators) {
            // w_xy = x(src) + z(src) = x + 1; the grid's x is the normalised one × largest.
            assert!((g.w_xy - 1.0 - (n.w_xy - 1.0) * largest as f64).abs() < 1e-12, "{}", g.hinge);
            assert!((n.w_xy - 1.0).abs() <= 1.0);
        }
    }

    #[test]
    fn antisymmetric_weights_make_every_oscillator_oscillate() {
        let body = protocol::robot_file::builtin("spider9").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let config = SubstrateConfig {
            oscillator_weights: OscillatorWeights::Antisymmetric,
            ..SubstrateConfig::PAPER
        };
        let substrate = Substrate::new(&body, &layout, &config);
        let cppn = Cppn::new(&x_plus_z(), 1);
        let params = substrate.cpg_params(&cppn);
        assert!(params.oscillators.iter().all(|o| o.w_yx == -o.w_xy));
        assert_eq!(cppn.queries(), substrate.query_count(), "one query fewer per hinge");
        // The independent query of y → x would have given x + (−1): the same sign as w_xy
        // wherever x > 1, a diverging oscillator.
        let independent = Substrate::new(&body, &layout, &SubstrateConfig::PAPER)
            .cpg_params(&Cppn::new(&x_plus_z(), 1));
        assert!(independent.oscillators.iter().any(|o| o.w_xy * o.w_yx > 0.0));

        // Shared: one frequency, the CPPN's at the core: x + z = 0 + 1.
        let config = SubstrateConfig {
            oscillator_weights: OscillatorWeights::Shared,
            ..SubstrateConfig::PAPER
        };
        let substrate = Substrate::new(&body, &layout, &config);
        let cppn = Cppn::new(&x_plus_z(), 1);
        let params = substrate.cpg_params(&cppn);
        assert!(
            params.oscillators.iter().all(|o| (o.w_xy, o.w_yx) == (1.0, -1.0)),
            "{:?}",
            params.oscillators
        );
        assert_eq!(cppn.queries(), substrate.query_count());
    }

    #[test]
    fn antisymmetric_couplings_make_no_mode_grow_or_decay() {
        let config = SubstrateConfig {
            coupling_weights: CouplingWeights::Antisymmetric,
            ..SubstrateConfig::default()
        };
        let (mutation, cppn_config) = (
            MutationConfig {
                add_node_probability: 0.5,
                add_connection_probability: 0.5,
                ..MutationConfig::default()
            },
            Default::default(),
        );
        for (seed, name) in protocol::robot_file::builtin_names().iter().enumerate() {
            let body = protocol::robot_file::builtin(name).unwrap();
            let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
            // A CPPN with some structure, so that the couplings differ from pair to pair.
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed as u64);
            let mut genome = Genome::initial(&mut rng, &mutation);
            let mut innovations = crate::hyperneat::innovation::Innovations::new(
                crate::hyperneat::genome::INITIAL_CONNECTIONS,
                crate::hyperneat::genome::FIRST_HIDDEN,
            );
            for _ in 0..10 {
                genome.mutate(&mut rng, &mut innovations, &mutation, &cppn_config);
            }
            let substrate = Substrate::new(&body, &layout, &config);
            let cppn = Cppn::new(&genome, 1);
            let params = substrate.cpg_params(&cppn);
            assert_eq!(
                cppn.queries(),
                substrate.query_count(),
                "{name}: one query per coupled pair"
            );
            for pair in params.couplings.chunks(2) {
                assert_eq!(
                    (pair[0].from.as_str(), pair[0].to.as_str()),
                    (pair[1].to.as_str(), pair[1].from.as_str())
                );
                assert_eq!(pair[1].weight, -pair[0].weight, "{name}");
            }
            assert!(
                params.couplings.iter().any(|c| c.weight.abs() > 1e-3),
                "{name}: couplings are not all zero"
            );
            let largest = sim::cpg::eigenvalues(&body, &params)
                .iter()
                .map(|(re, _)| re.abs())
                .fold(0.0, f64::max);
            assert!(largest < 1e-9, "{name}: an eigenvalue with real part {largest}");
            // The paper's independent couplings on the same CPPN let modes grow.
            let independent =
                Substrate::new(&body, &layout, &SubstrateConfig::default()).cpg_params(&cppn);
            if !independent.couplings.is_empty() {
                assert!(sim::cpg::eigenvalues(&body, &independent)[0].0 > 1e-3, "{name}");
            }
        }
    }
}
