//! The conformance suite's OBJ loader on arbitrary bytes: see
//! `meshcolors_conformance::fuzzing::obj_loader`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    meshcolors_conformance::fuzzing::obj_loader(data);
});
