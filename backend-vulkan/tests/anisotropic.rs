//! Hardware anisotropic rendering (`RenderOptions::anisotropic`) on a grazing plane through
//! the Vulkan backend: the cases are `meshcolors_test_support::cases::anisotropic`, which the
//! wgpu backend runs too.

mod common;

use common::with_context;
use meshcolors::glam::{Vec3, Vec4};
use meshcolors::{Error, MipChain, TexelFormat};
use meshcolors_cpu::Camera;
use meshcolors_test_support::cases::anisotropic::{self, RenderCase, SceneRenderer, hardware};
use meshcolors_vulkan::{GpuContext, RenderOptions, Renderer, check_anisotropic};

struct Vulkan<'a>(&'a GpuContext);

impl SceneRenderer for Vulkan<'_> {
    fn describe(&self) -> String {
        self.0.info().name.clone()
    }

    fn unsupported(&self) -> Option<String> {
        let probe = options(hardware(TexelFormat::Rgba32Float, Some(16)));
        check_anisotropic(self.0, &probe)
            .err()
            .map(|e| e.to_string())
    }

    fn render(
        &self,
        chain: &MipChain,
        positions: &[Vec3],
        cam: &Camera,
        case: RenderCase,
    ) -> Result<Vec<Vec4>, Error> {
        let r = Renderer::new(self.0, chain, positions, options(case))?;
        let frame = r.render_offscreen(cam.width, cam.height, cam.view_proj_f32(), Vec4::ZERO)?;
        Ok(frame.pixels)
    }
}

fn options(case: RenderCase) -> RenderOptions {
    RenderOptions {
        path: case.path,
        filter: case.filter,
        anisotropic: case.anisotropic,
        hardware: case.hardware,
        ..RenderOptions::default()
    }
}

/// Runs `case` on the device unless it has no GPU or cannot render the cases (then it skips,
/// naming the reason).
fn run(name: &str, case: fn(&dyn SceneRenderer)) {
    with_context(name, |ctx| {
        let b = Vulkan(ctx);
        match b.unsupported() {
            Some(why) => common::skipped(name, &why),
            None => case(&b),
        }
    });
}

#[test]
fn anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear() {
    run(
        "anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear",
        anisotropic::anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear,
    );
}

#[test]
fn anisotropic_options_the_renderer_cannot_do_are_unsupported() {
    run(
        "anisotropic_options_the_renderer_cannot_do_are_unsupported",
        anisotropic::anisotropic_options_the_renderer_cannot_do_are_unsupported,
    );
}
