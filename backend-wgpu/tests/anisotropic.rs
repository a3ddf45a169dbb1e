//! Hardware anisotropic rendering ([`RenderOptions::anisotropic`]) on a grazing plane: it
//! renders, its options are checked, and it is closer to the exact anisotropic path
//! (`meshcolors::anisotropic`) than trilinear is. The cases are
//! `meshcolors_test_support::cases::anisotropic`, which the Vulkan backend runs too.

mod common;

use common::gpu;
use meshcolors::glam::{Vec3, Vec4};
use meshcolors::{Error, MipChain, TexelFormat};
use meshcolors_cpu::Camera;
use meshcolors_test_support::cases::anisotropic::{self, RenderCase, SceneRenderer, hardware};
use meshcolors_wgpu::{GpuContext, RenderOptions, Renderer, check_anisotropic, wgpu};

struct Wgpu<'a>(&'a GpuContext);

impl SceneRenderer for Wgpu<'_> {
    fn describe(&self) -> String {
        self.0.describe()
    }

    /// The comparison is against `f32` colors: wgpu's GL backend on llvmpipe has no
    /// `Rgba32Float` target.
    fn unsupported(&self) -> Option<String> {
        let target = wgpu::TextureFormat::Rgba32Float;
        let usages = self.0.format_features(target).allowed_usages;
        if !usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT) {
            return Some(format!(
                "{target:?} is not a render target on {}",
                self.describe()
            ));
        }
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
    let Some(g) = gpu(name) else {
        return;
    };
    let b = Wgpu(g.as_ref().unwrap());
    match b.unsupported() {
        Some(why) => common::skipped(name, &why),
        None => case(&b),
    }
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
