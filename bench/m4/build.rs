//! memory.x for cortex-m-rt, and CasADi's C for the two CasADi binaries: bench/m4/run.sh
//! compiles it and resolves its newlib (libm, libc) and libgcc members into
//! `$IDAPBC_M4_CASADI_DIR/libcasadi_{double,float,float_<system>}.a`; and the `ours_recip_*`
//! rows' code: `iida_step` of every shipped system's JSON as `idapbc codegen --float f32` writes
//! it (the float-only kernels) but with the opt-in, inexact `reciprocals` pass on,
//! `$OUT_DIR/<system>_recip.rs` (a measured proposal: the firmware's files are generated
//! without it).
use std::path::{Path, PathBuf};

/// `$OUT_DIR/<system>_recip.rs` for every shipped system.
fn generate_recip(out: &Path) {
    use idapbc_codegen::{CompileOptions, EmitOptions, Float, Math, Options, PassOptions};
    for system in ["uips", "iwp", "furuta", "nxt"] {
        let json = Path::new("../../controller/model").join(format!("{system}.json"));
        println!("cargo::rerun-if-changed={}", json.display());
        let opts = Options {
            compile: CompileOptions {
                passes: PassOptions {
                    reciprocals: true,
                    ..PassOptions::default()
                },
                functions: Some(vec!["iida_step".into()]),
            },
            emit: EmitOptions {
                float: Float::F32,
                math: Math::Kernels,
            },
        };
        let src = idapbc_codegen::generate_from_path(&json, &opts)
            .unwrap_or_else(|e| panic!("generating {}: {e}", json.display()));
        std::fs::write(out.join(format!("{system}_recip.rs")), src)
            .expect("write the generated file");
    }
}

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
    generate_recip(&out);
    println!("cargo::rustc-link-search={}", out.display());
    println!("cargo::rerun-if-changed=memory.x");
    println!("cargo::rerun-if-env-changed=IDAPBC_M4_CASADI_DIR");
    let Some(dir) = std::env::var_os("IDAPBC_M4_CASADI_DIR") else {
        println!("cargo::warning=IDAPBC_M4_CASADI_DIR unset: the casadi_* binaries will not link (use bench/m4/run.sh)");
        return;
    };
    let dir = PathBuf::from(dir);
    // The cart-pole's two (`casadi_double`, `casadi_float`) and the float C of every other system.
    for v in ["double", "float", "float_iwp", "float_furuta", "float_nxt"] {
        let lib = dir.join(format!("libcasadi_{v}.a"));
        println!("cargo::rerun-if-changed={}", lib.display());
        let bin = format!("casadi_{v}");
        println!("cargo::rustc-link-arg-bin={bin}=-L{}", dir.display());
        // The step with its newlib and libgcc members, already resolved by `ld -r`.
        println!("cargo::rustc-link-arg-bin={bin}=-lcasadi_{v}");
    }
}
