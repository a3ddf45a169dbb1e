//! Shared storage of samples by element (vertex, edge, face interior) and level, and reading a
//! face's lattice from it.
//!
//! # Storage
//! Element-major: each vertex, edge and face interior keeps its levels next to each other, in
//! one array per kind of element, located by one `u64` start per element. Inside an element,
//! level `m` starts at a closed-form offset (levels `0..m` hold `m` vertex colors, `2^m - 1 - m`
//! edge samples and `sum (2^n - 1)(2^n - 2)/2` face-interior samples), so there are no
//! per-level offset arrays, nothing is kept for elements absent at a level, and a vertex no
//! face uses holds nothing. [`crate::MeshColors`] keeps each element's finest level only
//! ([`Levels::Finest`]), [`crate::MipChain`] levels `0..=finest` ([`Levels::All`]). Offsets are
//! `u64` throughout: a level past `2^32` samples does not wrap.
//!
//! # The edge rule (faces of different resolution)
//! An edge is stored at the *smallest* resolution of the faces around it, and a vertex at the
//! smallest resolution of the faces around it. A face finer than one of its edges reads its
//! lattice points on that edge as the linear interpolation of the edge's samples. Levels are
//! *absolute*: level `k` means resolution `2^k` for every face, and every element is read at
//! `min(k, its own finest level)`. A face at level `k` reads an edge at `min(k, k_edge)` and that
//! edge reads its end vertices at `min(k, k_edge, k_vertex) = min(k, k_vertex)`, which is what
//! the face reads for its corners: so two faces at the same absolute level compute the same
//! piecewise-linear function of the same samples all along a shared edge, whatever their own
//! resolutions. Storing the edge at the *larger* resolution instead would let the coarse face
//! read only a subset of it and leave a seam under magnification.

use alloc::vec::Vec;

use crate::{Color, Error, Limits, Topology};

/// The level of a vertex no face uses: it holds no color.
pub(crate) const NO_LEVEL: u8 = u8::MAX;

/// What a lattice point of a face is, in the shared storage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatticePoint {
    /// One of the face's corners: a mesh vertex.
    Vertex(u32),
    /// A point on one of the face's edges, `index` counted from the edge's canonical start
    /// (its lower vertex), `1..R` at the face's resolution `R`.
    Edge {
        /// The unique edge.
        edge: u32,
        /// Local edge index `0..3` in the face.
        local: u8,
        /// Index along the edge in canonical direction, at the face's resolution.
        index: u32,
    },
    /// A point strictly inside the face.
    Interior,
}

/// Classifies `(i, j)` of `face` at resolution `r` (`i + j <= r` assumed).
pub(crate) fn classify(topo: &Topology, face: u32, r: u32, i: u32, j: u32) -> LatticePoint {
    let v = topo.face(face);
    let fe = topo.face_edges(face);
    // (local edge, parameter along it in the face's direction)
    let (local, p) = if i == 0 && j == 0 {
        return LatticePoint::Vertex(v[0]);
    } else if i == r {
        return LatticePoint::Vertex(v[1]);
    } else if j == r {
        return LatticePoint::Vertex(v[2]);
    } else if j == 0 {
        (0u8, i)
    } else if i + j == r {
        (1u8, j)
    } else if i == 0 {
        (2u8, r - j)
    } else {
        return LatticePoint::Interior;
    };
    let e = fe[local as usize];
    let index = if e.reversed { r - p } else { p };
    LatticePoint::Edge {
        edge: e.edge,
        local,
        index,
    }
}

/// Index of interior point `(i, j)` (`i, j >= 1`, `i + j <= r - 1`) in a face's interior array,
/// row by row in `j`.
#[inline]
pub(crate) fn interior_index(r: u32, i: u32, j: u32) -> u32 {
    // Row jj (1-based) holds r - 1 - jj points.
    let jm = j - 1;
    jm * (r - 1) - jm * (jm + 1) / 2 + (i - 1)
}

/// Samples strictly inside an edge at resolution `2^m`.
#[inline]
pub(crate) const fn edge_level_len(m: u8) -> u64 {
    (1u64 << m) - 1
}

/// Samples strictly inside a face at resolution `2^m`.
#[inline]
pub(crate) const fn face_level_len(m: u8) -> u64 {
    let r = 1u64 << m;
    if r < 3 { 0 } else { (r - 1) * (r - 2) / 2 }
}

/// Edge samples of levels `0..m`: `sum (2^n - 1) = 2^m - 1 - m`.
pub(crate) const fn edge_levels_below(m: u8) -> u64 {
    (1u64 << m) - 1 - m as u64
}

/// Face-interior samples of levels `0..m`: `sum (2^n - 1)(2^n - 2)/2 =
/// ((4^m - 1)/3 + 2m - 3 (2^m - 1)) / 2`.
pub(crate) const fn face_levels_below(m: u8) -> u64 {
    let p2 = 1u64 << m;
    let p4 = p2 * p2;
    // Added before subtracting: every partial result stays non-negative.
    ((p4 - 1) / 3 + 2 * m as u64 - 3 * (p2 - 1)) / 2
}

/// Entries of the offset tables: levels `0..=MAX_LOG2 + 1`, so that an element's length
/// (`below(k + 1)`) is a lookup too.
const TABLE: usize = crate::Resolution::MAX_LOG2 as usize + 2;

/// `(edge_levels_below(m), face_levels_below(m))` for every `m` in the tables.
const fn tables() -> [[u64; TABLE]; 2] {
    let mut t = [[0u64; TABLE]; 2];
    let mut m = 0;
    while m < TABLE {
        t[0][m] = edge_levels_below(m as u8);
        t[1][m] = face_levels_below(m as u8);
        m += 1;
    }
    t
}

static EDGE_BELOW: [u64; TABLE] = tables()[0];
static FACE_BELOW: [u64; TABLE] = tables()[1];

/// Which levels of each element a [`Store`] keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Levels {
    /// Only the element's finest level (the mesh colors).
    Finest,
    /// Every level from 0 to the element's finest (the mip chain).
    All,
}

impl Levels {
    /// Colors a vertex of finest level `k` holds.
    pub(crate) fn vertex_len(self, k: u8) -> u64 {
        match (k, self) {
            (NO_LEVEL, _) => 0,
            (_, Levels::Finest) => 1,
            (_, Levels::All) => u64::from(k) + 1,
        }
    }

    /// Samples an edge of finest level `k` holds.
    pub(crate) fn edge_len(self, k: u8) -> u64 {
        match self {
            Levels::Finest => edge_level_len(k),
            Levels::All => edge_levels_below(k + 1),
        }
    }

    /// Samples a face interior of finest level `k` holds.
    pub(crate) fn face_len(self, k: u8) -> u64 {
        match self {
            Levels::Finest => face_level_len(k),
            Levels::All => face_levels_below(k + 1),
        }
    }
}

/// Where each element's samples start when element `n` holds `len(ks[n])`: one `u64` per
/// element, and the total. Sums in `u64` (at most `2^32` elements of fewer than `2^27` samples
/// each, so no overflow).
pub(crate) fn starts(
    ks: &[u8],
    len: impl Fn(u8) -> u64,
    limits: &Limits,
    what: &'static str,
) -> Result<(Vec<u64>, u64), Error> {
    let mut out = limits.vec_with_capacity(what, ks.len() as u64)?;
    let mut n = 0u64;
    for &k in ks {
        out.push(n);
        n += len(k);
    }
    Ok((out, n))
}

/// The samples of a mesh by element, and the finest level of every element.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Store {
    pub(crate) face_k: Vec<u8>,
    pub(crate) edge_k: Vec<u8>,
    /// [`NO_LEVEL`] for a vertex no face uses.
    pub(crate) vertex_k: Vec<u8>,
    pub(crate) levels: Levels,
    /// The finest level of any face.
    pub(crate) max_level: u8,
    vertex_start: Vec<u64>,
    edge_start: Vec<u64>,
    face_start: Vec<u64>,
    pub(crate) vertices: Vec<Color>,
    pub(crate) edges: Vec<Color>,
    pub(crate) faces: Vec<Color>,
}

/// Bytes a [`Store`] keeps per element besides its samples: its finest level (`u8`) and its
/// start (`u64`).
pub(crate) const ELEMENT_OVERHEAD_BYTES: u64 = 9;

/// Bytes of a stored color.
pub(crate) const COLOR_BYTES: u64 = core::mem::size_of::<Color>() as u64;

impl Store {
    /// Allocates zeroed storage of `levels` for elements of these finest levels, after checking
    /// the whole structure's bytes (`what`) against `limits`.
    pub(crate) fn allocate(
        face_k: Vec<u8>,
        edge_k: Vec<u8>,
        vertex_k: Vec<u8>,
        levels: Levels,
        limits: &Limits,
        what: &'static str,
    ) -> Result<Store, Error> {
        let elements = (face_k.len() + edge_k.len() + vertex_k.len()) as u64;
        limits.check(what, elements, ELEMENT_OVERHEAD_BYTES)?;
        let (vertex_start, nv) = starts(&vertex_k, |k| levels.vertex_len(k), limits, what)?;
        let (edge_start, ne) = starts(&edge_k, |k| levels.edge_len(k), limits, what)?;
        let (face_start, nf) = starts(&face_k, |k| levels.face_len(k), limits, what)?;
        let samples = nv + ne + nf;
        let total = samples
            .saturating_mul(COLOR_BYTES)
            .saturating_add(elements * ELEMENT_OVERHEAD_BYTES);
        limits.check(what, total, 1)?;
        Ok(Store {
            max_level: face_k.iter().copied().max().unwrap_or(0),
            face_k,
            edge_k,
            vertex_k,
            levels,
            vertex_start,
            edge_start,
            face_start,
            vertices: limits.vec_filled(what, nv, Color::ZERO)?,
            edges: limits.vec_filled(what, ne, Color::ZERO)?,
            faces: limits.vec_filled(what, nf, Color::ZERO)?,
        })
    }

    /// Colors held, each shared sample once per level it is present at.
    pub(crate) fn stored_samples(&self) -> u64 {
        (self.vertices.len() + self.edges.len() + self.faces.len()) as u64
    }

    /// Bytes of the heap memory held (capacities, not lengths).
    pub(crate) fn heap_bytes(&self) -> u64 {
        let k = self.face_k.capacity() + self.edge_k.capacity() + self.vertex_k.capacity();
        let s =
            self.vertex_start.capacity() + self.edge_start.capacity() + self.face_start.capacity();
        let c = self.vertices.capacity() + self.edges.capacity() + self.faces.capacity();
        k as u64 + 8 * s as u64 + COLOR_BYTES * c as u64
    }

    /// A face's finest resolution (`face` in range).
    #[inline]
    pub(crate) fn face_resolution(&self, face: u32) -> crate::Resolution {
        // Levels were built from valid `Resolution`s, so the exponent is in range.
        crate::Resolution::from_log2(self.face_k[face as usize]).unwrap_or(crate::Resolution::MAX)
    }

    /// Index in `vertices` of vertex `v` at level `m` (`m <= vertex_k[v]`, the finest for
    /// [`Levels::Finest`]).
    #[inline]
    pub(crate) fn vertex_index(&self, v: u32, m: u8) -> usize {
        let off = match self.levels {
            Levels::Finest => 0,
            Levels::All => u64::from(m),
        };
        (self.vertex_start[v as usize] + off) as usize
    }

    /// Index in `edges` of the first sample (`q = 1`) of `edge` at level `m`.
    #[inline]
    pub(crate) fn edge_index(&self, edge: u32, m: u8) -> usize {
        let off = match self.levels {
            Levels::Finest => 0,
            Levels::All => EDGE_BELOW[m as usize],
        };
        (self.edge_start[edge as usize] + off) as usize
    }

    /// Index in `faces` of the first interior sample of `face` at level `m`.
    #[inline]
    pub(crate) fn face_index(&self, face: u32, m: u8) -> usize {
        let off = match self.levels {
            Levels::Finest => 0,
            Levels::All => FACE_BELOW[m as usize],
        };
        (self.face_start[face as usize] + off) as usize
    }

    #[inline]
    pub(crate) fn vertex(&self, v: u32, k: u8) -> Color {
        let k = k.min(self.vertex_k[v as usize]);
        self.vertices[self.vertex_index(v, k)]
    }

    /// Point `q` (`0..=2^ke`, canonical) of `edge` at exactly level `ke <= edge_k`.
    #[inline]
    fn edge_point(&self, topo: &Topology, edge: u32, ke: u8, q: u32) -> Color {
        let [lo, hi] = topo.edge(edge);
        if q == 0 {
            return self.vertex(lo, ke);
        }
        if q == 1 << ke {
            return self.vertex(hi, ke);
        }
        self.edges[self.edge_index(edge, ke) + (q - 1) as usize]
    }

    /// Point `index` (canonical, `0..=2^k`) of `edge` as read by a face at level `k`.
    #[inline]
    pub(crate) fn edge_at(&self, topo: &Topology, edge: u32, k: u8, index: u32) -> Color {
        let ke = k.min(self.edge_k[edge as usize]);
        let s = k - ke;
        if s == 0 {
            return self.edge_point(topo, edge, ke, index);
        }
        let q = index >> s;
        let rem = index & ((1 << s) - 1);
        let a = self.edge_point(topo, edge, ke, q);
        if rem == 0 {
            return a;
        }
        let b = self.edge_point(topo, edge, ke, q + 1);
        // rem / 2^s is exact in f32 for s <= 13.
        let t = rem as f32 / (1u32 << s) as f32;
        a + (b - a) * t
    }

    /// Lattice point `(i, j)` of `face` at absolute level `k <= face_k[face]`.
    #[inline]
    pub(crate) fn point(&self, topo: &Topology, face: u32, k: u8, i: u32, j: u32) -> Color {
        let r = 1u32 << k;
        match classify(topo, face, r, i, j) {
            LatticePoint::Vertex(v) => self.vertex(v, k),
            LatticePoint::Edge { edge, index, .. } => self.edge_at(topo, edge, k, index),
            LatticePoint::Interior => {
                self.faces[self.face_index(face, k) + interior_index(r, i, j) as usize]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_index_is_dense_and_row_major() {
        for r in [3u32, 4, 8, 16] {
            let mut next = 0;
            for j in 1..r {
                for i in 1..r - j {
                    assert_eq!(interior_index(r, i, j), next);
                    next += 1;
                }
            }
            assert_eq!(next, (r - 1) * (r - 2) / 2);
        }
    }

    #[test]
    fn level_offsets_in_closed_form_are_the_running_sums() {
        let (mut e, mut f) = (0u64, 0u64);
        for m in 0..TABLE as u8 {
            assert_eq!(
                (edge_levels_below(m), face_levels_below(m)),
                (e, f),
                "level {m}"
            );
            assert_eq!((EDGE_BELOW[m as usize], FACE_BELOW[m as usize]), (e, f));
            e += edge_level_len(m);
            f += face_level_len(m);
        }
        // Level 13 is 8192: 8191 edge samples, (8191 * 8190) / 2 interior samples.
        assert_eq!(edge_level_len(13), 8191);
        assert_eq!(face_level_len(13), 33_542_145);
        assert_eq!(Levels::All.face_len(13), FACE_BELOW[14]);
        assert_eq!(Levels::All.vertex_len(13), 14);
        assert_eq!(Levels::Finest.vertex_len(NO_LEVEL), 0);
        assert_eq!(Levels::All.vertex_len(NO_LEVEL), 0);
    }

    /// Finding 3 of issue 8: with `u32` offsets, a level of more than `2^32` samples (129
    /// faces at R = 8192) made later faces alias face 0. The starts are `u64` sums: every
    /// face's range is its own, past `2^32` too.
    #[test]
    fn face_starts_do_not_wrap_past_2_pow_32_samples() {
        let limits = Limits::ADDRESS_SPACE;
        for levels in [Levels::Finest, Levels::All] {
            let ks = [13u8; 200];
            let (st, total) = starts(&ks, |k| levels.face_len(k), &limits, "t").unwrap();
            let n = levels.face_len(13);
            assert_eq!(total, 200 * n);
            assert!(total > 3 << 31);
            for (f, &s) in st.iter().enumerate() {
                assert_eq!(s, f as u64 * n, "face {f}");
            }
            // Face 128's last sample lies past 2^32 at its own index, not face 0's.
            let last = st[128] + n - 1;
            assert!(last > u64::from(u32::MAX));
            assert_eq!(last, 129 * n - 1);
            if levels == Levels::Finest {
                // Wrapped to 32 bits (the old arithmetic) it would be a sample of face 0.
                assert!(u64::from(last as u32) < n);
            }
        }
        // Mixed levels: each start is the sum of the lengths before it.
        let ks = [13u8, 0, 5, 13, 1, 13];
        let (st, total) = starts(&ks, |k| Levels::All.edge_len(k), &limits, "t").unwrap();
        let mut n = 0;
        for (e, &k) in ks.iter().enumerate() {
            assert_eq!(st[e], n);
            n += EDGE_BELOW[k as usize + 1];
        }
        assert_eq!(total, n);
    }
}
