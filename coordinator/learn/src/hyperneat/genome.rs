//! A CPPN's genome: node and connection genes, NEAT's mutations, crossover and distance.
//!
//! Node ids: 0-5 are the six inputs (the source and destination substrate positions), 6 is the
//! bias, 7-9 are the outputs (weight, bias, gain); hidden nodes are numbered from 10.

use super::activation::Activation;
use super::innovation::Innovations;
use crate::config::{CppnConfig, MutationConfig, SpeciesConfig};
use crate::gaussian;
use rand::Rng;
use rand::seq::IndexedRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Inputs of the CPPN.
pub const INPUTS: u32 = 6;
/// The bias node's id.
pub const BIAS: u32 = 6;
/// Outputs of the CPPN.
pub const OUTPUTS: u32 = 3;
/// The first output's id.
pub const FIRST_OUTPUT: u32 = 7;
/// The first hidden node's id.
pub const FIRST_HIDDEN: u32 = FIRST_OUTPUT + OUTPUTS;
/// Connections of the initial genome: every input and the bias to every output.
pub const INITIAL_CONNECTIONS: u32 = (INPUTS + 1) * OUTPUTS;

/// What a node is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeKind {
    Input,
    Bias,
    Output,
    Hidden,
}

/// A node gene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeGene {
    pub id: u32,
    pub kind: NodeKind,
    pub activation: Activation,
}

/// A connection gene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConnectionGene {
    /// The global innovation number that aligns this gene in crossover.
    pub innovation: u32,
    pub from: u32,
    pub to: u32,
    pub weight: f64,
    pub enabled: bool,
}

/// A genome: nodes sorted by id, connections sorted by innovation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Genome {
    pub nodes: Vec<NodeGene>,
    pub connections: Vec<ConnectionGene>,
}

/// What one mutation changed: recorded per child (`evaluations.csv`'s `mutation` column), so
/// that a child's change of gait can be traced to the operator that made it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Mutation {
    /// Weights moved by a Gaussian step.
    pub perturbed: u32,
    /// Weights redrawn from the initial distribution.
    pub redrawn: u32,
    pub connection_added: bool,
    pub node_added: bool,
    /// A hidden node's activation function was replaced by another one.
    pub activation_changed: bool,
}

impl Mutation {
    /// Its parts joined by `+`, in this order: `weights` (any perturbed), `redraw`,
    /// `connection`, `node`, `activation`; `none` if it changed nothing.
    pub fn name(&self) -> String {
        let parts = [
            (self.perturbed > 0, "weights"),
            (self.redrawn > 0, "redraw"),
            (self.connection_added, "connection"),
            (self.node_added, "node"),
            (self.activation_changed, "activation"),
        ];
        let named: Vec<&str> = parts.iter().filter(|(on, _)| *on).map(|(_, name)| *name).collect();
        if named.is_empty() { "none".to_string() } else { named.join("+") }
    }
}

/// A fresh weight: N(0, initial σ), within the weight limit.
fn fresh_weight(rng: &mut ChaCha8Rng, mutation: &MutationConfig) -> f64 {
    gaussian(rng, mutation.initial_weight_sigma)
        .clamp(-mutation.weight_limit, mutation.weight_limit)
}

impl Genome {
    /// The minimal genome: every input and the bias connected to every output, with random
    /// weights. Innovation of input i → output k is i·3 + k, the same in every genome.
    pub fn initial(rng: &mut ChaCha8Rng, mutation: &MutationConfig) -> Genome {
        let mut nodes: Vec<NodeGene> = (0..INPUTS)
            .map(|id| NodeGene { id, kind: NodeKind::Input, activation: Activation::Linear })
            .collect();
        nodes.push(NodeGene { id: BIAS, kind: NodeKind::Bias, activation: Activation::Linear });
        nodes.extend((0..OUTPUTS).map(|k| NodeGene {
            id: FIRST_OUTPUT + k,
            kind: NodeKind::Output,
            activation: Activation::Linear,
        }));
        let mut connections = Vec::new();
        for from in 0..=BIAS {
            for k in 0..OUTPUTS {
                connections.push(ConnectionGene {
                    innovation: from * OUTPUTS + k,
                    from,
                    to: FIRST_OUTPUT + k,
                    weight: fresh_weight(rng, mutation),
                    enabled: true,
                });
            }
        }
        Genome { nodes, connections }
    }

    /// Why this genome is not one the CPPN can be built from, if it is not: a genome read
    /// from a file (an inherited one, in a run's `config.toml`) is checked before use.
    pub fn check(&self) -> Result<(), String> {
        if !self.nodes.windows(2).all(|w| w[0].id < w[1].id) {
            return Err("its nodes are not sorted by id without repeats".into());
        }
        for id in 0..FIRST_HIDDEN {
            let kind = match id {
                BIAS => NodeKind::Bias,
                id if id < INPUTS => NodeKind::Input,
                _ => NodeKind::Output,
            };
            if self.node(id).map(|n| n.kind) != Some(kind) {
                return Err(format!("node {id} should be {kind:?}"));
            }
        }
        if let Some(n) =
            self.nodes.iter().find(|n| n.id >= FIRST_HIDDEN && n.kind != NodeKind::Hidden)
        {
            return Err(format!("node {} should be Hidden", n.id));
        }
        if !self.connections.windows(2).all(|w| w[0].innovation < w[1].innovation) {
            return Err("its connections are not sorted by innovation without repeats".into());
        }
        for c in &self.connections {
            let into = self.node(c.to).map(|n| n.kind);
            if self.node(c.from).is_none()
                || into.is_none()
                || matches!(into, Some(NodeKind::Input | NodeKind::Bias))
                || !c.weight.is_finite()
            {
                return Err(format!(
                    "connection {} ({} -> {}, weight {}) joins no valid nodes or has no finite weight",
                    c.innovation, c.from, c.to, c.weight
                ));
            }
        }
        Ok(())
    }

    /// The next innovation number and node id after every one this genome uses.
    pub fn next_numbers(&self) -> (u32, u32) {
        let innovation = self.connections.iter().map(|c| c.innovation + 1).max().unwrap_or(0);
        let node = self.nodes.iter().map(|n| n.id + 1).max().unwrap_or(0);
        (innovation, node)
    }

    fn node(&self, id: u32) -> Option<&NodeGene> {
        self.nodes.binary_search_by_key(&id, |n| n.id).ok().map(|i| &self.nodes[i])
    }

    fn insert_connection(&mut self, gene: ConnectionGene) {
        let at = self.connections.partition_point(|c| c.innovation < gene.innovation);
        self.connections.insert(at, gene);
    }

    fn insert_node(&mut self, gene: NodeGene) {
        let at = self.nodes.partition_point(|n| n.id < gene.id);
        self.nodes.insert(at, gene);
    }

    /// Whether `to` reaches `from` through enabled or disabled connections (so from → to
    /// would close a cycle).
    pub fn reaches(&self, to: u32, from: u32) -> bool {
        let mut stack = vec![to];
        let mut seen = vec![to];
        while let Some(n) = stack.pop() {
            if n == from {
                return true;
            }
            for c in self.connections.iter().filter(|c| c.from == n) {
                if !seen.contains(&c.to) {
                    seen.push(c.to);
                    stack.push(c.to);
                }
            }
        }
        false
    }

    /// Mutates in place: weights always, and each structural or activation mutation with its
    /// probability. Returns what changed.
    pub fn mutate(
        &mut self,
        rng: &mut ChaCha8Rng,
        innovations: &mut Innovations,
        mutation: &MutationConfig,
        cppn: &CppnConfig,
    ) -> Mutation {
        let mut done = Mutation::default();
        for c in &mut self.connections {
            let r: f64 = rng.random();
            if r < mutation.weight_replace_probability {
                c.weight = gaussian(rng, mutation.initial_weight_sigma);
                done.redrawn += 1;
            } else if r < mutation.weight_replace_probability + mutation.weight_perturb_probability
            {
                c.weight += gaussian(rng, mutation.weight_sigma);
                done.perturbed += 1;
            }
            c.weight = c.weight.clamp(-mutation.weight_limit, mutation.weight_limit);
        }
        if rng.random_bool(mutation.add_connection_probability) {
            done.connection_added = self.add_connection(rng, innovations, mutation, cppn);
        }
        if rng.random_bool(mutation.add_node_probability) {
            done.node_added = self.add_node(rng, innovations, cppn);
        }
        if rng.random_bool(mutation.activation_probability) {
            let hidden: Vec<usize> =
                (0..self.nodes.len()).filter(|&i| self.nodes[i].kind == NodeKind::Hidden).collect();
            if let Some(&i) = hidden.choose(rng) {
                let activation = *cppn.hidden_activations.choose(rng).expect("validated non-empty");
                done.activation_changed = activation != self.nodes[i].activation;
                self.nodes[i].activation = activation;
            }
        }
        done
    }

    /// Adds a connection between two unconnected nodes, never into an input or the bias, and
    /// never closing a cycle unless the config allows it. Gives up after a few tries.
    pub fn add_connection(
        &mut self,
        rng: &mut ChaCha8Rng,
        innovations: &mut Innovations,
        mutation: &MutationConfig,
        cppn: &CppnConfig,
    ) -> bool {
        let sources: Vec<u32> = self
            .nodes
            .iter()
            .filter(|n| cppn.allow_recurrent || n.kind != NodeKind::Output)
            .map(|n| n.id)
            .collect();
        let targets: Vec<u32> = self
            .nodes
            .iter()
            .filter(|n| matches!(n.kind, NodeKind::Hidden | NodeKind::Output))
            .map(|n| n.id)
            .collect();
        for _ in 0..20 {
            let (&from, &to) = (
                sources.choose(rng).expect("inputs exist"),
                targets.choose(rng).expect("outputs exist"),
            );
            if self.connections.iter().any(|c| c.from == from && c.to == to) {
                continue;
            }
            if !cppn.allow_recurrent && (from == to || self.reaches(to, from)) {
                continue;
            }
            let innovation = innovations.connection(from, to);
            if self.connections.iter().any(|c| c.innovation == innovation) {
                continue;
            }
            self.insert_connection(ConnectionGene {
                innovation,
                from,
                to,
                weight: fresh_weight(rng, mutation),
                enabled: true,
            });
            return true;
        }
        false
    }

    /// Splits a random enabled connection a → b into a → new → b: the old one is disabled, the
    /// first new one weighs 1 and the second the old weight.
    pub fn add_node(
        &mut self,
        rng: &mut ChaCha8Rng,
        innovations: &mut Innovations,
        cppn: &CppnConfig,
    ) -> bool {
        let enabled: Vec<usize> =
            (0..self.connections.len()).filter(|&i| self.connections[i].enabled).collect();
        let Some(&i) = enabled.choose(rng) else { return false };
        let old = self.connections[i].clone();
        let (node, in_innovation, out_innovation) = innovations.split(old.innovation);
        if self.node(node).is_some() {
            return false;
        }
        let activation = *cppn.hidden_activations.choose(rng).expect("validated non-empty");
        self.connections[i].enabled = false;
        self.insert_node(NodeGene { id: node, kind: NodeKind::Hidden, activation });
        self.insert_connection(ConnectionGene {
            innovation: in_innovation,
            from: old.from,
            to: node,
            weight: 1.0,
            enabled: true,
        });
        self.insert_connection(ConnectionGene {
            innovation: out_innovation,
            from: node,
            to: old.to,
            weight: old.weight,
            enabled: true,
        });
        true
    }

    /// The child of `fitter` and `other`: genes aligned by innovation; matching genes from either
    /// parent at random, disjoint and excess genes from the fitter. A gene disabled in either
    /// parent stays disabled with probability 0.75.
    pub fn crossover(fitter: &Genome, other: &Genome, rng: &mut ChaCha8Rng) -> Genome {
        let mut connections = Vec::with_capacity(fitter.connections.len());
        let mut j = 0;
        for c in &fitter.connections {
            while j < other.connections.len() && other.connections[j].innovation < c.innovation {
                j += 1;
            }
            let matching = other.connections.get(j).filter(|o| o.innovation == c.innovation);
            let mut gene = match matching {
                Some(o) if rng.random_bool(0.5) => o.clone(),
                _ => c.clone(),
            };
            if let Some(o) = matching {
                gene.enabled = if !c.enabled || !o.enabled { !rng.random_bool(0.75) } else { true };
            }
            connections.push(gene);
        }
        let nodes = fitter
            .nodes
            .iter()
            .map(|n| match other.node(n.id) {
                Some(o) if n.kind == NodeKind::Hidden && rng.random_bool(0.5) => o.clone(),
                _ => n.clone(),
            })
            .collect();
        Genome { nodes, connections }
    }

    /// The compatibility distance c_e·E/N + c_d·D/N + c_w·W̄: E excess and D disjoint genes,
    /// W̄ the mean weight difference of matching genes, N the larger genome's gene count.
    pub fn distance(&self, other: &Genome, species: &SpeciesConfig) -> f64 {
        let (a, b) = (&self.connections, &other.connections);
        let max_a = a.last().map_or(0, |c| c.innovation);
        let max_b = b.last().map_or(0, |c| c.innovation);
        let (mut i, mut j) = (0, 0);
        let (mut disjoint, mut excess, mut matching, mut weight_diff) =
            (0usize, 0usize, 0usize, 0.0f64);
        while i < a.len() || j < b.len() {
            match (a.get(i), b.get(j)) {
                (Some(x), Some(y)) if x.innovation == y.innovation => {
                    matching += 1;
                    weight_diff += (x.weight - y.weight).abs();
                    i += 1;
                    j += 1;
                }
                (Some(x), Some(y)) if x.innovation < y.innovation => {
                    if x.innovation > max_b {
                        excess += 1
                    } else {
                        disjoint += 1
                    }
                    i += 1;
                }
                (Some(_), Some(y)) => {
                    if y.innovation > max_a {
                        excess += 1
                    } else {
                        disjoint += 1
                    }
                    j += 1;
                }
                (Some(_), None) => {
                    excess += 1;
                    i += 1;
                }
                (None, Some(_)) => {
                    excess += 1;
                    j += 1;
                }
                (None, None) => unreachable!(),
            }
        }
        let n = a.len().max(b.len()).max(1) as f64;
        let w = if matching > 0 { weight_diff / matching as f64 } else { 0.0 };
        species.excess_coefficient * excess as f64 / n
            + species.disjoint_coefficient * disjoint as f64 / n
            + species.weight_coefficient * w
    }
}

#[cfg(test)]
mod tests;
