//! Writing batch results into memory that may be uninitialised (a response loaned from shared
//! memory): the kernels take `&mut [MaybeUninit<f64>]`, only ever store into it, and write
//! every value; in-process callers hand them initialised buffers through `as_output`.

use std::mem::MaybeUninit;

/// Writes `values` into the (possibly uninitialised) `out` of the same length.
#[inline(always)]
pub fn write_values(out: &mut [MaybeUninit<f64>], values: &[f64]) {
    debug_assert_eq!(out.len(), values.len());
    for (slot, &value) in out.iter_mut().zip(values) {
        slot.write(value);
    }
}

/// Views initialised values as an output the batch kernels write (they only ever store
/// initialised `f64` values into it and read nothing), so that one kernel serves both
/// in-process buffers and loaned shared memory.
pub(crate) fn as_output(values: &mut [f64]) -> &mut [MaybeUninit<f64>] {
    // SAFETY: `MaybeUninit<f64>` has the size, alignment and layout of `f64`. The view could be
    // used to de-initialise `values` by storing `MaybeUninit::uninit()`; it is crate-private and
    // handed only to the batch kernels, which store initialised values only, so `values` is
    // still fully initialised when the borrow ends.
    unsafe { &mut *(values as *mut [f64] as *mut [MaybeUninit<f64>]) }
}
