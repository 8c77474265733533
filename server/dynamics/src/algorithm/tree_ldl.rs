//! M = U D Uᵀ for the mass matrix of a kinematic tree, exploiting the sparsity its branches
//! induce (Featherstone, "Efficient factorization of the joint-space inertia matrix for
//! branched kinematic trees", 2005), and the solve M x = b with the factor. One text for one
//! configuration (`f64`) and for a block of them (lane vectors): see [`Real`].
//!
//! M's entry (i, j) can be non-zero only where one of the two joints supports the other, and U
//! (unit upper triangular) has exactly that pattern: U_ij ≠ 0 for i < j only where i is an
//! ancestor of j. In depth-first dof order the descendants of joint j are the contiguous range
//! `j + 1 .. subtree_end[j]`, so every sum of the factorisation runs over one contiguous piece
//! of a row: the work is Σⱼ |subtree(j)| · depth(j) multiply-adds, n³/6 on a chain (a dense
//! factorisation, element for element) and far fewer on a humanoid's branches.
//!
//! Row-major n × n storage, in place: the upper triangle of M becomes U, the diagonal D. Only
//! the upper triangle is read; the lower one is left as it was.

use crate::real::Real;

/// The tree's shape as the factorisation reads it: for each dof (in depth-first order) its
/// parent's slot (0: the fixed root, `p + 1`: dof p) and the end of its subtree's range.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TreeSparsity {
    parent_slot: Vec<usize>,
    subtree_end: Vec<usize>,
}

impl TreeSparsity {
    /// From each dof's parent slot (0 for the root, `p + 1` for dof p, with p smaller than the
    /// dof itself: depth-first order).
    pub fn new(parent_slot: &[usize]) -> TreeSparsity {
        let n = parent_slot.len();
        let mut subtree_end: Vec<usize> = (1..=n).collect();
        for k in (0..n).rev() {
            assert!(parent_slot[k] <= k, "dof {k}: parent after its child");
            if parent_slot[k] > 0 {
                let parent = parent_slot[k] - 1;
                subtree_end[parent] = subtree_end[parent].max(subtree_end[k]);
            }
        }
        // Depth-first (pre-order): each dof hangs on the dof before it or on one of that
        // dof's ancestors (or on the root), so that a subtree is a contiguous range.
        for k in 0..n {
            let mut slot = k; // dof k − 1's slot
            while slot != parent_slot[k] {
                assert!(slot > 0, "dof {k}: not depth-first order");
                slot = parent_slot[slot - 1];
            }
        }
        TreeSparsity {
            parent_slot: parent_slot.to_vec(),
            subtree_end,
        }
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.parent_slot.len()
    }

    /// Whether every joint carries the next one (M is dense).
    pub fn is_chain(&self) -> bool {
        self.parent_slot.iter().enumerate().all(|(k, &p)| p == k)
    }

    /// Non-zero entries of U above the diagonal: the multiply-adds of one solve, and a measure
    /// of how much sparser than a chain the tree is.
    pub fn off_diagonal_entries(&self) -> usize {
        (0..self.dof()).map(|j| self.subtree_end[j] - j - 1).sum()
    }
}

/// Factorises M (row-major n × n, upper triangle read) into U D Uᵀ in place: U above the
/// diagonal, D on it. `inverse_pivots` (n values) receives 1 / D, `scaled_row` (n values) is
/// workspace. A pivot that is not positive (M not positive definite) makes its 1 / D NaN, and
/// with it every value that depends on it: the caller checks the solution for finiteness.
#[inline(always)]
pub fn factor<T: Real>(
    tree: &TreeSparsity,
    mass: &mut [T],
    inverse_pivots: &mut [T],
    scaled_row: &mut [T],
) {
    let n = tree.dof();
    let (mass, inverse_pivots, scaled_row) = (
        &mut mass[..n * n],
        &mut inverse_pivots[..n],
        &mut scaled_row[..n],
    );
    for j in (0..n).rev() {
        let descendants = j + 1..tree.subtree_end[j];
        // D_j = M_jj − Σ_k U_jk² D_k over j's descendants k, with (U_jk D_k) kept for the
        // column of U above it.
        let mut pivot = mass[j * n + j];
        for k in descendants.clone() {
            let u = mass[j * n + k];
            let scaled = u * mass[k * n + k];
            scaled_row[k] = scaled;
            pivot = scaled.neg_mul_add(u, pivot);
        }
        mass[j * n + j] = pivot;
        let inverse = pivot.positive_recip();
        inverse_pivots[j] = inverse;
        // U_ij = (M_ij − Σ_k U_ik D_k U_jk) / D_j for every ancestor i of j.
        let mut slot = tree.parent_slot[j];
        while slot > 0 {
            let i = slot - 1;
            let mut value = mass[i * n + j];
            for k in descendants.clone() {
                value = mass[i * n + k].neg_mul_add(scaled_row[k], value);
            }
            mass[i * n + j] = value * inverse;
            slot = tree.parent_slot[i];
        }
    }
}

/// Solves M x = b in place in `b`, with the factor and inverse pivots [`factor`] left.
#[inline(always)]
pub fn solve<T: Real>(tree: &TreeSparsity, factor: &[T], inverse_pivots: &[T], b: &mut [T]) {
    let n = tree.dof();
    let (factor, b) = (&factor[..n * n], &mut b[..n]);
    // U y = b, from the leaves up: y_j = b_j − Σ_k U_jk y_k over j's descendants; then D.
    for j in (0..n).rev() {
        let mut value = b[j];
        for k in j + 1..tree.subtree_end[j] {
            value = factor[j * n + k].neg_mul_add(b[k], value);
        }
        b[j] = value;
    }
    for (value, inverse) in b.iter_mut().zip(inverse_pivots) {
        *value = *value * *inverse;
    }
    // Uᵀ x = z, from the root out: x_j = z_j − Σ_i U_ij x_i over j's ancestors.
    for j in 0..n {
        let mut value = b[j];
        let mut slot = tree.parent_slot[j];
        while slot > 0 {
            let i = slot - 1;
            value = factor[i * n + j].neg_mul_add(b[i], value);
            slot = tree.parent_slot[i];
        }
        b[j] = value;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive definite matrix with the tree's pattern, U D Uᵀ from a known unit
    /// upper factor U (non-zero only at ancestor pairs) and a positive D.
    fn matrix_from_factor(tree: &TreeSparsity, seed: u64) -> Vec<f64> {
        let n = tree.dof();
        let mut u = vec![0.0; n * n];
        let mut d = vec![0.0; n];
        let mut x = seed;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for j in 0..n {
            u[j * n + j] = 1.0;
            d[j] = 0.5 + next().abs() * 3.0;
            let mut slot = tree.parent_slot[j];
            while slot > 0 {
                u[(slot - 1) * n + j] = next();
                slot = tree.parent_slot[slot - 1];
            }
        }
        // M = U D Uᵀ.
        let mut m = vec![0.0; n * n];
        for a in 0..n {
            for b in 0..n {
                m[a * n + b] = (0..n).map(|k| u[a * n + k] * d[k] * u[b * n + k]).sum();
            }
        }
        m
    }

    fn trees() -> Vec<TreeSparsity> {
        vec![
            TreeSparsity::new(&[0]),
            TreeSparsity::new(&[0, 1, 2, 3, 4, 5, 6]),
            // Two legs and two arms on a torso: 0 torso, 1-3 leg, 4-6 leg, 7-9 arm, 10-11 arm.
            TreeSparsity::new(&[0, 1, 2, 3, 1, 5, 6, 1, 8, 9, 1, 11]),
            // A forest: two roots.
            TreeSparsity::new(&[0, 1, 0, 3, 3]),
        ]
    }

    #[test]
    fn the_factorisation_solves_tree_matrices() {
        for tree in trees() {
            let n = tree.dof();
            let m = matrix_from_factor(&tree, 7 + n as u64);
            let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.1).collect();
            let mut b: Vec<f64> = (0..n)
                .map(|a| (0..n).map(|k| m[a * n + k] * x_true[k]).sum())
                .collect();
            let (mut f, mut inv, mut row) = (m.clone(), vec![0.0; n], vec![0.0; n]);
            factor(&tree, &mut f, &mut inv, &mut row);
            solve(&tree, &f, &inv, &mut b);
            for (got, want) in b.iter().zip(&x_true) {
                assert!((got - want).abs() < 1e-12, "{tree:?}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_gives_nan() {
        let tree = TreeSparsity::new(&[0, 1, 1]);
        let mut m = matrix_from_factor(&tree, 3);
        // The root's pivot, the last one formed, goes negative.
        m[0] = -1.0;
        let (mut inv, mut row, mut b) = (vec![0.0; 3], vec![0.0; 3], vec![1.0; 3]);
        factor(&tree, &mut m, &mut inv, &mut row);
        solve(&tree, &m, &inv, &mut b);
        assert!(b.iter().any(|v| v.is_nan()), "{b:?}");
    }

    #[test]
    fn shapes_are_read_off_the_parents() {
        let chain = TreeSparsity::new(&[0, 1, 2]);
        assert!(chain.is_chain());
        assert_eq!(chain.off_diagonal_entries(), 3);
        let tree = TreeSparsity::new(&[0, 1, 2, 3, 1, 5, 6, 1, 8, 9, 1, 11]);
        assert!(!tree.is_chain());
        assert_eq!(
            tree.subtree_end,
            vec![12, 4, 4, 4, 7, 7, 7, 10, 10, 10, 12, 12]
        );
    }

    #[test]
    #[should_panic(expected = "not depth-first")]
    fn an_order_that_is_not_depth_first_is_refused() {
        // dof 2 hangs on dof 0, but dof 1 (a sibling branch) sits between them.
        TreeSparsity::new(&[0, 1, 1, 2]);
    }
}
