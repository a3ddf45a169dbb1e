//! The mesh colors themselves: one shared array per kind of element.

use alloc::boxed::Box;
use alloc::sync::Arc;

use glam::{DVec3, Vec3};

use crate::lattice::{LatticePoint, Levels, NO_LEVEL, Store, classify, interior_index};
use crate::limits::{MAX_COLOR, check_color};
use crate::{Color, Error, Resolution, Topology};

/// Where a sample sits, as handed to the closure of [`MeshColors::from_fn`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSite {
    /// A face that contains the sample (for a shared sample, the lowest-numbered face that
    /// stores it at its own resolution).
    pub face: u32,
    /// Barycentric weights of the sample on that face's `(v0, v1, v2)`: `(R - i - j, i, j) / R`,
    /// exact in `f32` (`R` is a power of two).
    pub bary: Vec3,
    /// Its position, the same combination of the vertex positions, computed in `f64` (from the
    /// `f64` positions of [`MeshColors::from_fn_f64`], or the `f32` ones of
    /// [`MeshColors::from_fn`] widened exactly).
    pub position: DVec3,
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
/// Colors are linear RGBA `f32`, straight alpha. Every color stored is finite with channels of
/// magnitude at most [`MAX_COLOR`]: anything else is an error, so that no backend has to guess
/// what a NaN texel filters to, and no filter overflows.
///
/// # Memory
/// [`MeshColors::heap_bytes`]: 16 bytes per stored color ([`MeshColors::stored_samples`]) plus
/// 9 bytes per vertex, edge and face (its level and where its samples start). A vertex that no
/// face uses holds no color. Checked against the topology's [`Limits`](crate::Limits) before
/// anything is allocated ([`Error::TooLarge`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshColors {
    topo: Arc<Topology>,
    pub(crate) store: Store,
}

/// `Ok` unless a channel of `c` is not finite or beyond [`MAX_COLOR`]; else
/// [`Error::AtSample`] around the error of [`check_color`] for that channel.
fn check_sample_color(face: u32, i: u32, j: u32, c: Color) -> Result<(), Error> {
    if c.is_finite() && c.abs().max_element() <= MAX_COLOR {
        return Ok(());
    }
    for (n, x) in c.to_array().into_iter().enumerate() {
        check_color("color channel", n as u64, Color::splat(x)).map_err(|error| {
            Error::AtSample {
                face,
                i,
                j,
                error: Box::new(error),
            }
        })?;
    }
    Ok(())
}

impl MeshColors {
    /// All samples zero (transparent black), face `f` at `resolutions[f]`.
    ///
    /// Errors: [`Error::LengthMismatch`], and [`Error::TooLarge`] when the colors would take
    /// more bytes than the topology's [`Limits`](crate::Limits) allow (checked before
    /// allocating; 200 faces at [`Resolution::MAX`] need 107 GB).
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
        const WHAT: &str = "mesh colors (bytes)";
        let limits = *topology.limits();
        let mut face_k = limits.vec_with_capacity(WHAT, nf as u64)?;
        face_k.extend(resolutions.iter().map(|r| r.log2()));
        let mut edge_k = limits.vec_filled(WHAT, topology.edge_count().into(), u8::MAX)?;
        // A vertex no face references keeps `NO_LEVEL` and holds nothing.
        let mut vertex_k = limits.vec_filled(WHAT, topology.vertex_count().into(), NO_LEVEL)?;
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
        let store = Store::allocate(face_k, edge_k, vertex_k, Levels::Finest, &limits, WHAT)?;
        Ok(MeshColors {
            topo: topology,
            store,
        })
    }

    /// Evaluates `f` once at every stored sample. `positions` holds one position per vertex;
    /// a sample's position is the barycentric combination of its face's vertex positions,
    /// computed in `f64` ([`SampleSite::position`]).
    ///
    /// Errors: those of [`MeshColors::new`], a length mismatch, a non-finite position, and
    /// [`Error::AtSample`] for a color from `f` that is not finite or beyond
    /// [`MAX_COLOR`] (naming the face and sample).
    pub fn from_fn(
        topology: Topology,
        resolutions: &[Resolution],
        positions: &[Vec3],
        f: impl FnMut(SampleSite) -> Color,
    ) -> Result<Self, Error> {
        check_positions(&topology, positions.len(), |v| positions[v].is_finite())?;
        Self::fill(
            Arc::new(topology),
            resolutions,
            |v| positions[v].as_dvec3(),
            f,
        )
    }

    /// [`MeshColors::from_fn`] with `f64` vertex positions, for a color function (a gold
    /// reference) that needs positions beyond `f32` precision.
    pub fn from_fn_f64(
        topology: Topology,
        resolutions: &[Resolution],
        positions: &[DVec3],
        f: impl FnMut(SampleSite) -> Color,
    ) -> Result<Self, Error> {
        check_positions(&topology, positions.len(), |v| positions[v].is_finite())?;
        Self::fill(Arc::new(topology), resolutions, |v| positions[v], f)
    }

    /// Allocates, then sets every stored sample to `f` of its site; `position(v)` is vertex
    /// `v`'s position.
    fn fill(
        topo: Arc<Topology>,
        resolutions: &[Resolution],
        position: impl Fn(usize) -> DVec3,
        mut f: impl FnMut(SampleSite) -> Color,
    ) -> Result<Self, Error> {
        let mut mc = Self::with_shared(topo.clone(), resolutions)?;
        let mut visit = |face: u32, i: u32, j: u32, mc: &mut MeshColors| -> Result<(), Error> {
            let r = mc.resolution(face).get();
            let bary = Vec3::new((r - i - j) as f32, i as f32, j as f32) / r as f32;
            let b = bary.as_dvec3();
            let v = topo.face(face);
            let position = position(v[0] as usize) * b.x
                + position(v[1] as usize) * b.y
                + position(v[2] as usize) * b.z;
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
        let limits = *topo.limits();
        let what = "mesh colors (bytes)";
        let mut vertex_done = limits.vec_filled(what, topo.vertex_count().into(), false)?;
        let mut edge_done = limits.vec_filled(what, topo.edge_count().into(), false)?;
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
    ///
    /// Errors: those of [`MeshColors::new`], a length mismatch, and a vertex color that is not
    /// finite ([`Error::NonFinite`]) or beyond [`MAX_COLOR`] ([`Error::ValueOutOfRange`]),
    /// naming the vertex. (The interpolation of colors within the bound stays within it: the
    /// weights are exact dyadic fractions summing to 1.)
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
        for (v, &c) in colors.iter().enumerate() {
            check_color("vertex color", v as u64, c)?;
        }
        let topo = Arc::new(topology);
        let faces = topo.clone();
        Self::fill(
            topo,
            resolutions,
            |_| DVec3::ZERO,
            |s| {
                let v = faces.face(s.face);
                colors[v[0] as usize] * s.bary.x
                    + colors[v[1] as usize] * s.bary.y
                    + colors[v[2] as usize] * s.bary.z
            },
        )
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

    /// A face's resolution.
    ///
    /// # Panics
    /// If `face` is out of range; [`Topology::check_face`] says whether it is.
    #[inline]
    pub fn resolution(&self, face: u32) -> Resolution {
        self.store.face_resolution(face)
    }

    /// An edge's resolution: the smallest of its faces'.
    ///
    /// # Panics
    /// If `edge` is out of range; [`Topology::check_edge`] says whether it is.
    #[inline]
    pub fn edge_resolution(&self, edge: u32) -> Resolution {
        // Every edge has a face, so its level is a face's: a valid exponent.
        Resolution::from_log2(self.store.edge_k[edge as usize]).unwrap_or(Resolution::MAX)
    }

    /// The range `[lowest, highest]` of every channel of every stored sample (`[0, 0]` with
    /// none), the `values` a [`Requirements`](crate::Requirements) for these colors declares.
    /// Filtering stays inside it: every filter is a convex combination of stored samples (mip
    /// levels are too).
    pub fn value_range(&self) -> [f32; 2] {
        let st = &self.store;
        let mut it = st.vertices.iter().chain(&st.edges).chain(&st.faces);
        let Some(first) = it.next() else {
            return [0.0, 0.0];
        };
        let (lo, hi) = it.fold((first.min_element(), first.max_element()), |(lo, hi), c| {
            (lo.min(c.min_element()), hi.max(c.max_element()))
        });
        [lo, hi]
    }

    /// The finest absolute level of any face.
    #[inline]
    pub fn max_level(&self) -> u8 {
        self.store.max_level
    }

    /// Number of colors stored (each shared sample once; a vertex no face uses has none).
    pub fn stored_samples(&self) -> u64 {
        self.store.stored_samples()
    }

    /// Bytes of heap memory these colors hold, not counting the shared [`Topology`]
    /// ([`Topology::heap_bytes`]): 16 per stored color plus 9 per vertex, edge and face.
    pub fn heap_bytes(&self) -> u64 {
        self.store.heap_bytes()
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
    ///
    /// Errors: [`Error::FaceOutOfRange`], [`Error::SampleOutOfRange`].
    pub fn get(&self, face: u32, i: u32, j: u32) -> Result<Color, Error> {
        self.check(face, i, j)?;
        let k = self.store.face_k[face as usize];
        Ok(self.store.point(&self.topo, face, k, i, j))
    }

    /// Sets sample `(i, j)` of `face`. A shared sample is stored once, so this changes it for
    /// every face around it.
    ///
    /// Errors: [`Error::FaceOutOfRange`], [`Error::SampleOutOfRange`], a point on an edge
    /// coarser than the face ([`Error::DerivedSample`]), and [`Error::AtSample`] for a color
    /// with a channel not finite or beyond [`MAX_COLOR`] (the inner error names the channel
    /// and, when finite, its value). Nothing is written on error.
    pub fn set(&mut self, face: u32, i: u32, j: u32, color: Color) -> Result<(), Error> {
        let r = self.check(face, i, j)?;
        check_sample_color(face, i, j, color)?;
        let k = self.store.face_k[face as usize];
        let st = &mut self.store;
        match classify(&self.topo, face, r, i, j) {
            LatticePoint::Vertex(v) => {
                // A vertex is stored once, at its own (smallest) level, which every face
                // around it reads for its corner.
                let n = st.vertex_index(v, st.vertex_k[v as usize]);
                st.vertices[n] = color;
            }
            LatticePoint::Edge { edge, index, .. } => {
                let ke = st.edge_k[edge as usize];
                let s = k - ke;
                if index & ((1 << s) - 1) != 0 {
                    return Err(Error::DerivedSample { face, i, j });
                }
                let n = st.edge_index(edge, ke) + ((index >> s) - 1) as usize;
                st.edges[n] = color;
            }
            LatticePoint::Interior => {
                let n = st.face_index(face, k) + interior_index(r, i, j) as usize;
                st.faces[n] = color;
            }
        }
        Ok(())
    }
}

/// [`Error::LengthMismatch`] unless there is one position per vertex, [`Error::NonFinite`] for
/// the first position that `finite` rejects.
fn check_positions(
    topology: &Topology,
    len: usize,
    finite: impl Fn(usize) -> bool,
) -> Result<(), Error> {
    let nv = topology.vertex_count() as usize;
    if len != nv {
        return Err(Error::LengthMismatch {
            what: "vertex positions",
            expected: nv,
            actual: len,
        });
    }
    if let Some(i) = (0..nv).find(|&v| !finite(v)) {
        return Err(Error::NonFinite {
            what: "vertex position",
            index: i,
        });
    }
    Ok(())
}
