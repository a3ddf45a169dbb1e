// Exact (software) filtering of mesh colors on the GPU: a WGSL port of `meshcolors::filter`.
//
// Used by the wgpu backend and, translated to SPIR-V by naga, by the Vulkan backend. Only plain
// WGSL: storage buffers, uniforms, no extensions, no override constants.
//
// # Data: the dense per-face, per-level lattice
// `colors` holds, for every face `f` and every stored level `k` from `faces[f].first` to
// `faces[f].level` (its finest, absolute: resolution `r = 2^k`), the face's whole lattice of
// `(r+1)(r+2)/2` points, row by row in `j`: point `(i, j)` is at
//     faces[f].base + level_offset(first, k) + j (r + 1) - j (j - 1) / 2 + i,
// `level_offset(first, k) = sum_{m=first}^{k-1} (2^m+1)(2^m+2)/2`. Vertex and edge samples are
// duplicated into every face (as `MipChain::point` reads them, the edge rule included), so the
// shader never looks at topology. `first == level` when the mips were not uploaded.
//
// # Bindings, group 0
//   binding 0  colors   storage, read         array<vec4<f32>>      all entry points
//   binding 1  faces    storage, read         array<FaceEntry>      all entry points
//   binding 2  params   uniform               Params                all entry points
//   binding 3  queries  storage, read         array<Query>          cs_sample_exact only
//   binding 4  out      storage, read_write   array<vec4<f32>>      cs_sample_exact only
//
// # Entry points
//   cs_sample_exact  compute, workgroup_size(64): out[n] = filter(queries[n]) for n < count.
//   fs_exact         fragment (its input `VsOut` is what `RENDER_VERTEX`'s `mc_vs_exact`
//                    writes: location 0 barycentrics, location 1 face, flat): lod from the screen derivatives of (b1, b2) times R, as
//                    `filter::lod_from_footprint`, then the same filter; writes location 0.
//   fs_exact_query   fragment: the query fs_exact filters, (b0, b1, b2, lod), to location 0.
//   fs_exact_face    fragment: the face as f32 (exact below 2^24), to location 0.
//
// # Arithmetic
// The same f32 operations in the same order as `meshcolors::filter::sample` (weights through
// `clamp_weights`, nearest's third weight from x0 = r b0 / s); the only allowed differences are
// a GPU's fused multiply-adds and, when the weights do not sum to exactly 1, its division
// (Vulkan allows 2.5 ulp). With weights summing to 1 the division is skipped: x / 1 = x
// exactly, so the cell and the nearest sample are those of the CPU. Measured on lavapipe:
// bit-equal on every query tested, divisions included.

struct FaceEntry {
    base: u32,
    level: u32,
    first: u32,
    pad: u32,
}

struct Params {
    // Number of queries in this dispatch (compute) / unused (render).
    count: u32,
    // 0 nearest, 1 linear, 2 trilinear.
    mode: u32,
    // Number of faces, to guard the face id.
    face_count: u32,
    // 1 when coarser levels are stored; 0 reads every face at its finest level.
    mips: u32,
}

@group(0) @binding(0) var<storage, read> colors: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> faces: array<FaceEntry>;
@group(0) @binding(2) var<uniform> params: Params;

// Where a point falls in a level's lattice: kind 0 = on sample (i, j), 1 = upward sub-triangle
// of cell (i, j), 2 = downward. g: the third weight nearest compares (`filter::Cell`): for up
// x0 - k, the weight of (i, j); for down k - x0, the weight of (i+1, j+1); x0 = r b0 / s,
// k = r - 1 - i - j.
struct Cell {
    kind: u32,
    i: u32,
    j: u32,
    fx: f32,
    fy: f32,
    g: f32,
}

fn locate(r: u32, bary: vec3<f32>) -> Cell {
    let b = clamp_weights(bary);
    let s = b.x + b.y + b.z;
    let rr = f32(r);
    var x0 = rr * b.x;
    var x = rr * b.y;
    var y = rr * b.z;
    if (s != 1.0) {
        x0 = x0 / s;
        x = x / s;
        y = y / s;
    }
    if (x > rr) {
        x = rr;
    }
    let ymax = rr - x;
    if (y > ymax) {
        y = ymax;
    }
    let i = u32(floor(x));
    let j = u32(floor(y));
    let fx = x - f32(i);
    let fy = y - f32(j);
    if (i + j >= r) {
        // `r - x` rounded up and let y reach r: on the long edge within rounding
        // (`filter::locate`); the upward cell would read outside the face.
        return Cell(0u, i, r - i, 0.0, 0.0, 0.0);
    }
    if (fx == 0.0 && fy == 0.0) {
        return Cell(0u, i, j, 0.0, 0.0, 0.0);
    }
    let k = f32(r - 1u - i - j);
    if (fx + fy > 1.0 && i + j + 2u <= r) {
        return Cell(2u, i, j, fx, fy, k - x0);
    }
    return Cell(1u, i, j, fx, fy, x0 - k);
}

// `filter::nearest`: the largest weight; ties go to the smaller j, then the smaller i (a later
// candidate must be strictly larger).
fn nearest(c: Cell) -> vec2<u32> {
    if (c.kind == 0u) {
        return vec2<u32>(c.i, c.j);
    }
    if (c.kind == 1u) {
        var best = vec2<u32>(c.i, c.j);
        var w = c.g;
        if (c.fx > w) {
            best = vec2<u32>(c.i + 1u, c.j);
            w = c.fx;
        }
        if (c.fy > w) {
            best = vec2<u32>(c.i, c.j + 1u);
        }
        return best;
    }
    var best = vec2<u32>(c.i + 1u, c.j);
    var w = 1.0 - c.fy;
    let w2 = 1.0 - c.fx;
    if (w2 > w) {
        best = vec2<u32>(c.i, c.j + 1u);
        w = w2;
    }
    if (c.g > w) {
        best = vec2<u32>(c.i + 1u, c.j + 1u);
    }
    return best;
}

fn level_size(k: u32) -> u32 {
    let r = 1u << k;
    return (r + 1u) * (r + 2u) / 2u;
}

// Index of the first point of `face` at absolute level `k` (first <= k <= level).
fn level_base(face: u32, k: u32) -> u32 {
    let e = faces[face];
    var o = e.base;
    for (var m = e.first; m < k; m = m + 1u) {
        o = o + level_size(m);
    }
    return o;
}

fn fetch(base: u32, r: u32, i: u32, j: u32) -> vec4<f32> {
    // j (r + 1) - j (j - 1) / 2: rows hold r + 1, r, r - 1, ... points. j (j - 1) is even.
    let jm = select(0u, j - 1u, j > 0u);
    return colors[base + j * (r + 1u) - (j * jm) / 2u + i];
}

fn level_color(face: u32, k: u32, mode: u32, b: vec3<f32>) -> vec4<f32> {
    let r = 1u << k;
    let base = level_base(face, k);
    let c = locate(r, b);
    if (mode == 0u) {
        let p = nearest(c);
        return fetch(base, r, p.x, p.y);
    }
    if (c.kind == 0u) {
        return fetch(base, r, c.i, c.j);
    }
    if (c.kind == 1u) {
        let c0 = fetch(base, r, c.i, c.j);
        let c1 = fetch(base, r, c.i + 1u, c.j);
        let c2 = fetch(base, r, c.i, c.j + 1u);
        return c0 + c.fx * (c1 - c0) + c.fy * (c2 - c0);
    }
    let c3 = fetch(base, r, c.i + 1u, c.j + 1u);
    let c2 = fetch(base, r, c.i, c.j + 1u);
    let c1 = fetch(base, r, c.i + 1u, c.j);
    let gx = 1.0 - c.fx;
    let gy = 1.0 - c.fy;
    return c3 + gx * (c2 - c3) + gy * (c1 - c3);
}

fn sample_exact(face: u32, b: vec3<f32>, lod: f32, mode: u32) -> vec4<f32> {
    let e = faces[face];
    var blend = select_levels(mode, e.level, lod);
    if (params.mips == 0u) {
        // Only the finest level is stored (the host rejects queries that need more).
        blend = Blend(e.level, 0.0);
    }
    let a = level_color(face, blend.fine, mode, b);
    if (blend.t == 0.0) {
        return a;
    }
    let c = level_color(face, blend.fine - 1u, mode, b);
    return a + (c - a) * blend.t;
}

// `filter::lod_from_footprint` of a face's screen derivatives dx, dy of (b1, b2):
// 0.5 log2(max |db/dx|^2, |db/dy|^2) + log2(R).
fn footprint_lod(face: u32, dx: vec2<f32>, dy: vec2<f32>) -> f32 {
    let kf = faces[face].level;
    let lx = dx.x * dx.x + dx.y * dx.y;
    let ly = dy.x * dy.x + dy.y * dy.y;
    // The floor keeps log2 finite (WGSL lets an implementation assume no infinities); any lod
    // below 0 reads the finest level, so the result is that of a zero footprint.
    return 0.5 * log2(max(max(lx, ly), 1e-30)) + f32(kf);
}

// ---- end of the filter library: everything above (after common.wgsl) is also
// `meshcolors::shaders::exact_library`, renamed and regrouped; keep entry points and the
// bindings they alone use below this line. ----

// ---- compute: a batch of queries ----

@group(0) @binding(3) var<storage, read> queries: array<Query>;
@group(0) @binding(4) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cs_sample_exact(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = gid.x;
    if (n >= params.count) {
        return;
    }
    let q = queries[n];
    if (q.face >= params.face_count) {
        // Validated on the host; kept so a bad id can never read another face's data.
        out[n] = vec4<f32>(0.0);
        return;
    }
    out[n] = sample_exact(q.face, vec3<f32>(q.b0, q.b1, q.b2), q.lod, params.mode);
}

// ---- render ----

// The fragment input: what `RENDER_VERTEX` writes. Its world normal and position (locations 2
// and 3) are for callers' shaders and unread here, but declared, so that the fragment stage
// consumes every vertex output (Vulkan's validation layer reports one it does not:
// `OutputNotConsumed`).
struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) bary: vec3<f32>,
    @location(1) @interpolate(flat) face: u32,
    @location(2) normal: vec3<f32>,
    @location(3) world: vec3<f32>,
}

// The level of detail of a fragment, `filter::lod_from_footprint` of the 2x2-quad derivatives.
// Call from uniform control flow (it takes derivatives).
fn fragment_lod(v: VsOut, face: u32) -> f32 {
    return footprint_lod(face, dpdxFine(v.bary.yz), dpdyFine(v.bary.yz));
}

// The bodies of the fragment entries below, each written once for its two entries.
fn exact_color(v: VsOut) -> vec4<f32> {
    let face = min(v.face, params.face_count - 1u);
    let lod = fragment_lod(v, face);
    return sample_exact(face, v.bary, lod, params.mode);
}

fn exact_query(v: VsOut) -> vec4<f32> {
    let face = min(v.face, params.face_count - 1u);
    let lod = fragment_lod(v, face);
    return vec4<f32>(v.bary, lod);
}

fn exact_face(v: VsOut) -> vec4<f32> {
    return vec4<f32>(f32(min(v.face, params.face_count - 1u)), 0.0, 0.0, 1.0);
}

@fragment
fn fs_exact(v: VsOut) -> @location(0) vec4<f32> {
    return exact_color(v);
}

// The query `fs_exact` filters at a fragment, so that a render can be checked for its
// rasterization apart from its sampling: the interpolated barycentrics and the lod, and, from
// `fs_exact_face` (a second draw with the same state, so the same fragments), the face as an
// `f32` (exact below 2^24 faces).
@fragment
fn fs_exact_query(v: VsOut) -> @location(0) vec4<f32> {
    return exact_query(v);
}

@fragment
fn fs_exact_face(v: VsOut) -> @location(0) vec4<f32> {
    return exact_face(v);
}

// The same three as the bit patterns of their `f32` values, for an `Rgba32Uint` target where
// `Rgba32Float` is no render target (wgpu's GL backend on llvmpipe): a readback that casts
// them back gets every bit the `f32` entries write.
@fragment
fn fs_exact_bits(v: VsOut) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(exact_color(v));
}

@fragment
fn fs_exact_query_bits(v: VsOut) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(exact_query(v));
}

@fragment
fn fs_exact_face_bits(v: VsOut) -> @location(0) vec4<u32> {
    return bitcast<vec4<u32>>(exact_face(v));
}
