//! The `.meshcolors` file reader on arbitrary bytes: see
//! `meshcolors_conformance::fuzzing::file_reader`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    meshcolors_conformance::fuzzing::file_reader(data);
});
