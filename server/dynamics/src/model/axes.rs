//! Axis-aligned joint frames. Most robots chain their joint frames by quarter turns, so the
//! constant rotation between a body and the next joint frame is usually a signed permutation
//! of the axes; the lane kernels apply such a rotation by picking and negating components
//! instead of a full matrix product.

use glam::{DMat3, DVec3};

/// Entries this close to 0 or ±1 in a matrix that is a signed permutation up to rounding
/// (quarter turns written as 1.5707963267948966 give 6e-17) are made exact.
const SNAP: f64 = 1e-14;

/// How the axes of a joint frame (at q = 0) are read off its parent's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointAxes {
    /// Component k in the joint frame = `sign[k]` · component `source[k]` in the parent frame.
    SignedPermutation {
        /// Which parent component each joint component comes from.
        source: [usize; 3],
        /// Its sign.
        sign: [f64; 3],
    },
    /// Any other rotation: a matrix product (`Model::parent_from_joint_rotation`).
    General,
}

/// `rotation` with its entries made exact when it is a signed permutation up to rounding;
/// otherwise unchanged.
pub fn snap_quarter_turns(rotation: DMat3) -> DMat3 {
    let cols = rotation.to_cols_array();
    let near = |v: f64, target: f64| (v - target).abs() <= SNAP;
    if !cols
        .iter()
        .all(|&v| near(v, 0.0) || near(v, 1.0) || near(v, -1.0))
    {
        return rotation;
    }
    let snapped = cols.map(|v| if near(v, 0.0) { 0.0 } else { v.signum() });
    let m = DMat3::from_cols_array(&snapped);
    // One ±1 per row and column, and a proper rotation.
    let ones_per_column = [m.x_axis, m.y_axis, m.z_axis].map(|c| c.abs().element_sum());
    if ones_per_column == [1.0; 3] && m.determinant() == 1.0 {
        m
    } else {
        rotation
    }
}

/// Classifies `parent_from_joint` (already snapped).
pub fn joint_axes(parent_from_joint: DMat3) -> JointAxes {
    let mut source = [0; 3];
    let mut sign = [0.0; 3];
    // Joint component k = column k of the rotation · parent vector.
    for (k, column) in [
        parent_from_joint.x_axis,
        parent_from_joint.y_axis,
        parent_from_joint.z_axis,
    ]
    .iter()
    .enumerate()
    {
        let entries = column.to_array();
        let nonzero: Vec<usize> = (0..3).filter(|&j| entries[j] != 0.0).collect();
        match nonzero.as_slice() {
            [j] if entries[*j].abs() == 1.0 => {
                source[k] = *j;
                sign[k] = entries[*j];
            }
            _ => return JointAxes::General,
        }
    }
    JointAxes::SignedPermutation { source, sign }
}

/// The joint origin expressed in the joint's own axes: rᵀ t.
pub fn lever_in_joint_axes(parent_from_joint: DMat3, translation: DVec3) -> DVec3 {
    parent_from_joint.transpose() * translation
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_become_exact_permutations() {
        let r = DMat3::from_rotation_x(std::f64::consts::FRAC_PI_2);
        let snapped = snap_quarter_turns(r);
        assert_ne!(r, snapped);
        match joint_axes(snapped) {
            JointAxes::SignedPermutation { source, sign } => {
                let v = DVec3::new(1.0, 2.0, 3.0);
                let expected = snapped.transpose() * v;
                let picked = DVec3::new(
                    sign[0] * v[source[0]],
                    sign[1] * v[source[1]],
                    sign[2] * v[source[2]],
                );
                assert_eq!(picked, expected);
            }
            JointAxes::General => panic!("a quarter turn is a signed permutation"),
        }
        let tilted = DMat3::from_rotation_x(0.3);
        assert_eq!(snap_quarter_turns(tilted), tilted);
        assert_eq!(joint_axes(tilted), JointAxes::General);
    }
}
