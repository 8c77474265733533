//! cos q and sin q of a block's revolute joints, by the instruction set's own sin and cos (the
//! joint primitives themselves are `algorithm::joint`'s, for every number type).

use super::data::{SimdData, Turn};
use super::lanes::lanes_sin_cos;
use crate::model::{Model, Motion};

/// cos q and sin q of every revolute joint of the block, into `data.turns`. Independent of
/// the recursions, they fill the pipelines better in one run than interleaved with them.
/// `AVX2`: by the AVX2 form of the same method (see `sincos::avx2`), same results to the bit.
#[inline(always)]
pub(crate) fn update_turns<const AVX2: bool>(model: &Model, data: &mut SimdData) {
    for (i, joint) in model.constants().iter().enumerate() {
        if joint.motion == Motion::Revolute {
            if AVX2 {
                #[cfg(target_arch = "x86_64")]
                {
                    let Turn { cos, sin } = &mut data.turns[i];
                    // SAFETY: `AVX2` is true only in the block loop of the AVX2 variant, which
                    // runs only after the processor reported AVX2 and FMA (`super::dispatch`).
                    unsafe {
                        crate::sincos::avx2::sin_cos8(&data.input[i].0, &mut sin.0, &mut cos.0)
                    };
                    continue;
                }
            }
            let (sin, cos) = lanes_sin_cos(data.q(i));
            data.turns[i] = Turn { cos, sin };
        }
    }
}
