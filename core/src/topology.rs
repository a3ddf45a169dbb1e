//! Mesh connectivity: unique edges, and how each face walks them.

use alloc::vec::Vec;

use crate::{Error, Limits};

/// Index of a unique edge in a [`Topology`].
pub type EdgeId = u32;

/// One of a face's three edges, as the face sees it.
///
/// Local edge `0` runs `v0 -> v1`, `1` runs `v1 -> v2`, `2` runs `v2 -> v0`. Each unique edge is
/// stored once in its canonical direction, from its lower vertex index to its higher one;
/// `reversed` says the face walks it the other way, so the face's sample `k` on it is the
/// edge's sample `R - k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceEdge {
    /// The unique edge.
    pub edge: EdgeId,
    /// Whether the face's direction is the opposite of the canonical one.
    pub reversed: bool,
}

/// Connectivity of a triangle mesh.
///
/// Any topology is accepted: boundaries, non-manifold edges shared by three or more faces,
/// inconsistent winding, isolated vertices. Every face reads shared vertex and edge data in its
/// own direction, so none of these need a special case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topology {
    faces: Vec<[u32; 3]>,
    vertex_count: u32,
    face_edges: Vec<[FaceEdge; 3]>,
    /// Canonical endpoints `(lo, hi)`, `lo < hi`.
    edges: Vec<[u32; 2]>,
    /// CSR: faces around each edge, as `(face, local edge)`.
    edge_face_start: Vec<u32>,
    edge_faces: Vec<(u32, u8)>,
    /// CSR: edges around each vertex.
    vertex_edge_start: Vec<u32>,
    vertex_edges: Vec<EdgeId>,
    limits: Limits,
}

impl Topology {
    /// Builds the connectivity of `faces`, each three indices below `vertex_count`, under
    /// [`Limits::DEFAULT`].
    ///
    /// Errors: [`Error::EmptyMesh`], [`Error::VertexOutOfRange`], [`Error::RepeatedVertex`];
    /// [`Error::TooLarge`] past `u32::MAX / 3` faces, past `u32::MAX / 2` edges, or when the
    /// build would allocate more than the limits allow (see [`Topology::with_limits`]).
    pub fn from_triangles(faces: &[[u32; 3]], vertex_count: u32) -> Result<Self, Error> {
        Self::with_limits(faces, vertex_count, Limits::DEFAULT)
    }

    /// Bytes the build of `f` faces and `v` vertices allocates at most, temporaries included,
    /// with the edge count at its bound `3f`: 168 per face and 8 per vertex (plus 8).
    fn build_bytes(f: u64, v: u64) -> u64 {
        let per_face = 12 // faces
            + 24 // face_edges
            + 3 * (8 + 4 + 8) // edges, edge_face_start, edge_faces
            + 6 * 4 // vertex_edges
            + 3 * 16; // the sorted half-edges
        // vertex_edge_start and the fill cursor.
        f * per_face + (v + 1) * 8
    }

    /// [`Topology::from_triangles`] under `limits` instead of [`Limits::DEFAULT`]; everything
    /// built from this topology checks its sizes against them too.
    ///
    /// The build's memory (168 bytes per face and 8 per vertex at most, whether or not a face
    /// uses the vertex) is checked against `limits` before anything is allocated:
    /// `from_triangles(&[[0, 1, 2]], u32::MAX)` is [`Error::TooLarge`] under the default
    /// limits, not an attempt at 32 GiB.
    pub fn with_limits(
        faces: &[[u32; 3]],
        vertex_count: u32,
        limits: Limits,
    ) -> Result<Self, Error> {
        if faces.is_empty() {
            return Err(Error::EmptyMesh);
        }
        let limit = (u32::MAX / 3) as usize;
        if faces.len() > limit {
            return Err(Error::TooLarge {
                what: "face count",
                size: faces.len() as u64,
                limit: limit as u64,
            });
        }
        for (f, tri) in faces.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                if v >= vertex_count {
                    return Err(Error::VertexOutOfRange {
                        face: f as u32,
                        vertex: v,
                        vertex_count,
                    });
                }
                if tri[(k + 1) % 3] == v {
                    return Err(Error::RepeatedVertex {
                        face: f as u32,
                        vertex: v,
                    });
                }
            }
        }
        const WHAT: &str = "topology (bytes)";
        let nf = faces.len() as u64;
        let nv = u64::from(vertex_count);
        limits.check(WHAT, Self::build_bytes(nf, nv), 1)?;
        // Sort the 3F half-edges by canonical key; equal keys are one edge. Sorting (not a hash
        // map) keeps edge ids deterministic and needs nothing beyond `alloc`.
        let mut half: Vec<(u32, u32, u32, u8)> = limits.vec_with_capacity(WHAT, 3 * nf)?;
        for (f, tri) in faces.iter().enumerate() {
            for l in 0..3u8 {
                let a = tri[l as usize];
                let b = tri[(l as usize + 1) % 3];
                half.push((a.min(b), a.max(b), f as u32, l));
            }
        }
        half.sort_unstable();
        let new_edge =
            |n: usize| n == 0 || (half[n - 1].0, half[n - 1].1) != (half[n].0, half[n].1);
        let ne = (0..half.len()).filter(|&n| new_edge(n)).count() as u64;
        // Each edge appears twice in the vertex-edge lists, indexed by `u32`.
        let edge_limit = u64::from(u32::MAX / 2);
        if ne > edge_limit {
            return Err(Error::TooLarge {
                what: "edge count",
                size: ne,
                limit: edge_limit,
            });
        }
        let mut edges: Vec<[u32; 2]> = limits.vec_with_capacity(WHAT, ne)?;
        let mut edge_face_start: Vec<u32> = limits.vec_with_capacity(WHAT, ne + 1)?;
        let mut edge_faces: Vec<(u32, u8)> = limits.vec_with_capacity(WHAT, 3 * nf)?;
        let mut face_edges = limits.vec_filled(
            WHAT,
            nf,
            [FaceEdge {
                edge: 0,
                reversed: false,
            }; 3],
        )?;
        for (n, &(lo, hi, f, l)) in half.iter().enumerate() {
            if new_edge(n) {
                edge_face_start.push(edge_faces.len() as u32);
                edges.push([lo, hi]);
            }
            let e = (edges.len() - 1) as u32;
            edge_faces.push((f, l));
            let a = faces[f as usize][l as usize];
            face_edges[f as usize][l as usize] = FaceEdge {
                edge: e,
                reversed: a != lo,
            };
        }
        edge_face_start.push(edge_faces.len() as u32);
        drop(half);

        let mut vertex_edge_start = limits.vec_filled(WHAT, nv + 1, 0u32)?;
        for &[lo, hi] in &edges {
            vertex_edge_start[lo as usize + 1] += 1;
            vertex_edge_start[hi as usize + 1] += 1;
        }
        for v in 0..vertex_count as usize {
            vertex_edge_start[v + 1] += vertex_edge_start[v];
        }
        let mut fill = limits.vec_with_capacity(WHAT, nv)?;
        fill.extend_from_slice(&vertex_edge_start[..vertex_count as usize]);
        let mut vertex_edges = limits.vec_filled(WHAT, 2 * ne, 0)?;
        for (e, &[lo, hi]) in edges.iter().enumerate() {
            for v in [lo, hi] {
                vertex_edges[fill[v as usize] as usize] = e as u32;
                fill[v as usize] += 1;
            }
        }
        let mut own_faces = limits.vec_with_capacity(WHAT, nf)?;
        own_faces.extend_from_slice(faces);
        Ok(Topology {
            faces: own_faces,
            vertex_count,
            face_edges,
            edges,
            edge_face_start,
            edge_faces,
            vertex_edge_start,
            vertex_edges,
            limits,
        })
    }

    /// The memory limits that structures built from this topology are checked against.
    #[inline]
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Replaces the limits (for structures built from now on).
    pub fn set_limits(&mut self, limits: Limits) {
        self.limits = limits;
    }

    /// Bytes of heap memory the connectivity holds: about 100 per face and 4 per vertex.
    pub fn heap_bytes(&self) -> u64 {
        use core::mem::size_of;
        (self.faces.capacity() * size_of::<[u32; 3]>()
            + self.face_edges.capacity() * size_of::<[FaceEdge; 3]>()
            + self.edges.capacity() * size_of::<[u32; 2]>()
            + self.edge_face_start.capacity() * 4
            + self.edge_faces.capacity() * size_of::<(u32, u8)>()
            + self.vertex_edge_start.capacity() * 4
            + self.vertex_edges.capacity() * 4) as u64
    }

    /// Number of faces.
    #[inline]
    pub fn face_count(&self) -> u32 {
        self.faces.len() as u32
    }

    /// Number of vertices (including any no face references).
    #[inline]
    pub fn vertex_count(&self) -> u32 {
        self.vertex_count
    }

    /// Number of unique edges.
    #[inline]
    pub fn edge_count(&self) -> u32 {
        self.edges.len() as u32
    }

    /// The faces' vertex indices.
    #[inline]
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// A face's vertices `(v0, v1, v2)`.
    ///
    /// # Panics
    /// If `face` is out of range; [`Topology::check_face`] says whether it is.
    #[inline]
    pub fn face(&self, face: u32) -> [u32; 3] {
        self.faces[face as usize]
    }

    /// A face's three edges, local edge `l` running from `v_l` to `v_(l+1 mod 3)`.
    ///
    /// # Panics
    /// If `face` is out of range; [`Topology::check_face`] says whether it is.
    #[inline]
    pub fn face_edges(&self, face: u32) -> [FaceEdge; 3] {
        self.face_edges[face as usize]
    }

    /// An edge's endpoints in canonical order (`lo < hi`).
    ///
    /// # Panics
    /// If `edge` is out of range; [`Topology::check_edge`] says whether it is.
    #[inline]
    pub fn edge(&self, edge: EdgeId) -> [u32; 2] {
        self.edges[edge as usize]
    }

    /// The faces around an edge, as `(face, local edge index)`; one for a boundary edge, three
    /// or more for a non-manifold one.
    ///
    /// # Panics
    /// If `edge` is out of range; [`Topology::check_edge`] says whether it is.
    #[inline]
    pub fn edge_faces(&self, edge: EdgeId) -> &[(u32, u8)] {
        let s = self.edge_face_start[edge as usize] as usize;
        let e = self.edge_face_start[edge as usize + 1] as usize;
        &self.edge_faces[s..e]
    }

    /// The edges around a vertex (none for a vertex no face uses).
    ///
    /// # Panics
    /// If `vertex` is out of range; [`Topology::check_vertex`] says whether it is.
    #[inline]
    pub fn vertex_edges(&self, vertex: u32) -> &[EdgeId] {
        let s = self.vertex_edge_start[vertex as usize] as usize;
        let e = self.vertex_edge_start[vertex as usize + 1] as usize;
        &self.vertex_edges[s..e]
    }

    /// [`Error::FaceOutOfRange`] unless `face` is a face of this mesh.
    #[inline]
    pub fn check_face(&self, face: u32) -> Result<(), Error> {
        if face < self.face_count() {
            Ok(())
        } else {
            Err(Error::FaceOutOfRange {
                face,
                faces: self.face_count(),
            })
        }
    }

    /// [`Error::EdgeOutOfRange`] unless `edge` is an edge of this mesh.
    #[inline]
    pub fn check_edge(&self, edge: EdgeId) -> Result<(), Error> {
        if edge < self.edge_count() {
            Ok(())
        } else {
            Err(Error::EdgeOutOfRange {
                edge,
                edges: self.edge_count(),
            })
        }
    }

    /// [`Error::VertexIdOutOfRange`] unless `vertex` is below the vertex count.
    #[inline]
    pub fn check_vertex(&self, vertex: u32) -> Result<(), Error> {
        if vertex < self.vertex_count {
            Ok(())
        } else {
            Err(Error::VertexIdOutOfRange {
                vertex,
                vertices: self.vertex_count,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_triangles_share_one_edge_in_opposite_directions() {
        let t = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
        assert_eq!(t.edge_count(), 5);
        let shared = t.face_edges(0)[1];
        let other = t.face_edges(1)[0];
        assert_eq!(shared.edge, other.edge);
        assert_ne!(shared.reversed, other.reversed);
        assert_eq!(t.edge(shared.edge), [1, 2]);
        assert_eq!(t.edge_faces(shared.edge).len(), 2);
        assert_eq!(t.vertex_edges(1).len(), 3);
    }

    #[test]
    fn non_manifold_edge_lists_every_face() {
        let t = Topology::from_triangles(&[[0, 1, 2], [1, 0, 3], [0, 1, 4]], 5).unwrap();
        let e = t.face_edges(0)[0].edge;
        assert_eq!(t.edge_faces(e).len(), 3);
    }

    #[test]
    fn bad_input_gives_typed_errors() {
        assert_eq!(Topology::from_triangles(&[], 3), Err(Error::EmptyMesh));
        assert_eq!(
            Topology::from_triangles(&[[0, 1, 3]], 3),
            Err(Error::VertexOutOfRange {
                face: 0,
                vertex: 3,
                vertex_count: 3
            })
        );
        assert_eq!(
            Topology::from_triangles(&[[0, 1, 2], [0, 2, 2]], 3),
            Err(Error::RepeatedVertex { face: 1, vertex: 2 })
        );
    }
}
