//! [`TargetTextures`]: the attachments of a [`RenderTarget`] (color, the resolve target of a
//! multisampled color, depth), for a caller who renders offscreen into their own pass, and for
//! [`crate::Renderer::render_offscreen`].

use crate::RenderTarget;

/// The textures of a pass with the attachments of a [`RenderTarget`] at one size: the color
/// (multisampled when the target is), its single-sampled resolve target when multisampled,
/// and the depth texture when the target has depth. [`TargetTextures::output`] (the resolved
/// or only color, with `COPY_SRC`) is what [`crate::read_texture`] reads back.
#[derive(Debug)]
pub struct TargetTextures {
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    resolve: Option<(wgpu::Texture, wgpu::TextureView)>,
    depth: Option<wgpu::TextureView>,
    stencil: bool,
}

impl TargetTextures {
    /// Creates the textures (no error scope: a failure, such as a size over the device's
    /// limits, is the device's validation error, seen by the caller's scopes or handler).
    pub fn new(device: &wgpu::Device, target: &RenderTarget, width: u32, height: u32) -> Self {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, samples, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | usage,
                view_formats: &[],
            })
        };
        let samples = target.sample_count();
        let format = target.color_format;
        let copy = wgpu::TextureUsages::COPY_SRC;
        let none = wgpu::TextureUsages::empty();
        let color = texture(
            "meshcolors color",
            samples,
            format,
            if samples > 1 { none } else { copy },
        );
        let resolve = (samples > 1).then(|| {
            let t = texture("meshcolors resolved color", 1, format, copy);
            let v = t.create_view(&Default::default());
            (t, v)
        });
        let depth = target.depth_format().map(|df| {
            texture("meshcolors depth", samples, df, none).create_view(&Default::default())
        });
        TargetTextures {
            color_view: color.create_view(&Default::default()),
            color,
            resolve,
            depth,
            stencil: target
                .depth_format()
                .is_some_and(|f| f.has_stencil_aspect()),
        }
    }

    /// The single-sampled color texture the pass leaves its image in (the resolve target of
    /// a multisampled pass), with `COPY_SRC`.
    pub fn output(&self) -> &wgpu::Texture {
        self.resolve.as_ref().map_or(&self.color, |(t, _)| t)
    }

    /// The color attachment, cleared to `clear`: stored when single-sampled, resolved (and
    /// the samples discarded) when multisampled.
    pub fn color_attachment(&self, clear: wgpu::Color) -> wgpu::RenderPassColorAttachment<'_> {
        wgpu::RenderPassColorAttachment {
            view: &self.color_view,
            depth_slice: None,
            resolve_target: self.resolve.as_ref().map(|(_, v)| v),
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(clear),
                store: if self.resolve.is_some() {
                    wgpu::StoreOp::Discard
                } else {
                    wgpu::StoreOp::Store
                },
            },
        }
    }

    /// The depth (and stencil) attachment, cleared to depth 1 (and stencil 0) and discarded
    /// at the end of the pass; `None` for a target without depth.
    pub fn depth_attachment(&self) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
        let store = wgpu::StoreOp::Discard;
        self.depth
            .as_ref()
            .map(|view| wgpu::RenderPassDepthStencilAttachment {
                view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store,
                }),
                stencil_ops: self.stencil.then_some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0),
                    store,
                }),
            })
    }

    /// Begins a render pass on `encoder` with these attachments, the color cleared to `clear`:
    /// the caller's pass, to draw the renderer and anything else into.
    pub fn begin_pass<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        clear: wgpu::Color,
    ) -> wgpu::RenderPass<'e> {
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("meshcolors pass"),
            color_attachments: &[Some(self.color_attachment(clear))],
            depth_stencil_attachment: self.depth_attachment(),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }
}
