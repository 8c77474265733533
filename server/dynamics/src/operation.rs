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
    /// The joint-space mass matrix M(q), n × n row-major per configuration (composite rigid
    /// body algorithm); input per configuration `[q]`.
    MassMatrix,
    /// Nonlinear effects C(q, q̇) q̇ + g(q); input per configuration `[q | q̇]`.
    NonlinearEffects,
    /// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)); input per configuration
    /// `[q | q̇ | τ]`.
    ForwardDynamics,
}

impl Operation {
    /// Every operation, in a fixed order.
    pub const ALL: [Operation; 5] = [
        Operation::InverseDynamics,
        Operation::Gravity,
        Operation::MassMatrix,
        Operation::NonlinearEffects,
        Operation::ForwardDynamics,
    ];

    /// The name used on command lines and in JSON (`rnea`, `gravity`, `mass-matrix`, `nle`,
    /// `forward`).
    pub fn name(self) -> &'static str {
        match self {
            Operation::InverseDynamics => "rnea",
            Operation::Gravity => "gravity",
            Operation::MassMatrix => "mass-matrix",
            Operation::NonlinearEffects => "nle",
            Operation::ForwardDynamics => "forward",
        }
    }

    /// The key of the result in JSON output (`tau`, `M`, `qdd`).
    pub fn output_key(self) -> &'static str {
        match self {
            Operation::InverseDynamics | Operation::Gravity | Operation::NonlinearEffects => "tau",
            Operation::MassMatrix => "M",
            Operation::ForwardDynamics => "qdd",
        }
    }

    /// Values of one configuration's input: q (nq values), then each further field (nv).
    pub fn input_stride(self, nq: usize, nv: usize) -> usize {
        nq + (self.input_fields().len() - 1) * nv
    }

    /// Where input field `k` (of [`Operation::input_fields`]) sits in one configuration's
    /// input: q first (nq values), the others nv values each.
    pub fn input_field(self, k: usize, nq: usize, nv: usize) -> std::ops::Range<usize> {
        if k == 0 {
            0..nq
        } else {
            nq + (k - 1) * nv..nq + k * nv
        }
    }

    /// Values per configuration in a batch's output: n·n for M, n otherwise.
    pub fn output_stride(self, dof: usize) -> usize {
        match self {
            Operation::MassMatrix => dof * dof,
            _ => dof,
        }
    }

    /// The input fields of one configuration, in layout order.
    pub fn input_fields(self) -> &'static [&'static str] {
        match self {
            Operation::InverseDynamics => &["q", "qd", "qdd"],
            Operation::Gravity | Operation::MassMatrix => &["q"],
            Operation::NonlinearEffects => &["q", "qd"],
            Operation::ForwardDynamics => &["q", "qd", "tau"],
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
            .ok_or_else(|| {
                format!("unknown operation '{text}' (rnea, gravity, mass-matrix, nle or forward)")
            })
    }
}
