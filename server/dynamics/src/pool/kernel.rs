//! Which kernel evaluates a batch, and the per-thread scratch each kernel needs.

use std::mem::MaybeUninit;

use crate::algorithm::batch::{all_finite, evaluate_scalar_loaded_into};
use crate::algorithm::Data;
use crate::loads::Loads;
use crate::model::Model;
use crate::operation::Operation;
use crate::simd::{detected_isa, evaluate_simd_loaded_into, Isa, SimdData};

/// Which kernel evaluates a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KernelChoice {
    /// One configuration at a time.
    Scalar,
    /// Lanes across configurations.
    Simd,
    /// SIMD for batches of at least one lane block, scalar otherwise.
    #[default]
    Auto,
}

/// The kernel actually run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// The scalar recursion, one configuration at a time.
    Scalar,
    /// The lane kernels, 8 configurations at a time, on the widest instruction set here.
    Simd,
}

impl Kernel {
    /// `scalar`, `simd-avx512`, `simd-avx2` or `simd-portable`.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Simd => match detected_isa() {
                Isa::Avx512 => "simd-avx512",
                Isa::Avx2 => "simd-avx2",
                Isa::Portable => "simd-portable",
            },
        }
    }
}

/// Per-thread scratch for one model.
#[derive(Debug)]
pub(crate) struct Workspace {
    data: Data,
    lanes: SimdData,
}

impl Workspace {
    pub(crate) fn new(model: &Model) -> Self {
        Workspace {
            data: Data::new(model),
            lanes: SimdData::new(model),
        }
    }

    /// A kinematics query over a batch, in lane blocks (see
    /// [`crate::simd::evaluate_kinematics_simd_into`]).
    pub(crate) fn kinematics(
        &mut self,
        model: &Model,
        query: &crate::algorithm::kinematics::KinematicsQuery,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        crate::simd::evaluate_kinematics_simd_into(
            detected_isa(),
            model,
            &mut self.lanes,
            query,
            input,
            output,
        )
    }

    /// Evaluates, writing every value of `output`; returns whether every input and every
    /// output value was finite (otherwise the output is meaningless).
    pub(crate) fn run(
        &mut self,
        model: &Model,
        kernel: Kernel,
        op: Operation,
        loads: &Loads,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        match kernel {
            Kernel::Simd => evaluate_simd_loaded_into(
                detected_isa(),
                model,
                &mut self.lanes,
                op,
                loads,
                input,
                output,
            ),
            Kernel::Scalar => {
                let outputs_finite =
                    evaluate_scalar_loaded_into(model, &mut self.data, op, loads, input, output);
                outputs_finite & all_finite(input)
            }
        }
    }
}
