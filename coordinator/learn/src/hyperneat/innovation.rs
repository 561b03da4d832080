//! Innovation numbers: the historical markings that align genes in crossover.
//!
//! The same structural mutation made twice in one generation (the same connection added, or
//! the same connection split) gets the same numbers, as in canonical NEAT.

use serde::{Deserialize, Serialize};

/// Hands out innovation numbers and node ids, remembering this generation's mutations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Innovations {
    next_innovation: u32,
    next_node: u32,
    /// (from, to) → innovation of connections added this generation.
    added: Vec<((u32, u32), u32)>,
    /// split connection's innovation → (new node, innovation in, innovation out), this generation.
    splits: Vec<(u32, (u32, u32, u32))>,
}

impl Innovations {
    /// Starts numbering after the initial genome's connections and nodes.
    pub fn new(next_innovation: u32, next_node: u32) -> Self {
        Innovations { next_innovation, next_node, added: Vec::new(), splits: Vec::new() }
    }

    /// Forgets this generation's mutations; numbers keep increasing.
    pub fn new_generation(&mut self) {
        self.added.clear();
        self.splits.clear();
    }

    /// The innovation of a new connection from → to.
    pub fn connection(&mut self, from: u32, to: u32) -> u32 {
        if let Some(&(_, i)) = self.added.iter().find(|(k, _)| *k == (from, to)) {
            return i;
        }
        let i = self.next_innovation;
        self.next_innovation += 1;
        self.added.push(((from, to), i));
        i
    }

    /// The node and two innovations for splitting connection `innovation` (from → to) into
    /// from → node → to.
    pub fn split(&mut self, innovation: u32) -> (u32, u32, u32) {
        if let Some(&(_, s)) = self.splits.iter().find(|(k, _)| *k == innovation) {
            return s;
        }
        let node = self.next_node;
        self.next_node += 1;
        let s = (node, self.next_innovation, self.next_innovation + 1);
        self.next_innovation += 2;
        self.splits.push((innovation, s));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_mutation_in_one_generation_gets_the_same_numbers() {
        let mut inn = Innovations::new(21, 10);
        let a = inn.connection(0, 7);
        assert_eq!(a, 21);
        assert_eq!(inn.connection(0, 7), a);
        assert_eq!(inn.connection(1, 7), 22);
        let s = inn.split(3);
        assert_eq!(s, (10, 23, 24));
        assert_eq!(inn.split(3), s);
        assert_eq!(inn.split(4), (11, 25, 26));
        inn.new_generation();
        // The next generation's same mutation is a new innovation.
        assert_eq!(inn.connection(0, 7), 27);
        assert_eq!(inn.split(3), (12, 28, 29));
    }
}
