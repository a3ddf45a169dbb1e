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

/// Asks for the cache line holding `p` to be brought into L2 (and the last level), not L1:
/// `prefetcht1` (`x86_64`). A core keeps many more L2 requests in flight
/// than L1 fill buffers (measured here: one random line every 9.2 ns with `prefetcht1` far
/// enough ahead, against 13 ns with `prefetcht0`), and a load that then hits L2 waits about
/// 15 cycles, which the out-of-order core hides. `p` need not be valid, as for [`read`].
/// Only the AVX2 kernel uses it, so it exists on `x86_64` only.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn read_l2<T>(p: *const T) {
    use core::arch::x86_64::{_MM_HINT_T1, _mm_prefetch};
    // SAFETY: as for `read`: a hint that never faults.
    unsafe { _mm_prefetch::<_MM_HINT_T1>(p.cast::<i8>()) }
}
