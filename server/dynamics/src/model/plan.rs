//! [`Plan`]: what the kernels precompute of a model, built once when the model is built and
//! kept beside its constants (never in its description): the tree's sparsity pattern for
//! factorising M, and the constants of the chain kernels of the mass matrix.

use super::JointConstants;
use crate::algorithm::tree_ldl::TreeSparsity;

/// The per-model precomputation of the kernels.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Which entries of M and of its factor can be non-zero.
    pub(crate) sparsity: TreeSparsity,
    /// A chain of at most eight joints: the constants of its mass-matrix kernel.
    #[cfg(target_arch = "x86_64")]
    pub(crate) chain: Option<crate::simd::chain_mass_matrix_joints_in_lanes::ChainConstants>,
    /// A chain of any length: the constants of its mass-matrix kernel for blocks.
    #[cfg(target_arch = "x86_64")]
    pub(crate) block_chain: Option<crate::simd::chain_mass_matrix_avx2_blocks::BlockChainConstants>,
}

impl Plan {
    /// The plan of a model with these joint constants (dof order).
    pub fn of(constants: &[JointConstants]) -> Plan {
        let parents: Vec<usize> = constants.iter().map(|c| c.parent_slot).collect();
        Plan {
            sparsity: TreeSparsity::new(&parents),
            #[cfg(target_arch = "x86_64")]
            chain: crate::simd::chain_mass_matrix_joints_in_lanes::ChainConstants::of(constants),
            #[cfg(target_arch = "x86_64")]
            block_chain: crate::simd::chain_mass_matrix_avx2_blocks::BlockChainConstants::of(
                constants,
            ),
        }
    }

    /// The tree's sparsity pattern.
    pub fn sparsity(&self) -> &TreeSparsity {
        &self.sparsity
    }
}
