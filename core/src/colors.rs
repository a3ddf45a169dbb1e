//! The mesh colors themselves: one shared array per kind of element.

use alloc::sync::Arc;
use alloc::vec::Vec;

use glam::Vec3;

use crate::lattice::{LatticePoint, Store, classify, interior_index};
use crate::{Color, Error, Resolution, Topology};

/// Where a sample sits, as handed to the closure of [`MeshColors::from_fn`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSite {
    /// A face that contains the sample (for a shared sample, the lowest-numbered such face).
    pub face: u32,
    /// Barycentric weights of the sample on that face's `(v0, v1, v2)`.
    pub bary: Vec3,
    /// Its position, the same combination of the vertex positions.
    pub position: Vec3,
    /// What the sample is: a vertex, an edge sample or a face-interior sample.
    pub point: LatticePoint,
}

/// Colors on a triangle mesh at a per-face [`Resolution`], stored once and shared.
///
/// A closed mesh holds `V + E (R - 1) + F (R - 1)(R - 2) / 2` colors at uniform `R`, about
/// `F R^2 / 2`. Edges and vertices take the smallest resolution of the faces around them (see
/// the edge rule in the crate docs of [`MipChain`](crate::MipChain)); a finer face reads its
/// points on a coarser edge as the linear interpolation of that edge's samples.
///
/// Colors are linear RGBA `f32`, straight alpha. Every color stored is finite: setting NaN or
/// infinity is an error, so that no backend has to guess what a NaN texel filters to.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshColors {
    topo: Arc<Topology>,
    pub(crate) store: Store,
}

impl MeshColors {
    /// All samples zero (transparent black), face `f` at `resolutions[f]`.
    pub fn new(topology: Topology, resolutions: &[Resolution]) -> Result<Self, Error> {
        Self::with_shared(Arc::new(topology), resolutions)
    }

    /// As [`MeshColors::new`], sharing an existing topology.
    pub fn with_shared(topology: Arc<Topology>, resolutions: &[Resolution]) -> Result<Self, Error> {
        let nf = topology.face_count() as usize;
        if resolutions.len() != nf {
            return Err(Error::LengthMismatch {
                what: "face resolutions",
                expected: nf,
                actual: resolutions.len(),
            });
        }
        let face_k: Vec<u8> = resolutions.iter().map(|r| r.log2()).collect();
        let mut edge_k = alloc::vec![u8::MAX; topology.edge_count() as usize];
        let mut vertex_k = alloc::vec![u8::MAX; topology.vertex_count() as usize];
        for (f, &k) in face_k.iter().enumerate() {
            for fe in topology.face_edges(f as u32) {
                let e = &mut edge_k[fe.edge as usize];
                *e = (*e).min(k);
            }
            for v in topology.face(f as u32) {
                let e = &mut vertex_k[v as usize];
                *e = (*e).min(k);
            }
        }
        // A vertex no face references is never read; give it level 0.
        for k in &mut vertex_k {
            if *k == u8::MAX {
                *k = 0;
            }
        }
        let store = Store::allocate(face_k, edge_k, vertex_k, |ke, k| ke == k);
        Ok(MeshColors {
            topo: topology,
            store,
        })
    }

    /// Evaluates `f` once at every stored sample. `positions` holds one position per vertex;
    /// a sample's position is the barycentric combination of its face's vertex positions.
    ///
    /// Errors: a length mismatch, a non-finite position, or a non-finite color from `f`.
    pub fn from_fn(
        topology: Topology,
        resolutions: &[Resolution],
        positions: &[Vec3],
        mut f: impl FnMut(SampleSite) -> Color,
    ) -> Result<Self, Error> {
        let nv = topology.vertex_count() as usize;
        if positions.len() != nv {
            return Err(Error::LengthMismatch {
                what: "vertex positions",
                expected: nv,
                actual: positions.len(),
            });
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite {
                what: "vertex position",
                index: i,
            });
        }
        let mut mc = Self::new(topology, resolutions)?;
        let topo = mc.topo.clone();
        let mut visit = |face: u32, i: u32, j: u32, mc: &mut MeshColors| -> Result<(), Error> {
            let r = mc.resolution(face).get();
            let bary = Vec3::new((r - i - j) as f32, i as f32, j as f32) / r as f32;
            let v = topo.face(face);
            let position = positions[v[0] as usize] * bary.x
                + positions[v[1] as usize] * bary.y
                + positions[v[2] as usize] * bary.z;
            let point = classify(&topo, face, r, i, j);
            let c = f(SampleSite {
                face,
                bary,
                position,
                point,
            });
            mc.set(face, i, j, c)
        };
        // Each stored sample is visited once, from the lowest face that stores it at its own
        // resolution: vertices and edges from a face of their (smallest) resolution.
        let mut vertex_done = alloc::vec![false; nv];
        let mut edge_done = alloc::vec![false; topo.edge_count() as usize];
        for face in 0..topo.face_count() {
            let kf = mc.store.face_k[face as usize];
            let r = 1u32 << kf;
            let fv = topo.face(face);
            for (c, &(i, j)) in [(0, 0), (r, 0), (0, r)].iter().enumerate() {
                let v = fv[c] as usize;
                if !vertex_done[v] && mc.store.vertex_k[v] == kf {
                    vertex_done[v] = true;
                    visit(face, i, j, &mut mc)?;
                }
            }
            for (l, fe) in topo.face_edges(face).iter().enumerate() {
                let e = fe.edge as usize;
                if edge_done[e] || mc.store.edge_k[e] != kf {
                    continue;
                }
                edge_done[e] = true;
                for p in 1..r {
                    let (i, j) = match l {
                        0 => (p, 0),
                        1 => (r - p, p),
                        _ => (0, r - p),
                    };
                    visit(face, i, j, &mut mc)?;
                }
            }
            for j in 1..r {
                for i in 1..r - j {
                    visit(face, i, j, &mut mc)?;
                }
            }
        }
        Ok(mc)
    }

    /// Colors linear across each face between per-vertex colors: every sample is the
    /// barycentric interpolation of its face's vertex colors, so linear filtering at the finest
    /// level reproduces the classic Gouraud interpolant. Coarser levels reproduce it too
    /// wherever the mip filter sees a sample's whole, regular neighbourhood (every face of a
    /// regular grid that does not touch the boundary, tested in `tests/linear_field.rs`); on
    /// boundary vertices and edges the renormalised filter pulls samples towards the inside.
    pub fn from_vertex_colors(
        topology: Topology,
        resolutions: &[Resolution],
        colors: &[Color],
    ) -> Result<Self, Error> {
        let nv = topology.vertex_count() as usize;
        if colors.len() != nv {
            return Err(Error::LengthMismatch {
                what: "vertex colors",
                expected: nv,
                actual: colors.len(),
            });
        }
        if let Some(i) = colors.iter().position(|c| !c.is_finite()) {
            return Err(Error::NonFinite {
                what: "vertex color",
                index: i,
            });
        }
        let faces = topology.faces().to_vec();
        let positions = alloc::vec![Vec3::ZERO; nv];
        Self::from_fn(topology, resolutions, &positions, |s| {
            let v = faces[s.face as usize];
            colors[v[0] as usize] * s.bary.x
                + colors[v[1] as usize] * s.bary.y
                + colors[v[2] as usize] * s.bary.z
        })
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

    /// A face's resolution. Panics if `face` is out of range.
    #[inline]
    pub fn resolution(&self, face: u32) -> Resolution {
        self.store.face_resolution(face)
    }

    /// An edge's resolution: the smallest of its faces'.
    #[inline]
    pub fn edge_resolution(&self, edge: u32) -> Resolution {
        Resolution::from_log2(self.store.edge_k[edge as usize])
            .expect("stored resolutions are valid")
    }

    /// The finest absolute level of any face.
    #[inline]
    pub fn max_level(&self) -> u8 {
        (self.store.levels.len() - 1) as u8
    }

    /// Number of colors stored (each shared sample once).
    pub fn stored_samples(&self) -> u64 {
        self.store.stored_samples()
    }

    fn check(&self, face: u32, i: u32, j: u32) -> Result<u32, Error> {
        self.topo.check_face(face)?;
        let r = self.resolution(face).get();
        if i.checked_add(j).is_none_or(|s| s > r) {
            return Err(Error::SampleOutOfRange {
                face,
                i,
                j,
                resolution: r,
            });
        }
        Ok(r)
    }

    /// Sample `(i, j)` of `face` at its resolution, including points on a coarser edge (which are
    /// interpolated).
    pub fn get(&self, face: u32, i: u32, j: u32) -> Result<Color, Error> {
        self.check(face, i, j)?;
        let k = self.store.face_k[face as usize];
        Ok(self.store.point(&self.topo, face, k, i, j))
    }

    /// Sets sample `(i, j)` of `face`. A shared sample is stored once, so this changes it for
    /// every face around it.
    ///
    /// Errors: out-of-range face or sample, a non-finite color, or a point on an edge coarser
    /// than the face ([`Error::DerivedSample`]).
    pub fn set(&mut self, face: u32, i: u32, j: u32, color: Color) -> Result<(), Error> {
        let r = self.check(face, i, j)?;
        if !color.is_finite() {
            return Err(Error::NonFinite {
                what: "color of face",
                index: face as usize,
            });
        }
        let k = self.store.face_k[face as usize];
        match classify(&self.topo, face, r, i, j) {
            LatticePoint::Vertex(v) => {
                // A vertex is stored once, at its own (smallest) level, which every face
                // around it reads for its corner.
                let kv = self.store.vertex_k[v as usize];
                self.store.levels[kv as usize].vertices[v as usize] = color;
            }
            LatticePoint::Edge { edge, index, .. } => {
                let ke = self.store.edge_k[edge as usize];
                let s = k - ke;
                if index & ((1 << s) - 1) != 0 {
                    return Err(Error::DerivedSample { face, i, j });
                }
                let lvl = &mut self.store.levels[ke as usize];
                let q = index >> s;
                lvl.edges[(lvl.edge_offset[edge as usize] + q - 1) as usize] = color;
            }
            LatticePoint::Interior => {
                let lvl = &mut self.store.levels[k as usize];
                let n = lvl.face_offset[face as usize] + interior_index(r, i, j);
                lvl.faces[n as usize] = color;
            }
        }
        Ok(())
    }
}
