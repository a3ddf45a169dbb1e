//! What a renderer draws, the same for every GPU backend: the views (cameras) and instances of
//! a frame, and the vertex streams of the built-in vertex stage (`mc_vs_exact`, `mc_vs_hardware` of
//! [`crate::shaders::RENDER_VERTEX`]) for the color mesh or for a render mesh drawn with its colors.

use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use meshcolors::layout::TextureLayout;
use meshcolors::render_mesh::RenderMesh;
use meshcolors::{Error, Topology};

/// One camera of a frame: a backend's `Renderer::prepare` gives each its own uniform slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// World to clip space, wgpu's conventions (y up, depth `0..1`), on every backend.
    pub view_proj: Mat4,
    /// `[x, y, width, height]` in pixels, set as the viewport (depth `0..1`) when the view is
    /// drawn (wgpu `Renderer::draw`, Vulkan `Renderer::record`); `None` leaves the caller's
    /// viewport as it is. The scissor is always the caller's.
    pub viewport: Option<[f32; 4]>,
}

impl View {
    /// A view through `view_proj`, in the caller's viewport.
    pub fn new(view_proj: Mat4) -> Self {
        View {
            view_proj,
            viewport: None,
        }
    }

    /// With the viewport `[x, y, width, height]`.
    pub fn with_viewport(mut self, x: f32, y: f32, width: f32, height: f32) -> Self {
        self.viewport = Some([x, y, width, height]);
        self
    }
}

/// One copy of the mesh: its model matrix (object to world space). Where a renderer passes
/// normals on, they go through the inverse transpose of its upper 3x3, so a scaled instance
/// is lit right; a model whose normal matrix is not finite (singular) is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    /// Object to world space.
    pub model: Mat4,
}

impl Instance {
    /// The mesh where it is.
    pub const IDENTITY: Instance = Instance {
        model: Mat4::IDENTITY,
    };

    /// The mesh moved by `model`.
    pub fn new(model: Mat4) -> Self {
        Instance { model }
    }
}

/// The exact path's vertex (`mc_vs_exact`, slot 0): a corner's position, its
/// color barycentrics and its color face.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ExactVertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Barycentrics in the color face.
    pub bary: [f32; 3],
    /// The color face.
    pub face: u32,
}

/// The hardware path's vertex (`mc_vs_hardware`, slot 0): a corner's position, the
/// layout's 4D coordinate there and its color face.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct HwVertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// The layout's `(u0, u_delta)` coordinate ([`TextureLayout::corner_coords`]).
    pub coord: [f32; 4],
    /// The color face.
    pub face: u32,
}

/// `Ok` when `positions` has one finite position per vertex of `topology`, what a renderer
/// checks before building anything: [`Error::LengthMismatch`] or [`Error::NonFinite`] (naming
/// the first bad vertex) otherwise.
pub fn check_positions(topology: &Topology, positions: &[Vec3]) -> Result<(), Error> {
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
    Ok(())
}

/// The corner barycentrics of a face, in corner order.
const CORNERS: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Three vertices per face of `topology` (a triangle list, no index buffer), at `positions`
/// (indexed by vertex; the caller checked their count).
pub fn exact_vertices(topology: &Topology, positions: &[Vec3]) -> Vec<ExactVertex> {
    (0..topology.face_count())
        .flat_map(|f| {
            let v = topology.face(f);
            (0..3).map(move |c| ExactVertex {
                position: positions[v[c] as usize].to_array(),
                bary: CORNERS[c],
                face: f,
            })
        })
        .collect()
}

/// Three vertices per face of `topology` at `positions`, each with its corner's coordinate in
/// `layout`. Errors: those of [`TextureLayout::corner_coords`].
pub fn hardware_vertices(
    topology: &Topology,
    positions: &[Vec3],
    layout: &TextureLayout,
) -> Result<Vec<HwVertex>, Error> {
    let mut out = Vec::with_capacity(3 * topology.face_count() as usize);
    for f in 0..topology.face_count() {
        let coords = layout.corner_coords(f)?;
        for (c, v) in topology.face(f).into_iter().enumerate() {
            out.push(HwVertex {
                position: positions[v as usize].to_array(),
                coord: coords[c],
                face: f,
            });
        }
    }
    Ok(out)
}

/// Three vertices per triangle of `mesh`, each with its corner's color face and barycentrics:
/// affine over a color face, so the fragment stage interpolates what it would on the color
/// mesh. At subdivision level 0 the same bits as [`exact_vertices`].
pub fn exact_mesh_vertices(mesh: &RenderMesh) -> Vec<ExactVertex> {
    mesh.corners()
        .map(|c| ExactVertex {
            position: c.position.to_array(),
            bary: c.bary,
            face: c.face,
        })
        .collect()
}

/// Three vertices per triangle of `mesh`, each with the layout's coordinate at its corner's
/// color barycentrics ([`RenderMesh::hardware_coord`]). Errors: those of
/// [`RenderMesh::hardware_coord`].
pub fn hardware_mesh_vertices(
    mesh: &RenderMesh,
    layout: &TextureLayout,
) -> Result<Vec<HwVertex>, Error> {
    mesh.corners()
        .map(|c| {
            Ok(HwVertex {
                position: c.position.to_array(),
                coord: RenderMesh::hardware_coord(layout, &c)?,
                face: c.face,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{offset_of, size_of};

    /// The vertex stages read these byte offsets (`@location(0..2)` of `mc_vs_exact` / `mc_vs_hardware`,
    /// the backends' vertex-buffer layouts).
    #[test]
    fn vertices_have_the_layout_of_the_vertex_stage() {
        assert_eq!(size_of::<ExactVertex>(), 28);
        assert_eq!(
            [offset_of!(ExactVertex, bary), offset_of!(ExactVertex, face)],
            [12, 24]
        );
        assert_eq!(size_of::<HwVertex>(), 32);
        assert_eq!(
            [offset_of!(HwVertex, coord), offset_of!(HwVertex, face)],
            [12, 28]
        );
    }

    #[test]
    fn mesh_vertices_at_level_0_are_the_color_mesh_vertices() {
        use meshcolors::layout::{LayoutOptions, TextureLayout};
        use meshcolors::{MeshColors, MipChain, Resolution};
        let s = meshcolors::shapes::icosphere(0);
        let topo = Topology::from_triangles(&s.faces, s.vertex_count()).unwrap();
        let res = [Resolution::new(4).unwrap(); 20];
        let colors = MeshColors::from_fn(topo, &res, &s.positions, |_| glam::Vec4::ONE).unwrap();
        let chain = MipChain::build(&colors);
        let mesh = RenderMesh::subdivide(chain.topology(), &s.positions, 0).unwrap();
        assert_eq!(
            exact_mesh_vertices(&mesh),
            exact_vertices(chain.topology(), &s.positions)
        );
        let layout = TextureLayout::build(&chain, LayoutOptions::default()).unwrap();
        assert_eq!(
            hardware_mesh_vertices(&mesh, &layout).unwrap(),
            hardware_vertices(chain.topology(), &s.positions, &layout).unwrap()
        );
        assert_eq!(exact_vertices(chain.topology(), &s.positions).len(), 60);
    }
}
