//! The mip chain: every absolute level from the finest down to vertex colors.
//!
//! # Filter
//! Level `k` is made from level `k + 1` with the hat function of the triangle lattice: the
//! sample at the same position weighs `1/4`, each of its lattice neighbours at level `k + 1`
//! weighs `1/8`, renormalised by the sum of the weights present. An interior sample has 6
//! neighbours (weights sum to 1). A shared sample gathers its neighbours from *all* faces around
//! it, so it is computed once and every face reads the same value: an edge sample takes its 2
//! neighbours along the edge plus 2 from each face around it (6 for a manifold edge, 4 at a
//! boundary, more when non-manifold); a vertex takes the first sample along each of its edges.
//!
//! The sum is formed as `centre + sum(w (n - centre)) / W` in `f64`, then rounded once to
//! `f32`: a constant color is preserved exactly, and the order of the terms is fixed, so the
//! result is deterministic. An element is filtered only below its own finest level (see the
//! edge rule in [`crate::MeshColors`]): above it, it is read at its finest.

use alloc::sync::Arc;

use glam::DVec4;

use crate::lattice::Store;
use crate::{Color, Error, MeshColors, Resolution, Topology};

/// All levels of a [`MeshColors`], immutable; what samplers read.
#[derive(Debug, Clone, PartialEq)]
pub struct MipChain {
    topo: Arc<Topology>,
    store: Store,
}

fn hat(centre: Color, neighbours: impl Iterator<Item = Color>) -> Color {
    let c = centre.as_dvec4();
    let mut acc = DVec4::ZERO;
    let mut w = 0.25f64;
    for n in neighbours {
        acc += n.as_dvec4() - c;
        w += 0.125;
    }
    (c + acc * 0.125 / w).as_vec4()
}

impl MipChain {
    /// Builds every level of `colors`.
    pub fn build(colors: &MeshColors) -> MipChain {
        let topo = colors.shared_topology().clone();
        let src = &colors.store;
        let mut st = Store::allocate(
            src.face_k.clone(),
            src.edge_k.clone(),
            src.vertex_k.clone(),
            |ke, k| k <= ke,
        );
        // The finest level of each element is copied as it is.
        for (v, &kv) in src.vertex_k.iter().enumerate() {
            st.levels[kv as usize].vertices[v] = src.levels[kv as usize].vertices[v];
        }
        for (e, &ke) in src.edge_k.iter().enumerate() {
            let (s, d) = (&src.levels[ke as usize], &mut st.levels[ke as usize]);
            if s.edge_offset[e] != crate::lattice::ABSENT {
                let n = (1usize << ke) - 1;
                let (a, b) = (s.edge_offset[e] as usize, d.edge_offset[e] as usize);
                d.edges[b..b + n].copy_from_slice(&s.edges[a..a + n]);
            }
        }
        for (f, &kf) in src.face_k.iter().enumerate() {
            let (s, d) = (&src.levels[kf as usize], &mut st.levels[kf as usize]);
            if s.face_offset[f] != crate::lattice::ABSENT {
                let n = Resolution::from_log2(kf).map_or(0, |r| r.interior_samples()) as usize;
                let (a, b) = (s.face_offset[f] as usize, d.face_offset[f] as usize);
                d.faces[b..b + n].copy_from_slice(&s.faces[a..a + n]);
            }
        }
        let kmax = st.levels.len() as u8 - 1;
        for k in (0..kmax).rev() {
            let up = k + 1;
            let r2 = 1u32 << up;
            let r = 1u32 << k;
            // Level k is computed from level k+1 only; collect, then write.
            let mut vertices = alloc::vec::Vec::new();
            for v in 0..topo.vertex_count() {
                if st.vertex_k[v as usize] <= k {
                    continue;
                }
                let c = st.vertex(v, up);
                let ns = topo.vertex_edges(v).iter().map(|&e| {
                    let q = if topo.edge(e)[0] == v { 1 } else { r2 - 1 };
                    st.edge_at(&topo, e, up, q)
                });
                vertices.push((v, hat(c, ns)));
            }
            let mut edges = alloc::vec::Vec::new();
            for e in 0..topo.edge_count() {
                if st.edge_k[e as usize] <= k {
                    continue;
                }
                for t in 1..r {
                    let p2 = 2 * t;
                    let c = st.edge_at(&topo, e, up, p2);
                    let along = [p2 - 1, p2 + 1]
                        .into_iter()
                        .map(|q| st.edge_at(&topo, e, up, q));
                    let faces = topo.edge_faces(e).iter().flat_map(|&(f, l)| {
                        let p = if topo.face_edges(f)[l as usize].reversed {
                            r2 - p2
                        } else {
                            p2
                        };
                        let ij = match l {
                            0 => [(p, 1), (p - 1, 1)],
                            1 => [(r2 - p - 1, p), (r2 - p, p - 1)],
                            _ => [(1, r2 - p), (1, r2 - p - 1)],
                        };
                        ij.into_iter().map(move |(i, j)| (f, i, j))
                    });
                    let faces = faces.map(|(f, i, j)| st.point(&topo, f, up, i, j));
                    edges.push((e, t, hat(c, along.chain(faces))));
                }
            }
            let mut faces = alloc::vec::Vec::new();
            for f in 0..topo.face_count() {
                if st.face_k[f as usize] <= k {
                    continue;
                }
                for j in 1..r {
                    for i in 1..r - j {
                        let (x, y) = (2 * i, 2 * j);
                        let c = st.point(&topo, f, up, x, y);
                        let ns = [
                            (x + 1, y),
                            (x - 1, y),
                            (x, y + 1),
                            (x, y - 1),
                            (x + 1, y - 1),
                            (x - 1, y + 1),
                        ]
                        .into_iter()
                        .map(|(i, j)| st.point(&topo, f, up, i, j));
                        faces.push((f, crate::lattice::interior_index(r, i, j), hat(c, ns)));
                    }
                }
            }
            let lvl = &mut st.levels[k as usize];
            for (v, c) in vertices {
                lvl.vertices[v as usize] = c;
            }
            for (e, t, c) in edges {
                lvl.edges[(lvl.edge_offset[e as usize] + t - 1) as usize] = c;
            }
            for (f, n, c) in faces {
                lvl.faces[(lvl.face_offset[f as usize] + n) as usize] = c;
            }
        }
        MipChain { topo, store: st }
    }

    /// The connectivity.
    #[inline]
    pub fn topology(&self) -> &Topology {
        &self.topo
    }

    /// The connectivity, shared.
    #[inline]
    pub fn shared_topology(&self) -> &Arc<Topology> {
        &self.topo
    }

    /// A face's finest resolution. Panics if `face` is out of range.
    #[inline]
    pub fn resolution(&self, face: u32) -> Resolution {
        self.store.face_resolution(face)
    }

    /// A face's finest absolute level, `log2(R)`. Panics if `face` is out of range.
    #[inline]
    pub fn face_level(&self, face: u32) -> u8 {
        self.store.face_k[face as usize]
    }

    /// The finest level of any face.
    #[inline]
    pub fn max_level(&self) -> u8 {
        self.store.levels.len() as u8 - 1
    }

    /// Lattice point `(i, j)` of `face` at absolute level `level` (resolution `2^level`), which
    /// must not exceed the face's own level; `i + j <= 2^level`.
    pub fn get(&self, face: u32, level: u8, i: u32, j: u32) -> Result<Color, Error> {
        self.topo.check_face(face)?;
        let kf = self.face_level(face);
        if level > kf {
            return Err(Error::InvalidResolution {
                value: 1u32 << level.min(31),
                reason: "level above the face's finest",
            });
        }
        let r = 1u32 << level;
        if i.checked_add(j).is_none_or(|s| s > r) {
            return Err(Error::SampleOutOfRange {
                face,
                i,
                j,
                resolution: r,
            });
        }
        Ok(self.point(face, level, i, j))
    }

    /// Unchecked [`MipChain::get`]: the caller guarantees the face and point are in range
    /// (misuse panics or returns an arbitrary sample, never undefined behaviour).
    #[inline]
    pub fn point(&self, face: u32, level: u8, i: u32, j: u32) -> Color {
        self.store.point(&self.topo, face, level, i, j)
    }

    /// Colors stored over all levels (each shared sample once per level).
    pub fn stored_samples(&self) -> u64 {
        self.store.stored_samples()
    }
}
