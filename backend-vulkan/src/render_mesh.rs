//! [`Renderer::with_render_mesh`]: draw a finer mesh than the one that holds the colors
//! ([`meshcolors::render_mesh`]). A child module of `render`, so that it sets the renderer's
//! vertex buffer.
//!
//! Only the vertex buffer differs from [`Renderer::new`]: the shaders, the uploads and the
//! pipeline are the color mesh's. Per render corner, the exact path's vertex carries the
//! corner's color barycentrics and color face (`mc_vs_exact`), the hardware path's the layout's
//! 4D coordinate at those barycentrics ([`RenderMesh::hardware_coord`], `mc_vs_hardware`); both are
//! affine over a color face, so the fragment shaders interpolate what they would on the
//! color mesh and take the level of detail from its derivatives, unchanged.

use ash::vk;
use glam::Vec3;
use meshcolors::render_mesh::RenderMesh;
use meshcolors::{Error, MipChain};

use meshcolors_gpu::scene::{exact_mesh_vertices, hardware_mesh_vertices};

use super::{RenderOptions, Renderer, Scene};
use crate::{Buffer, GpuContext, Location};

impl Renderer {
    /// A renderer that draws `mesh` with the colors of `chain`, the color mesh `mesh` was
    /// built on: every path and option of [`Renderer::new`], including
    /// [`Renderer::render_queries_offscreen`]. `mesh` at subdivision level 0 gives the vertex
    /// buffer of [`Renderer::new`] bit for bit.
    ///
    /// Errors: [`Error::LengthMismatch`] when `mesh` was built on a mesh of another face
    /// count, and those of [`Renderer::new`].
    pub fn with_render_mesh(
        ctx: &GpuContext,
        chain: &MipChain,
        mesh: &RenderMesh,
        options: RenderOptions,
    ) -> Result<Self, Error> {
        mesh.check_colors(chain.topology())?;
        // The color mesh's vertex buffer is built (84 or 96 bytes per color face, on the coarse
        // mesh), then replaced.
        let placeholder = vec![Vec3::ZERO; chain.topology().vertex_count() as usize];
        let mut renderer = Self::new(ctx, chain, &placeholder, options)?;
        let bytes: Vec<u8> = match &renderer.scene {
            Scene::Exact(_) => bytemuck::cast_slice(&exact_mesh_vertices(mesh)).to_vec(),
            Scene::Hardware(hw) => {
                bytemuck::cast_slice(&hardware_mesh_vertices(mesh, hw.texture_layout())?).to_vec()
            }
        };
        let vb = vk::BufferUsageFlags::VERTEX_BUFFER;
        renderer.vertices = Buffer::with_data(ctx, &bytes, vb, Location::Device)?;
        renderer.vertex_count = mesh.triangle_count() * 3;
        Ok(renderer)
    }
}
