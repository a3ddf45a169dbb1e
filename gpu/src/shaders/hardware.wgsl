// Hardware filtering of mesh colors on the GPU: the core 2D texture layout
// (`meshcolors::layout::TextureLayout`) in a 2D array texture, filtered by the texture unit.
//
// Used by the wgpu backend and, translated to SPIR-V by naga, by the Vulkan backend. Only plain
// WGSL: storage buffers, uniforms, one texture, one sampler; no extensions.
//
// # Coordinates
// `TextureLayout::texel_coord`, replicated in the same f32 order (see the layout's module docs):
// level l = min(level, frame.max_level), r = 2^l, b = clamp_weights(b) (common.wgsl),
// x = r b1 / s, y = r b2 / s (clamped as in
// `filter::locate`), base = (r u0 + delta) + level_offset[l], uv = (base + x axis_i) + y axis_j,
// in texels with centres at +0.5. The texture unit gets uv / size (size = the page for tight
// levels, the mip image for a halving chain) and reads mip `mip_of(l)` explicitly with
// `textureSampleLevel`, so no hardware mip selection or mip blending is involved.
//
// # Filters
// - linear: one bilinear lookup (linear sampler) at the level `filter::select_levels` picks.
// - nearest: one lookup with the nearest sampler (the texel containing uv).
// - trilinear: two bilinear lookups, at levels fine and fine - 1, blended in f32 in the shader:
//   a + (b - a) t, as `filter::sample` does (no mipmapPrecisionBits involved).
// The result is mapped by the layout's decode: bias + scale * filtered.
//
// # Bindings, group 0
//   binding 0  frames    storage, read        array<FaceFrame> (40 bytes, `layout::FaceFrame`)
//   binding 1  atlas     texture_2d_array<f32> (filterable float)
//   binding 2  samp      sampler (filtering): linear for linear/trilinear, nearest for nearest;
//                        clamp to edge; mipmap filter nearest
//   binding 3  params    uniform HwParams
//   binding 4  queries   storage, read        array<Query>        cs_sample_hw only
//   binding 5  out       storage, read_write  array<vec4<f32>>    cs_sample_hw only
//
// # Entry points
//   cs_sample_hw  compute, workgroup_size(64).
//   fs_hw         fragment (its input `VsOut` is what `RENDER_VERTEX`'s `mc_vs_hardware`
//                 writes: location 0 the 4D coordinate, location 1 face, flat): lod from the screen derivatives of u0 (texels of level 0 per level
//                 step; |d u0| = |d(b1, b2)| because the axes are perpendicular unit steps) times R,
//                 as `filter::lod_from_footprint`; level l read at 2^l u0 + delta + offset.
//
// # Library
// Everything above the "end of the filter library" line (bindings 0 to 3 and the functions the
// entry points filter through: `sample_bary`, `sample_coord`, `coord_lod`, `fragment_lod`) is
// also `meshcolors::shaders::hardware_library`, for a caller's own shaders.
//   fs_hw_aniso   fragment: hardware anisotropic filtering (an opt-in render mode; binding 2 is
//                 then an anisotropic sampler: linear min, mag and mip filters, anisotropy clamp,
//                 on a layout of one mip: tight levels). See `fs_hw_aniso`.
//   fs_hw_query   fragment: the interpolated 4D coordinate, for checking a render's sampling.
//   fs_hw_face    fragment: (face, lod, 0, 1) of the same fragments.

struct FaceFrame {
    u0: vec2<f32>,
    delta: vec2<f32>,
    axis_i: vec2<f32>,
    axis_j: vec2<f32>,
    page: u32,
    max_level: u32,
}

struct Level {
    // xy: the level's offset on the page (texels); zw: the size uv is divided by.
    offset_size: vec4<f32>,
    // x: the hardware mip holding the level; yz: the level's size in texels.
    mip: vec4<f32>,
}

struct HwParams {
    count: u32,
    // 0 nearest, 1 linear, 2 trilinear.
    mode: u32,
    face_count: u32,
    // 1 when coarser levels are stored; 0 reads every face at its finest level.
    mips: u32,
    scale: vec4<f32>,
    bias: vec4<f32>,
    // Indexed by absolute level, 0..=13.
    levels: array<Level, 14>,
    // x: the anisotropy clamp of fs_hw_aniso (1 elsewhere); yzw: padding.
    anisotropy: vec4<u32>,
}

@group(0) @binding(0) var<storage, read> frames: array<FaceFrame>;
@group(0) @binding(1) var atlas: texture_2d_array<f32>;
@group(0) @binding(2) var samp: sampler;
@group(0) @binding(3) var<uniform> params: HwParams;

// One lookup at level l of face f, at texel coordinate uv (in the level's frame, offset added).
// uv is first clamped to the centres of the level's outermost texels: a fragment a rounding
// outside its face at the level's border (rasterizers extrapolate attributes there) reads the
// border texel, never the texture's padding beyond the layout (a power-of-two extent), which
// holds zeros. Inside a face the clamp changes nothing. `TextureUnitSampler` clamps alike.
fn lookup(f: FaceFrame, l: u32, uv: vec2<f32>) -> vec4<f32> {
    let lv = params.levels[l];
    let lo = lv.offset_size.xy + vec2<f32>(0.5);
    let hi = lv.offset_size.xy + lv.mip.yz - vec2<f32>(0.5);
    let coord = clamp(uv, lo, hi) / lv.offset_size.zw;
    return textureSampleLevel(atlas, samp, coord, f.page, lv.mip.x);
}

// `TextureLayout::texel_coord_unchecked`'s uv, for validated barycentrics.
fn query_uv(f: FaceFrame, l: u32, b: vec3<f32>) -> vec2<f32> {
    let r = f32(1u << l);
    let c = clamp_weights(b);
    let s = c.x + c.y + c.z;
    var x = r * c.y;
    var y = r * c.z;
    if (s != 1.0) {
        x = x / s;
        y = y / s;
    }
    if (x > r) {
        x = r;
    }
    if (y > r - x) {
        y = r - x;
    }
    let base = (r * f.u0 + f.delta) + params.levels[l].offset_size.xy;
    return (base + x * f.axis_i) + y * f.axis_j;
}

fn decode(c: vec4<f32>) -> vec4<f32> {
    return params.bias + params.scale * c;
}

// The levels read for `lod` with filter `mode` (`filter::select_levels`), or the face's finest
// alone when the coarser levels are not stored.
fn level_blend(f: FaceFrame, mode: u32, lod: f32) -> Blend {
    if (params.mips == 0u) {
        return Blend(f.max_level, 0.0);
    }
    return select_levels(mode, f.max_level, lod);
}

// The filter of face `face` (below `params.face_count`) at barycentrics `b` (validated on the
// host) and level of detail `lod`, with filter `mode`: what `cs_sample_hw` writes.
fn sample_bary(face: u32, b: vec3<f32>, lod: f32, mode: u32) -> vec4<f32> {
    let f = frames[face];
    let blend = level_blend(f, mode, lod);
    let a = lookup(f, blend.fine, query_uv(f, blend.fine, b));
    if (blend.t == 0.0) {
        return decode(a);
    }
    let c = lookup(f, blend.fine - 1u, query_uv(f, blend.fine - 1u, b));
    return decode(a + (c - a) * blend.t);
}

// Level l's texel coordinate of a fragment's interpolated 4D coordinate (u0.xy, delta.zw):
// (2^l u0 + delta) + the level's offset.
fn coord_uv(l: u32, coord: vec4<f32>) -> vec2<f32> {
    let r = f32(1u << l);
    return (r * coord.xy + coord.zw) + params.levels[l].offset_size.xy;
}

// The filter of face `face` (below `params.face_count`) at 4D coordinate `coord` and level of
// detail `lod`, with filter `mode` (matching the bound sampler): what `fs_hw` writes.
fn sample_coord(face: u32, coord: vec4<f32>, lod: f32, mode: u32) -> vec4<f32> {
    let f = frames[face];
    let blend = level_blend(f, mode, lod);
    let a = lookup(f, blend.fine, coord_uv(blend.fine, coord));
    if (blend.t == 0.0) {
        return decode(a);
    }
    let c = lookup(f, blend.fine - 1u, coord_uv(blend.fine - 1u, coord));
    return decode(a + (c - a) * blend.t);
}

// `filter::lod_from_footprint` of the screen derivatives dx, dy of u0 (texels of level 0 per
// level step, so |d u0| = |d(b1, b2)|): 0.5 log2(max |du0/dx|^2, |du0/dy|^2) + log2(R).
fn coord_lod(face: u32, dx: vec2<f32>, dy: vec2<f32>) -> f32 {
    let lx = dx.x * dx.x + dx.y * dx.y;
    let ly = dy.x * dy.x + dy.y * dy.y;
    // The floor keeps log2 finite (WGSL lets an implementation assume no infinities).
    return 0.5 * log2(max(max(lx, ly), 1e-30)) + f32(frames[face].max_level);
}

// The level of detail of a fragment: `coord_lod` of the 2x2-quad derivatives of u0. Call from
// uniform control flow (it takes derivatives).
fn fragment_lod(face: u32, coord: vec4<f32>) -> f32 {
    return coord_lod(face, dpdxFine(coord.xy), dpdyFine(coord.xy));
}

// ---- end of the filter library: everything above (after common.wgsl) is also
// `meshcolors::shaders::hardware_library`, renamed and regrouped; keep entry points and the
// bindings they alone use below this line. ----

@group(0) @binding(4) var<storage, read> queries: array<Query>;
@group(0) @binding(5) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cs_sample_hw(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = gid.x;
    if (n >= params.count) {
        return;
    }
    let q = queries[n];
    if (q.face >= params.face_count) {
        out[n] = vec4<f32>(0.0);
        return;
    }
    out[n] = sample_bary(q.face, vec3<f32>(q.b0, q.b1, q.b2), q.lod, params.mode);
}

// The fragment input: what `RENDER_VERTEX` writes. Its world normal and position (locations 2
// and 3) are for callers' shaders and unread here, but declared, so that the fragment stage
// consumes every vertex output (Vulkan's validation layer reports one it does not:
// `OutputNotConsumed`).
struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) coord: vec4<f32>,
    @location(1) @interpolate(flat) face: u32,
    @location(2) normal: vec3<f32>,
    @location(3) world: vec3<f32>,
}

fn hw_color(v: VsOut) -> vec4<f32> {
    let face = min(v.face, params.face_count - 1u);
    return sample_coord(face, v.coord, fragment_lod(face, v.coord), params.mode);
}

@fragment
fn fs_hw(v: VsOut) -> @location(0) vec4<f32> {
    return hw_color(v);
}

// One anisotropic lookup at level l: the texel coordinate clamped as `lookup` clamps it, and
// the derivatives of level l's texel coordinate (2^l d u0: delta is constant on a face),
// normalised as the coordinate is. The texture unit places its probes itself, wherever they
// fall (today's hardware: past the face's edge they read what lies there).
fn aniso_lookup(f: FaceFrame, l: u32, uv: vec2<f32>, du: vec2<f32>, dv: vec2<f32>) -> vec4<f32> {
    let lv = params.levels[l];
    let lo = lv.offset_size.xy + vec2<f32>(0.5);
    let hi = lv.offset_size.xy + lv.mip.yz - vec2<f32>(0.5);
    let coord = clamp(uv, lo, hi) / lv.offset_size.zw;
    let r = f32(1u << l);
    let gx = r * du / lv.offset_size.zw;
    let gy = r * dv / lv.offset_size.zw;
    return textureSampleGrad(atlas, samp, coord, f.page, gx, gy);
}

// Hardware anisotropic filtering of a fragment. The level of detail follows the rule of the
// CPU texture-unit model (`texture_unit::anisotropic`, the Vulkan specification's reference
// scheme): with Px, Py the lengths of the quad derivatives of u0, N = min(ceil(Pmax / Pmin),
// clamp) (the clamp when Pmin = 0, 1 when Pmax = 0), lod' = lod - log2(N) with lod as
// `fragment_lod`; the levels and blend are trilinear's at lod', each level read by one
// `textureSampleGrad` (`aniso_lookup`), blended in f32 as `fs_hw` blends. The probes within a
// level are the device's own scheme (lavapipe: Gaussian weights over an ellipse), so this is
// measured against the exact anisotropic path, not bit-compared with the model. Measured on
// the conformance suite's grazing plane: SwiftShader is as close to the exact path as the
// model's plain hardware; lavapipe (Mesa 22.3) is farther from it than trilinear.
fn hw_aniso_color(v: VsOut) -> vec4<f32> {
    let face = min(v.face, params.face_count - 1u);
    let f = frames[face];
    let dx = dpdxFine(v.coord.xy);
    let dy = dpdyFine(v.coord.xy);
    let lod = coord_lod(face, dx, dy);
    let lx = dx.x * dx.x + dx.y * dx.y;
    let ly = dy.x * dy.x + dy.y * dy.y;
    let pmax = sqrt(max(lx, ly));
    let pmin = sqrt(min(lx, ly));
    let cap = f32(params.anisotropy.x);
    var n = 1.0;
    if (pmax > 0.0) {
        n = cap;
        if (pmin > 0.0) {
            n = min(ceil(pmax / pmin), cap);
        }
    }
    let blend = level_blend(f, 2u, lod - log2(n));
    // Both lookups on every fragment (the coarser one weighs 0 when t = 0): a texture unit
    // that takes its footprint from the quad's coordinates (lavapipe) then sees every lane
    // sample.
    let a = aniso_lookup(f, blend.fine, coord_uv(blend.fine, v.coord), dx, dy);
    let coarse = select(blend.fine, blend.fine - 1u, blend.fine > 0u);
    let c = aniso_lookup(f, coarse, coord_uv(coarse, v.coord), dx, dy);
    return decode(a + (c - a) * blend.t);
}

@fragment
fn fs_hw_aniso(v: VsOut) -> @location(0) vec4<f32> {
    return hw_aniso_color(v);
}

fn hw_face(v: VsOut) -> vec4<f32> {
    let face = min(v.face, params.face_count - 1u);
    return vec4<f32>(f32(face), fragment_lod(face, v.coord), 0.0, 1.0);
}

// What `fs_hw` filters at a fragment, so that a hardware render can be checked for its
// rasterization apart from its sampling: the interpolated 4D coordinate (`fs_hw_query`) and,
// from a second draw with the same state (so the same fragments), the face as an `f32` (exact
// below 2^24 faces) and the lod (`fs_hw_face`). `TextureUnitSampler::sample_coords` filters
// these the way `fs_hw` does.
@fragment
fn fs_hw_query(v: VsOut) -> @location(0) vec4<f32> {
    return v.coord;
}

@fragment
fn fs_hw_face(v: VsOut) -> @location(0) vec4<f32> {
    return hw_face(v);
}

// The same four as the bit patterns of their `f32` values, for an `Rgba32Uint` target (see
// `fs_exact_bits`).
@fragment
fn fs_hw_bits(v: VsOut) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(hw_color(v));
}

@fragment
fn fs_hw_aniso_bits(v: VsOut) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(hw_aniso_color(v));
}

@fragment
fn fs_hw_query_bits(v: VsOut) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(v.coord);
}

@fragment
fn fs_hw_face_bits(v: VsOut) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(hw_face(v));
}
