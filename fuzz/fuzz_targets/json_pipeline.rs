//! Raw bytes → the whole pipeline of idapbc-codegen (see the oracles in src/lib.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idapbc_fuzz::check_bytes(data);
});
