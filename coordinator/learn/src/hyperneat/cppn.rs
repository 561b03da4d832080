//! A CPPN built from a genome, ready to query.

use super::activation::Activation;
use super::genome::{BIAS, FIRST_OUTPUT, Genome, INPUTS, NodeKind, OUTPUTS};

/// A network: nodes in evaluation order, each with its incoming enabled connections.
#[derive(Clone, Debug)]
pub struct Cppn {
    /// Per node slot: (activation, incoming (slot, weight)).
    nodes: Vec<(Activation, Vec<(usize, f64)>)>,
    /// Slots of the inputs, the bias and the outputs.
    inputs: [usize; INPUTS as usize],
    bias: usize,
    outputs: [usize; OUTPUTS as usize],
    /// Non-input slots in topological order, or in slot order when the network has cycles.
    order: Vec<usize>,
    passes: u32,
    queries: std::cell::Cell<usize>,
}

impl Cppn {
    /// Builds the network of `genome`. An acyclic network is evaluated once in topological order;
    /// one with cycles is relaxed `recurrent_passes` times.
    pub fn new(genome: &Genome, recurrent_passes: u32) -> Cppn {
        let slot = |id: u32| {
            genome
                .nodes
                .binary_search_by_key(&id, |n| n.id)
                .expect("connections join existing nodes")
        };
        let mut nodes: Vec<(Activation, Vec<(usize, f64)>)> =
            genome.nodes.iter().map(|n| (n.activation, Vec::new())).collect();
        for c in genome.connections.iter().filter(|c| c.enabled) {
            nodes[slot(c.to)].1.push((slot(c.from), c.weight));
        }
        let computed: Vec<usize> = (0..genome.nodes.len())
            .filter(|&i| matches!(genome.nodes[i].kind, NodeKind::Hidden | NodeKind::Output))
            .collect();
        // Kahn's algorithm over the computed nodes.
        let mut order = Vec::with_capacity(computed.len());
        let mut done = vec![false; nodes.len()];
        for (i, n) in genome.nodes.iter().enumerate() {
            done[i] = matches!(n.kind, NodeKind::Input | NodeKind::Bias);
        }
        let mut progress = true;
        while progress && order.len() < computed.len() {
            progress = false;
            for &i in &computed {
                if !done[i] && nodes[i].1.iter().all(|&(s, _)| done[s]) {
                    done[i] = true;
                    order.push(i);
                    progress = true;
                }
            }
        }
        let cyclic = order.len() < computed.len();
        if cyclic {
            order = computed;
        }
        Cppn {
            nodes,
            inputs: std::array::from_fn(|k| slot(k as u32)),
            bias: slot(BIAS),
            outputs: std::array::from_fn(|k| slot(FIRST_OUTPUT + k as u32)),
            order,
            passes: if cyclic { recurrent_passes.max(1) } else { 1 },
            queries: std::cell::Cell::new(0),
        }
    }

    /// How many times the network has been queried.
    pub fn queries(&self) -> usize {
        self.queries.get()
    }

    /// The three outputs (weight, bias, gain) for six inputs. Non-finite values become 0.
    pub fn query(&self, input: [f64; 6]) -> [f64; 3] {
        self.queries.set(self.queries.get() + 1);
        let mut value = vec![0.0; self.nodes.len()];
        for (k, &s) in self.inputs.iter().enumerate() {
            value[s] = input[k];
        }
        value[self.bias] = 1.0;
        for _ in 0..self.passes {
            for &i in &self.order {
                let (activation, incoming) = &self.nodes[i];
                let sum: f64 = incoming.iter().map(|&(s, w)| w * value[s]).sum();
                value[i] = activation.apply(sum);
            }
        }
        self.outputs.map(|s| if value[s].is_finite() { value[s] } else { 0.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hyperneat::genome::{ConnectionGene, NodeGene};

    #[test]
    fn a_hand_built_cppn_computes_what_it_should() {
        // out0 = 2·in0 − in5 + 0.5·bias; h = sin(in1); out1 = 3·h; out2 = gaussian-free: only the bias.
        let mut nodes: Vec<NodeGene> = (0..6)
            .map(|id| NodeGene { id, kind: NodeKind::Input, activation: Activation::Linear })
            .collect();
        nodes.push(NodeGene { id: 6, kind: NodeKind::Bias, activation: Activation::Linear });
        for k in 0..3 {
            nodes.push(NodeGene {
                id: 7 + k,
                kind: NodeKind::Output,
                activation: Activation::Linear,
            });
        }
        nodes.push(NodeGene { id: 10, kind: NodeKind::Hidden, activation: Activation::Sine });
        let c = |innovation, from, to, weight| ConnectionGene {
            innovation,
            from,
            to,
            weight,
            enabled: true,
        };
        let mut connections = vec![
            c(0, 0, 7, 2.0),
            c(1, 5, 7, -1.0),
            c(2, 6, 7, 0.5),
            c(3, 1, 10, 1.0),
            c(4, 10, 8, 3.0),
            c(5, 6, 9, -0.25),
        ];
        connections.push(ConnectionGene {
            innovation: 6,
            from: 2,
            to: 9,
            weight: 100.0,
            enabled: false,
        });
        let cppn = Cppn::new(&Genome { nodes, connections }, 3);
        let out = cppn.query([1.0, 0.5, 7.0, 0.0, 0.0, 2.0]);
        assert_eq!(out[0], 2.0 - 2.0 + 0.5);
        assert!((out[1] - 3.0 * 0.5f64.sin()).abs() < 1e-15);
        assert_eq!(out[2], -0.25, "the disabled connection does not count");
    }
}
