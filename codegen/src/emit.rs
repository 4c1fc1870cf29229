//! Emission: a [`Program`] to Rust tokens (through `quote`/`proc-macro2`), and to a formatted
//! file (through `syn::File` and `prettyplease`).
//!
//! The emitted code uses no heap, no indexing, no `unwrap` and no `unsafe`; with
//! [`Math::Libm`] it needs nothing but `core` and the `libm` crate. Its shape (the generated
//! API) is documented in the crate root.
//!
//! A `sin` and a `cos` of the same argument are emitted as one `sincos` call
//! ([`sin_cos_pairs`]): one argument reduction instead of two, and the same bits.
//! With [`Math::Kernels`] (f32) the math calls go to the float-only kernels of
//! [`crate::kernels`], emitted at the end of the file as a private module `kernels`.

use std::str::FromStr;

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use crate::error::Error;
use crate::ir::{BinOp, Constraint, Function, Graph, Id, Node, ParamKind, UnOp};
use crate::Program;

/// The float type of the generated code.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default, Hash)]
pub enum Float {
    /// `f64` (the default).
    #[default]
    F64,
    /// `f32`: parameters, constants, inputs, outputs and per-step arithmetic in `f32`;
    /// the hoisted values are computed in `f64` and then rounded to `f32`.
    F32,
}

/// Where the math functions come from.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default, Hash)]
pub enum Math {
    /// The `libm` crate: `no_std` (the default of f64 code).
    #[default]
    Libm,
    /// The inherent `f64`/`f32` methods of `std`.
    Std,
    /// f32 only: the float-only kernels of [`crate::kernels`] for `sin`, `cos`, `log` and
    /// `atan`, emitted into the file as a private module (the default of f32 code, see
    /// [`Math::default_for`]); every other op, all f64 code and the hoisted values use `libm`.
    Kernels,
}

impl FromStr for Float {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f64" => Ok(Float::F64),
            "f32" => Ok(Float::F32),
            _ => Err(format!("unknown float type {s:?} (expected f64 or f32)")),
        }
    }
}

impl FromStr for Math {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "libm" => Ok(Math::Libm),
            "std" => Ok(Math::Std),
            "kernels" => Ok(Math::Kernels),
            _ => Err(format!(
                "unknown math backend {s:?} (expected libm, std or kernels)"
            )),
        }
    }
}

impl Float {
    /// `"f64"` or `"f32"`.
    pub fn name(self) -> &'static str {
        match self {
            Float::F64 => "f64",
            Float::F32 => "f32",
        }
    }
}

impl Math {
    /// `"libm"`, `"std"` or `"kernels"`.
    pub fn name(self) -> &'static str {
        match self {
            Math::Libm => "libm",
            Math::Std => "std",
            Math::Kernels => "kernels",
        }
    }

    /// The math used when none is asked for: [`Math::Kernels`] for f32 (so that f32 code has
    /// no f64 operation per step), [`Math::Libm`] for f64.
    pub fn default_for(float: Float) -> Math {
        match float {
            Float::F64 => Math::Libm,
            Float::F32 => Math::Kernels,
        }
    }
}

/// Emission options.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default, Hash)]
pub struct EmitOptions {
    /// The float type.
    pub float: Float,
    /// The math backend.
    pub math: Math,
}

/// The version of this generator, named in the header of every generated file.
pub const GENERATOR_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Lints that generated code may trip and that say nothing about it: names keep the JSON's
/// case, a function need not read every declared input, and straight-line arithmetic with
/// literals from CasADi trips a few style lints.
fn allows() -> TokenStream {
    quote! {
        #[allow(
            non_snake_case,
            non_camel_case_types,
            unused_variables,
            clippy::approx_constant,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::let_and_return,
            clippy::too_many_arguments,
            clippy::too_many_lines,
            clippy::eq_op,
            clippy::many_single_char_names,
            clippy::similar_names,
            clippy::doc_markdown,
            clippy::cast_possible_truncation
        )]
    }
}

/// The allows a type definition needs (names only).
fn allow_names() -> TokenStream {
    quote!(#[allow(non_snake_case, non_camel_case_types, clippy::doc_markdown)])
}

fn float_ty(f: Float) -> TokenStream {
    match f {
        Float::F64 => quote!(f64),
        Float::F32 => quote!(f32),
    }
}

/// A literal for `v` in type `f`: the shortest decimal that reads back as the same value
/// (for f32, the same f32 as `v as f32`). Negative numbers get a leading `-` token.
fn literal(v: f64, f: Float) -> Result<TokenStream, Error> {
    let ty = float_ty(f);
    let (text, neg, finite) = match f {
        Float::F64 => (
            format!("{:?}", v.abs()),
            v.is_sign_negative(),
            v.is_finite(),
        ),
        Float::F32 => {
            let x = v as f32;
            (
                format!("{:?}", x.abs()),
                x.is_sign_negative(),
                x.is_finite(),
            )
        }
    };
    if !finite {
        return Ok(if text.contains("NaN") {
            quote!(#ty::NAN)
        } else if neg {
            quote!(#ty::NEG_INFINITY)
        } else {
            quote!(#ty::INFINITY)
        });
    }
    let lit = Literal::from_str(&text).map_err(|e| Error::Internal {
        path: ".".into(),
        message: format!("float literal {text:?}: {e}"),
    })?;
    Ok(if neg { quote!(-#lit) } else { quote!(#lit) })
}

fn ident(name: &str) -> Result<Ident, Error> {
    // Names were checked by the boundary; this is a second line of defence against a panic.
    let ok = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        syn::parse_str::<Ident>(name).map_err(|_| Error::InvalidName {
            path: ".".into(),
            name: name.into(),
            reason: "a Rust keyword",
        })
    } else {
        Err(Error::InvalidName {
            path: ".".into(),
            name: name.into(),
            reason: "not an identifier ([A-Za-z_][A-Za-z0-9_]*)",
        })
    }
}

/// A doc attribute; control characters are replaced by spaces.
fn doc(text: &str) -> TokenStream {
    let clean: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let s = format!(" {clean}");
    quote!(#[doc = #s])
}

/// The prefix of temporaries: `t`, unless a name of the model could clash with `t<digits>`.
fn temp_prefix(program: &Program) -> String {
    let names = || {
        program
            .model
            .inputs
            .iter()
            .map(|i| i.name.as_str())
            .chain(program.model.params.iter().map(|p| p.name.as_str()))
    };
    let mut prefix = String::from("t");
    loop {
        let clash = names().any(|n| {
            n.strip_prefix(prefix.as_str())
                .is_some_and(|rest| !rest.is_empty() && rest.chars().all(|c| c.is_ascii_digit()))
        });
        if !clash {
            return prefix;
        }
        prefix.insert(0, '_');
    }
}

/// How to read the leaves of a graph in one emitted context.
struct Ctx<'a> {
    program: &'a Program,
    /// The float type of this context's arithmetic.
    float: Float,
    math: Math,
    /// How a parameter is read (`self.params.k` or a local `k`).
    param: &'a dyn Fn(u32) -> Result<TokenStream, Error>,
    /// How a hoisted value is read.
    hoisted: &'a dyn Fn(u32) -> TokenStream,
    temp_prefix: &'a str,
}

impl Ctx<'_> {
    /// The operand for node `id` (a leaf's read, or the temporary of an operation).
    fn operand(
        &self,
        graph: &Graph,
        temps: &[Option<Ident>],
        id: Id,
    ) -> Result<TokenStream, Error> {
        if let Some(Some(t)) = temps.get(id.index()) {
            return Ok(quote!(#t));
        }
        match graph.get(id) {
            Some(Node::Const(c)) => literal(c.value(), self.float),
            Some(Node::Input(i)) => {
                let name = self
                    .program
                    .model
                    .inputs
                    .get(*i as usize)
                    .map(|d| d.name.as_str())
                    .unwrap_or("");
                let id = ident(name)?;
                Ok(quote!(#id))
            }
            Some(Node::Param(p)) => (self.param)(*p),
            Some(Node::Hoisted(h)) => Ok((self.hoisted)(*h)),
            _ => Err(Error::Internal {
                path: ".".into(),
                message: format!("no operand for node {id}"),
            }),
        }
    }

    fn call1(&self, op: UnOp, a: TokenStream) -> Result<TokenStream, Error> {
        if let Some(k) = crate::kernels::unary(op).filter(|_| self.kernels()) {
            return Ok(crate::kernels::call(k, a));
        }
        let ty = float_ty(self.float);
        let (libm, std) = match op {
            UnOp::Sqrt => ("sqrt", "sqrt"),
            UnOp::Exp => ("exp", "exp"),
            UnOp::Log => ("log", "ln"),
            UnOp::Sin => ("sin", "sin"),
            UnOp::Cos => ("cos", "cos"),
            UnOp::Tan => ("tan", "tan"),
            UnOp::Asin => ("asin", "asin"),
            UnOp::Acos => ("acos", "acos"),
            UnOp::Atan => ("atan", "atan"),
            UnOp::Sinh => ("sinh", "sinh"),
            UnOp::Cosh => ("cosh", "cosh"),
            UnOp::Tanh => ("tanh", "tanh"),
            UnOp::Fabs => ("fabs", "abs"),
            UnOp::Floor => ("floor", "floor"),
            UnOp::Ceil => ("ceil", "ceil"),
            op => {
                return Err(Error::Internal {
                    path: ".".into(),
                    message: format!("`{}` is not a math function", op.name()),
                })
            }
        };
        Ok(match self.math {
            Math::Libm | Math::Kernels => {
                let f = self.libm_name(libm);
                quote!(::libm::#f(#a))
            }
            Math::Std => {
                let f = format_ident!("{}", std);
                quote!(#ty::#f(#a))
            }
        })
    }

    /// Whether this context calls the float-only kernels ([`Math::Kernels`] in f32).
    fn kernels(&self) -> bool {
        crate::kernels::active(self.float, self.math)
    }

    fn libm_name(&self, base: &str) -> Ident {
        match self.float {
            Float::F64 => format_ident!("{}", base),
            Float::F32 => format_ident!("{}f", base),
        }
    }

    fn call2(&self, libm: &str, std: &str, a: TokenStream, b: TokenStream) -> TokenStream {
        let ty = float_ty(self.float);
        match self.math {
            Math::Libm | Math::Kernels => {
                let f = self.libm_name(libm);
                quote!(::libm::#f(#a, #b))
            }
            Math::Std => {
                let f = format_ident!("{}", std);
                quote!(#ty::#f(#a, #b))
            }
        }
    }

    /// The expression of operation node `n`.
    fn expr(&self, graph: &Graph, temps: &[Option<Ident>], n: &Node) -> Result<TokenStream, Error> {
        let one = literal(1.0, self.float)?;
        let zero = literal(0.0, self.float)?;
        let bool01 = |cond: TokenStream| quote!(if #cond { #one } else { #zero });
        Ok(match *n {
            Node::Unary(op, a) => {
                let a_is_neg_const =
                    matches!(graph.get(a), Some(Node::Const(c)) if c.value().is_sign_negative());
                let a = self.operand(graph, temps, a)?;
                match op {
                    UnOp::Neg if a_is_neg_const => quote!(-(#a)),
                    UnOp::Neg => quote!(-#a),
                    UnOp::Sq => quote!(#a * #a),
                    UnOp::Twice => quote!(#a + #a),
                    UnOp::Inv => quote!(#one / #a),
                    UnOp::Sign => {
                        let m1 = literal(-1.0, self.float)?;
                        quote!(if #a < #zero { #m1 } else if #a > #zero { #one } else { #a })
                    }
                    UnOp::Not => bool01(quote!(#a == #zero)),
                    op => self.call1(op, a)?,
                }
            }
            Node::Binary(op, a, b) => {
                let a = self.operand(graph, temps, a)?;
                let b = self.operand(graph, temps, b)?;
                match op {
                    BinOp::Add => quote!(#a + #b),
                    BinOp::Sub => quote!(#a - #b),
                    BinOp::Mul => quote!(#a * #b),
                    BinOp::Div => quote!(#a / #b),
                    BinOp::Pow | BinOp::ConstPow => self.call2("pow", "powf", a, b),
                    BinOp::Atan2 => self.call2("atan2", "atan2", a, b),
                    BinOp::Fmin => self.call2("fmin", "min", a, b),
                    BinOp::Fmax => self.call2("fmax", "max", a, b),
                    BinOp::Fmod => match self.math {
                        Math::Libm | Math::Kernels => self.call2("fmod", "fmod", a, b),
                        Math::Std => quote!(#a % #b),
                    },
                    BinOp::Copysign => self.call2("copysign", "copysign", a, b),
                    BinOp::Lt => bool01(quote!(#a < #b)),
                    BinOp::Le => bool01(quote!(#a <= #b)),
                    BinOp::Eq => bool01(quote!(#a == #b)),
                    BinOp::Ne => bool01(quote!(#a != #b)),
                    BinOp::And => bool01(quote!(#a != #zero && #b != #zero)),
                    BinOp::Or => bool01(quote!(#a != #zero || #b != #zero)),
                    BinOp::IfElseZero => quote!(if #a != #zero { #b } else { #zero }),
                }
            }
            _ => {
                return Err(Error::Internal {
                    path: ".".into(),
                    message: "leaf given as an operation".into(),
                })
            }
        })
    }

    /// `sincos(a)` (libm) or `T::sin_cos(a)` (std): `(sin a, cos a)` in one call.
    fn sincos(&self, a: TokenStream) -> TokenStream {
        if self.kernels() {
            return crate::kernels::call(crate::kernels::SINCOS, a);
        }
        let ty = float_ty(self.float);
        match self.math {
            Math::Libm | Math::Kernels => {
                let f = self.libm_name("sincos");
                quote!(::libm::#f(#a))
            }
            Math::Std => quote!(#ty::sin_cos(#a)),
        }
    }

    /// `let` statements for the operations of `graph` that `roots` need, in order. Returns
    /// the statements and, per node, the temporary that holds it.
    ///
    /// A live `sin(a)` and a live `cos(a)` of the same `a` become one
    /// `let (ts, tc) = sincos(a);` at the place of the first ([`sin_cos_pairs`]).
    fn lets(
        &self,
        graph: &Graph,
        roots: &[Id],
    ) -> Result<(Vec<TokenStream>, Vec<Option<Ident>>), Error> {
        let live = crate::passes::dce::live(graph, roots.iter().copied());
        let ty = float_ty(self.float);
        let mut pair_of: std::collections::HashMap<Id, (Id, Id)> = std::collections::HashMap::new();
        for (s, c) in sin_cos_pairs(graph, &live) {
            pair_of.insert(s, (s, c));
            pair_of.insert(c, (s, c));
        }
        let mut temps: Vec<Option<Ident>> = vec![None; graph.len()];
        let mut stmts = Vec::new();
        let mut k = 0usize;
        for (id, n) in graph.iter() {
            if n.is_leaf() || !live[id.index()] || temps[id.index()].is_some() {
                continue;
            }
            if let (Some(&(s, c)), Node::Unary(_, a)) = (pair_of.get(&id), n) {
                let a = self.operand(graph, &temps, *a)?;
                let ts = format_ident!("{}{}", self.temp_prefix, k);
                let tc = format_ident!("{}{}", self.temp_prefix, k + 1);
                k += 2;
                let call = self.sincos(a);
                stmts.push(quote!(let (#ts, #tc): (#ty, #ty) = #call;));
                temps[s.index()] = Some(ts);
                temps[c.index()] = Some(tc);
                continue;
            }
            let e = self.expr(graph, &temps, n)?;
            let t = format_ident!("{}{}", self.temp_prefix, k);
            k += 1;
            stmts.push(quote!(let #t: #ty = #e;));
            temps[id.index()] = Some(t);
        }
        Ok((stmts, temps))
    }
}

/// The `(sin a, cos a)` pairs of live nodes with the same argument `a`, which the emitter
/// computes with one `sincos` call (libm's `sincos`/`sincosf` return the same bits as its
/// `sin`/`cos` and `sinf`/`cosf`: they share the argument reduction and the kernels; std's
/// `sin_cos` is `(sin, cos)`). In graph order of the `sin` node.
pub fn sin_cos_pairs(graph: &Graph, live: &[bool]) -> Vec<(Id, Id)> {
    let mut sin_of: std::collections::HashMap<Id, Id> = std::collections::HashMap::new();
    let mut cos_of: std::collections::HashMap<Id, Id> = std::collections::HashMap::new();
    for (id, n) in graph.iter() {
        if !live.get(id.index()).copied().unwrap_or(false) {
            continue;
        }
        match *n {
            Node::Unary(UnOp::Sin, a) => {
                sin_of.entry(a).or_insert(id);
            }
            Node::Unary(UnOp::Cos, a) => {
                cos_of.entry(a).or_insert(id);
            }
            _ => {}
        }
    }
    let mut pairs: Vec<(Id, Id)> = sin_of
        .iter()
        .filter_map(|(a, &s)| cos_of.get(a).map(|&c| (s, c)))
        .collect();
    pairs.sort_unstable();
    pairs
}

fn shape_ty(rows: u32, cols: u32, ty: &TokenStream) -> TokenStream {
    let r = Literal::usize_unsuffixed(rows as usize);
    let c = Literal::usize_unsuffixed(cols as usize);
    match (rows, cols) {
        (1, 1) => quote!(#ty),
        (_, 1) => quote!([#ty; #r]),
        _ => quote!([[#ty; #c]; #r]),
    }
}

fn shape_value(rows: u32, cols: u32, entries: &[TokenStream]) -> TokenStream {
    match (rows, cols) {
        (1, 1) => entries.first().cloned().unwrap_or_default(),
        (_, 1) => quote!([#(#entries),*]),
        _ => {
            let rows_ts = entries
                .chunks(cols.max(1) as usize)
                .map(|row| quote!([#(#row),*]));
            quote!([#(#rows_ts),*])
        }
    }
}

fn out_struct_name(f: &Function) -> Result<Ident, Error> {
    ident(&format!("{}Out", f.name))
}

fn return_type(f: &Function, ty: &TokenStream) -> Result<TokenStream, Error> {
    match f.outputs.as_slice() {
        [o] => Ok(shape_ty(o.rows, o.cols, ty)),
        _ => {
            let s = out_struct_name(f)?;
            Ok(quote!(#s))
        }
    }
}

fn emit_params(program: &Program, ty: &TokenStream, float: Float) -> Result<TokenStream, Error> {
    let allow = allows();
    let names_allow = allow_names();
    let model = &program.model;
    let mut fields = Vec::new();
    let mut defaults = Vec::new();
    let mut names = Vec::new();
    let mut reads = Vec::new();
    let mut checks = Vec::new();
    for p in &model.params {
        let id = ident(&p.name)?;
        let kind = match p.kind {
            ParamKind::Physical => "physical",
            ParamKind::Gain => "gain",
        };
        let d = doc(&format!(
            "{} [{}] ({kind}; default {:?}).",
            p.doc, p.unit, p.default
        ));
        fields.push(quote!(#d pub #id: #ty,));
        let v = literal(p.default, float)?;
        defaults.push(quote!(#id: #v,));
        let name = p.name.as_str();
        names.push(quote!(#name));
        reads.push(quote!(self.#id));
        let zero = literal(0.0, float)?;
        let ok = match p.constraint {
            Constraint::Positive => quote!(self.#id.is_finite() && self.#id > #zero),
            Constraint::Nonnegative => quote!(self.#id.is_finite() && self.#id >= #zero),
            Constraint::Any => quote!(self.#id.is_finite()),
        };
        let req = p.constraint.requirement();
        checks.push(quote! {
            if !(#ok) {
                return Err(InvalidParam { name: #name, value: self.#id, requirement: #req });
            }
        });
    }
    let n = Literal::usize_unsuffixed(model.params.len());
    let idents: Vec<Ident> = model
        .params
        .iter()
        .map(|p| ident(&p.name))
        .collect::<Result<_, _>>()?;
    let sdoc = doc(&format!(
        "The parameters of the `{}` model: physical constants and gains, one field per JSON \
         parameter, same names. `Params::DEFAULT` holds the JSON defaults.",
        model.name
    ));
    Ok(quote! {
        #sdoc
        #[derive(Clone, Copy, Debug, PartialEq)]
        #names_allow
        pub struct Params {
            #(#fields)*
        }

        #allow
        impl Params {
            /// The JSON defaults (the paper's simulation values).
            pub const DEFAULT: Params = Params { #(#defaults)* };
            /// The parameter names, in the JSON order.
            pub const NAMES: [&'static str; #n] = [#(#names),*];

            /// The values in the JSON order (the order of [`Params::NAMES`]).
            #[inline]
            #[must_use]
            pub const fn to_array(&self) -> [#ty; #n] {
                [#(#reads),*]
            }

            /// From values in the JSON order (the order of [`Params::NAMES`]).
            #[inline]
            #[must_use]
            pub const fn from_array(a: [#ty; #n]) -> Params {
                let [#(#idents),*] = a;
                Params { #(#idents),* }
            }

            /// Checks every parameter against its JSON `constraint` (finite; > 0 or >= 0 where
            /// the design declares it), in the JSON order, and names the first that fails.
            #[inline]
            pub fn validate(&self) -> Result<(), InvalidParam> {
                #(#checks)*
                Ok(())
            }
        }

        /// A parameter outside its admissible range, from [`Params::validate`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct InvalidParam {
            /// The parameter's name, as in the JSON and in [`Params`].
            pub name: &'static str,
            /// The value given.
            pub value: #ty,
            /// What it must be, e.g. `finite and > 0`.
            pub requirement: &'static str,
        }

        impl Default for Params {
            /// [`Params::DEFAULT`].
            #[inline]
            fn default() -> Self {
                Params::DEFAULT
            }
        }
    })
}

fn emit_hoisted(program: &Program, opts: &EmitOptions, prefix: &str) -> Result<TokenStream, Error> {
    let allow = allows();
    let names_allow = allow_names();
    let ty = float_ty(opts.float);
    let docs = crate::render::hoisted_docs(program);
    let mut fields = Vec::new();
    for (k, d) in docs.iter().enumerate() {
        let h = format_ident!("h{}", k);
        let d = doc(&format!("`{d}`"));
        fields.push(quote!(#d #h: #ty,));
    }
    // The prelude, in f64; parameters bound to locals of their own names.
    let model = &program.model;
    let used: Vec<u32> = {
        let mut v: Vec<u32> = program
            .prelude
            .nodes()
            .iter()
            .filter_map(|n| match n {
                Node::Param(p) => Some(*p),
                _ => None,
            })
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let mut names = Vec::new();
    let mut converts = Vec::new();
    for &p in &used {
        let name = model
            .params
            .get(p as usize)
            .map(|d| d.name.as_str())
            .unwrap_or("");
        let id = ident(name)?;
        if opts.float == Float::F32 {
            converts.push(quote!(let #id: f64 = f64::from(#id);));
        }
        names.push(id);
    }
    let binds = if names.is_empty() {
        quote!()
    } else {
        quote! {
            let Params { #(#names,)* .. } = *params;
            #(#converts)*
        }
    };
    let param_local = |p: u32| -> Result<TokenStream, Error> {
        let name = model
            .params
            .get(p as usize)
            .map(|d| d.name.as_str())
            .unwrap_or("");
        let id = ident(name)?;
        Ok(quote!(#id))
    };
    let no_hoisted = |_h: u32| quote!(::core::f64::NAN);
    let cx = Ctx {
        program,
        float: Float::F64,
        math: opts.math,
        param: &param_local,
        hoisted: &no_hoisted,
        temp_prefix: prefix,
    };
    let (stmts, temps) = cx.lets(&program.prelude, &program.hoisted)?;
    let mut inits = Vec::new();
    for (k, &id) in program.hoisted.iter().enumerate() {
        let h = format_ident!("h{}", k);
        let v = cx.operand(&program.prelude, &temps, id)?;
        inits.push(match opts.float {
            Float::F64 => quote!(#h: #v,),
            Float::F32 => quote!(#h: #v as f32,),
        });
    }
    let how = match opts.float {
        Float::F64 => "in f64",
        Float::F32 => "in f64, then rounded to f32",
    };
    let sdoc = doc(&format!(
        "The {} values that depend only on the parameters, computed once by [`Model::new`] \
         ({how}).",
        program.hoisted.len()
    ));
    Ok(quote! {
        #sdoc
        #[derive(Clone, Copy, Debug, PartialEq)]
        #names_allow
        struct Hoisted {
            #(#fields)*
        }

        #allow
        impl Hoisted {
            /// Computes the parameter-only values (hoisting).
            #[inline]
            fn new(params: &Params) -> Hoisted {
                #binds
                #(#stmts)*
                Hoisted { #(#inits)* }
            }
        }
    })
}

fn emit_function(
    program: &Program,
    f: &Function,
    opts: &EmitOptions,
    prefix: &str,
) -> Result<(TokenStream, TokenStream), Error> {
    let names_allow = allow_names();
    let ty = float_ty(opts.float);
    let model = &program.model;
    let name = ident(&f.name)?;
    let mut args = Vec::new();
    let mut arg_docs = Vec::new();
    for &g in &f.inputs {
        let d = model.inputs.get(g as usize);
        let n = d.map(|d| d.name.as_str()).unwrap_or("");
        let id = ident(n)?;
        args.push(quote!(#id: #ty));
        if let Some(d) = d {
            arg_docs.push(format!("`{}` [{}]: {}", d.name, d.unit, d.doc));
        }
    }
    let param_self = |p: u32| -> Result<TokenStream, Error> {
        let n = model
            .params
            .get(p as usize)
            .map(|d| d.name.as_str())
            .unwrap_or("");
        let id = ident(n)?;
        Ok(quote!(self.params.#id))
    };
    let hoisted_self = |h: u32| {
        let id = format_ident!("h{}", h);
        quote!(self.h.#id)
    };
    let cx = Ctx {
        program,
        float: opts.float,
        math: opts.math,
        param: &param_self,
        hoisted: &hoisted_self,
        temp_prefix: prefix,
    };
    let roots: Vec<Id> = f
        .outputs
        .iter()
        .flat_map(|o| o.nodes.iter().copied())
        .collect();
    let (stmts, temps) = cx.lets(&f.graph, &roots)?;
    let mut values = Vec::new();
    for o in &f.outputs {
        let entries = o
            .nodes
            .iter()
            .map(|&id| cx.operand(&f.graph, &temps, id))
            .collect::<Result<Vec<_>, _>>()?;
        values.push(shape_value(o.rows, o.cols, &entries));
    }
    let ret = return_type(f, &ty)?;
    let body_ret = match f.outputs.as_slice() {
        [_] => values.first().cloned().unwrap_or_default(),
        _ => {
            let s = out_struct_name(f)?;
            let fields = f
                .outputs
                .iter()
                .zip(&values)
                .map(|(o, v)| {
                    let id = ident(&o.name)?;
                    Ok(quote!(#id: #v))
                })
                .collect::<Result<Vec<_>, Error>>()?;
            quote!(#s { #(#fields),* })
        }
    };
    let shapes: Vec<String> = f
        .outputs
        .iter()
        .map(|o| format!("`{}` ({}×{})", o.name, o.rows, o.cols))
        .collect();
    let d1 = doc(&f.doc);
    let d2 = doc("");
    let d3 = doc(&format!(
        "Paper: {}. Role: {}. Returns {}.",
        f.equation,
        f.role.name(),
        shapes.join(", ")
    ));
    let dargs: Vec<TokenStream> = arg_docs.iter().map(|a| doc(&format!("- {a}"))).collect();
    let dargs_head = if dargs.is_empty() {
        quote!()
    } else {
        let h = doc("");
        let h2 = doc("Inputs:");
        quote!(#h #h2)
    };
    let method = quote! {
        #d1 #d2 #d3 #dargs_head #(#dargs)*
        #[inline]
        #[must_use]
        pub fn #name(&self #(, #args)*) -> #ret {
            #(#stmts)*
            #body_ret
        }
    };
    let out_struct = if f.outputs.len() > 1 {
        let s = out_struct_name(f)?;
        let fields = f
            .outputs
            .iter()
            .map(|o| {
                let id = ident(&o.name)?;
                let t = shape_ty(o.rows, o.cols, &ty);
                let d = doc(&format!("`{}`, {}×{}.", o.name, o.rows, o.cols));
                Ok(quote!(#d pub #id: #t,))
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let sd = doc(&format!(
            "The outputs of [`Model::{}`] ({}).",
            f.name, f.equation
        ));
        quote! {
            #sd
            #[derive(Clone, Copy, Debug, PartialEq)]
            #names_allow
            pub struct #s { #(#fields)* }
        }
    } else {
        quote!()
    };
    Ok((method, out_struct))
}

/// The generated code as tokens (what the `model!` macro expands to).
pub fn emit_tokens(program: &Program, opts: &EmitOptions) -> Result<TokenStream, Error> {
    let ty = float_ty(opts.float);
    let prefix = temp_prefix(program);
    let params = emit_params(program, &ty, opts.float)?;
    let hoisted = emit_hoisted(program, opts, &prefix)?;
    let mut methods = Vec::new();
    let mut structs = Vec::new();
    for f in &program.functions {
        let (m, s) = emit_function(program, f, opts, &prefix)?;
        methods.push(m);
        structs.push(s);
    }
    let kernels = crate::kernels::module(program, opts)?;
    let allow = allows();
    let mdoc = doc(&format!(
        "The `{}` model with its parameters set: holds the parameters and the {} hoisted \
         values, and evaluates each function of the JSON by a method of the same name.",
        program.model.name,
        program.hoisted.len()
    ));
    Ok(quote! {
        #params
        #hoisted

        #mdoc
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Model {
            params: Params,
            h: Hoisted,
        }

        impl Default for Model {
            /// The model with [`Params::DEFAULT`].
            #[inline]
            fn default() -> Self {
                Model::new(&Params::DEFAULT)
            }
        }

        #allow
        impl Model {
            /// Sets the parameters and computes the hoisted values.
            #[inline]
            #[must_use]
            pub fn new(params: &Params) -> Model {
                Model { params: *params, h: Hoisted::new(params) }
            }

            /// The parameters.
            #[inline]
            #[must_use]
            pub fn params(&self) -> &Params {
                &self.params
            }

            /// Changes the parameters (and recomputes the hoisted values).
            #[inline]
            pub fn set_params(&mut self, params: &Params) {
                *self = Model::new(params);
            }

            #(#methods)*
        }

        #(#structs)*

        #kernels
    })
}

/// The header of a generated file.
pub fn header(program: &Program, opts: &EmitOptions) -> String {
    format!(
        "// @generated by idapbc-codegen {GENERATOR_VERSION} from the idapbc-graph model `{}`\n\
         // (JSON sha256 {}), float {}, math {}.\n\
         // Do not edit: regenerate with\n\
         // `idapbc codegen --model <json> --float {} --math {}`.\n\n",
        program.model.name,
        program.model.sha256,
        opts.float.name(),
        opts.math.name(),
        opts.float.name(),
        opts.math.name(),
    )
}

/// The generated code as a formatted file: the header, then `prettyplease`'s rendering.
pub fn emit_file(program: &Program, opts: &EmitOptions) -> Result<String, Error> {
    let tokens = emit_tokens(program, opts)?;
    let file: syn::File = syn::parse2(tokens).map_err(|e| Error::Internal {
        path: ".".into(),
        message: format!("generated tokens do not parse: {e}"),
    })?;
    let mut out = header(program, opts);
    out.push_str(&prettyplease::unparse(&file));
    Ok(out)
}
