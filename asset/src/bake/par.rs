//! A deterministic parallel map on scoped threads.
//!
//! Work items are handed out one at a time from an atomic counter (so uneven faces balance),
//! and every result is put back at its item's index: the output is the same whatever the
//! thread count or the order the threads finish in, as long as each item's result depends on
//! the item alone. `std::thread::scope` keeps the crate free of a thread-pool dependency.

use std::sync::atomic::{AtomicUsize, Ordering};

/// The thread count for a request of `requested` (`0`: the machine's available parallelism),
/// never more than `items`, at least 1.
pub(crate) fn thread_count(requested: usize, items: usize) -> usize {
    let n = if requested == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        requested
    };
    n.min(items).max(1)
}

/// `f(0), f(1), ..., f(items - 1)` computed on `threads` threads, in index order.
pub(crate) fn map<T: Send>(items: usize, threads: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = thread_count(threads, items);
    if threads <= 1 {
        return (0..items).map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let mut parts: Vec<Vec<(usize, T)>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut out = Vec::new();
                    loop {
                        let n = next.fetch_add(1, Ordering::Relaxed);
                        if n >= items {
                            break out;
                        }
                        out.push((n, f(n)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h.join() {
                Ok(v) => v,
                // A panic in `f` is a bug; pass it on as it is.
                Err(p) => std::panic::resume_unwind(p),
            })
            .collect()
    });
    let mut all: Vec<(usize, T)> = parts.drain(..).flatten().collect();
    all.sort_unstable_by_key(|(n, _)| *n);
    all.into_iter().map(|(_, t)| t).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_index_order_for_any_thread_count() {
        for threads in [1, 2, 3, 8] {
            let v = map(100, threads, |n| n * n);
            assert_eq!(v, (0..100).map(|n| n * n).collect::<Vec<_>>());
        }
        assert!(map(0, 4, |n| n).is_empty());
        assert_eq!(thread_count(5, 2), 2);
        assert_eq!(thread_count(3, 0), 1);
    }
}
