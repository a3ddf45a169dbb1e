//! The render cases every GPU backend runs, written once in `meshcolors_test_support::cases`
//! (which the Vulkan backend runs too): hardware anisotropic rendering on a grazing plane
//! (`RenderOptions::anisotropic`: it renders, a clamp of 1 is trilinear, bad options are
//! `Unsupported`; compared with the exact anisotropic path), and a render mesh drawn with the
//! colors of its coarse mesh, split as `tests/render.rs` splits renders (each drawn pixel is
//! the CPU reference of its own query or coordinate, bit for bit; rasterization within bounds;
//! level 0 is the color mesh's render bit for bit).

mod common;

meshcolors_test_support::render_case_tests!(common::run_render_case);
