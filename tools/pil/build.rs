//! With `IDAPBC_FIRMWARE_LAW` set (by `scripts/pil.sh` for a scenario whose system is a model
//! file: the absolute path of the standalone f32 file that `scripts/cross.sh --model` generated
//! for it, `<name>.rs` after its model), the crate compiles that file as `model_law` (cfg
//! `model_law`; its stem is passed on as `IDAPBC_FIRMWARE_LAW_NAME`), so that the host's
//! software in the loop runs the law the firmware image holds.
use std::path::Path;

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=IDAPBC_FIRMWARE_LAW");
    println!("cargo::rustc-check-cfg=cfg(model_law)");
    let law = std::env::var("IDAPBC_FIRMWARE_LAW").unwrap_or_default();
    if law.is_empty() {
        return;
    }
    let path = Path::new(&law);
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let ok = path.is_absolute()
        && path.is_file()
        && path.extension().is_some_and(|e| e == "rs")
        && !name.is_empty()
        && name.len() <= idapbc_pil_protocol_name_len()
        && name.starts_with(|c: char| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !ok {
        panic!(
            "IDAPBC_FIRMWARE_LAW must be the absolute path of an existing `<name>.rs` \
             (`idapbc codegen --float f32`; <name> lower-case, at most 16 bytes); got {law:?}"
        );
    }
    println!("cargo::rerun-if-changed={law}");
    println!("cargo::rustc-cfg=model_law");
    println!("cargo::rustc-env=IDAPBC_FIRMWARE_LAW_NAME={name}");
}

/// `idapbc_pil_protocol::NAME_LEN` (a build script cannot use the crate it builds for).
const fn idapbc_pil_protocol_name_len() -> usize {
    16
}
