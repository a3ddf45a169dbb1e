//! Hardware anisotropic rendering (`RenderOptions::anisotropic`) on a grazing plane: it
//! renders, its options are checked, and it is compared with the exact anisotropic path
//! (`meshcolors::anisotropic`). The cases are `meshcolors_test_support::cases::anisotropic`,
//! which the wgpu backend runs too.

mod common;

use common::run_render_case;
use meshcolors_test_support::cases::anisotropic;

#[test]
fn anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear() {
    run_render_case(
        "anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear",
        true,
        anisotropic::anisotropic_rendering_draws_the_plane_and_a_clamp_of_1_is_trilinear,
    );
}

#[test]
fn anisotropic_options_the_renderer_cannot_do_are_unsupported() {
    run_render_case(
        "anisotropic_options_the_renderer_cannot_do_are_unsupported",
        true,
        anisotropic::anisotropic_options_the_renderer_cannot_do_are_unsupported,
    );
}
