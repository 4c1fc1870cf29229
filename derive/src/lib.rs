//! `model!`: the code `idapbc-codegen` generates from a model JSON, expanded at compile time.
//!
//! ```ignore
//! pub mod f64 {
//!     idapbc_derive::model!("model/uips.json");
//! }
//! pub mod f32 {
//!     idapbc_derive::model!("model/uips.json", float = f32);
//! }
//! ```
//!
//! The path is relative to the `CARGO_MANIFEST_DIR` of the crate that uses the macro (an
//! absolute path is taken as it is); a bare name, `model!(uips)`, is `model!("model/uips.json")`
//! (the controller crate's systems list). The expansion is the generated API documented in
//! `idapbc_codegen` (`Params` with `get`/`set`, `Model`, one method per JSON function,
//! `<Name>Out` structs, and, for a model whose inputs declare roles, the standard interface:
//! `STATE`, `GUARD`, `INTEGRAL_GAINS`, `Params::without_integral`, `Model::law_step` and
//! `Model::law_diag`), plus `const _: &[u8] = include_bytes!("<absolute path>");`, which makes cargo rebuild the
//! crate whenever the JSON changes. The crate needs `libm` as a dependency (unless
//! `math = std`).
//!
//! # Options
//!
//! After the path, comma-separated, each at most once, in any order:
//!
//! | option | values | default | what |
//! |---|---|---|---|
//! | `float` | `f64`, `f32` | `f64` | the float type (with `f32`, the hoisted values are computed in f64, then rounded) |
//! | `math` | `libm`, `std`, `kernels` | `kernels` for f32, `libm` for f64 | math functions from the `libm` crate (`no_std`), from `std`, or (f32) the float-only kernels of `idapbc_codegen::kernels` with `libm` for the other ops |
//! | `identities` | `exact`, `relaxed`, `none` | `exact` | the algebraic identities applied (see `idapbc_codegen::passes::identities`) |
//! | `functions` | `[name, …]` | all | emit only these JSON functions, in this order |
//! | `params` | `[name, …]` | — | an assertion: the JSON's parameters are exactly these, in this order |
//!
//! `params` makes a change of the model's parameters (a new gain, a renamed constant) a
//! compile error at the place that lists them, instead of a silent change of `Params`.
//!
//! # Errors
//!
//! Every problem is a compile error, never a proc-macro panic: a file that cannot be read or
//! is not a valid model (pointing at the path, with the JSON path of the problem; malformed
//! roles included, `derive/tests/ui/fail_roles.rs`), an unknown
//! option or value, an unknown or repeated function in `functions` (pointing at the name), a
//! `params` list that does not match the JSON (pointing at the first wrong name, or at the
//! list when names are missing).
//!
//! For tests only: if the environment variable `IDAPBC_DERIVE_MANIFEST_DIR` is set, relative
//! paths are resolved against it instead of `CARGO_MANIFEST_DIR` (trybuild compiles its test
//! crates elsewhere).

use std::path::PathBuf;

use idapbc_codegen::{
    compile, emit_tokens, parse, CompileOptions, EmitOptions, Float, Identities, Math, PassOptions,
};
use proc_macro2::{Span, TokenStream};
use quote::quote;
use syn::parse::{Parse, ParseStream};
use syn::punctuated::Punctuated;
use syn::{bracketed, Ident, LitStr, Token};

/// Expands to the generated model code of a JSON file; see the crate documentation.
#[proc_macro]
pub fn model(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    guarded("model", expand, input)
}

/// Expands to an expression of type `idapbc_codegen::meta::Meta`: a model file's metadata
/// (names, units, domains, parameters, rig, each function's outputs and which inputs they
/// depend on), as Rust values written at compile time, so that the program never parses the
/// file. `meta!("path")`, or `meta!(uips, dir = "../controller/model")` for
/// `"<dir>/uips.json"`; the path as for `model!`. The crate needs `idapbc-codegen`.
#[proc_macro]
pub fn meta(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    guarded("meta", expand_meta, input)
}

/// Runs a macro's expansion: its error as a `compile_error!`, and a panic of the code
/// generator caught and said as one, never a proc-macro panic.
fn guarded(
    name: &str,
    expand: fn(TokenStream) -> syn::Result<TokenStream>,
    input: proc_macro::TokenStream,
) -> proc_macro::TokenStream {
    let input = TokenStream::from(input);
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| expand(input))) {
        Ok(Ok(ts)) => ts.into(),
        Ok(Err(e)) => e.to_compile_error().into(),
        Err(_) => syn::Error::new(
            Span::call_site(),
            format!(
                "idapbc_derive::{name}!: internal error (a bug in idapbc-codegen; please report it)"
            ),
        )
        .to_compile_error()
        .into(),
    }
}

/// `meta!`'s arguments: the file's path.
struct MetaArgs {
    path: LitStr,
}

impl Parse for MetaArgs {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        if input.peek(LitStr) {
            let path = input.parse()?;
            if !input.is_empty() {
                input.parse::<Token![,]>()?;
            }
            if !input.is_empty() {
                return Err(input.error("meta!(\"path\") takes no option"));
            }
            return Ok(MetaArgs { path });
        }
        let name: Ident = input
            .parse()
            .map_err(|e| syn::Error::new(e.span(), "expected a path or a system's name"))?;
        let mut dir = "model".to_string();
        if !input.is_empty() {
            input.parse::<Token![,]>()?;
            let key: Ident = input.parse()?;
            if key != "dir" {
                return Err(syn::Error::new(
                    key.span(),
                    format!("unknown option `{key}`: expected dir"),
                ));
            }
            input.parse::<Token![=]>()?;
            dir = input.parse::<LitStr>()?.value();
            if !input.is_empty() {
                input.parse::<Token![,]>()?;
            }
        }
        if !input.is_empty() {
            return Err(input.error("unexpected tokens after the options"));
        }
        Ok(MetaArgs {
            path: LitStr::new(&format!("{dir}/{name}.json"), name.span()),
        })
    }
}

fn expand_meta(input: TokenStream) -> syn::Result<TokenStream> {
    let MetaArgs { path: lit } = syn::parse2(input)?;
    let (path, model) = read_model(&lit)?;
    let table = idapbc_codegen::meta::Meta::of(&model).tokens();
    let abs = std::fs::canonicalize(&path).unwrap_or(path);
    let abs = LitStr::new(&abs.to_string_lossy(), lit.span());
    Ok(quote! {{
        // Cargo rebuilds the crate when an `include_bytes!`'d file changes.
        const _: &[u8] = include_bytes!(#abs);
        #table
    }})
}

/// The file at `lit` (relative to the crate's manifest), read and parsed.
fn read_model(lit: &LitStr) -> syn::Result<(PathBuf, idapbc_codegen::Model)> {
    let rel = lit.value();
    let base = std::env::var_os("IDAPBC_DERIVE_MANIFEST_DIR")
        .or_else(|| std::env::var_os("CARGO_MANIFEST_DIR"))
        .map(PathBuf::from)
        .unwrap_or_default();
    let path = base.join(&rel);
    let bytes = std::fs::read(&path).map_err(|e| {
        syn::Error::new(
            lit.span(),
            format!("cannot read the model `{rel}` (relative to CARGO_MANIFEST_DIR): {e}"),
        )
    })?;
    let model = parse(&bytes)
        .map_err(|e| syn::Error::new(lit.span(), format!("`{rel}` is not a valid model: {e}")))?;
    Ok((path, model))
}

/// A list `[a, b, …]` and the span of its brackets.
struct NameList {
    span: Span,
    names: Vec<Ident>,
}

impl Parse for NameList {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let content;
        let bracket = bracketed!(content in input);
        let names: Punctuated<Ident, Token![,]> =
            content.parse_terminated(syn::ext::IdentExt::parse_any, Token![,])?;
        Ok(NameList {
            span: bracket.span.join(),
            names: names.into_iter().collect(),
        })
    }
}

#[derive(Default)]
struct Args {
    path: Option<LitStr>,
    float: Option<Float>,
    math: Option<Math>,
    identities: Option<Identities>,
    functions: Option<NameList>,
    params: Option<NameList>,
}

const OPTIONS: &str = "float, math, identities, functions, params";

fn one_of<T: Copy>(id: &Ident, what: &str, choices: &[(&str, T)]) -> syn::Result<T> {
    let s = id.to_string();
    choices
        .iter()
        .find(|(n, _)| *n == s)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = choices.iter().map(|(n, _)| *n).collect();
            syn::Error::new(
                id.span(),
                format!("unknown {what} `{s}`: expected one of {}", names.join(", ")),
            )
        })
}

impl Parse for Args {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let mut args = Args::default();
        if input.is_empty() {
            return Err(
                input.error("expected the path of a model JSON, e.g. model!(\"model/uips.json\")")
            );
        }
        // A bare name stands for the registry's file of that system (the controller crate's
        // systems list names each system once): `model!(iwp)` is `model!("model/iwp.json")`.
        args.path = Some(if input.peek(Ident) && !input.peek2(Token![=]) {
            let name: Ident = input.parse()?;
            LitStr::new(&format!("model/{name}.json"), name.span())
        } else {
            input.parse()?
        });
        while !input.is_empty() {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            let key: Ident = syn::ext::IdentExt::parse_any(input)?;
            input.parse::<Token![=]>()?;
            let dup = || syn::Error::new(key.span(), format!("option `{key}` given twice"));
            match key.to_string().as_str() {
                "float" => {
                    let v: Ident = input.parse()?;
                    let f = one_of(
                        &v,
                        "float type",
                        &[("f64", Float::F64), ("f32", Float::F32)],
                    )?;
                    if args.float.replace(f).is_some() {
                        return Err(dup());
                    }
                }
                "math" => {
                    let v: Ident = syn::ext::IdentExt::parse_any(input)?;
                    let m = one_of(
                        &v,
                        "math backend",
                        &[
                            ("libm", Math::Libm),
                            ("std", Math::Std),
                            ("kernels", Math::Kernels),
                        ],
                    )?;
                    if args.math.replace(m).is_some() {
                        return Err(dup());
                    }
                }
                "identities" => {
                    let v: Ident = syn::ext::IdentExt::parse_any(input)?;
                    let i = one_of(
                        &v,
                        "identities level",
                        &[
                            ("exact", Identities::Exact),
                            ("relaxed", Identities::Relaxed),
                            ("none", Identities::None),
                        ],
                    )?;
                    if args.identities.replace(i).is_some() {
                        return Err(dup());
                    }
                }
                "functions" => {
                    if args.functions.replace(input.parse()?).is_some() {
                        return Err(dup());
                    }
                }
                "params" => {
                    if args.params.replace(input.parse()?).is_some() {
                        return Err(dup());
                    }
                }
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!("unknown option `{other}`: expected one of {OPTIONS}"),
                    ))
                }
            }
        }
        Ok(args)
    }
}

fn push_error(acc: &mut Option<syn::Error>, e: syn::Error) {
    match acc {
        Some(a) => a.combine(e),
        None => *acc = Some(e),
    }
}

fn expand(input: TokenStream) -> syn::Result<TokenStream> {
    let args: Args = syn::parse2(input)?;
    let Some(lit) = args.path else {
        return Err(syn::Error::new(Span::call_site(), "expected a path"));
    };
    let rel = lit.value();
    let (path, model) = read_model(&lit)?;

    let mut errors = None;
    if let Some(list) = &args.params {
        check_params(&model, list, &rel, &mut errors);
    }
    let mut selected = None;
    if let Some(list) = &args.functions {
        let mut names: Vec<String> = Vec::with_capacity(list.names.len());
        for id in &list.names {
            let s = id.to_string();
            if model.function(&s).is_none() {
                let all: Vec<&str> = model.functions.iter().map(|f| f.name.as_str()).collect();
                push_error(
                    &mut errors,
                    syn::Error::new(
                        id.span(),
                        format!("unknown function `{s}`: `{rel}` has {}", all.join(", ")),
                    ),
                );
            } else if names.contains(&s) {
                push_error(
                    &mut errors,
                    syn::Error::new(id.span(), format!("function `{s}` listed twice")),
                );
            }
            names.push(s);
        }
        selected = Some(names);
    }
    if let Some(e) = errors {
        return Err(e);
    }

    let opts = CompileOptions {
        passes: PassOptions {
            identities: args.identities.unwrap_or_default(),
            ..PassOptions::default()
        },
        functions: selected,
    };
    let float = args.float.unwrap_or_default();
    let emit = EmitOptions {
        float,
        math: args.math.unwrap_or(Math::default_for(float)),
    };
    let generated = compile(&model, &opts)
        .and_then(|program| emit_tokens(&program, &emit))
        .map_err(|e| syn::Error::new(lit.span(), format!("`{rel}`: {e}")))?;

    // Cargo rebuilds the crate when an `include_bytes!`'d file changes.
    let abs = std::fs::canonicalize(&path).unwrap_or(path);
    let abs = abs.to_string_lossy();
    let abs = LitStr::new(&abs, lit.span());
    Ok(quote! {
        const _: &[u8] = include_bytes!(#abs);
        #generated
    })
}

fn check_params(
    model: &idapbc_codegen::Model,
    list: &NameList,
    rel: &str,
    errors: &mut Option<syn::Error>,
) {
    let json: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
    let all = json.join(", ");
    let mut order_reported = false;
    for (i, id) in list.names.iter().enumerate() {
        let s = id.to_string();
        if !json.contains(&s.as_str()) {
            push_error(
                errors,
                syn::Error::new(
                    id.span(),
                    format!("`{rel}` has no parameter `{s}`; its parameters are: {all}"),
                ),
            );
        } else if json.get(i) != Some(&s.as_str()) && !order_reported {
            order_reported = true;
            let expected = json.get(i).copied().unwrap_or("");
            push_error(
                errors,
                syn::Error::new(
                    id.span(),
                    format!(
                        "parameter `{s}` out of order: `{rel}` has `{expected}` at position {i}; \
                         its parameters are: {all}"
                    ),
                ),
            );
        }
    }
    let missing: Vec<&str> = json
        .iter()
        .filter(|n| !list.names.iter().any(|id| id == *n))
        .copied()
        .collect();
    if !missing.is_empty() {
        push_error(
            errors,
            syn::Error::new(
                list.span,
                format!(
                    "`params` misses {} of `{rel}`: the list must name every parameter, in the \
                     JSON order: {all}",
                    missing
                        .iter()
                        .map(|m| format!("`{m}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::expand;
    use quote::quote;

    #[test]
    fn the_expansion_includes_the_json_so_that_cargo_rebuilds() {
        let out = expand(quote!("../codegen/tests/fixtures/tiny.json"))
            .unwrap()
            .to_string();
        let abs = std::fs::canonicalize(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../codegen/tests/fixtures/tiny.json"),
        )
        .unwrap();
        let needle = format!("include_bytes ! ({:?})", abs.to_string_lossy());
        assert!(out.starts_with("const _ : & [u8] ="), "{}", &out[..80]);
        assert!(out.contains(&needle), "{needle}");
        assert!(out.contains("pub struct Params"));
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        let cases = [
            quote!(),
            quote!(42),
            quote!("x.json" "y.json"),
            quote!("../codegen/tests/fixtures/tiny.json", float),
            quote!("../codegen/tests/fixtures/tiny.json", float = ),
            quote!("../codegen/tests/fixtures/tiny.json", functions = scale),
            quote!("../codegen/tests/fixtures/tiny.json", functions = [1, 2]),
            quote!("../codegen/tests/fixtures/tiny.json", params = []),
            quote!("../codegen/tests/fixtures/tiny.json",,),
            quote!("/"),
            quote!(""),
        ];
        for c in cases {
            let text = c.to_string();
            assert!(expand(c).is_err(), "{text}");
        }
        // A trailing comma is fine.
        assert!(expand(quote!("../codegen/tests/fixtures/tiny.json",)).is_ok());
    }
}
