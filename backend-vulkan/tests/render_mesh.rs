//! A render mesh (a finer mesh, here a displaced subdivision) drawn with the colors of its
//! coarse mesh, split as `tests/render.rs` splits renders. The case is
//! `meshcolors_test_support::cases::render_mesh`, which the wgpu backend runs too.

mod common;

use common::run_render_case;
use meshcolors_test_support::cases::render_mesh;

#[test]
fn render_mesh_draws_the_coarse_colors_exact_and_hardware() {
    run_render_case(
        "render_mesh_draws_the_coarse_colors_exact_and_hardware",
        false,
        render_mesh::render_mesh_draws_the_coarse_colors_exact_and_hardware,
    );
}
