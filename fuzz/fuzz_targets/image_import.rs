//! Image decoding through the importers: arbitrary bytes as the texture file of a fixed OBJ +
//! MTL and a fixed glTF, see `meshcolors_conformance::fuzzing::image_import`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    meshcolors_conformance::fuzzing::image_import(data);
});
