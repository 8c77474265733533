//! [`Plan`]: what the kernels precompute of a model, built once when the model is built and
//! kept beside its constants (never in its description): the tree's sparsity pattern for
//! factorising M, and the constants of the chain kernels of the mass matrix.

use super::{JointConstants, RootJoint};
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
    pub fn of(constants: &[JointConstants], root_joint: RootJoint) -> Plan {
        // A free-flyer's six dofs come first and carry everything: in M's pattern they are a
        // chain of six (a dense 6 × 6 block) on which the root's children hang.
        let base = root_joint.velocity_len();
        let parents: Vec<usize> = (0..base)
            .chain(constants.iter().map(|c| {
                if c.parent_slot == 0 {
                    base
                } else {
                    c.parent_slot + base
                }
            }))
            .collect();
        let floating = base > 0;
        Plan {
            sparsity: TreeSparsity::new(&parents),
            #[cfg(target_arch = "x86_64")]
            chain: crate::simd::chain_mass_matrix_joints_in_lanes::ChainConstants::of(constants)
                .filter(|_| !floating),
            #[cfg(target_arch = "x86_64")]
            block_chain: crate::simd::chain_mass_matrix_avx2_blocks::BlockChainConstants::of(
                constants,
            )
            .filter(|_| !floating),
        }
    }

    /// The tree's sparsity pattern.
    pub fn sparsity(&self) -> &TreeSparsity {
        &self.sparsity
    }
}
