//! [`Renderer::with_render_mesh`]: draw a finer mesh than the one that holds the colors
//! ([`meshcolors::render_mesh`]). A child module of `render`, so that it sets the renderer's
//! vertex buffer.
//!
//! Only the vertex buffer differs from [`Renderer::new`]: the shaders, the uploads and every
//! pipeline are the color mesh's. Per render corner, the exact path's vertex carries the
//! corner's color barycentrics and color face (`vs_exact`), the hardware path's the layout's
//! 4D coordinate at those barycentrics ([`RenderMesh::hardware_coord`], `vs_hw`); both are
//! affine over a color face, so the fragment shaders interpolate what they would on the
//! color mesh and take the level of detail from its derivatives, unchanged.

use glam::Vec3;
use meshcolors::render_mesh::RenderMesh;
use meshcolors::{Error, MipChain};

use super::{ExactVertex, RenderOptions, Renderer, Scene};
use crate::GpuContext;

/// `vs_hw`'s vertex: the layout of `hardware::HwVertex` (position, 4D coordinate, face).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct HwCornerVertex {
    position: [f32; 3],
    coord: [f32; 4],
    face: u32,
}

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
        let stride = std::mem::size_of::<HwCornerVertex>() as u64;
        ctx.check_buffer("vertex buffer (bytes)", corners * stride, false)?;
        // The color mesh's vertex buffer is built (84 or 96 bytes per color face, on the coarse
        // mesh), then replaced; a hardware scene keeps it alive.
        let placeholder = vec![Vec3::ZERO; chain.topology().vertex_count() as usize];
        let mut renderer = Self::new_async(ctx, chain, &placeholder, options).await?;
        let bytes: Vec<u8> = match &renderer.scene {
            Scene::Exact { .. } => {
                let v: Vec<ExactVertex> = mesh
                    .corners()
                    .map(|c| ExactVertex {
                        position: c.position.to_array(),
                        bary: c.bary,
                        face: c.face,
                    })
                    .collect();
                bytemuck::cast_slice(&v).to_vec()
            }
            Scene::Hardware(hw) => {
                let layout = hw.layout();
                let v = mesh
                    .corners()
                    .map(|c| {
                        Ok(HwCornerVertex {
                            position: c.position.to_array(),
                            coord: RenderMesh::hardware_coord(layout, &c)?,
                            face: c.face,
                        })
                    })
                    .collect::<Result<Vec<_>, Error>>()?;
                bytemuck::cast_slice(&v).to_vec()
            }
        };
        let vertices = ctx
            .scoped_async("render mesh vertices", || {
                ctx.buffer_with_data(
                    "meshcolors render mesh vertices",
                    &bytes,
                    wgpu::BufferUsages::VERTEX,
                )
            })
            .await?;
        renderer.vertices = vertices;
        renderer.vertex_count = corners as u32;
        Ok(renderer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hardware_vertices_have_the_layout_of_the_shaders() {
        assert_eq!(
            std::mem::size_of::<HwCornerVertex>(),
            std::mem::size_of::<crate::hardware::HwVertex>()
        );
        assert_eq!(std::mem::size_of::<HwCornerVertex>(), 32);
        assert!(std::mem::size_of::<ExactVertex>() <= 32);
    }
}
