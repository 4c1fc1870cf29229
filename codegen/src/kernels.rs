//! Float-only math kernels for [`Math::Kernels`](crate::Math::Kernels), the default math of
//! f32 code.
//!
//! The `libm` crate's `sinf`, `cosf` and `sincosf` evaluate in `f64` (musl's design); on an
//! FPU without double precision (Cortex-M4F) every such operation is a soft-double call. The
//! kernels in [`f32`] use `f32` and integer operations only. The generated file gets a
//! private module `kernels` holding the items of [`f32`] that its per-step functions call
//! (and what those need), copied from the same source that this crate compiles and that
//! `codegen/kernel-tests` tests on every f32 of each domain (`docs/kernels.md`: domains and
//! ulp bounds).
//!
//! | op | kernel |
//! |---|---|
//! | `sin` and `cos` of one argument | [`f32::sincos`] |
//! | `sin`, `cos` alone | [`f32::sin`], [`f32::cos`] (the same bits as `sincos`) |
//! | `log` | [`f32::log`] |
//! | `atan` | [`f32::atan`] |
//! | `log1p` | [`f32::log1p`] (from [`f32::log`]) |
//! | `asinh`, `acosh`, `atanh` | [`f32::asinh`], [`f32::acosh`], [`f32::atanh`] (from `log`, `log1p`) |
//! | `hypot` | [`f32::hypot`] (`libm`'s `hypotf` computes in `f64`) |
//!
//! Every other math op falls back to `libm` (its f32 function; `docs/kernels.md` says which of
//! those are float-only). The kernels' square roots are `libm`'s `sqrtf` (float-only). The hoisted values (computed in f64 once, in `Model::new`)
//! always use `libm`; f64 code with [`Math::Kernels`](crate::Math::Kernels) is refused
//! ([`Error::KernelsNeedF32`](crate::Error::KernelsNeedF32)).

use std::collections::BTreeSet;

use proc_macro2::{Ident, TokenStream, TokenTree};
use quote::{format_ident, quote};

use crate::emit::{EmitOptions, Float, Math};
use crate::error::Error;
use crate::ir::{BinOp, Node, UnOp};
use crate::Program;

// The same lints as the module emitted into generated files (`module` below): the constants are
// exact splits and fitted coefficients written to the last digit, and the comparisons are
// negated on purpose (a NaN takes the branch).
#[allow(
    clippy::excessive_precision,
    clippy::unreadable_literal,
    clippy::neg_cmp_op_on_partial_ord,
    clippy::approx_constant
)]
pub mod f32;

/// The source of [`f32`], copied into generated files.
const SOURCE: &str = include_str!("kernels/f32.rs");

/// The name of the generated module.
const MODULE: &str = "kernels";

/// Whether the kernels replace `libm` for this float and math.
pub fn active(float: Float, math: Math) -> bool {
    float == Float::F32 && math == Math::Kernels
}

/// The kernel of a unary op, if there is one.
pub fn unary(op: UnOp) -> Option<&'static str> {
    match op {
        UnOp::Sin => Some("sin"),
        UnOp::Cos => Some("cos"),
        UnOp::Log => Some("log"),
        UnOp::Atan => Some("atan"),
        UnOp::Log1p => Some("log1p"),
        UnOp::Asinh => Some("asinh"),
        UnOp::Acosh => Some("acosh"),
        UnOp::Atanh => Some("atanh"),
        _ => None,
    }
}

/// The kernel of a binary op, if there is one.
pub fn binary(op: BinOp) -> Option<&'static str> {
    match op {
        BinOp::Hypot => Some("hypot"),
        _ => None,
    }
}

/// The fused kernel of a `sin` and a `cos` of one argument.
pub const SINCOS: &str = "sincos";

/// The call `kernels::<name>(a)`.
pub(crate) fn call(name: &str, a: TokenStream) -> TokenStream {
    let m = format_ident!("{}", MODULE);
    let f = format_ident!("{}", name);
    quote!(#m::#f(#a))
}

/// The call `kernels::<name>(a, b)`.
pub(crate) fn call2(name: &str, a: TokenStream, b: TokenStream) -> TokenStream {
    let m = format_ident!("{}", MODULE);
    let f = format_ident!("{}", name);
    quote!(#m::#f(#a, #b))
}

/// The kernels the per-step functions of `program` call, as [`crate::emit`] emits them.
pub fn used(program: &Program, opts: &EmitOptions) -> BTreeSet<&'static str> {
    let mut out = BTreeSet::new();
    if !active(opts.float, opts.math) {
        return out;
    }
    for f in &program.functions {
        let roots = f.outputs.iter().flat_map(|o| o.nodes.iter().copied());
        let live = crate::passes::dce::live(&f.graph, roots);
        let paired: BTreeSet<_> = crate::emit::sin_cos_pairs(&f.graph, &live)
            .into_iter()
            .flat_map(|(s, c)| [s, c])
            .collect();
        for (id, n) in f.graph.iter() {
            if !live.get(id.index()).copied().unwrap_or(false) {
                continue;
            }
            match n {
                Node::Unary(op, _) => {
                    if let Some(k) = unary(*op) {
                        out.insert(if paired.contains(&id) { SINCOS } else { k });
                    }
                }
                Node::Binary(op, _, _) => {
                    if let Some(k) = binary(*op) {
                        out.insert(k);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// The module `kernels` with the kernels `program` calls and everything they need, or
/// nothing when it calls none.
pub(crate) fn module(program: &Program, opts: &EmitOptions) -> Result<TokenStream, Error> {
    let roots = used(program, opts);
    if roots.is_empty() {
        return Ok(quote!());
    }
    let items = items_for(roots.iter().copied())?;
    let m = format_ident!("{}", MODULE);
    Ok(quote! {
        /// Float-only math kernels (f32 and integer operations only; domains and ulp bounds in
        /// `docs/kernels.md` of idapbc). Copied from `idapbc-codegen`'s `kernels/f32.rs`.
        #[allow(
            dead_code,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::neg_cmp_op_on_partial_ord,
            clippy::approx_constant,
            clippy::cast_possible_truncation,
            clippy::cast_possible_wrap,
            clippy::cast_sign_loss,
            clippy::cast_precision_loss
        )]
        mod #m {
            #(#items)*
        }
    })
}

/// The items of the kernel source named in `roots` and, transitively, every item they
/// mention, in source order.
pub fn items_for<'a>(roots: impl IntoIterator<Item = &'a str>) -> Result<Vec<syn::Item>, Error> {
    let file: syn::File = syn::parse_str(SOURCE).map_err(|e| Error::Internal {
        path: ".".into(),
        message: format!("kernel source does not parse: {e}"),
    })?;
    let named: Vec<(String, syn::Item)> = file
        .items
        .into_iter()
        .filter_map(|it| item_name(&it).map(|n| (n, it)))
        .collect();
    let mut want: BTreeSet<String> = BTreeSet::new();
    let mut todo: Vec<String> = roots.into_iter().map(str::to_owned).collect();
    while let Some(n) = todo.pop() {
        if !want.insert(n.clone()) {
            continue;
        }
        let Some((_, item)) = named.iter().find(|(m, _)| *m == n) else {
            return Err(Error::Internal {
                path: ".".into(),
                message: format!("no kernel item `{n}`"),
            });
        };
        let mut idents = BTreeSet::new();
        collect_idents(quote!(#item), &mut idents);
        for i in idents {
            let s = i.to_string();
            if s != n && named.iter().any(|(m, _)| *m == s) && !want.contains(&s) {
                todo.push(s);
            }
        }
    }
    Ok(named
        .into_iter()
        .filter(|(n, _)| want.contains(n))
        .map(|(_, it)| it)
        .collect())
}

fn item_name(item: &syn::Item) -> Option<String> {
    match item {
        syn::Item::Fn(f) => Some(f.sig.ident.to_string()),
        syn::Item::Const(c) => Some(c.ident.to_string()),
        _ => None,
    }
}

fn collect_idents(ts: TokenStream, out: &mut BTreeSet<Ident>) {
    for t in ts {
        match t {
            TokenTree::Ident(i) => {
                out.insert(i);
            }
            TokenTree::Group(g) => collect_idents(g.stream(), out),
            _ => {}
        }
    }
}
