//! memory.x for cortex-m-rt, and CasADi's C for the two CasADi binaries: bench/m4/run.sh
//! compiles it and resolves its newlib (libm, libc) and libgcc members into
//! `$IDAPBC_M4_CASADI_DIR/libcasadi_{double,float,float_<system>}.a`.
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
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
