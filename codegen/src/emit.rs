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
use crate::interface::LawArg;
use crate::ir::{
    BinArith, BinKind, BinOp, Constraint, Function, Graph, Id, MathFn, Node, ParamId, ParamKind,
    Slot, StdMath, UnArith, UnKind, UnOp,
};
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
            clippy::cast_possible_truncation,
            clippy::match_single_binding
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

/// The f32 nearest `v` that is inside the closed interval on the side `toward`: `v` rounded
/// up when `toward` is `+1` (a lower bound), down when `-1` (an upper bound), so that an f32
/// guard never admits a value the f64 domain does not.
fn f32_inward(v: f64, toward: i8) -> f32 {
    let x = v as f32;
    let step = |x: f32, up: bool| -> f32 {
        // The next f32 up or down (x finite and not NaN here; a zero steps to the smallest
        // subnormal of the needed sign).
        if x == 0.0 {
            let tiny = f32::from_bits(1);
            return if up { tiny } else { -tiny };
        }
        let bits = x.to_bits();
        let away = (x > 0.0) == up;
        f32::from_bits(if away { bits + 1 } else { bits - 1 })
    };
    if !x.is_finite() || !v.is_finite() {
        return x;
    }
    match toward {
        t if t > 0 && f64::from(x) < v => step(x, true),
        t if t < 0 && f64::from(x) > v => step(x, false),
        _ => x,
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
    // The one `Internal` here, and it is external: proc-macro2's (or the compiler's) lexer
    // refusing a finite f64 as `{:?}` writes it, which it never does.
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

/// Text from the JSON, for a doc comment: `[` and `]` escaped, so that rustdoc does not take
/// `[m]` or `[1, 2]` for a link.
fn esc(text: &str) -> String {
    text.replace('[', "\\[").replace(']', "\\]")
}

/// A unit, for a doc comment: ` \[V\]`.
fn unit_doc(unit: &str) -> String {
    format!("\\[{}\\]", esc(unit))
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
    param: &'a dyn Fn(ParamId) -> Result<TokenStream, Error>,
    /// How a hoisted value is read.
    hoisted: &'a dyn Fn(Slot) -> TokenStream,
    temp_prefix: &'a str,
}

impl Ctx<'_> {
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

    /// A call of math function `m` on `args`.
    fn call(&self, m: MathFn, args: &[TokenStream]) -> TokenStream {
        let ty = float_ty(self.float);
        match (self.math, m.std) {
            (Math::Libm | Math::Kernels, _) | (Math::Std, StdMath::Libm) => {
                let f = self.libm_name(m.libm);
                quote!(::libm::#f(#(#args),*))
            }
            (Math::Std, StdMath::Method(name)) => {
                let f = format_ident!("{}", name);
                quote!(#ty::#f(#(#args),*))
            }
            (Math::Std, StdMath::Rem) => quote!(#(#args)%*),
        }
    }

    /// The expression of `op(a)`; `a_is_neg_const` when `a` is a negative constant.
    fn unary(&self, op: UnOp, a: &TokenStream, a_is_neg_const: bool) -> Result<TokenStream, Error> {
        let one = literal(1.0, self.float)?;
        let zero = literal(0.0, self.float)?;
        if let Some(k) = crate::kernels::unary(op).filter(|_| self.kernels()) {
            return Ok(crate::kernels::call(k, a.clone()));
        }
        Ok(match op.kind() {
            UnKind::Math(m) => self.call(m, core::slice::from_ref(a)),
            UnKind::Arith(UnArith::Neg) if a_is_neg_const => quote!(-(#a)),
            UnKind::Arith(UnArith::Neg) => quote!(-#a),
            UnKind::Arith(UnArith::Sq) => quote!(#a * #a),
            UnKind::Arith(UnArith::Twice) => quote!(#a + #a),
            UnKind::Arith(UnArith::Inv) => quote!(#one / #a),
            UnKind::Arith(UnArith::Sign) => {
                let m1 = literal(-1.0, self.float)?;
                quote!(if #a < #zero { #m1 } else if #a > #zero { #one } else { #a })
            }
            UnKind::Arith(UnArith::Not) => quote!(if #a == #zero { #one } else { #zero }),
        })
    }

    /// The expression of `op(a, b)`.
    fn binary(&self, op: BinOp, a: &TokenStream, b: &TokenStream) -> Result<TokenStream, Error> {
        let one = literal(1.0, self.float)?;
        let zero = literal(0.0, self.float)?;
        let bool01 = |cond: TokenStream| quote!(if #cond { #one } else { #zero });
        if let Some(k) = crate::kernels::binary(op).filter(|_| self.kernels()) {
            return Ok(crate::kernels::call2(k, a.clone(), b.clone()));
        }
        Ok(match op.kind() {
            BinKind::Math(m) => self.call(m, &[a.clone(), b.clone()]),
            BinKind::Arith(x) => match x {
                BinArith::Add => quote!(#a + #b),
                BinArith::Sub => quote!(#a - #b),
                BinArith::Mul => quote!(#a * #b),
                BinArith::Div => quote!(#a / #b),
                BinArith::Lt => bool01(quote!(#a < #b)),
                BinArith::Le => bool01(quote!(#a <= #b)),
                BinArith::Eq => bool01(quote!(#a == #b)),
                BinArith::Ne => bool01(quote!(#a != #b)),
                BinArith::And => bool01(quote!(#a != #zero && #b != #zero)),
                BinArith::Or => bool01(quote!(#a != #zero || #b != #zero)),
                BinArith::IfElseZero => quote!(if #a != #zero { #b } else { #zero }),
            },
        })
    }

    /// `sincos(a)` (libm) or `T::sin_cos(a)` (std): `(sin a, cos a)` in one call.
    fn sincos(&self, a: &TokenStream) -> TokenStream {
        if self.kernels() {
            return crate::kernels::call(crate::kernels::SINCOS, a.clone());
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

    /// `let` statements for the operations of `graph` that `roots` need, in order, and the
    /// operand (a temporary, a leaf's read or a literal) of each root, in the order of `roots`.
    ///
    /// A live `sin(a)` and a live `cos(a)` of the same `a` become one
    /// `let (ts, tc) = sincos(a);` at the place of the first ([`sin_cos_pairs`]).
    fn lets(
        &self,
        graph: &Graph,
        roots: &[Id],
    ) -> Result<(Vec<TokenStream>, Vec<TokenStream>), Error> {
        // Only what the roots need, so that every node below gets an operand.
        let (graph, roots) = crate::passes::dce::extract(graph, roots);
        let ty = float_ty(self.float);
        let mut partner: std::collections::HashMap<Id, Id> = std::collections::HashMap::new();
        for (s, c) in sin_cos_pairs(&graph, &vec![true; graph.len()]) {
            partner.insert(s, c);
            partner.insert(c, s);
        }
        // The temporary of the second of a sincos pair, set when the first is emitted.
        let mut pending: std::collections::HashMap<Id, Ident> = std::collections::HashMap::new();
        let mut operands: Vec<TokenStream> = Vec::with_capacity(graph.len());
        let mut stmts = Vec::new();
        let mut k = 0usize;
        let mut temp = || {
            let t = format_ident!("{}{}", self.temp_prefix, k);
            k += 1;
            t
        };
        for (id, n) in graph.iter() {
            // Children are earlier, so their operands are there.
            let operand = match *n {
                Node::Unary(op, a) => {
                    if let Some(t) = pending.remove(&id) {
                        quote!(#t)
                    } else if let Some(&other) = partner.get(&id) {
                        // The first of a sin/cos pair: both from one call, in the order
                        // (sin, cos) whichever comes first.
                        let arg = &operands[a.index()];
                        let (ts, tc) = (temp(), temp());
                        let call = self.sincos(arg);
                        stmts.push(quote!(let (#ts, #tc): (#ty, #ty) = #call;));
                        let (mine, theirs) = if op == UnOp::Sin { (ts, tc) } else { (tc, ts) };
                        pending.insert(other, theirs);
                        quote!(#mine)
                    } else {
                        let neg =
                            matches!(graph[a], Node::Const(c) if c.value().is_sign_negative());
                        let e = self.unary(op, &operands[a.index()], neg)?;
                        let t = temp();
                        stmts.push(quote!(let #t: #ty = #e;));
                        quote!(#t)
                    }
                }
                Node::Binary(op, a, b) => {
                    let e = self.binary(op, &operands[a.index()], &operands[b.index()])?;
                    let t = temp();
                    stmts.push(quote!(let #t: #ty = #e;));
                    quote!(#t)
                }
                Node::Const(c) => literal(c.value(), self.float)?,
                Node::Input(i) => {
                    let name = ident(&self.program.model.input(i).name)?;
                    quote!(#name)
                }
                Node::Param(p) => (self.param)(p)?,
                Node::Hoisted(h) => (self.hoisted)(h),
            };
            operands.push(operand);
        }
        let roots = roots.iter().map(|r| operands[r.index()].clone()).collect();
        Ok((stmts, roots))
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
    let mut gets = Vec::new();
    let mut sets = Vec::new();
    for p in &model.params {
        let id = ident(&p.name)?;
        let kind = match p.kind {
            ParamKind::Physical => "physical",
            ParamKind::Gain => "gain",
        };
        let role = p
            .role
            .map(|r| format!(", role {}", r.name()))
            .unwrap_or_default();
        let d = doc(&format!(
            "{} {} ({kind}{role}; default {:?}).",
            esc(&p.doc),
            unit_doc(&p.unit),
            p.default
        ));
        fields.push(quote!(#d pub #id: #ty,));
        let v = literal(p.default, float)?;
        defaults.push(quote!(#id: #v,));
        let name = p.name.as_str();
        names.push(quote!(#name));
        reads.push(quote!(self.#id));
        gets.push(quote!(#name => Some(self.#id),));
        sets.push(quote!(#name => self.#id = value,));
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
    let without = match &model.interface {
        None => quote!(),
        Some(ifc) => {
            let zero = literal(0.0, float)?;
            let gains = ifc
                .integral
                .iter()
                .map(|&p| {
                    let id = ident(&model.param(p).name)?;
                    Ok(quote!(#id: #zero,))
                })
                .collect::<Result<Vec<_>, Error>>()?;
            let body = if gains.is_empty() {
                quote!(*self)
            } else {
                quote!(Params { #(#gains)* ..*self })
            };
            quote! {
                /// These parameters with every integral gain ([`INTEGRAL_GAINS`]) set to 0:
                /// plain IDA-PBC.
                #[inline]
                #[must_use]
                pub const fn without_integral(&self) -> Params {
                    #body
                }
            }
        }
    };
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

            /// The parameter of that name (as in [`Params::NAMES`]), if there is one.
            #[inline]
            #[must_use]
            pub fn get(&self, name: &str) -> Option<#ty> {
                match name {
                    #(#gets)*
                    _ => None,
                }
            }

            /// Sets the parameter of that name (as in [`Params::NAMES`]); an unknown name
            /// changes nothing.
            #[inline]
            pub fn set(&mut self, name: &str, value: #ty) -> Result<(), UnknownParam> {
                match name {
                    #(#sets)*
                    _ => return Err(UnknownParam),
                }
                Ok(())
            }

            #without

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

        /// [`Params::set`] was given a name that is not in [`Params::NAMES`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct UnknownParam;

        impl ::core::fmt::Display for UnknownParam {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str("no parameter of that name")
            }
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

/// The items of the standard interface outside `impl Params` and `impl Model`: `Scalar`,
/// `STATE_LEN`, `STATE`, `GUARD`, `INTEGRAL_GAINS` (empty without roles).
fn emit_interface_items(program: &Program, float: Float) -> Result<TokenStream, Error> {
    let model = &program.model;
    let Some(ifc) = &model.interface else {
        return Ok(quote!());
    };
    let ty = float_ty(float);
    let len = Literal::usize_unsuffixed(ifc.state_len());
    let mut names = Vec::new();
    let mut guards = Vec::new();
    let mut rows = Vec::new();
    for g in ifc.state() {
        let d = model.input(g);
        let name = d.name.as_str();
        names.push(quote!(#name));
        let [lo, hi] = if d.guarded {
            match float {
                Float::F64 => [literal(d.domain[0], float)?, literal(d.domain[1], float)?],
                Float::F32 => [
                    literal(f64::from(f32_inward(d.domain[0], 1)), float)?,
                    literal(f64::from(f32_inward(d.domain[1], -1)), float)?,
                ],
            }
        } else {
            [
                literal(f64::NEG_INFINITY, float)?,
                literal(f64::INFINITY, float)?,
            ]
        };
        guards.push(quote!([#lo, #hi]));
        let role = d.role.map_or("", |r| r.name());
        let guard = if d.guarded {
            format!("guarded to \\[{:?}, {:?}\\]", d.domain[0], d.domain[1])
        } else {
            "not guarded".to_string()
        };
        rows.push(doc(&format!(
            "- `{}` {} ({role}, {guard}): {}",
            d.name,
            unit_doc(&d.unit),
            esc(&d.doc)
        )));
    }
    let gains: Vec<&str> = ifc
        .integral
        .iter()
        .map(|&p| model.param(p).name.as_str())
        .collect();
    let k = Literal::usize_unsuffixed(gains.len());
    let zeta = model.input(ifc.zeta);
    let zdoc = doc(&format!(
        "The law's other input is the integral state ζ, `{}` {}: {}",
        zeta.name,
        unit_doc(&zeta.unit),
        esc(&zeta.doc)
    ));
    let laws: Vec<String> = program
        .functions
        .iter()
        .filter_map(|f| ifc.law(&f.name))
        .map(|l| format!("[`Model::{}`]", l.method))
        .collect();
    let laws_doc = match laws.as_slice() {
        [] => quote!(),
        [one] => doc(&format!("{one} takes the state in this order.")),
        many => doc(&format!(
            "{} take the state in this order.",
            many.join(" and ")
        )),
    };
    let tdoc = doc(&format!(
        "The float type of the `{}` model.",
        program.model.name
    ));
    Ok(quote! {
        #tdoc
        pub type Scalar = #ty;

        /// The length of the state: the configuration coordinates, then their rates.
        pub const STATE_LEN: usize = #len;

        /// The state's entries, by input name: the `q` inputs, then the `q_dot` inputs, in
        /// the JSON order.
        #laws_doc
        ///
        #(#rows)*
        ///
        #zdoc
        pub const STATE: [&str; STATE_LEN] = [#(#names),*];

        /// Per entry of [`STATE`], the closed interval outside which the law is not certified
        /// and the controllers refuse the state: the input's `domain` if it is guarded,
        /// `[-inf, inf]` if not.
        pub const GUARD: [[Scalar; 2]; STATE_LEN] = [#(#guards),*];

        /// The iIDA-PBC gains (the parameters of role `integral`); all of them 0 is plain
        /// IDA-PBC ([`Params::without_integral`]).
        pub const INTEGRAL_GAINS: [&str; #k] = [#(#gains),*];
    })
}

/// `law_step` / `law_diag` for the law functions of `program` (empty without roles).
fn emit_laws(program: &Program, opts: &EmitOptions) -> Result<TokenStream, Error> {
    let model = &program.model;
    let Some(ifc) = &model.interface else {
        return Ok(quote!());
    };
    let names_taken = |n: &str| model.inputs.iter().any(|d| d.name == n);
    // A state entry is bound to its input's name, except one named like the `zeta` argument.
    let zeta_arg = format_ident!("zeta");
    let binding = |g: crate::ir::InputId| -> Result<Ident, Error> {
        let name = &model.input(g).name;
        if name == "zeta" {
            let mut fresh = String::from("_zeta");
            while names_taken(&fresh) {
                fresh.insert(0, '_');
            }
            ident(&fresh)
        } else {
            ident(name)
        }
    };
    let ty = float_ty(opts.float);
    let mut methods = Vec::new();
    for f in &program.functions {
        let Some(law) = ifc.law(&f.name) else {
            continue;
        };
        let used = |g| law.args.contains(&LawArg::State(g));
        let pattern = ifc
            .state()
            .map(|g| {
                if used(g) {
                    let b = binding(g)?;
                    Ok(quote!(#b))
                } else {
                    Ok(quote!(_))
                }
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let destructure = if ifc.state().any(used) {
            quote!(let [#(#pattern),*] = *state;)
        } else {
            quote!()
        };
        let args = law
            .args
            .iter()
            .map(|a| match *a {
                LawArg::State(g) => {
                    let b = binding(g)?;
                    Ok(quote!(#b))
                }
                LawArg::Zeta => Ok(quote!(#zeta_arg)),
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let method = ident(law.method)?;
        let callee = ident(&f.name)?;
        let ret = return_type(f, &ty)?;
        let d1 = doc(&format!(
            "[`Model::{}`] on a state in the order of [`STATE`] and the integral state ζ.",
            f.name
        ));
        methods.push(quote! {
            #d1
            #[inline]
            #[must_use]
            pub fn #method(&self, state: &[Scalar; STATE_LEN], #zeta_arg: Scalar) -> #ret {
                #destructure
                self.#callee(#(#args),*)
            }
        });
    }
    // The swing-up: every model with roles has `law_swingup`, `None` without one, so that
    // `controller::impl_law!` is the same for all of them.
    let emitted = ifc.swingup.as_ref().and_then(|sw| {
        program
            .functions
            .iter()
            .find(|f| f.name == crate::interface::swingup::FUNCTION)
            .map(|f| (sw, f))
    });
    let body = match emitted {
        Some((sw, f)) => {
            let pattern = ifc
                .state()
                .map(|g| {
                    if sw.args.contains(&g) {
                        let b = binding(g)?;
                        Ok(quote!(#b))
                    } else {
                        Ok(quote!(_))
                    }
                })
                .collect::<Result<Vec<_>, Error>>()?;
            let args = sw
                .args
                .iter()
                .map(|&g| binding(g))
                .collect::<Result<Vec<_>, Error>>()?;
            let callee = ident(&f.name)?;
            let v = ident(&f.outputs[sw.v].name)?;
            let e = ident(&f.outputs[sw.e].name)?;
            // Two distinct outputs (the interface checked both), so the function returns a struct.
            let pick = quote!(Some([o.#v, o.#e]));
            quote! {
                let [#(#pattern),*] = *state;
                let o = self.#callee(#(#args),*);
                #pick
            }
        }
        None => quote! {
            let _ = state;
            None
        },
    };
    let method = ident(crate::interface::LAW_SWINGUP)?;
    methods.push(quote! {
        /// The swing-up (docs/math/swingup.md) on a state in the order of [`STATE`]: `[v, E]`,
        /// or `None` if the model has none.
        #[inline]
        #[must_use]
        pub fn #method(&self, state: &[Scalar; STATE_LEN]) -> Option<[#ty; 2]> {
            #body
        }
    });
    let allow = allows();
    Ok(quote! {
        /// The standard interface: the law on the state array.
        #allow
        impl Model {
            #(#methods)*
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
    let used: Vec<ParamId> = {
        let mut v: Vec<ParamId> = program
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
        let id = ident(&model.param(p).name)?;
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
    let param_local = |p: ParamId| -> Result<TokenStream, Error> {
        let id = ident(&model.param(p).name)?;
        Ok(quote!(#id))
    };
    // The prelude has no hoisted leaves (it is what they are computed from).
    let no_hoisted = |_h: Slot| quote!(::core::f64::NAN);
    let cx = Ctx {
        program,
        float: Float::F64,
        math: opts.math,
        param: &param_local,
        hoisted: &no_hoisted,
        temp_prefix: prefix,
    };
    let (stmts, values) = cx.lets(&program.prelude, &program.hoisted)?;
    let mut inits = Vec::new();
    for (k, v) in values.iter().enumerate() {
        let h = format_ident!("h{}", k);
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

/// ` \[unit\]` if the output has one.
fn unit_suffix(unit: &Option<String>) -> String {
    unit.as_deref()
        .map(|u| format!(" {}", unit_doc(u)))
        .unwrap_or_default()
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
        let d = model.input(g);
        let id = ident(&d.name)?;
        args.push(quote!(#id: #ty));
        arg_docs.push(format!(
            "`{}` {}: {}",
            d.name,
            unit_doc(&d.unit),
            esc(&d.doc)
        ));
    }
    let param_self = |p: ParamId| -> Result<TokenStream, Error> {
        let id = ident(&model.param(p).name)?;
        Ok(quote!(self.params.#id))
    };
    let hoisted_self = |h: Slot| {
        let id = format_ident!("h{}", h.index());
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
    let (stmts, entries) = cx.lets(&f.graph, &roots)?;
    let mut values = Vec::new();
    let mut rest = entries.as_slice();
    for o in &f.outputs {
        let (mine, tail) = rest.split_at(o.nodes.len().min(rest.len()));
        rest = tail;
        values.push(shape_value(o.rows, o.cols, mine));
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
        .map(|o| {
            format!(
                "`{}` ({}×{}){}",
                o.name,
                o.rows,
                o.cols,
                unit_suffix(&o.unit)
            )
        })
        .collect();
    let d1 = doc(&esc(&f.doc));
    let d2 = doc("");
    let d3 = doc(&format!(
        "Paper: {}. Role: {}. Returns {}.",
        esc(&f.equation),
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
                let d = doc(&format!(
                    "`{}`, {}×{}{}.",
                    o.name,
                    o.rows,
                    o.cols,
                    unit_suffix(&o.unit)
                ));
                Ok(quote!(#d pub #id: #t,))
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let sd = doc(&format!(
            "The outputs of [`Model::{}`] ({}).",
            f.name,
            esc(&f.equation)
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
    if opts.float == Float::F64 && opts.math == Math::Kernels {
        return Err(Error::KernelsNeedF32);
    }
    let ty = float_ty(opts.float);
    let prefix = temp_prefix(program);
    let params = emit_params(program, &ty, opts.float)?;
    let interface = emit_interface_items(program, opts.float)?;
    let hoisted = emit_hoisted(program, opts, &prefix)?;
    let mut methods = Vec::new();
    let mut structs = Vec::new();
    for f in &program.functions {
        let (m, s) = emit_function(program, f, opts, &prefix)?;
        methods.push(m);
        structs.push(s);
    }
    let laws = emit_laws(program, opts)?;
    let kernels = crate::kernels::module(program, opts)?;
    let allow = allows();
    let options = if program.model.options.is_empty() {
        String::new()
    } else {
        let kv: Vec<String> = program
            .model
            .options
            .iter()
            .map(|(k, v)| format!("{} = {}", esc(k), esc(v)))
            .collect();
        format!(" Design options: {}.", kv.join(", "))
    };
    let mdoc = doc(&format!(
        "The `{}` model with its parameters set: holds the parameters and the {} hoisted \
         values, and evaluates each function of the JSON by a method of the same name.{options}",
        program.model.name,
        program.hoisted.len()
    ));
    Ok(quote! {
        #params
        #interface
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

        #laws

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
    // The other `Internal`, an external check of our own output: syn refusing the tokens.
    let file: syn::File = syn::parse2(tokens).map_err(|e| Error::Internal {
        path: ".".into(),
        message: format!("generated tokens do not parse: {e}"),
    })?;
    let mut out = header(program, opts);
    out.push_str(&prettyplease::unparse(&file));
    Ok(out)
}
