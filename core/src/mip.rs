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

use crate::lattice::{Levels, NO_LEVEL, Store, edge_level_len, face_level_len, interior_index};
use crate::{Color, Error, MeshColors, Resolution, Topology};

/// All levels of a [`MeshColors`], immutable; what samplers read.
///
/// # Memory
/// Each element keeps its levels `0..=finest` next to each other: a face of resolution `R`
/// about `2/3 R^2` interior samples (`4/3` of its finest level), an edge about `2R`, a vertex
/// one color per level, and a vertex no face uses nothing. [`MipChain::heap_bytes`]: 16 bytes
/// per stored color ([`MipChain::stored_samples`]) plus 9 per vertex, edge and face, checked
/// against the topology's [`Limits`](crate::Limits) before allocating.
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
    ///
    /// Errors: [`Error::TooLarge`] when the chain would take more bytes than the topology's
    /// [`Limits`](crate::Limits) allow (checked before allocating), [`Error::Backend`] when
    /// the allocator refuses memory under the limit.
    pub fn try_build(colors: &MeshColors) -> Result<MipChain, Error> {
        const WHAT: &str = "mip chain (bytes)";
        let topo = colors.shared_topology().clone();
        let limits = *topo.limits();
        let src = &colors.store;
        let copy = |ks: &[u8]| -> Result<alloc::vec::Vec<u8>, Error> {
            let mut v = limits.vec_with_capacity(WHAT, ks.len() as u64)?;
            v.extend_from_slice(ks);
            Ok(v)
        };
        let mut st = Store::allocate(
            copy(&src.face_k)?,
            copy(&src.edge_k)?,
            copy(&src.vertex_k)?,
            Levels::All,
            &limits,
            WHAT,
        )?;
        // The finest level of each element is copied as it is.
        for (v, &kv) in src.vertex_k.iter().enumerate() {
            if kv != NO_LEVEL {
                let (a, b) = (
                    src.vertex_index(v as u32, kv),
                    st.vertex_index(v as u32, kv),
                );
                st.vertices[b] = src.vertices[a];
            }
        }
        for (e, &ke) in src.edge_k.iter().enumerate() {
            let n = edge_level_len(ke) as usize;
            let (a, b) = (src.edge_index(e as u32, ke), st.edge_index(e as u32, ke));
            st.edges[b..b + n].copy_from_slice(&src.edges[a..a + n]);
        }
        for (f, &kf) in src.face_k.iter().enumerate() {
            let n = face_level_len(kf) as usize;
            let (a, b) = (src.face_index(f as u32, kf), st.face_index(f as u32, kf));
            st.faces[b..b + n].copy_from_slice(&src.faces[a..a + n]);
        }
        // Level k is computed from level k+1 only. A sample is written at level k only for
        // elements finer than k, and those are read only at levels above k in this pass, so
        // writing each result at once gives what collecting them first would.
        for k in (0..st.max_level).rev() {
            let up = k + 1;
            let r2 = 1u32 << up;
            let r = 1u32 << k;
            for v in 0..topo.vertex_count() {
                let kv = st.vertex_k[v as usize];
                if kv == NO_LEVEL || kv <= k {
                    continue;
                }
                let c = st.vertex(v, up);
                let ns = topo.vertex_edges(v).iter().map(|&e| {
                    let q = if topo.edge(e)[0] == v { 1 } else { r2 - 1 };
                    st.edge_at(&topo, e, up, q)
                });
                let c = hat(c, ns);
                let n = st.vertex_index(v, k);
                st.vertices[n] = c;
            }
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
                    let c = hat(c, along.chain(faces));
                    let n = st.edge_index(e, k) + (t - 1) as usize;
                    st.edges[n] = c;
                }
            }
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
                        let c = hat(c, ns);
                        let n = st.face_index(f, k) + interior_index(r, i, j) as usize;
                        st.faces[n] = c;
                    }
                }
            }
        }
        Ok(MipChain { topo, store: st })
    }

    /// [`MipChain::try_build`] for colors known to fit (tests, examples, meshes the program
    /// made itself).
    ///
    /// # Panics
    /// Where [`MipChain::try_build`] returns an error: a chain over the topology's
    /// [`Limits`](crate::Limits), or memory refused. Code that builds from user input calls
    /// [`MipChain::try_build`].
    pub fn build(colors: &MeshColors) -> MipChain {
        match Self::try_build(colors) {
            Ok(c) => c,
            Err(e) => panic!("MipChain::build: {e}"),
        }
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

    /// A face's finest resolution.
    ///
    /// # Panics
    /// If `face` is out of range; [`Topology::check_face`] says whether it is.
    #[inline]
    pub fn resolution(&self, face: u32) -> Resolution {
        self.store.face_resolution(face)
    }

    /// A face's finest absolute level, `log2(R)`.
    ///
    /// # Panics
    /// If `face` is out of range; [`Topology::check_face`] says whether it is.
    #[inline]
    pub fn face_level(&self, face: u32) -> u8 {
        self.store.face_k[face as usize]
    }

    /// The finest level of any face.
    #[inline]
    pub fn max_level(&self) -> u8 {
        self.store.max_level
    }

    /// Lattice point `(i, j)` of `face` at absolute level `level` (resolution `2^level`), which
    /// must not exceed the face's own level; `i + j <= 2^level`.
    ///
    /// Errors: [`Error::FaceOutOfRange`], [`Error::LevelOutOfRange`] (with the face's finest
    /// level), [`Error::SampleOutOfRange`].
    pub fn get(&self, face: u32, level: u8, i: u32, j: u32) -> Result<Color, Error> {
        self.topo.check_face(face)?;
        let kf = self.face_level(face);
        if level > kf {
            return Err(Error::LevelOutOfRange {
                face,
                level,
                finest: kf,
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

    /// Unchecked [`MipChain::get`], for samplers' inner loops: the caller guarantees the face
    /// and point are in range.
    ///
    /// # Panics
    /// On a face, level or point out of range, unless it happens to land on another sample,
    /// which is then returned: misuse is never undefined behaviour, but only
    /// [`MipChain::get`] reports it.
    #[inline]
    pub fn point(&self, face: u32, level: u8, i: u32, j: u32) -> Color {
        self.store.point(&self.topo, face, level, i, j)
    }

    /// Colors stored over all levels (each shared sample once per level; a vertex no face uses
    /// has none).
    pub fn stored_samples(&self) -> u64 {
        self.store.stored_samples()
    }

    /// Bytes of heap memory the chain holds, not counting the shared [`Topology`]
    /// ([`Topology::heap_bytes`]): 16 per stored color plus 9 per vertex, edge and face.
    pub fn heap_bytes(&self) -> u64 {
        self.store.heap_bytes()
    }
}
