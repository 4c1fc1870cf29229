//! Puts memory.x where the linker finds it (cortex-m-rt's link.x includes it). With the feature
//! `model-law`, checks `IDAPBC_FIRMWARE_LAW` (the absolute path of the standalone f32 file of a
//! model file's law, named `<name>.rs` after its model) and passes its stem on to the crate as
//! `IDAPBC_FIRMWARE_LAW_NAME`.
use std::path::{Path, PathBuf};

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
    println!("cargo::rustc-link-search={}", out.display());
    println!("cargo::rerun-if-changed=memory.x");
    println!("cargo::rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_MODEL_LAW").is_some() {
        println!("cargo::rerun-if-env-changed=IDAPBC_FIRMWARE_LAW");
        let law = std::env::var("IDAPBC_FIRMWARE_LAW").unwrap_or_default();
        let path = Path::new(&law);
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        let ok = path.is_absolute()
            && path.is_file()
            && path.extension().is_some_and(|e| e == "rs")
            && !name.is_empty()
            && name.len() <= 16
            && name.starts_with(|c: char| c.is_ascii_lowercase())
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if !ok {
            panic!(
                "the feature model-law needs IDAPBC_FIRMWARE_LAW, the absolute path of an existing \
                 `<name>.rs` (`idapbc codegen --float f32`; <name> lower-case, at most 16 bytes); \
                 got {law:?}"
            );
        }
        println!("cargo::rerun-if-changed={law}");
        println!("cargo::rustc-env=IDAPBC_FIRMWARE_LAW_NAME={name}");
    }
}
