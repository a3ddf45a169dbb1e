// Baseline for benchmarks: a plain 2D texture sampled by the same kind of compute kernel as
// `cs_sample_exact` / `cs_sample_hw` (same query input, same output, one filtered lookup per
// query, or two and a lerp for trilinear), so that the cost of mesh colors can be reported as a
// ratio to ordinary texturing.
//
// # Bindings, group 0
//   binding 0  tex      texture_2d<f32> (filterable float, with mips)
//   binding 1  samp     sampler (filtering)
//   binding 2  params   uniform PlainParams
//   binding 3  queries  storage, read        array<Query>  (`meshcolors::Query`, 20 bytes)
//   binding 4  out      storage, read_write  array<vec4<f32>>
//
// # Entry point
//   cs_sample_plain  compute, workgroup_size(64): uv = (b1, b2) / (b0 + b1 + b2), level from
//                    the query's lod (clamped to the texture's mips); mode 2 blends two levels.

struct PlainParams {
    count: u32,
    mode: u32,
    levels: u32,
    pad: u32,
}

struct Query {
    face: u32,
    b0: f32,
    b1: f32,
    b2: f32,
    lod: f32,
}

@group(0) @binding(0) var tex: texture_2d<f32>;
@group(0) @binding(1) var samp: sampler;
@group(0) @binding(2) var<uniform> params: PlainParams;
@group(0) @binding(3) var<storage, read> queries: array<Query>;
@group(0) @binding(4) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cs_sample_plain(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = gid.x;
    if (n >= params.count) {
        return;
    }
    let q = queries[n];
    let s = max(q.b0, 0.0) + max(q.b1, 0.0) + max(q.b2, 0.0);
    let uv = vec2<f32>(max(q.b1, 0.0), max(q.b2, 0.0)) / s;
    let top = f32(params.levels - 1u);
    let l = clamp(q.lod, 0.0, top);
    if (params.mode != 2u) {
        out[n] = textureSampleLevel(tex, samp, uv, floor(l + 0.5));
        return;
    }
    let m = floor(l);
    let t = l - m;
    let a = textureSampleLevel(tex, samp, uv, m);
    if (t == 0.0) {
        out[n] = a;
        return;
    }
    let c = textureSampleLevel(tex, samp, uv, min(m + 1.0, top));
    out[n] = a + (c - a) * t;
}
