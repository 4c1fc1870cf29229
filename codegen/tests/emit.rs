//! Emission: the generated API's shape, its guarantees (no heap, no indexing, no unwrap, no
//! unsafe; `#[inline]` and a doc comment on every function), the header, options, and
//! determinism.

use idapbc_codegen::interface::{self, LawArg};
use idapbc_codegen::{
    compile, emit_file, eval, generate, op_count, parse, render, CompileOptions, EmitOptions,
    Error, Float, Math, Options,
};
use serde_json::{json, Value};
use syn::visit::Visit;

const TINY: &str = include_str!("fixtures/tiny.json");
const INTERFACE: &str = include_str!("fixtures/interface.json");
/// The names of the real model files (`controller/model/*.json`), sorted: every system's.
fn models() -> Vec<String> {
    let dir = format!("{}/../controller/model", env!("CARGO_MANIFEST_DIR"));
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "json")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    v.sort();
    assert!(v.iter().any(|m| m == "uips"), "{v:?}");
    v
}

fn model_json(name: &str) -> Vec<u8> {
    std::fs::read(format!(
        "{}/../controller/model/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn uips() -> Vec<u8> {
    model_json("uips")
}

fn gen(json: &[u8], float: Float, math: Math) -> String {
    generate(
        json,
        &Options {
            emit: EmitOptions { float, math },
            ..Options::default()
        },
    )
    .unwrap()
}

/// Collects what the generated code must not contain, and the functions' attributes.
#[derive(Default)]
struct Audit {
    index_exprs: usize,
    unsafe_blocks: usize,
    unwraps: usize,
    macros: Vec<String>,
    fns: Vec<(String, bool, bool)>,
    paths: Vec<String>,
}

impl<'ast> Visit<'ast> for Audit {
    fn visit_expr_index(&mut self, i: &'ast syn::ExprIndex) {
        self.index_exprs += 1;
        syn::visit::visit_expr_index(self, i);
    }
    fn visit_expr_unsafe(&mut self, i: &'ast syn::ExprUnsafe) {
        self.unsafe_blocks += 1;
        syn::visit::visit_expr_unsafe(self, i);
    }
    fn visit_expr_method_call(&mut self, i: &'ast syn::ExprMethodCall) {
        let m = i.method.to_string();
        if m.starts_with("unwrap") || m == "expect" {
            self.unwraps += 1;
        }
        syn::visit::visit_expr_method_call(self, i);
    }
    fn visit_macro(&mut self, i: &'ast syn::Macro) {
        self.macros
            .push(quote::ToTokens::to_token_stream(&i.path).to_string());
        syn::visit::visit_macro(self, i);
    }
    fn visit_impl_item_fn(&mut self, i: &'ast syn::ImplItemFn) {
        let inline = i.attrs.iter().any(|a| a.path().is_ident("inline"));
        let doc = i.attrs.iter().any(|a| a.path().is_ident("doc"));
        self.fns.push((i.sig.ident.to_string(), inline, doc));
        syn::visit::visit_impl_item_fn(self, i);
    }
    fn visit_item_fn(&mut self, i: &'ast syn::ItemFn) {
        self.fns.push((i.sig.ident.to_string(), false, false));
        syn::visit::visit_item_fn(self, i);
    }
    fn visit_path(&mut self, p: &'ast syn::Path) {
        self.paths
            .push(quote::ToTokens::to_token_stream(p).to_string());
        syn::visit::visit_path(self, p);
    }
}

fn audit(src: &str) -> Audit {
    let file = syn::parse_file(src).unwrap();
    let mut a = Audit::default();
    a.visit_file(&file);
    a
}

#[test]
fn generated_code_has_no_heap_indexing_unwrap_or_unsafe() {
    let names = models();
    let mut cases: Vec<(Vec<u8>, &str)> =
        names.iter().map(|m| (model_json(m), m.as_str())).collect();
    cases.push((TINY.as_bytes().to_vec(), "tiny"));
    cases.push((INTERFACE.as_bytes().to_vec(), "interface"));
    for (json, name) in cases {
        for float in [Float::F64, Float::F32] {
            for math in [Math::Libm, Math::Std, Math::Kernels] {
                if float == Float::F64 && math == Math::Kernels {
                    continue; // refused (`kernels_replace_libm_for_their_ops_only`)
                }
                let src = gen(&json, float, math);
                let a = audit(&src);
                assert_eq!(a.index_exprs, 0, "{name}");
                assert_eq!(a.unsafe_blocks, 0, "{name}");
                assert_eq!(a.unwraps, 0, "{name}");
                assert!(a.macros.is_empty(), "{name}: macros {:?}", a.macros);
                assert!(!src.contains("unsafe"), "{name}");
                for banned in ["Vec", "Box", "String", "alloc", "std ::", "panic", "assert"] {
                    assert!(
                        !a.paths.iter().any(|p| p.contains(banned)),
                        "{name} {float:?} {math:?}: a path contains {banned}"
                    );
                }
                if math != Math::Std {
                    assert!(
                        a.paths.iter().all(|p| !p.starts_with(":: std")),
                        "{name}: libm code uses std"
                    );
                }
            }
        }
    }
}

#[test]
fn every_function_is_inline_and_documented() {
    for m in models() {
        let m = m.as_str();
        let json = model_json(m);
        let src = gen(&json, Float::F64, Math::Libm);
        let a = audit(&src);
        assert!(a.fns.len() > 20);
        for (name, inline, doc) in &a.fns {
            // `Display::fmt` of `UnknownParam` is a trait method: documented by the trait.
            if name == "fmt" {
                continue;
            }
            assert!(*inline, "{m}: {name} is not #[inline]");
            assert!(*doc, "{m}: {name} has no doc comment");
        }
        // Each JSON function's doc comment names its paper equation.
        let model = parse(&json).unwrap();
        for f in &model.functions {
            let needle = format!("/// Paper: {}.", f.equation);
            assert!(src.contains(&needle), "{m} {}: {needle}", f.name);
        }
    }
}

#[test]
fn header_names_the_hash_and_the_generator_version() {
    let json = uips();
    let src = gen(&json, Float::F64, Math::Libm);
    let sha = idapbc_codegen::schema::sha256_hex(&json);
    let first: Vec<&str> = src.lines().take(4).collect();
    assert!(
        first[0].starts_with("// @generated by idapbc-codegen "),
        "{}",
        first[0]
    );
    assert!(first[0].contains(idapbc_codegen::GENERATOR_VERSION));
    assert!(first[1].contains(&sha));
    assert!(src.contains("Do not edit"));
}

#[test]
fn two_runs_give_byte_identical_output() {
    let json = uips();
    for float in [Float::F64, Float::F32] {
        let a = gen(&json, float, Math::Libm);
        let b = gen(&json, float, Math::Libm);
        assert_eq!(a, b);
    }
}

#[test]
fn the_generated_api_has_the_documented_shape() {
    let src = gen(TINY.as_bytes(), Float::F64, Math::Libm);
    let file = syn::parse_file(&src).unwrap();
    let mut sigs = Vec::new();
    for item in &file.items {
        if let syn::Item::Impl(imp) = item {
            for it in &imp.items {
                if let syn::ImplItem::Fn(f) = it {
                    let vis = quote::ToTokens::to_token_stream(&f.vis).to_string();
                    let s = format!("{vis} {}", quote::ToTokens::to_token_stream(&f.sig));
                    sigs.push(s.split_whitespace().collect::<Vec<_>>().join(" "));
                }
            }
        }
    }
    let expect = [
        "pub fn scale (& self , theta : f64) -> f64",
        "pub fn vec (& self , x : f64 , theta : f64) -> [f64 ; 2]",
        "pub fn M (& self , x : f64 , theta : f64) -> [[f64 ; 2] ; 2]",
        "pub fn pair (& self , x : f64) -> pairOut",
        "pub fn gains (& self) -> [[f64 ; 3] ; 1]",
        "pub fn new (params : & Params) -> Model",
        "pub fn params (& self) -> & Params",
        "pub fn set_params (& mut self , params : & Params)",
        "pub fn get (& self , name : & str) -> Option < f64 >",
        "pub fn set (& mut self , name : & str , value : f64) -> Result < () , UnknownParam >",
    ];
    for e in expect {
        assert!(sigs.iter().any(|s| s == e), "missing `{e}` in {sigs:#?}");
    }
    assert!(src.contains("pub struct pairOut {"));
    assert!(src.contains("pub const DEFAULT: Params = Params {"));
    assert!(src.contains("pub K_v: f64,"));
    assert!(src.contains("pub struct UnknownParam;"));
    assert!(src.contains("f.write_str(\"no parameter of that name\")"));
    // get/set cover every parameter.
    for p in ["k", "l", "K_v"] {
        assert!(src.contains(&format!("\"{p}\" => Some(self.{p}),")), "{p}");
        assert!(
            src.contains(&format!("\"{p}\" => self.{p} = value,")),
            "{p}"
        );
    }
    // No roles: no standard interface.
    for item in [
        "pub type Scalar",
        "STATE_LEN",
        "GUARD",
        "INTEGRAL_GAINS",
        "without_integral",
        "law_step",
    ] {
        assert!(
            !src.contains(item),
            "tiny has no roles, but the code has {item}"
        );
    }
}

#[test]
fn f32_uses_f32_everywhere_but_hoists_in_f64() {
    let src = gen(TINY.as_bytes(), Float::F32, Math::Libm);
    assert!(src.contains("pub k: f32,"));
    assert!(src.contains("pub fn scale(&self, theta: f32) -> f32"));
    assert!(src.contains("::libm::cosf(theta)"));
    // Model::new computes the hoisted values in f64 and rounds once.
    assert!(src.contains("let l: f64 = f64::from(l);"), "{src}");
    assert!(src.contains(" as f32,"));
    assert!(!src.contains("::libm::cos("), "per-step code must use cosf");
}

#[test]
fn std_math_uses_inherent_methods() {
    let src = gen(TINY.as_bytes(), Float::F64, Math::Std);
    assert!(src.contains("f64::cos(theta)"));
    assert!(!src.contains("libm"));
}

#[test]
fn functions_can_be_selected() {
    let model = parse(TINY.as_bytes()).unwrap();
    let p = compile(
        &model,
        &CompileOptions {
            functions: Some(vec!["vec".into(), "scale".into()]),
            ..CompileOptions::default()
        },
    )
    .unwrap();
    let names: Vec<&str> = p.functions.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["vec", "scale"]);
    let src = emit_file(&p, &EmitOptions::default()).unwrap();
    assert!(!src.contains("fn M("));
    let e = compile(
        &model,
        &CompileOptions {
            functions: Some(vec!["nope".into()]),
            ..CompileOptions::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        Error::UnknownName {
            kind: "function",
            ..
        }
    ));
}

#[test]
fn constants_are_emitted_exactly() {
    let text = TINY.replacen("\"value\": 3.0", "\"value\": 0.1", 1);
    let src = gen(text.as_bytes(), Float::F64, Math::Libm);
    assert!(src.contains("0.1"));
    // The defaults are written as the shortest decimal that reads back as the same value.
    let src = gen(TINY.as_bytes(), Float::F32, Math::Libm);
    assert!(src.contains("K_v: 0.1 }"), "{src}");
}

#[test]
fn render_reads_like_the_paper() {
    let model = parse(TINY.as_bytes()).unwrap();
    let p = compile(&model, &CompileOptions::default()).unwrap();
    let scale = render(&model, &p.optimized[0]);
    assert!(scale.contains("scale = k * cos(theta)"), "{scale}");
    let m = render(&model, &p.optimized[2]);
    assert!(m.contains("M = [k * cos(theta), "), "{m}");
    // x + 0 stays (it is not x for x = -0); x - 0 goes.
    let pair = render(&model, &p.optimized[3]);
    assert!(pair.contains("a = x\n"), "{pair}");
    assert!(pair.contains("b = x + 0.0\n"), "{pair}");
}

#[test]
fn op_counts_split_hoisted_from_per_step() {
    let model = parse(TINY.as_bytes()).unwrap();
    let p = compile(&model, &CompileOptions::default()).unwrap();
    let c = op_count(&p, "vec").unwrap();
    assert_eq!(c.json_nodes, 9);
    assert_eq!(c.json_ops, 5);
    // sq(x) -> x*x, twice(theta) -> theta+theta, then * h0; h0 = k / (l + l).
    assert_eq!(c.step_ops, 3);
    assert_eq!(c.hoisted_values, 1);
    assert_eq!(c.hoisted_ops, 2);
    let g = op_count(&p, "gains").unwrap();
    assert_eq!(g.step_ops, 0);
    assert!(op_count(&p, "nope").is_none());
}

#[test]
fn eval_checks_its_arguments() {
    let model = parse(TINY.as_bytes()).unwrap();
    let e = model
        .eval("scale", &[0.0, 1.0], &[1.0, 2.0, 3.0])
        .unwrap_err();
    assert!(matches!(
        e,
        Error::EvalArity {
            what: "inputs",
            expected: 1,
            found: 2,
            ..
        }
    ));
    let e = model.eval("scale", &[0.0], &[1.0]).unwrap_err();
    assert!(matches!(
        e,
        Error::EvalArity {
            what: "parameters",
            ..
        }
    ));
    let v = model.eval("scale", &[0.0], &[5.0, 0.5, 0.1]).unwrap();
    assert_eq!(v, vec![vec![5.0]]);
    let v = model.eval("M", &[0.0, 0.0], &[5.0, 0.5, 0.1]).unwrap();
    assert_eq!(v[0], vec![5.0, 5.0, 5.0, 5.0 / 0.75]);
}

#[test]
fn sin_and_cos_of_one_argument_are_one_sincos_call() {
    // uips: iida_step reads both sin θ and cos θ (g1, g_d read sin θ only).
    let json = uips();
    for (float, math, call, single) in [
        (
            Float::F64,
            Math::Libm,
            "::libm::sincos(theta)",
            "::libm::sin(theta)",
        ),
        (
            Float::F32,
            Math::Libm,
            "::libm::sincosf(theta)",
            "::libm::sinf(theta)",
        ),
        (
            Float::F64,
            Math::Std,
            "f64::sin_cos(theta)",
            "f64::sin(theta)",
        ),
        (
            Float::F32,
            Math::Std,
            "f32::sin_cos(theta)",
            "f32::sin(theta)",
        ),
    ] {
        let src = gen(&json, float, math);
        let step = src
            .split("pub fn iida_step(")
            .nth(1)
            .and_then(|s| s.split("pub fn ").next())
            .unwrap();
        assert!(step.contains(call), "{float:?} {math:?}: no {call}");
        assert!(
            !step.contains(single),
            "{float:?} {math:?}: a lone {single} is left"
        );
    }
    // A lone cos (TINY has no sin) stays a plain call.
    let src = gen(TINY.as_bytes(), Float::F64, Math::Libm);
    assert!(src.contains("::libm::cos(theta)") && !src.contains("sincos"));
    // And the op counts count the pair as one call.
    let model = parse(&json).unwrap();
    let p = compile(&model, &CompileOptions::default()).unwrap();
    let c = op_count(&p, "iida_step").unwrap();
    assert_eq!(c.step_calls, 2, "sincos and log");
}

/// libm's sincos returns the bits of its sin and cos (they share the argument reduction and
/// the kernels), which is what makes the fusion exact; checked here on a grid and on random
/// bit patterns (and once, exhaustively, for every f32).
#[test]
fn libm_sincos_is_bitwise_sin_and_cos() {
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    let same32 = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    let mut seed = 0x5eed_u64;
    for i in 0..400_000u64 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let x = match i % 4 {
            0 => f64::from_bits(seed),
            1 => ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 20.0,
            2 => (i as f64 - 200_000.0) * 1e-5,
            _ => ((seed >> 11) as f64 / (1u64 << 53) as f64) * 1e-7,
        };
        let (s, c) = libm::sincos(x);
        assert!(same(s, libm::sin(x)) && same(c, libm::cos(x)), "{x:e}");
        let xf = x as f32;
        let (s, c) = libm::sincosf(xf);
        assert!(
            same32(s, libm::sinf(xf)) && same32(c, libm::cosf(xf)),
            "{xf:e}"
        );
    }
    for x in [
        0.0,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        1e-300,
        2e-8,
    ] {
        let (s, c) = libm::sincos(x);
        assert!(same(s, libm::sin(x)) && same(c, libm::cos(x)), "{x:e}");
    }
}

const ALL_OPS: &str = include_str!("fixtures/all_ops.json");

/// f32 with `Math::Kernels`: sin, cos (fused), log and atan go to the emitted module
/// `kernels`, every other math op to libm's f32 function; the module holds only what is
/// called; the hoisted values are libm's, and f64 code with the kernels is refused.
#[test]
fn kernels_replace_libm_for_their_ops_only() {
    let k = gen(ALL_OPS.as_bytes(), Float::F32, Math::Kernels);
    let l = gen(ALL_OPS.as_bytes(), Float::F32, Math::Libm);
    assert!(k.contains("mod kernels {"));
    for call in ["kernels::sincos(", "kernels::log(", "kernels::atan("] {
        assert!(k.contains(call), "{call}");
    }
    for libm in ["::libm::sincosf(", "::libm::logf(", "::libm::atanf("] {
        assert!(l.contains(libm), "{libm} with libm");
    }
    for gone in [
        "::libm::sinf(",
        "::libm::cosf(",
        "::libm::sincosf(",
        "::libm::logf(",
        "::libm::atanf(",
    ] {
        assert!(!k.contains(gone), "{gone} with kernels");
    }
    // The ops without a kernel keep libm's f32 function.
    for kept in [
        "::libm::sqrtf(",
        "::libm::tanf(",
        "::libm::expf(",
        "::libm::powf(",
    ] {
        assert!(l.contains(kept) && k.contains(kept), "{kept}");
    }
    // Only the kernels used: the uips model calls sincos and log, never atan.
    let u = gen(&uips(), Float::F32, Math::Kernels);
    assert!(u.contains("pub fn sincos(") && u.contains("pub fn log("));
    assert!(!u.contains("pub fn atan("), "an unused kernel is emitted");
    // f64 with the kernels is refused: they are f32 functions, and the code would call libm
    // under a header that says "math kernels".
    let k64 = generate(
        &uips(),
        &Options {
            emit: EmitOptions {
                float: Float::F64,
                math: Math::Kernels,
            },
            ..Options::default()
        },
    );
    assert_eq!(k64, Err(idapbc_codegen::Error::KernelsNeedF32));
    // The default math of f32 is the kernels, of f64 libm.
    assert_eq!(Math::default_for(Float::F32), Math::Kernels);
    assert_eq!(Math::default_for(Float::F64), Math::Libm);
    assert_eq!("kernels".parse::<Math>(), Ok(Math::Kernels));
}

/// The ops of the extended vocabulary (asinh, acosh, atanh, log1p, expm1, erf, hypot): in f32
/// with `Math::Kernels`, log1p, the inverse hyperbolic functions and hypot go to kernels (the
/// module then holds `log1p` and `log` too, which they call) and expm1, erf to libm's
/// float-only f32 functions; the kernels have no f64 in them; f64 code calls libm, and
/// `Math::Std` the inherent methods, except erf (`f64::erf` is unstable), which stays libm's.
#[test]
fn the_extended_vocabulary_emits_kernels_libm_and_std() {
    let k = gen(ALL_OPS.as_bytes(), Float::F32, Math::Kernels);
    for call in [
        "kernels::asinh(",
        "kernels::acosh(",
        "kernels::atanh(",
        "kernels::log1p(",
        "kernels::hypot(",
        "::libm::expm1f(",
        "::libm::erff(",
    ] {
        assert!(k.contains(call), "{call}");
    }
    for gone in ["asinhf(", "acoshf(", "atanhf(", "log1pf(", "hypotf("] {
        assert!(
            !k.contains(&format!("::libm::{gone}")),
            "{gone} with kernels"
        );
    }
    let module = k.split("mod kernels {").nth(1).expect("the kernels module");
    for item in [
        "pub fn log1p(",
        "pub fn log(",
        "pub fn hypot(",
        "fn two_prod(",
    ] {
        assert!(module.contains(item), "{item}");
    }
    assert!(!module.contains("f64"), "f64 in the f32 kernels");
    let l = gen(ALL_OPS.as_bytes(), Float::F64, Math::Libm);
    for call in ["asinh", "acosh", "atanh", "log1p", "expm1", "erf"] {
        assert!(l.contains(&format!("::libm::{call}(x)")), "{call}");
    }
    assert!(l.contains("::libm::hypot(x, y)"));
    let s = gen(ALL_OPS.as_bytes(), Float::F64, Math::Std);
    for call in [
        "f64::asinh(x)",
        "f64::acosh(x)",
        "f64::atanh(x)",
        "f64::ln_1p(x)",
        "f64::exp_m1(x)",
        "f64::hypot(x, y)",
        "::libm::erf(x)",
    ] {
        assert!(s.contains(call), "{call}");
    }
}

/// The items of a generated file, by name.
struct Items {
    file: syn::File,
}

impl Items {
    fn new(src: &str) -> Items {
        Items {
            file: syn::parse_file(src).unwrap(),
        }
    }

    fn konst(&self, name: &str) -> Option<&syn::ItemConst> {
        self.file.items.iter().find_map(|i| match i {
            syn::Item::Const(c) if c.ident == name => Some(c),
            _ => None,
        })
    }

    fn ty(&self, name: &str) -> Option<String> {
        self.file.items.iter().find_map(|i| match i {
            syn::Item::Type(t) if t.ident == name => Some(tokens(&t.ty)),
            _ => None,
        })
    }

    /// A method of some `impl` block.
    fn method(&self, name: &str) -> Option<&syn::ImplItemFn> {
        self.file.items.iter().find_map(|i| match i {
            syn::Item::Impl(imp) => imp.items.iter().find_map(|it| match it {
                syn::ImplItem::Fn(f) if f.sig.ident == name => Some(f),
                _ => None,
            }),
            _ => None,
        })
    }

    fn strings(&self, name: &str) -> Vec<String> {
        let c = self
            .konst(name)
            .unwrap_or_else(|| panic!("no const {name}"));
        let syn::Expr::Array(a) = &*c.expr else {
            panic!("{name} is not an array")
        };
        a.elems
            .iter()
            .map(|e| match e {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => s.value(),
                e => panic!("{name}: {}", tokens(e)),
            })
            .collect()
    }

    /// GUARD as numbers (literals read as `float`, as the compiler reads them).
    fn guard(&self, float: Float) -> Vec<[f64; 2]> {
        let c = self.konst("GUARD").expect("GUARD");
        let syn::Expr::Array(a) = &*c.expr else {
            panic!("GUARD is not an array")
        };
        a.elems
            .iter()
            .map(|row| {
                let syn::Expr::Array(r) = row else {
                    panic!("{}", tokens(row))
                };
                let v: Vec<f64> = r.elems.iter().map(|e| number(e, float)).collect();
                [v[0], v[1]]
            })
            .collect()
    }
}

fn tokens(t: &impl quote::ToTokens) -> String {
    t.to_token_stream().to_string()
}

/// The value of an emitted float expression: a literal, `-literal`, or `T::INFINITY`-like.
fn number(e: &syn::Expr, float: Float) -> f64 {
    match e {
        syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Float(f),
            ..
        }) => match float {
            Float::F64 => f.base10_parse::<f64>().unwrap(),
            Float::F32 => f64::from(f.base10_parse::<f32>().unwrap()),
        },
        syn::Expr::Unary(u) if matches!(u.op, syn::UnOp::Neg(_)) => -number(&u.expr, float),
        syn::Expr::Path(p) => match p.path.segments.last().unwrap().ident.to_string().as_str() {
            "INFINITY" => f64::INFINITY,
            "NEG_INFINITY" => f64::NEG_INFINITY,
            other => panic!("{other}"),
        },
        e => panic!("not a number: {}", tokens(e)),
    }
}

/// A law method's body: the names bound from `state` (`_` for unused entries) and the
/// arguments of its call.
fn law_body(f: &syn::ImplItemFn) -> (Vec<String>, String, Vec<String>) {
    let mut pattern = Vec::new();
    let mut call = None;
    for st in &f.block.stmts {
        match st {
            syn::Stmt::Local(l) => {
                let syn::Pat::Slice(sl) = &l.pat else {
                    panic!("{}", tokens(&l.pat))
                };
                pattern = sl.elems.iter().map(tokens).collect();
                let init = l.init.as_ref().unwrap();
                assert_eq!(tokens(&init.expr), "* state");
            }
            syn::Stmt::Expr(syn::Expr::MethodCall(m), None) => {
                assert_eq!(tokens(&m.receiver), "self");
                call = Some((m.method.to_string(), m.args.iter().map(tokens).collect()));
            }
            other => panic!("unexpected statement {}", tokens(other)),
        }
    }
    let (callee, args) = call.expect("a call");
    (pattern, callee, args)
}

#[test]
fn the_standard_interface_of_every_model() {
    // What each file implies: the state is its q inputs then its q_dot inputs.
    let expect_state: Vec<(String, Vec<String>)> = models()
        .into_iter()
        .map(|name| {
            let m = parse(&model_json(&name)).unwrap();
            let of = |r| {
                m.inputs
                    .iter()
                    .filter(move |i| i.role == Some(r))
                    .map(|i| i.name.clone())
            };
            let state = of(idapbc_codegen::ir::InputRole::Q)
                .chain(of(idapbc_codegen::ir::InputRole::QDot))
                .collect();
            (name, state)
        })
        .collect();
    for (name, state) in &expect_state {
        let (name, state) = (
            name.as_str(),
            state.iter().map(String::as_str).collect::<Vec<_>>(),
        );
        let json = model_json(name);
        let model = parse(&json).unwrap();
        for float in [Float::F64, Float::F32] {
            let src = gen(&json, float, Math::Libm);
            let it = Items::new(&src);
            let what = format!("{name} {float:?}");
            assert_eq!(it.ty("Scalar").as_deref(), Some(float.name()), "{what}");
            assert_eq!(tokens(&*it.konst("STATE_LEN").unwrap().expr), "4", "{what}");
            assert_eq!(it.strings("STATE"), state, "{what}");
            assert_eq!(it.strings("INTEGRAL_GAINS"), ["c1", "c2", "c3"], "{what}");
            // GUARD: the domain of the guarded input, unbounded elsewhere.
            let guard = it.guard(float);
            assert_eq!(guard.len(), 4);
            for (s, g) in state.iter().zip(&guard) {
                let d = model.input(model.input_id(s).unwrap());
                if d.guarded {
                    assert!(d.guarded);
                    match float {
                        Float::F64 => assert_eq!(*g, d.domain, "{what} {s}"),
                        Float::F32 => {
                            // The nearest f32 inside the domain.
                            assert!(g[0] >= d.domain[0] && g[1] <= d.domain[1], "{what} {s}");
                            assert!((g[0] - d.domain[0]).abs() < 1e-6, "{what} {s}");
                            assert!((g[1] - d.domain[1]).abs() < 1e-6, "{what} {s}");
                        }
                    }
                } else {
                    assert_eq!(*g, [f64::NEG_INFINITY, f64::INFINITY], "{what} {s}");
                }
            }
            // without_integral zeroes exactly the integral gains.
            let w = it.method("without_integral").expect("without_integral");
            assert!(w.sig.constness.is_some(), "{what}: a const fn");
            let body = tokens(&w.block);
            for c in ["c1", "c2", "c3"] {
                assert!(body.contains(&format!("{c} : 0.0")), "{what}: {body}");
            }
            assert!(body.contains(".. * self"), "{what}: {body}");
            // The laws.
            let ty = float.name();
            for (f, m) in [(interface::STEP, "law_step"), (interface::DIAG, "law_diag")] {
                let law = it.method(m).unwrap_or_else(|| panic!("{what}: no {m}"));
                let sig = format!("{} {}", tokens(&law.vis), tokens(&law.sig));
                assert_eq!(
                    sig,
                    format!(
                        "pub fn {m} (& self , state : & [Scalar ; STATE_LEN] , zeta : Scalar) -> {f}Out"
                    ),
                    "{what}"
                );
                let (pattern, callee, args) = law_body(law);
                assert_eq!(callee, f);
                assert_eq!(pattern, state, "{what}: every state entry is read");
                let mut declared = vec![];
                declared.extend(state.iter().copied());
                declared.push("zeta");
                assert_eq!(args, declared, "{what} {m}");
                let _ = ty;
            }
        }
    }
}

#[test]
fn law_step_is_iida_step_on_the_same_inputs() {
    // Read the mapping out of the emitted code, apply it to random states through the
    // interpreter, and compare with iida_step fed by input name.
    let mut seed = 0x1234_5678_u64;
    let mut unit = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut fixtures: Vec<(String, Vec<u8>)> = models()
        .into_iter()
        .map(|m| {
            let j = model_json(&m);
            (m, j)
        })
        .collect();
    fixtures.push(("interface".into(), INTERFACE.as_bytes().to_vec()));
    fixtures.push(("hostile".into(), hostile_names()));
    for (name, json) in fixtures {
        let model = parse(&json).unwrap();
        let ifc = model.interface.as_ref().unwrap();
        let src = gen(&json, Float::F64, Math::Libm);
        let it = Items::new(&src);
        let state_names = it.strings("STATE");
        let zeta_name = &model.input(ifc.zeta).name;
        let params = model.default_params();
        for law in &ifc.laws {
            let f = model.function(law.function).unwrap();
            let (pattern, callee, args) = law_body(it.method(law.method).unwrap());
            assert_eq!(callee, law.function);
            let zeta_arg = {
                let sig = &it.method(law.method).unwrap().sig;
                let syn::FnArg::Typed(t) = sig.inputs.iter().nth(2).unwrap() else {
                    panic!()
                };
                tokens(&t.pat)
            };
            assert_eq!(zeta_arg, "zeta");
            for _ in 0..20 {
                let state: Vec<f64> = ifc
                    .state()
                    .map(|g| {
                        let [lo, hi] = model.input(g).domain;
                        lo + (hi - lo) * unit()
                    })
                    .collect();
                let zeta = {
                    let [lo, hi] = model.input(ifc.zeta).domain;
                    lo + (hi - lo) * unit()
                };
                // As the emitted law_step does it.
                let via_law: Vec<f64> = args
                    .iter()
                    .map(|a| {
                        if *a == zeta_arg {
                            zeta
                        } else {
                            let k = pattern.iter().position(|p| p == a).unwrap();
                            state[k]
                        }
                    })
                    .collect();
                // By name.
                let by_name: Vec<f64> = f
                    .inputs
                    .iter()
                    .map(|&g| {
                        let n = &model.input(g).name;
                        if n == zeta_name {
                            zeta
                        } else {
                            state[state_names.iter().position(|s| s == n).unwrap()]
                        }
                    })
                    .collect();
                assert_eq!(via_law, by_name, "{name} {}", law.method);
                let a = eval(f, &via_law, &params).unwrap();
                let b = eval(f, &by_name, &params).unwrap();
                assert_eq!(a, b);
            }
        }
    }
}

/// interface.json with names that clash with law_step's own: a q input named `zeta` (the
/// name of the ζ argument) and one named `state`; the ζ input is `z`.
fn hostile_names() -> Vec<u8> {
    let mut v: Value = serde_json::from_str(INTERFACE).unwrap();
    let rename = |v: &mut Value, from: &str, to: &str| {
        for i in v["inputs"].as_array_mut().unwrap() {
            if i["name"] == from {
                i["name"] = json!(to);
            }
        }
        for f in v["functions"].as_array_mut().unwrap() {
            for i in f["inputs"].as_array_mut().unwrap() {
                if i == from {
                    *i = json!(to);
                }
            }
            for n in f["nodes"].as_array_mut().unwrap() {
                if n["op"] == "input" && n["name"] == from {
                    n["name"] = json!(to);
                }
            }
        }
    };
    rename(&mut v, "theta", "zeta");
    rename(&mut v, "x", "state");
    serde_json::to_vec(&v).unwrap()
}

#[test]
fn law_bindings_never_shadow_the_zeta_argument() {
    let src = gen(&hostile_names(), Float::F64, Math::Libm);
    let it = Items::new(&src);
    assert_eq!(it.strings("STATE"), ["state", "zeta", "x_dot", "theta_dot"]);
    let (pattern, _, args) = law_body(it.method("law_step").unwrap());
    assert_eq!(pattern, ["_", "_zeta", "x_dot", "theta_dot"]);
    assert_eq!(args, ["_zeta", "x_dot", "theta_dot", "zeta"]);
    let (pattern, _, args) = law_body(it.method("law_diag").unwrap());
    assert_eq!(pattern, ["state", "_zeta", "_", "_"]);
    assert_eq!(args, ["state", "_zeta", "zeta"]);
}

#[test]
fn the_interface_fixture_emits_its_own_interface() {
    for float in [Float::F64, Float::F32] {
        let src = gen(INTERFACE.as_bytes(), float, Math::Std);
        let it = Items::new(&src);
        assert_eq!(it.strings("STATE"), ["x", "theta", "x_dot", "theta_dot"]);
        assert_eq!(it.strings("INTEGRAL_GAINS"), ["c1", "c2"]);
        let guard = it.guard(float);
        let inf = [f64::NEG_INFINITY, f64::INFINITY];
        assert_eq!(guard[0], inf);
        assert_eq!(guard[2], inf);
        match float {
            Float::F64 => {
                assert_eq!(guard[1], [-1.2, 0.3]);
                assert_eq!(guard[3], [-0.1, 9.5]);
            }
            Float::F32 => {
                // -1.2, 0.3 and -0.1 have no f32; the nearest one is outside the domain for
                // each, so the guard takes the next one inward.
                let next_in = |v: f64, up: bool| {
                    let x = v as f32;
                    let bits = x.to_bits();
                    let y = if (f64::from(x) < v) == up {
                        if (x > 0.0) == up {
                            f32::from_bits(bits + 1)
                        } else {
                            f32::from_bits(bits - 1)
                        }
                    } else {
                        x
                    };
                    f64::from(y)
                };
                assert!(f64::from(-1.2f32) < -1.2 && f64::from(0.3f32) > 0.3);
                assert_eq!(guard[1], [next_in(-1.2, true), next_in(0.3, false)]);
                assert!(guard[1][0] > -1.2 && guard[1][1] < 0.3);
                assert_eq!(guard[3], [next_in(-0.1, true), 9.5]);
                assert!(guard[3][0] > -0.1);
            }
        }
        // law_diag: one 1×1 output, so a scalar; x, theta read, the rates not.
        let d = it.method("law_diag").unwrap();
        assert_eq!(
            format!("{} {}", tokens(&d.vis), tokens(&d.sig)),
            "pub fn law_diag (& self , state : & [Scalar ; STATE_LEN] , zeta : Scalar) -> f"
                .to_string()
                + &float.name()[1..]
        );
        let (pattern, callee, args) = law_body(d);
        assert_eq!(callee, "iida_diag");
        assert_eq!(pattern, ["x", "theta", "_", "_"]);
        assert_eq!(args, ["x", "theta", "zeta"]);
        let (pattern, _, args) = law_body(it.method("law_step").unwrap());
        assert_eq!(pattern, ["_", "theta", "x_dot", "theta_dot"]);
        assert_eq!(args, ["theta", "x_dot", "theta_dot", "zeta"]);
        // without_integral: c1 and c2.
        let body = tokens(&it.method("without_integral").unwrap().block);
        assert!(
            body.contains("c1 : 0.0") && body.contains("c2 : 0.0"),
            "{body}"
        );
        assert!(
            !body.contains("k : 0.0") && !body.contains("m : 0.0"),
            "{body}"
        );
        // Units and options reach the docs.
        // (brackets escaped: rustdoc would take `[V]` for a link.)
        assert!(src.contains("/// `zeta_dot`, 1×1 \\[(m/s)/s\\]."), "{src}");
        assert!(
            src.contains("Returns `v` (1×1) \\[V\\], `zeta_dot`"),
            "{src}"
        );
        assert!(src.contains("/// - `theta` \\[rad\\] (q, guarded to \\[-1.2, 0.3\\]): angle"));
        assert!(src.contains("Design options: convention = test, note = hand-written."));
    }
}

#[test]
fn law_methods_follow_the_function_selection() {
    let model = parse(INTERFACE.as_bytes()).unwrap();
    let select = |names: &[&str]| {
        let p = compile(
            &model,
            &CompileOptions {
                functions: Some(names.iter().map(|s| s.to_string()).collect()),
                ..CompileOptions::default()
            },
        )
        .unwrap();
        emit_file(&p, &EmitOptions::default()).unwrap()
    };
    let src = select(&["iida_diag", "predictions"]);
    assert!(src.contains("pub fn law_diag(") && !src.contains("law_step"));
    // The rest of the interface does not depend on the selection.
    assert!(src.contains("pub const STATE: [&str; STATE_LEN]"));
    assert!(src.contains("pub const fn without_integral"));
    let src = select(&["predictions"]);
    assert!(
        !src.contains("law_step") && !src.contains("law_diag") && src.contains("pub const GUARD")
    );
    // `law_swingup` is in every model with roles: `None` when its function is not emitted.
    let swing = src
        .split("pub fn law_swingup(")
        .nth(1)
        .expect("law_swingup");
    assert!(swing[..swing.find("\n    }").unwrap()].contains("None"));
    let _ = LawArg::Zeta;
}

#[test]
fn iida_step_op_counts_of_every_model() {
    // uips: 130 per step since the paper's reproduction (ARCHITECTURE, issue 11: ≤ 130).
    for name in models() {
        let model = parse(&model_json(&name)).unwrap();
        let p = compile(&model, &CompileOptions::default()).unwrap();
        let c = op_count(&p, interface::STEP).unwrap();
        eprintln!(
            "{name}: iida_step {} JSON ops, {} after the passes, {} per step, {} hoisted values ({} ops)",
            c.json_ops, c.optimized_ops, c.step_ops, c.hoisted_values, c.hoisted_ops
        );
        if name == "uips" {
            assert_eq!(c.step_ops, 130);
        }
        assert!(
            c.step_ops < c.optimized_ops,
            "{name}: hoisting took nothing"
        );
    }
}
