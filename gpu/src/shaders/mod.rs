//! WGSL sources of the GPU backends, shared so that every backend runs the same shader text
//! (the wgpu backend compiles it directly; the Vulkan backend translates it to SPIR-V with naga).
//!
//! Each file opens with its bindings and entry points; `common.wgsl` (the `Query` struct,
//! `clamp0`, `select_levels`) is prepended to the exact and hardware shaders, whose renders
//! take their vertex stage from [`RENDER_VERTEX`]. Only plain WGSL is used: storage buffers,
//! uniforms, textures and samplers, no extensions and no override constants.

mod library;

pub use library::{
    EXACT_COLORS_BINDING, EXACT_FACES_BINDING, EXACT_PARAMS_BINDING, HARDWARE_ATLAS_BINDING,
    HARDWARE_FRAMES_BINDING, HARDWARE_PARAMS_BINDING, HARDWARE_SAMPLER_BINDING, exact_library,
    hardware_library,
};

/// Exact filtering (the software path): the dense per-face per-level lattice in storage
/// buffers; entry points `cs_sample_exact` (compute, a batch of [`meshcolors::Query`]s) and
/// `fs_exact` (rendering, after [`RENDER_VERTEX`]'s `mc_vs_exact`; `fs_exact_query` and
/// `fs_exact_face` write the query it filters, for checking a render's rasterization apart
/// from its sampling; `fs_exact_bits`, `fs_exact_query_bits` and `fs_exact_face_bits` write
/// the same `f32` values' bit patterns, for an `Rgba32Uint` target where `Rgba32Float` is no
/// render target, read back as [`crate::ReadbackFormat::Rgba32FloatBits`]). A port of
/// [`meshcolors::filter::sample`].
pub const EXACT: &str = concat!(include_str!("common.wgsl"), include_str!("exact.wgsl"));

/// Hardware filtering (the hardware path): the 2D texture layout of [`meshcolors::layout`] in a 2D
/// array texture; entry points `cs_sample_hw` (compute) and `fs_hw` (rendering, after
/// [`RENDER_VERTEX`]'s `mc_vs_hardware`; `fs_hw_aniso` for hardware anisotropic filtering;
/// `fs_hw_query` and `fs_hw_face` write the [`meshcolors::layout::CoordQuery`] it filters;
/// each has a `_bits` twin, as [`EXACT`]'s entries do). Its
/// filter functions are also [`hardware_library`], for a caller's own shaders.
pub const HARDWARE: &str = concat!(include_str!("common.wgsl"), include_str!("hardware.wgsl"));

/// The atlas declaration and lookup of [`HARDWARE`] that [`hardware_single_page`] rewrites.
const ARRAY_DECL: &str = "var atlas: texture_2d_array<f32>;";
const ARRAY_LOOKUP: &str = "textureSampleLevel(atlas, samp, coord, f.page, lv.mip.x)";
const ARRAY_GRAD_LOOKUP: &str = "textureSampleGrad(atlas, samp, coord, f.page, gx, gy)";

/// [`HARDWARE`] for a layout of one page, with the atlas bound as a plain `texture_2d<f32>`
/// (binding 1, view dimension 2D) instead of a 2D array of one layer. Same lookups, same bits.
///
/// Why: wgpu's GL backend decides a texture's GL target from its layer count when it is
/// created (one layer: `TEXTURE_2D`; a multiple of six on a square: a cube map), so a one-page
/// atlas viewed as a 2D array is an incomplete texture there and every lookup reads black
/// (wgpu issues #1574, #1614, #2161). A 2D binding is what that target supports everywhere.
pub fn hardware_single_page() -> alloc::string::String {
    debug_assert_eq!(HARDWARE.matches(ARRAY_GRAD_LOOKUP).count(), 1);
    single_page(HARDWARE).replace(
        ARRAY_GRAD_LOOKUP,
        "textureSampleGrad(atlas, samp, coord, gx, gy)",
    )
}

/// `text` (hardware.wgsl's, whole or its library part) with the atlas declaration and its
/// `textureSampleLevel` lookup rewritten for a 2D binding, as [`hardware_single_page`] says.
fn single_page(text: &str) -> alloc::string::String {
    debug_assert_eq!(text.matches(ARRAY_DECL).count(), 1);
    debug_assert_eq!(text.matches(ARRAY_LOOKUP).count(), 1);
    text.replace(ARRAY_DECL, "var atlas: texture_2d<f32>;")
        .replace(
            ARRAY_LOOKUP,
            "textureSampleLevel(atlas, samp, coord, lv.mip.x)",
        )
}

/// The vertex stage of both backends' built-in renderers (entry points `mc_vs_exact` and
/// `mc_vs_hardware`), a module of its own beside the fragment stage's (`fs_exact`, `fs_hw`
/// and their query entries of [`EXACT`] / [`HARDWARE`], or a caller's shader after a
/// library), so that the two backends run the same vertex text.
///
/// # Contract
/// - Binding: `@group(1) @binding(0)` a uniform of one `mat4x4<f32>` (64 bytes), the view's
///   view-projection (world to clip space, wgpu's conventions); group 0 is left to the
///   fragment stage's mesh-color data.
/// - Vertex inputs: location 0 the position (`vec3<f32>`), 1 the barycentrics (`vec3<f32>`,
///   `mc_vs_exact`: [`crate::ExactVertex`]) or the 4D layout coordinate (`vec4<f32>`,
///   `mc_vs_hardware`: [`crate::HwVertex`]), 2 the face (`u32`), 3 the face's normal
///   (`vec3<f32>`, unit or zero), 4 to 7 the instance's model matrix by column and 8 to 10
///   its normal matrix by column (`vec4<f32>` each, `xyz` read).
/// - Outputs: the structs `McFragment` / `McHardwareFragment` between the file's
///   `MC_FRAGMENT_INPUTS_BEGIN` / `_END` markers: the clip position, location 0 the
///   interpolated barycentrics or 4D coordinate, 1 the face (flat), 2 the world normal,
///   3 the world position. Locations 0 and 1 are those of the built-in fragment entries.
/// - With the identity model the clip position is `view_proj * p` bit for bit.
pub const RENDER_VERTEX: &str = include_str!("render_vertex.wgsl");

/// Benchmark baseline: a plain mipmapped 2D texture sampled by the same kind of compute
/// kernel (entry point `cs_sample_plain`), for throughput ratios.
pub const PLAIN: &str = include_str!("plain.wgsl");

#[cfg(test)]
mod tests {
    #[test]
    fn the_single_page_variant_binds_a_2d_texture_and_drops_the_layer() {
        let s = super::hardware_single_page();
        assert!(!s.contains(super::ARRAY_DECL), "still an array binding");
        assert!(s.contains("var atlas: texture_2d<f32>;"));
        assert!(!s.contains("f.page"), "the layer is still read");
        // Only those three places differ.
        assert_eq!(
            super::HARDWARE.len() - s.len(),
            super::ARRAY_DECL.len() - "var atlas: texture_2d<f32>;".len() + 2 * ", f.page".len()
        );
    }
}
