//! What a request asks the engine to compute, and the input layout that goes with it.

use std::fmt;
use std::str::FromStr;

/// A quantity the engine computes for each configuration of a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Operation {
    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q), by the recursive Newton–Euler
    /// algorithm (RNEA); input per configuration `[q | q̇ | q̈]`.
    InverseDynamics,
    /// Gravity torques g(q); input per configuration `[q]`.
    Gravity,
}

impl Operation {
    /// Every operation, in a fixed order.
    pub const ALL: [Operation; 2] = [Operation::InverseDynamics, Operation::Gravity];

    /// The name used on command lines and in JSON (`rnea`, `gravity`).
    pub fn name(self) -> &'static str {
        match self {
            Operation::InverseDynamics => "rnea",
            Operation::Gravity => "gravity",
        }
    }

    /// Values per configuration in a batch's input (the wire layout): 3·dof for
    /// `[q | q̇ | q̈]`, dof for `[q]`. The one place this layout is decided on the engine's side
    /// (the protocol's `Operation::input_stride` is checked against it by a test).
    pub fn input_stride(self, dof: usize) -> usize {
        match self {
            Operation::InverseDynamics => 3 * dof,
            Operation::Gravity => dof,
        }
    }

    /// The input fields of one configuration, in layout order.
    pub fn input_fields(self) -> &'static [&'static str] {
        match self {
            Operation::InverseDynamics => &["q", "qd", "qdd"],
            Operation::Gravity => &["q"],
        }
    }
}

impl fmt::Display for Operation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Operation {
    type Err = String;

    fn from_str(text: &str) -> Result<Operation, String> {
        Operation::ALL
            .into_iter()
            .find(|op| op.name() == text)
            .ok_or_else(|| format!("unknown operation '{text}' (rnea or gravity)"))
    }
}
