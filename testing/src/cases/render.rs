//! What a GPU backend's renderer gives the shared render cases ([`SceneRenderer`], written for
//! a backend crate by [`crate::gpu_backend!`]), and how a backend's tests run them.

use meshcolors::glam::{Mat4, Vec3};
use meshcolors::render_mesh::RenderMesh;
use meshcolors::{Error, Filter, MipChain, TexelFormat};
use meshcolors_gpu::frame::{CoordFrame, Frame, QueryFrame};
use meshcolors_gpu::{GpuPath, HardwareOptions};

use super::backend::SamplerBackend;

/// What a render asks of the backend's renderer (each backend maps it onto its own
/// `RenderOptions`, the rest of which keep their defaults: an `Rgba32Float` target).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderCase {
    /// The path.
    pub path: GpuPath,
    /// The filter.
    pub filter: Filter,
    /// The anisotropy clamp, `None` for plain trilinear.
    pub anisotropic: Option<u16>,
    /// The hardware layout options.
    pub hardware: HardwareOptions,
}

impl RenderCase {
    /// The exact path with `filter`.
    pub fn exact(filter: Filter) -> RenderCase {
        RenderCase {
            path: GpuPath::Exact,
            filter,
            anisotropic: None,
            hardware: HardwareOptions::default(),
        }
    }

    /// The hardware path with `format` and `filter`.
    pub fn hardware(format: TexelFormat, filter: Filter) -> RenderCase {
        RenderCase {
            path: GpuPath::Hardware(format),
            ..RenderCase::exact(filter)
        }
    }
}

/// What is drawn: the color mesh itself, or a render mesh drawn with its colors.
#[derive(Debug, Clone, Copy)]
pub enum Geometry<'a> {
    /// The color mesh at these vertex positions (`Renderer::new`).
    Positions(&'a [Vec3]),
    /// A render mesh (`Renderer::with_render_mesh`).
    RenderMesh(&'a RenderMesh),
}

/// A backend under the render cases: its device facts, its sampler and its renderer's offscreen
/// renders (written by [`crate::gpu_backend!`]).
pub trait SceneRenderer: SamplerBackend {
    /// Why the renderer cannot run the anisotropic cases (`check_anisotropic` of the hardware
    /// path on `Rgba32Float` with a clamp of 16), or `None`.
    fn anisotropic_unsupported(&self) -> Option<String>;
    /// The linear colors of `geometry` drawn with `chain`'s colors by `view_proj`, `w x h`,
    /// background zero.
    fn render(
        &self,
        chain: &MipChain,
        geometry: Geometry<'_>,
        case: RenderCase,
        view_proj: Mat4,
        size: (u32, u32),
    ) -> Result<Frame, Error>;
    /// The queries the exact path filters for the same draw.
    fn render_queries(
        &self,
        chain: &MipChain,
        geometry: Geometry<'_>,
        case: RenderCase,
        view_proj: Mat4,
        size: (u32, u32),
    ) -> Result<QueryFrame, Error>;
    /// The coordinates the hardware path filters for the same draw.
    fn render_coords(
        &self,
        chain: &MipChain,
        geometry: Geometry<'_>,
        case: RenderCase,
        view_proj: Mat4,
        size: (u32, u32),
    ) -> Result<CoordFrame, Error>;
}

/// Implements [`SceneRenderer`] for `$ty` through the backend crate `$k`'s `Renderer` and
/// `RenderOptions` (part of [`crate::gpu_backend!`], which documents the arguments).
#[doc(hidden)]
#[macro_export]
macro_rules! scene_renderer {
    ($ty:ident, $k:ident) => {
        impl $ty<'_> {
            fn renderer(
                &self,
                chain: &meshcolors::MipChain,
                geometry: $crate::cases::render::Geometry<'_>,
                case: $crate::cases::render::RenderCase,
            ) -> Result<$k::Renderer, meshcolors::Error> {
                let options = $k::RenderOptions {
                    path: case.path,
                    filter: case.filter,
                    anisotropic: case.anisotropic,
                    hardware: case.hardware,
                    ..self.exact_options()
                };
                match geometry {
                    $crate::cases::render::Geometry::Positions(p) => {
                        $k::Renderer::new(self.0, chain, p, options)
                    }
                    $crate::cases::render::Geometry::RenderMesh(m) => {
                        $k::Renderer::with_render_mesh(self.0, chain, m, options)
                    }
                }
            }
        }

        impl $crate::cases::render::SceneRenderer for $ty<'_> {
            fn anisotropic_unsupported(&self) -> Option<String> {
                let probe = $k::RenderOptions {
                    path: $k::GpuPath::Hardware(meshcolors::TexelFormat::Rgba32Float),
                    anisotropic: Some(16),
                    ..$k::RenderOptions::default()
                };
                $k::check_anisotropic(self.0, &probe)
                    .err()
                    .map(|e| e.to_string())
            }
            fn render(
                &self,
                chain: &meshcolors::MipChain,
                geometry: $crate::cases::render::Geometry<'_>,
                case: $crate::cases::render::RenderCase,
                view_proj: meshcolors::glam::Mat4,
                (w, h): (u32, u32),
            ) -> Result<$k::Frame, meshcolors::Error> {
                let clear = meshcolors::glam::Vec4::ZERO;
                self.renderer(chain, geometry, case)?
                    .render_offscreen(w, h, view_proj, clear)
            }
            fn render_queries(
                &self,
                chain: &meshcolors::MipChain,
                geometry: $crate::cases::render::Geometry<'_>,
                case: $crate::cases::render::RenderCase,
                view_proj: meshcolors::glam::Mat4,
                (w, h): (u32, u32),
            ) -> Result<$k::QueryFrame, meshcolors::Error> {
                self.renderer(chain, geometry, case)?
                    .render_queries_offscreen(w, h, view_proj)
            }
            fn render_coords(
                &self,
                chain: &meshcolors::MipChain,
                geometry: $crate::cases::render::Geometry<'_>,
                case: $crate::cases::render::RenderCase,
                view_proj: meshcolors::glam::Mat4,
                (w, h): (u32, u32),
            ) -> Result<$k::CoordFrame, meshcolors::Error> {
                self.renderer(chain, geometry, case)?
                    .render_coords_offscreen(w, h, view_proj)
            }
        }
    };
}

/// Runs the render case `case` with `b` unless the device cannot render the cases
/// (`anisotropic`: the anisotropic ones); then `skip` gets the reason.
pub fn run(
    b: &dyn SceneRenderer,
    anisotropic: bool,
    skip: impl FnOnce(&str),
    case: fn(&dyn SceneRenderer),
) {
    let why = b
        .render_unsupported()
        .or_else(|| anisotropic.then(|| b.anisotropic_unsupported()).flatten());
    match why {
        Some(why) => skip(&why),
        None => case(b),
    }
}

/// Declares a backend's `#[test]` functions of the shared render cases, each calling
/// `$run(name, anisotropic, case)` (the backend's device setup around [`run`]).
#[macro_export]
macro_rules! render_case_tests {
    ($run:path) => {
        #[test]
        fn anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear() {
            $run(
                "anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear",
                true,
                $crate::cases::anisotropic::anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear,
            );
        }

        #[test]
        fn anisotropic_options_the_renderer_cannot_do_are_unsupported() {
            $run(
                "anisotropic_options_the_renderer_cannot_do_are_unsupported",
                true,
                $crate::cases::anisotropic::anisotropic_options_the_renderer_cannot_do_are_unsupported,
            );
        }

        #[test]
        fn render_mesh_draws_the_coarse_colors_exact_and_hardware() {
            $run(
                "render_mesh_draws_the_coarse_colors_exact_and_hardware",
                false,
                $crate::cases::render_mesh::render_mesh_draws_the_coarse_colors_exact_and_hardware,
            );
        }
    };
}
