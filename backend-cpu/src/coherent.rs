//! The coherent order of [`Kernel::Sorted`](crate::Kernel::Sorted): a batch's queries sorted
//! by face, filtered in that order by the pipelined kernel, and their colors gathered back into
//! the caller's order.
//!
//! # Why
//! Face blocks lie in the lattice in face order, so queries sorted by face read it at rising
//! addresses: queries on the same face share cache lines and DRAM pages, and the hardware
//! prefetcher sees the stream. For trilinear the coarse level lies in the same face block, so
//! its reads rise too.
//!
//! # How
//! The batch goes in chunks of [`SORT_CHUNK`] queries (the whole batch when shorter). A chunk
//! is counting-sorted by face, stable, in one pass: a histogram of the faces, its prefix sums,
//! then each query copied to its face's next slot, the slot noted in the query's place. The
//! sorted queries are filtered by [`Lattice::sample_f32_pipelined`], and each output takes the
//! color at its query's slot (a gather: random loads overlap, random stores would not). The
//! histogram has a bucket for `2^shift` consecutive faces, `shift` the smallest that leaves
//! at most one bucket a query, so that a chunk costs `O(chunk)` whatever the face count. A
//! bucket of several faces keeps its queries in arrival order; it spans more than one face
//! only when there are more faces than queries, when few queries share a bucket anyway. A
//! chunk already in face order (found by a pass that a disordered chunk leaves at once) is
//! filtered in place. Within a face queries keep their order: a chunk rarely holds two on
//! one face (below), so ordering by level or row could not help.
//!
//! # Memory
//! Per thread that ran this kernel, kept between batches (so that a warm batch allocates
//! nothing): the sorted queries (20 bytes), their slots (4) and colors (16) of a chunk, 40
//! bytes a query, and the histogram, 4 bytes a bucket: 176 KiB for a [`SORT_CHUNK`] of 4096,
//! which stays in L2 while the chunk is sorted, filtered and gathered back.
//!
//! # When it pays (measured)
//! Sorting makes the lattice reads coherent only as far as a chunk's queries share faces.
//! Measured with `examples/kernel_profile` (one thread, 2^20 queries of Ptex's stream on the
//! bench's 20 000 faces of `R = 32`, 239 MiB; a shared 2-core machine):
//! - what order is worth: the pipelined kernel takes 15.2 ns a linear query on the stream
//!   sorted by face against 22-27 ns on the random one (trilinear 20.3 against 35.5), and
//!   11-14.5 ns when the lattice fits L2 (128 faces): memory is a third to a half of a random
//!   query's time;
//! - chunks that stay in cache (1024 to 16 384 queries; this kernel): the sort costs 3 to
//!   5 ns a query (an extra pass over the queries from memory, the copy and the gather in L2)
//!   and gains nothing, as a chunk of 4096 holds 0.2 queries a face: 1.17x the pipelined
//!   kernel's time for linear, 1.07x for trilinear, 1.29x for nearest. On 512 to 8192 faces
//!   (1 to 8 queries a face a chunk, lattices of 6 to 98 MiB) still 1.22-1.34x for linear and
//!   1.06-1.27x for trilinear;
//! - whole batches (2^20 queries, 52 a face): the permutation is itself random access, over
//!   buffers of 40 MiB (the copy into 20 000 buckets, the gather back): 1.56x for linear,
//!   1.18x for trilinear; with chunks of 2^16 (2.6 MiB of buffers, past L2) even a stream
//!   already in face order, whose permutation is the identity, paid 9 ns a query for trilinear
//!   (before the in-order check below).
//!
//! The `sampling` bench's paired rounds (bursts of 2^18 queries, three runs) agree: sorted over
//! pipelined 1.32-1.57 for nearest, 1.19-1.38 for linear, 1.14-1.16 for trilinear on one
//! thread (1.11-1.30 on two), while the pipelined kernel on the stream sorted by face takes
//! 0.70-0.73 the time of the random one for linear, 0.68-0.71 for trilinear.
//!
//! Order also decides trilinear's cost against linear's (cachegrind, a 32 MiB last level, less
//! the run that filters nothing, a query): random, linear misses the last level 1.68 times
//! and trilinear 2.53 (1.51x; L1 misses 3.55 and 5.49), so that at one random line every 9.7
//! ns (`kernel_profile prefetched`) trilinear takes 1.66-1.73x linear's time; in face order
//! the coarse level's lines are shared, 1.42 against 1.83 misses (1.29x), and the ratio falls
//! to 1.34-1.37x, between the lines' 1.29x and the arithmetic's 1.52x (112 instructions
//! against 74; 1.25x the time with the lattice in L2).
//!
//! So this kernel is not the default, and a caller who can produce queries in face order (a
//! renderer's pass over faces) gains more by sending them so to the pipelined kernel (a chunk
//! already in order is filtered in place here, for 1.08-1.16x the pipelined kernel's time:
//! the extra pass over the queries). Sorting in the sampler would pay only where a chunk's queries
//! are dense in the faces they touch and those faces' blocks exceed the caches, as none of the
//! streams measured are.
//!
//! # Exactness
//! Each color is computed from its own query by the pipelined kernel, which gives the bits of
//! the scalar one for every query; only the order in which queries are filtered changes, and
//! the gather puts each color at its query's place.

use std::cell::RefCell;

use meshcolors::glam::Vec4;
use meshcolors::{Color, Filter, Query};

use crate::exact::Lattice;

/// Queries sorted together (see the module docs: chunks of 1024 to 16 384 measured alike,
/// whole batches far slower). Also a parallel task's share.
pub(crate) const SORT_CHUNK: usize = 4096;

/// Batches shorter than this go to the pipelined kernel unsorted: too few queries to share
/// lines, and the sort's fixed costs would show.
const SORT_AT_LEAST: usize = 64;

/// A chunk's sorted queries, each query's slot among them, their colors, and the histogram.
#[derive(Default)]
struct Scratch {
    queries: Vec<Query>,
    slots: Vec<u32>,
    colors: Vec<Color>,
    counts: Vec<u32>,
}

impl Scratch {
    /// Room for `n` queries and `buckets` buckets (the slots are overwritten before they are
    /// read; growing writes them once).
    fn reserve(&mut self, n: usize, buckets: usize) {
        if self.queries.len() < n {
            self.queries.resize(n, Query::new(0, [0.0; 3], 0.0));
            self.slots.resize(n, 0);
            self.colors.resize(n, Vec4::ZERO);
        }
        self.counts.clear();
        self.counts.resize(buckets + 1, 0);
    }
}

std::thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

impl Lattice {
    /// Filters validated `queries` into `out` (same length) in `f32` in the coherent order
    /// (see the module docs): the same bits as [`Lattice::sample_f32`] for every query.
    pub(crate) fn sample_f32_sorted(&self, filter: Filter, queries: &[Query], out: &mut [Color]) {
        debug_assert_eq!(queries.len(), out.len());
        if queries.len() < SORT_AT_LEAST || self.faces.is_empty() {
            return self.sample_f32_pipelined(filter, queries, out);
        }
        SCRATCH.with(|s| {
            // A thread filters one chunk at a time; should this ever be re-entered on a
            // thread, the inner call gets scratch of its own.
            let mut own = Scratch::default();
            let mut held = s.try_borrow_mut();
            let s = match held.as_deref_mut() {
                Ok(s) => s,
                Err(_) => &mut own,
            };
            for (qs, os) in queries.chunks(SORT_CHUNK).zip(out.chunks_mut(SORT_CHUNK)) {
                self.sorted_chunk(filter, qs, os, s);
            }
        });
    }

    /// One chunk: sort, filter, gather back.
    fn sorted_chunk(&self, filter: Filter, qs: &[Query], os: &mut [Color], s: &mut Scratch) {
        let n = qs.len().min(os.len());
        let faces = self.faces.len();
        // The fewest faces a bucket such that there are at most `n` buckets.
        let mut shift = 0;
        while (faces - 1) >> shift >= n {
            shift += 1;
        }
        let buckets = ((faces - 1) >> shift) + 1;
        // Validated queries have `face < faces`; the clamp keeps any other in range.
        let bucket = |q: &Query| ((q.face as usize) >> shift).min(buckets - 1);
        s.reserve(n, buckets);
        // A chunk already in face order (a coherent stream) would sort to itself: it is
        // filtered in place. (A separate pass, which a disordered chunk leaves at once: in the
        // histogram's, a run of one bucket would chain its increments through memory.)
        if qs[..n].windows(2).all(|w| w[0].face <= w[1].face) {
            return self.sample_f32_pipelined(filter, &qs[..n], &mut os[..n]);
        }
        // Counts at `b + 1`, so that the prefix sums leave bucket `b`'s first slot at `b`.
        for q in &qs[..n] {
            s.counts[bucket(q) + 1] += 1;
        }
        let mut sum = 0;
        for c in s.counts.iter_mut() {
            sum += *c;
            *c = sum;
        }
        let (queries, slots, colors) = (&mut s.queries[..n], &mut s.slots[..n], &mut s.colors[..n]);
        for (q, at) in qs[..n].iter().zip(slots.iter_mut()) {
            let next = &mut s.counts[bucket(q)];
            let p = *next;
            *next += 1;
            queries[p as usize] = *q;
            *at = p;
        }
        self.sample_f32_pipelined(filter, queries, colors);
        // Gathered back in the caller's order: random loads overlap, random stores would not.
        for (o, &p) in os[..n].iter_mut().zip(slots.iter()) {
            *o = colors[p as usize];
        }
    }
}
