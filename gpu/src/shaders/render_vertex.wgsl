// The vertex stage of the built-in renderers of both backends (`meshcolors_gpu::shaders::
// RENDER_VERTEX`): every pipeline they build (the built-in fragment shaders of
// `meshcolors_gpu::shaders::EXACT` / `HARDWARE`, their query entries, and on wgpu a caller's
// own fragment shader). A module of its own: the fragment stage comes from another module, and
// the two meet at the locations of `McFragment` / `McHardwareFragment`, whose first two
// (location 0: the barycentrics or the 4D coordinate, location 1: the face, flat) are those
// of the built-in fragment shaders' `VsOut`.
//
// # Bindings
//   group 1, binding 0  mc_view  uniform McView (64 bytes: the view-projection matrix)
// Group 0 is the fragment stage's mesh-color data (the exact or hardware library's bindings,
// or the whole EXACT / HARDWARE text's). On Vulkan a group is a descriptor set.
//
// # Vertex inputs
//   location 0     position (vec3<f32>, object space)
//   location 1     barycentrics (vec3<f32>, mc_vs_exact) or 4D coordinate (vec4<f32>,
//                  mc_vs_hardware)
//   location 2     face (u32)
//   location 3     the face's normal (vec3<f32>, object space, unit or zero)
//   locations 4..7 the instance's model matrix, by column (vec4<f32> each)
//   locations 8..10 the instance's normal matrix (the inverse transpose of the model's upper
//                  3x3), by column, xyz of each vec4<f32>
// The buffers are the renderer's: wgpu's puts locations 0..2 in slot 0 per vertex, 3 in slot 1
// per vertex, 4..10 in slot 2 per instance; Vulkan's 0..2 in binding 0 per vertex and 3..10
// in binding 1 per instance (a zero normal and the identity instance: it multiplies the model
// into the view on the CPU and reads neither output).
//
// # Exactness
// The clip position is `view_proj * (model * p)`: with the identity model `model * p` is `p`
// bit for bit (products by 1 and 0, sums with 0), so the clip position is `view_proj * p`, on
// both backends, and so are every fragment's interpolants.

struct McView {
    view_proj: mat4x4<f32>,
}

@group(1) @binding(0) var<uniform> mc_view: McView;

struct McInstance {
    @location(4) model0: vec4<f32>,
    @location(5) model1: vec4<f32>,
    @location(6) model2: vec4<f32>,
    @location(7) model3: vec4<f32>,
    @location(8) normal0: vec4<f32>,
    @location(9) normal1: vec4<f32>,
    @location(10) normal2: vec4<f32>,
}

// MC_FRAGMENT_INPUTS_BEGIN
// What the renderer's vertex stage hands a fragment shader (exact path).
struct McFragment {
    @builtin(position) clip: vec4<f32>,
    // The corner barycentrics (b0, b1, b2) on the color face, interpolated.
    @location(0) bary: vec3<f32>,
    @location(1) @interpolate(flat) face: u32,
    // The world-space normal (the instance's normal matrix times the face's), not normalized.
    @location(2) normal: vec3<f32>,
    // The world-space position.
    @location(3) world: vec3<f32>,
}

// What the renderer's vertex stage hands a fragment shader (hardware path).
struct McHardwareFragment {
    @builtin(position) clip: vec4<f32>,
    // The 4D layout coordinate (u0.xy, delta.xy), interpolated.
    @location(0) coord: vec4<f32>,
    @location(1) @interpolate(flat) face: u32,
    @location(2) normal: vec3<f32>,
    @location(3) world: vec3<f32>,
}
// MC_FRAGMENT_INPUTS_END

fn mc_world(p: vec3<f32>, i: McInstance) -> vec4<f32> {
    return mat4x4<f32>(i.model0, i.model1, i.model2, i.model3) * vec4<f32>(p, 1.0);
}

fn mc_normal(n: vec3<f32>, i: McInstance) -> vec3<f32> {
    return mat3x3<f32>(i.normal0.xyz, i.normal1.xyz, i.normal2.xyz) * n;
}

@vertex
fn mc_vs_exact(
    @location(0) position: vec3<f32>,
    @location(1) bary: vec3<f32>,
    @location(2) face: u32,
    @location(3) normal: vec3<f32>,
    inst: McInstance,
) -> McFragment {
    let world = mc_world(position, inst);
    return McFragment(mc_view.view_proj * world, bary, face, mc_normal(normal, inst), world.xyz);
}

@vertex
fn mc_vs_hardware(
    @location(0) position: vec3<f32>,
    @location(1) coord: vec4<f32>,
    @location(2) face: u32,
    @location(3) normal: vec3<f32>,
    inst: McInstance,
) -> McHardwareFragment {
    let world = mc_world(position, inst);
    return McHardwareFragment(
        mc_view.view_proj * world,
        coord,
        face,
        mc_normal(normal, inst),
        world.xyz,
    );
}
