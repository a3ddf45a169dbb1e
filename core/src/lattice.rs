//! Shared storage of samples by element (vertex, edge, face interior) and level, and reading a
//! face's lattice from it.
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

use crate::{Color, Topology};

pub(crate) const ABSENT: u32 = u32::MAX;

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

/// Samples of the elements present at one absolute level `k`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Level {
    pub(crate) vertices: Vec<Color>,
    pub(crate) vertex_present: Vec<bool>,
    pub(crate) edge_offset: Vec<u32>,
    pub(crate) edges: Vec<Color>,
    pub(crate) face_offset: Vec<u32>,
    pub(crate) faces: Vec<Color>,
}

/// The samples of a mesh by element and absolute level, and the finest level of every element.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Store {
    pub(crate) face_k: Vec<u8>,
    pub(crate) edge_k: Vec<u8>,
    pub(crate) vertex_k: Vec<u8>,
    pub(crate) levels: Vec<Level>,
}

impl Store {
    /// Allocates zeroed storage: level `k` holds every element whose finest level `ke`
    /// satisfies `keep(ke, k)`.
    pub(crate) fn allocate(
        face_k: Vec<u8>,
        edge_k: Vec<u8>,
        vertex_k: Vec<u8>,
        keep: impl Fn(u8, u8) -> bool,
    ) -> Store {
        let kmax = face_k.iter().copied().max().unwrap_or(0);
        let mut levels = Vec::with_capacity(kmax as usize + 1);
        for k in 0..=kmax {
            let r = 1u32 << k;
            let mut edge_offset = Vec::with_capacity(edge_k.len());
            let mut n = 0u32;
            for &ke in &edge_k {
                if keep(ke, k) && r > 1 {
                    edge_offset.push(n);
                    n += r - 1;
                } else {
                    edge_offset.push(ABSENT);
                }
            }
            let edges = alloc::vec![Color::ZERO; n as usize];
            let interior = if r < 3 { 0 } else { (r - 1) * (r - 2) / 2 };
            let mut face_offset = Vec::with_capacity(face_k.len());
            let mut n = 0usize;
            for &kf in &face_k {
                if keep(kf, k) && interior > 0 {
                    face_offset.push(n as u32);
                    n += interior as usize;
                } else {
                    face_offset.push(ABSENT);
                }
            }
            let faces = alloc::vec![Color::ZERO; n];
            let vertex_present: Vec<bool> = vertex_k.iter().map(|&kv| keep(kv, k)).collect();
            levels.push(Level {
                vertices: alloc::vec![Color::ZERO; vertex_k.len()],
                vertex_present,
                edge_offset,
                edges,
                face_offset,
                faces,
            });
        }
        Store {
            face_k,
            edge_k,
            vertex_k,
            levels,
        }
    }

    /// Colors held, each shared sample once per level it is present at.
    pub(crate) fn stored_samples(&self) -> u64 {
        self.levels
            .iter()
            .map(|l| {
                (l.vertex_present.iter().filter(|&&p| p).count() + l.edges.len() + l.faces.len())
                    as u64
            })
            .sum()
    }

    /// A face's finest resolution (`face` in range).
    #[inline]
    pub(crate) fn face_resolution(&self, face: u32) -> crate::Resolution {
        // Levels were built from valid `Resolution`s, so the exponent is in range.
        crate::Resolution::from_log2(self.face_k[face as usize]).unwrap_or(crate::Resolution::MAX)
    }

    #[inline]
    pub(crate) fn vertex(&self, v: u32, k: u8) -> Color {
        let k = k.min(self.vertex_k[v as usize]);
        self.levels[k as usize].vertices[v as usize]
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
        let lvl = &self.levels[ke as usize];
        lvl.edges[(lvl.edge_offset[edge as usize] + q - 1) as usize]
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
                let lvl = &self.levels[k as usize];
                lvl.faces[(lvl.face_offset[face as usize] + interior_index(r, i, j)) as usize]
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
}
