//! Forward dynamics on a block of configurations, one per lane: nonlinear effects by the lane
//! Newton–Euler kernel, M(q) by the lane composite rigid body kernel, and the solve by the
//! tree's sparse factorisation M = U D Uᵀ (`algorithm::tree_ldl`, the same text as one
//! configuration's).

use super::data::SimdData;
use super::instruction_set::InstructionSet;
use super::lanes::Lanes;
use crate::algorithm::aba::articulated_body;
use crate::algorithm::forward::ForwardMethod;
use crate::algorithm::rnea::{add_joint_terms, newton_euler};
use crate::algorithm::tree_ldl;
use crate::loads::Loads;
use crate::model::Model;

/// q̈ for the block held in `data.input` (`[q | q̇ | τ]`), into `data.tau`. Where M(q) is not
/// positive definite the lane's q̈ is NaN (the reciprocal of a pivot that is not positive),
/// which the block loop's finiteness check reports.
#[inline(always)]
pub(crate) fn forward_block<I: InstructionSet>(
    isa: I,
    model: &Model,
    loads: &Loads,
    data: &mut SimdData,
) {
    let (n, nq) = (model.dof(), model.nq());
    if model.plan().forward_methods().lanes == ForwardMethod::ArticulatedBody {
        isa.update_cos_sin(model, data);
        articulated_body(model, loads, data);
        return;
    }
    // The τ lanes move aside; Newton–Euler then runs at q̈ = 0, giving the nonlinear effects.
    let tau = nq + n..nq + 2 * n;
    data.rhs[..n].copy_from_slice(&data.input[tau.clone()]);
    data.input[tau].fill(Lanes::ZERO);
    isa.update_cos_sin(model, data);
    newton_euler(model, loads, data);
    add_joint_terms(model, loads, data);
    for (rhs, nle) in data.rhs[..n].iter_mut().zip(&data.tau[..n]) {
        *rhs = *rhs - *nle;
    }
    // Newton–Euler left cos q and sin q in `data.cos_sin`.
    super::mass_matrix_block(isa, model, data);
    let tree = model.plan().sparsity();
    tree_ldl::factor(
        tree,
        &mut data.mass,
        &mut data.inverse_pivots,
        &mut data.scaled_row,
    );
    tree_ldl::solve(tree, &data.mass, &data.inverse_pivots, &mut data.rhs);
    data.tau[..n].copy_from_slice(&data.rhs[..n]);
}
