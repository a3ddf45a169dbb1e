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

struct Camera {
    view_proj: mat4x4<f32>,
}

fn clamp0(v: f32) -> f32 {
    // `if v > 0 { v } else { 0 }`, not max(): max(-0, 0) may give -0.
    return select(0.0, v, v > 0.0);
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

