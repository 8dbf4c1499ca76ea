//! Any bytes as a mesh file, in every format and detected (`graspd::fuzzing::mesh_bytes`).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| graspd::fuzzing::mesh_bytes(data));
