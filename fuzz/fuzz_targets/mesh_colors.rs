//! Topology, mesh colors, mip chain and samplers built from arbitrary input: see
//! `meshcolors_conformance::fuzzing::mesh_colors`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    meshcolors_conformance::fuzzing::mesh_colors(data);
});
