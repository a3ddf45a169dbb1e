//! [`Renderer::with_render_mesh`]: draw a finer mesh than the one that holds the colors
//! ([`meshcolors::render_mesh`]). A child module of `render`, so that it sets the renderer's
//! vertex buffers.
//!
//! Only the vertex buffers differ from [`Renderer::new`]: the shaders, the uploads and every
//! pipeline are the color mesh's. Per render corner, the exact path's vertex carries the
//! corner's color barycentrics and color face, the hardware path's the layout's 4D coordinate
//! at those barycentrics ([`RenderMesh::hardware_coord`]); both are affine over a color face,
//! so the fragment shaders interpolate what they would on the color mesh and take the level
//! of detail from its derivatives, unchanged. The normals are the render triangles' own.

use glam::Vec3;
use meshcolors::render_mesh::RenderMesh;
use meshcolors::{Error, MipChain};

use meshcolors_gpu::scene::{exact_mesh_vertices, hardware_mesh_vertices};

use super::{RenderOptions, Renderer, Scene, face_normals};
use crate::GpuContext;
use crate::context::buffer_with_data;

impl Renderer {
    /// A renderer that draws `mesh` with the colors of `chain`, the color mesh `mesh` was
    /// built on, blocking ([`Renderer::with_render_mesh_async`] run to completion; native
    /// only). Every path and option of [`Renderer::new`], including
    /// [`Renderer::render_queries_offscreen`]. `mesh` at subdivision level 0 gives the vertex
    /// buffer of [`Renderer::new`] bit for bit.
    ///
    /// Errors: [`Error::LengthMismatch`] when `mesh` was built on a mesh of another face
    /// count, [`Error::TooLarge`] past the device's buffer limits, and those of
    /// [`Renderer::new`].
    #[cfg(not(target_arch = "wasm32"))]
    pub fn with_render_mesh(
        ctx: &GpuContext,
        chain: &MipChain,
        mesh: &RenderMesh,
        options: RenderOptions,
    ) -> Result<Self, Error> {
        pollster::block_on(Self::with_render_mesh_async(ctx, chain, mesh, options))
    }

    /// [`Renderer::with_render_mesh`] without blocking. Same errors.
    pub async fn with_render_mesh_async(
        ctx: &GpuContext,
        chain: &MipChain,
        mesh: &RenderMesh,
        options: RenderOptions,
    ) -> Result<Self, Error> {
        mesh.check_colors(chain.topology())?;
        let corners = u64::from(mesh.triangle_count()) * 3;
        // The larger of the two vertex kinds (28 bytes exact, 32 hardware).
        let stride = std::mem::size_of::<meshcolors_gpu::HwVertex>() as u64;
        ctx.check_buffer("vertex buffer (bytes)", corners * stride, false)?;
        if corners > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "vertex count",
                size: corners,
                limit: u64::from(u32::MAX),
            });
        }
        // The color mesh's vertex buffers are built (84 or 96 bytes per color face, on the
        // coarse mesh), then replaced.
        let placeholder = vec![Vec3::ZERO; chain.topology().vertex_count() as usize];
        let mut renderer = Self::new_async(ctx, chain, &placeholder, options).await?;
        let bytes: Vec<u8> = match &renderer.scene {
            Scene::Exact { .. } => bytemuck::cast_slice(&exact_mesh_vertices(mesh)).to_vec(),
            Scene::Hardware(hw) => {
                bytemuck::cast_slice(&hardware_mesh_vertices(mesh, &hw.data.layout)?).to_vec()
            }
        };
        let positions: Vec<Vec3> = mesh.corners().map(|c| c.position).collect();
        let normals = face_normals(&positions);
        let (vertices, normals) = ctx
            .scoped_async("render mesh vertices", || {
                let buffer = |label, data: &[u8]| {
                    buffer_with_data(
                        ctx.device(),
                        ctx.queue(),
                        label,
                        data,
                        wgpu::BufferUsages::VERTEX,
                    )
                };
                (
                    buffer("meshcolors render mesh vertices", &bytes),
                    buffer(
                        "meshcolors render mesh normals",
                        bytemuck::cast_slice(&normals),
                    ),
                )
            })
            .await?;
        renderer.vertices = vertices;
        renderer.normals = normals;
        renderer.vertex_count = corners as u32;
        Ok(renderer)
    }
}
