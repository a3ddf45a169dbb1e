//! A software prefetch: a hint to the memory system that a cache line will be read soon.
//!
//! On `x86_64` it is `prefetcht0` ([`core::arch::x86_64::_mm_prefetch`] with `_MM_HINT_T0`):
//! the line is brought into every cache level. Elsewhere it does nothing, and the pipelined
//! kernel then relies on the out-of-order core alone (its results are the same either way: a
//! prefetch changes when bytes arrive, never which bytes are read).

/// Asks for the cache line holding `p`. `p` need not be valid: a prefetch never faults and
/// has no effect on the program's state, only on its timing.
#[inline(always)]
pub(crate) fn read<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: `prefetcht0` is a hint: it reads no memory the program can observe and does
        // not fault on any address, mapped or not; SSE is part of the x86_64 baseline.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(p.cast::<i8>()) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = p;
    }
}
