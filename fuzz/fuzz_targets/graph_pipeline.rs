//! Bytes → a valid graph file (src/lib.rs, `graph_json`) → the whole pipeline, so that nearly
//! every execution reaches the passes, hoisting and the emitter.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idapbc_fuzz::check_bytes(&idapbc_fuzz::graph_json(data));
});
