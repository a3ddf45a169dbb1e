//! The smallest glTF documents the hostile-input tests (`asset/tests/hostile.rs`,
//! `cli/tests/hostile_assets.rs`) take apart: one triangle whose buffer, and optionally base
//! color image, is whatever URI the test names.

/// One triangle's positions (3 x VEC3 `f32`, bytes 0..36) and indices (3 x `u16` and one of
/// padding, bytes 36..44): the 44 bytes of the buffer [`triangle_gltf`] describes.
pub fn triangle_bin() -> Vec<u8> {
    let mut b: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    b.extend([0u16, 1, 2, 0].iter().flat_map(|x| x.to_le_bytes()));
    b
}

/// A glTF 2.0 document of one triangle (node 0, scene 0) whose 44-byte buffer is `buffer_uri`
/// (views 0 and 1: positions and indices; accessors 0 and 1 read them). With `image_uri`, a
/// material whose base color texture is that image, used by the triangle.
pub fn triangle_gltf(buffer_uri: &str, image_uri: Option<&str>) -> String {
    let (material, used) = match image_uri {
        Some(uri) => (
            format!(
                r#","images":[{{"uri":{uri:?}}}],"textures":[{{"source":0}}],"materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}]"#
            ),
            r#","material":0"#,
        ),
        None => (String::new(), ""),
    };
    format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":44,"uri":{buffer_uri:?}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}},{{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1{used}}}]}}],
"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0{material}}}"#
    )
}
