//! Transparent huge pages for the expanded lattice, where the OS offers them.
//!
//! A random query touches a random 4 KiB page of a lattice of hundreds of MiB, so with small
//! pages nearly every query also misses the TLB and waits for a page walk before its loads can
//! start. Backed by 2 MiB pages, the same lattice needs 512x fewer TLB entries. On Linux the
//! lattice's allocation is advised with `madvise(MADV_HUGEPAGE)` before it is first written (so
//! the kernel backs it with huge pages as it faults in, when
//! `/sys/kernel/mm/transparent_hugepage/enabled` is `always` or `madvise`); elsewhere nothing is
//! done. Only the 2 MiB-aligned part of the allocation is advised: an allocation smaller than
//! 4 MiB may get none. The advice changes how memory is backed, never what it holds.

/// The huge page size advised on.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// Advises the 2 MiB-aligned part of `v`'s allocation (its capacity, not only its length)
/// for huge pages (`on`) or against them; returns whether the OS took the advice (`false`
/// also when no aligned 2 MiB lies inside, or off Linux).
pub(crate) fn advise<T>(v: &Vec<T>, on: bool) -> bool {
    #[cfg(target_os = "linux")]
    {
        let start = v.as_ptr() as usize;
        let end = start + v.capacity() * size_of::<T>();
        let (a, b) = (
            start.next_multiple_of(HUGE_PAGE),
            end / HUGE_PAGE * HUGE_PAGE,
        );
        if b <= a {
            return false;
        }
        let advice = if on {
            libc::MADV_HUGEPAGE
        } else {
            libc::MADV_NOHUGEPAGE
        };
        // SAFETY: `[a, b)` lies inside `v`'s live allocation, and these two advices only
        // choose the size of the pages backing it: its contents are kept, nothing is unmapped.
        unsafe { libc::madvise(a as *mut libc::c_void, b - a, advice) == 0 }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (v, on);
        false
    }
}
