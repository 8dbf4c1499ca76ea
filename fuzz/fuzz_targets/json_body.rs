//! Any bytes as a REST JSON body, score and plan requests (`graspd::fuzzing::json_body`).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| graspd::fuzzing::json_body(data));
