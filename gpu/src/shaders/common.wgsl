// Declarations shared by `exact.wgsl` and `hardware.wgsl`: `meshcolors::shaders` prepends this
// file to each (WGSL has no includes), so both backends and both paths run one text of them.

// `meshcolors::Query`: 20 bytes, array stride 20.
struct Query {
    face: u32,
    b0: f32,
    b1: f32,
    b2: f32,
    lod: f32,
}

fn clamp0(v: f32) -> f32 {
    // `if v > 0 { v } else { 0 }`, not max(): max(-0, 0) may give -0.
    return select(0.0, v, v > 0.0);
}

// `filter::clamp_weights`: negatives to +0, then, when the largest is at least 2^64, all three
// times 2^-64 (a power of two: exact), so that neither their sum nor r * b can overflow.
// Weights below 2^64 are untouched: ordinary queries keep every bit.
fn clamp_weights(b: vec3<f32>) -> vec3<f32> {
    let c = vec3<f32>(clamp0(b.x), clamp0(b.y), clamp0(b.z));
    let m01 = select(c.x, c.y, c.y > c.x);
    let m = select(m01, c.z, c.z > m01);
    if (m >= 0x1p64f) {
        return c * 0x1p-64f;
    }
    return c;
}

// `filter::select_levels`: the finer absolute level read, and the weight of the next coarser.
struct Blend {
    fine: u32,
    t: f32,
}

fn select_levels(mode: u32, kf: u32, lod: f32) -> Blend {
    let fk = f32(kf);
    var l = 0.0;
    if (lod > fk) {
        l = fk;
    } else if (lod > 0.0) {
        l = lod;
    }
    if (mode != 2u) {
        let m = min(u32(floor(l + 0.5)), kf);
        return Blend(kf - m, 0.0);
    }
    let mf = floor(l);
    let t = l - mf;
    let m = u32(mf);
    if (m >= kf) {
        return Blend(0u, 0.0);
    }
    return Blend(kf - m, t);
}

