//! insta snapshots of the generated Rust for `controller/model/uips.json` (f64 and f32) and of
//! the infix rendering of M_d, Ω_d, J_2 and u_es, for review against the spec.
//!
//! CI runs with CI=true, so insta never writes: a change of the generated code must come with
//! reviewed, updated snapshots (`INSTA_UPDATE=always cargo test -p idapbc-tests` then read
//! the `.snap` files, or `cargo insta review`).

use idapbc_codegen::{compile, emit_file, parse, render, CompileOptions, EmitOptions, Float, Math};

fn program() -> idapbc_codegen::Program {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../controller/model/uips.json");
    let model = parse(&std::fs::read(path).unwrap()).unwrap();
    compile(&model, &CompileOptions::default()).unwrap()
}

#[test]
fn generated_uips_f64() {
    let src = emit_file(
        &program(),
        &EmitOptions {
            float: Float::F64,
            math: Math::Libm,
        },
    )
    .unwrap();
    insta::assert_snapshot!("codegen_uips_f64", src);
}

#[test]
fn generated_uips_f32() {
    // The default f32 output (`Math::Kernels`: the float-only kernels at the end of the file).
    let src = emit_file(
        &program(),
        &EmitOptions {
            float: Float::F32,
            math: Math::default_for(Float::F32),
        },
    )
    .unwrap();
    insta::assert_snapshot!("codegen_uips_f32", src);
}

#[test]
fn rendering_of_the_design_quantities() {
    let p = program();
    let mut out = String::new();
    for name in ["M_d", "V_d", "J2", "u_es"] {
        let f = p.optimized.iter().find(|f| f.name == name).unwrap();
        out.push_str(&render(&p.model, f));
        out.push('\n');
    }
    insta::assert_snapshot!("codegen_uips_render", out);
}

#[test]
fn rendering_of_the_hoisted_program_is_stable() {
    // Not a snapshot (the per-step graphs are in the f64 snapshot already): the rendering of
    // the hoisted values must name every slot.
    let p = program();
    let r = idapbc_codegen::render_program(&p);
    for k in 0..p.hoisted.len() {
        assert!(r.contains(&format!("  h{k} = ")), "h{k}");
    }
}
