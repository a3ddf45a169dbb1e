// The host's own fragment shader: Lambert-lit mesh colors. The renderer prepends the mesh-colors
// library (`mc_sample_exact`, `mc_fragment_lod`) and `McFragment` (barycentrics, face, world
// normal and position), so this text declares neither.

// Towards the light, unit length: (3, 4, 12) / 13.
const LIGHT: vec3<f32> = vec3<f32>(0.23076923, 0.30769231, 0.92307692);

@fragment
fn fs(v: McFragment) -> @location(0) vec4<f32> {
    let color = mc_sample_exact(v.face, v.bary, mc_fragment_lod(v.face, v.bary));
    let lambert = 0.2 + 0.8 * max(dot(normalize(v.normal), LIGHT), 0.0);
    return vec4<f32>(color.rgb * lambert, color.a);
}
