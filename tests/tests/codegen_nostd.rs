//! The standalone files that `idapbc codegen` writes, for every system, need nothing but
//! `core` and `libm`: they are compiled here in one throwaway `#![no_std]`,
//! `#![forbid(unsafe_code)]`, `#![deny(warnings)]` crate, offline (`cargo build --offline`), against the `libm` version of the workspace's
//! Cargo.lock, which cargo's registry cache holds since the workspace was built.

use std::path::{Path, PathBuf};
use std::process::Command;

use idapbc_codegen::{generate_from_path, EmitOptions, Float, Math, Options};

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The version of `libm` in the workspace's Cargo.lock: cargo has it in its registry cache,
/// so an `--offline` build can use it.
fn libm_version() -> String {
    let lock = std::fs::read_to_string(workspace().join("Cargo.lock")).expect("Cargo.lock");
    let mut lines = lock.lines();
    while let Some(l) = lines.next() {
        if l.trim() == "name = \"libm\"" {
            if let Some(v) = lines
                .next()
                .and_then(|v| v.trim().strip_prefix("version = "))
            {
                return v.trim_matches('"').to_string();
            }
        }
    }
    panic!("no libm in Cargo.lock");
}

/// The registered systems' names.
macro_rules! names {
    ($($name:ident),*) => { [$(stringify!($name)),*] };
}

#[test]
fn standalone_files_build_in_a_no_std_crate() {
    let dir = std::env::temp_dir().join(format!("idapbc-codegen-nostd-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let mut lib = String::from("#![no_std]\n#![forbid(unsafe_code)]\n#![deny(warnings)]\n");
    for system in controller::with_systems!(names) {
        let model = workspace().join(format!("controller/model/{system}.json"));
        for (suffix, float, ty) in [("64", Float::F64, "f64"), ("32", Float::F32, "f32")] {
            let src = generate_from_path(
                &model,
                &Options {
                    emit: EmitOptions {
                        float,
                        // f32: the float-only kernels, its default.
                        math: Math::default_for(float),
                    },
                    ..Options::default()
                },
            )
            .unwrap();
            let name = format!("{system}{suffix}");
            std::fs::write(dir.join("src").join(format!("{name}.rs")), src).unwrap();
            // The standard interface is what a firmware calls.
            lib.push_str(&format!(
                "pub mod {name};\n\
                 pub fn step_{name}(m: &{name}::Model, s: &[{ty}; {name}::STATE_LEN], z: {ty}) -> {ty} {{\n\
                     m.law_step(s, z).v\n}}\n"
            ));
        }
    }
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"nostd_check\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n\
             [dependencies]\nlibm = \"={}\"\n\n[workspace]\n",
            libm_version()
        ),
    )
    .unwrap();
    std::fs::write(dir.join("src/lib.rs"), lib).unwrap();
    let out = Command::new(cargo())
        .args(["build", "--offline", "--quiet"])
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .output()
        .expect("run cargo build");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if out.status.success() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        out.status.success(),
        "no_std build failed (left in {}):\n{stderr}",
        dir.display()
    );
}
