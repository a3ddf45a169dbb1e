//! The glTF / GLB importer on arbitrary bytes framed into a main file and side files in a
//! scratch folder: see `meshcolors_conformance::fuzzing::gltf_import` (and `GltfCase` for the
//! framing).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    meshcolors_conformance::fuzzing::gltf_import(data);
});
