//! [`Plan`]: what the kernels precompute of a model, built once when the model is built and
//! kept beside its constants (never in its description): the tree's sparsity pattern for
//! factorising M, and the constants of the chain kernels of the mass matrix.

use super::{JointConstants, RootJoint};
use crate::algorithm::forward::{ForwardMethod, ForwardMethods};
use crate::algorithm::tree_ldl::TreeSparsity;

/// The per-model precomputation of the kernels.
#[derive(Debug, Clone)]
pub struct Plan {
    /// How forward dynamics is computed for one configuration and for lane blocks.
    pub(crate) forward: ForwardMethods,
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
        let sparsity = TreeSparsity::new(&parents);
        Plan {
            forward: ForwardMethods::for_model(sparsity.dof(), floating),
            sparsity,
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

    /// How forward dynamics is computed for this model.
    pub fn forward_methods(&self) -> ForwardMethods {
        self.forward
    }

    /// The tree's sparsity pattern.
    pub fn sparsity(&self) -> &TreeSparsity {
        &self.sparsity
    }
}

impl ForwardMethods {
    /// The faster method for a model of `dof` degrees of freedom, as measured against each
    /// other (release build, AVX-512, `torqued bench --op forward --forward …`, see
    /// docs/performance.md): for one configuration the articulated-body algorithm wins on a
    /// floating base (Solo-12 0.5–0.85× the factorisation's time, Talos 0.54–0.86×) and on
    /// trees past two dozen dofs (fixed Talos 0.75×), the factorisation on small fixed models
    /// (Panda, Solo-12); on lane blocks the factorisation wins except on a large floating
    /// model (Talos on a free-flyer 0.7–0.95×).
    pub fn for_model(dof: usize, floating: bool) -> ForwardMethods {
        let pick = |aba: bool| {
            if aba {
                ForwardMethod::ArticulatedBody
            } else {
                ForwardMethod::FactorisedMassMatrix
            }
        };
        ForwardMethods {
            one: pick(floating || dof >= 24),
            lanes: pick(floating && dof >= 30),
        }
    }
}
