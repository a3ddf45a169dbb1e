// The caller's own shader of `own_shader.rs`: Lambert-lit mesh colors. The mesh-colors library
// (`ExactShading::wgsl`, bind group 1) is prepended. Per-instance vertex data carry each
// instance's model matrix and the view-projection of the view it is drawn in, so that one
// render pass draws two cameras (a viewport and an instance range each).

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) bary: vec3<f32>,
    @location(2) @interpolate(flat) face: u32,
}

// Towards the light, unit length: (3, 4, 12) / 13.
const LIGHT: vec3<f32> = vec3<f32>(0.23076923, 0.30769231, 0.92307692);

// A non-indexed triangle list, three vertices per face in face order: the face is the vertex
// index / 3 and the corner's barycentrics are the unit vector of vertex index % 3.
@vertex
fn vs(
    @builtin(vertex_index) v: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) vp0: vec4<f32>, @location(3) vp1: vec4<f32>,
    @location(4) vp2: vec4<f32>, @location(5) vp3: vec4<f32>,
    @location(6) m0: vec4<f32>, @location(7) m1: vec4<f32>,
    @location(8) m2: vec4<f32>, @location(9) m3: vec4<f32>,
) -> Out {
    var bary = vec3<f32>(0.0);
    bary[v % 3u] = 1.0;
    let model = mat4x4<f32>(m0, m1, m2, m3);
    let world = model * vec4<f32>(position, 1.0);
    // The models are rotations and translations: their upper 3x3 transforms normals.
    let n = (model * vec4<f32>(normal, 0.0)).xyz;
    return Out(mat4x4<f32>(vp0, vp1, vp2, vp3) * world, n, bary, v / 3u);
}

@fragment
fn fs(o: Out) -> @location(0) vec4<f32> {
    let color = mc_sample_exact(o.face, o.bary, mc_fragment_lod(o.face, o.bary));
    let lambert = 0.2 + 0.8 * max(dot(normalize(o.normal), LIGHT), 0.0);
    return vec4<f32>(color.rgb * lambert, 1.0);
}
