//! The activation functions of CPPN nodes.

use serde::{Deserialize, Serialize};

/// A node's activation. Hidden nodes draw from the configured set; outputs are linear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    Sigmoid,
    Tanh,
    Sine,
    Gaussian,
    Abs,
    Linear,
}

impl Activation {
    /// Applies the function. Pinned `libm` transcendentals keep runs identical across machines.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            // A steepened sigmoid centred on 0, mapping to (0, 1), as in neat-python's.
            Activation::Sigmoid => 1.0 / (1.0 + libm::exp(-4.9 * x)),
            Activation::Tanh => libm::tanh(x),
            Activation::Sine => libm::sin(x),
            Activation::Gaussian => libm::exp(-x * x),
            Activation::Abs => x.abs(),
            Activation::Linear => x,
        }
    }

    /// Every activation, in a fixed order.
    pub const ALL: [Activation; 6] = [
        Activation::Sigmoid,
        Activation::Tanh,
        Activation::Sine,
        Activation::Gaussian,
        Activation::Abs,
        Activation::Linear,
    ];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values() {
        assert_eq!(Activation::Sigmoid.apply(0.0), 0.5);
        assert_eq!(Activation::Tanh.apply(0.0), 0.0);
        assert_eq!(Activation::Gaussian.apply(0.0), 1.0);
        assert_eq!(Activation::Abs.apply(-2.0), 2.0);
        assert_eq!(Activation::Linear.apply(-2.0), -2.0);
        assert!((Activation::Sine.apply(std::f64::consts::FRAC_PI_2) - 1.0).abs() < 1e-15);
    }
}
