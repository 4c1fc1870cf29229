//! A model's metadata without its graphs: the names, units, domains, parameters, rig and the
//! shape of each function's outputs. A program that runs a compiled law needs these and no
//! graph; `idapbc_derive::meta!` writes a model file's [`Meta`] as Rust code at compile time
//! ([`Meta::tokens`]), so that such a program never parses the file again.

use proc_macro2::TokenStream;
use quote::quote;

use crate::ir::{
    Constraint, Function, InputDecl, InputId, InputRole, Model, Node, ParamDecl, ParamId,
    ParamKind, ParamRole, Rig, Role,
};

/// What a model file declares, apart from its graphs.
#[derive(Clone, Debug, PartialEq)]
pub struct Meta {
    /// The model's name (`uips`).
    pub name: String,
    /// Where the equations come from.
    pub spec: Option<String>,
    /// State inputs, in canonical order, indexed by [`InputId`].
    pub inputs: Vec<InputDecl>,
    /// Parameters, indexed by [`ParamId`].
    pub params: Vec<ParamDecl>,
    /// The functions, in the file's order.
    pub functions: Vec<FunctionMeta>,
    /// The hardware the firmware runs on, if the design module declares it.
    pub rig: Option<Rig>,
}

/// A function's name, role and outputs, and which inputs its outputs depend on.
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionMeta {
    /// Name, a Rust identifier.
    pub name: String,
    /// Its role.
    pub role: Role,
    /// Name, rows, columns and unit of each output, in order.
    pub outputs: Vec<OutputMeta>,
    /// `depends[i]`: whether some output depends on the model's input `i` (a reachability
    /// walk of the graph, done where the graph is at hand).
    depends: Vec<bool>,
}

/// One output's name, shape and unit.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputMeta {
    /// Name, a Rust identifier.
    pub name: String,
    /// Rows (≥ 1).
    pub rows: u32,
    /// Columns (≥ 1).
    pub cols: u32,
    /// Unit, if the file gives one.
    pub unit: Option<String>,
}

impl FunctionMeta {
    /// Whether some output of the function depends on input `input` of its model.
    pub fn depends_on(&self, input: InputId) -> bool {
        self.depends[input.index()]
    }

    /// The position of the output of that name.
    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o.name == name)
    }
}

/// Whether `f`'s outputs depend on each input of a model of `inputs` inputs.
fn depends(f: &Function, inputs: usize) -> Vec<bool> {
    let nodes = f.graph.nodes();
    let mut seen = vec![false; nodes.len()];
    let mut out = vec![false; inputs];
    let mut stack: Vec<usize> = f
        .outputs
        .iter()
        .flat_map(|o| o.nodes.iter().map(|id| id.index()))
        .collect();
    while let Some(i) = stack.pop() {
        if std::mem::replace(&mut seen[i], true) {
            continue;
        }
        match nodes[i] {
            Node::Input(g) => out[g.index()] = true,
            n => stack.extend(n.children().map(|c| c.index())),
        }
    }
    out
}

impl Meta {
    /// The metadata of a parsed model.
    pub fn of(m: &Model) -> Meta {
        Meta {
            name: m.name.clone(),
            spec: m.spec.clone(),
            inputs: m.inputs.clone(),
            params: m.params.clone(),
            functions: m
                .functions
                .iter()
                .map(|f| FunctionMeta {
                    name: f.name.clone(),
                    role: f.role,
                    outputs: f
                        .outputs
                        .iter()
                        .map(|o| OutputMeta {
                            name: o.name.clone(),
                            rows: o.rows,
                            cols: o.cols,
                            unit: o.unit.clone(),
                        })
                        .collect(),
                    depends: depends(f, m.inputs.len()),
                })
                .collect(),
            rig: m.rig.clone(),
        }
    }

    /// The function of that name.
    pub fn function(&self, name: &str) -> Option<&FunctionMeta> {
        self.functions.iter().find(|f| f.name == name)
    }

    /// The declaration of parameter `id` (an id of this model's).
    pub fn param(&self, id: ParamId) -> &ParamDecl {
        &self.params[id.index()]
    }

    /// The ids of the parameters, in order, with their declarations.
    pub fn param_ids(&self) -> impl Iterator<Item = (ParamId, &ParamDecl)> {
        self.params
            .iter()
            .enumerate()
            .map(|(i, d)| (ParamId::new(i), d))
    }

    /// The parameter of that name.
    pub fn param_id(&self, name: &str) -> Option<ParamId> {
        self.param_ids()
            .find(|(_, d)| d.name == name)
            .map(|(id, _)| id)
    }

    /// The input of that name.
    pub fn input_id(&self, name: &str) -> Option<InputId> {
        self.inputs
            .iter()
            .position(|d| d.name == name)
            .map(InputId::new)
    }

    /// The declaration of input `id` (an id of this model's).
    pub fn input(&self, id: InputId) -> &InputDecl {
        &self.inputs[id.index()]
    }

    /// Rust code of an expression that builds this value (`idapbc_derive::meta!`): every
    /// number by its bits, so that the value built is this one exactly.
    pub fn tokens(&self) -> TokenStream {
        let c = quote!(::idapbc_codegen);
        let s = |v: &str| quote!(::std::string::String::from(#v));
        let os = |v: &Option<String>| match v {
            Some(v) => {
                let v = s(v);
                quote!(::core::option::Option::Some(#v))
            }
            None => quote!(::core::option::Option::None),
        };
        let f = |v: f64| {
            let bits = v.to_bits();
            quote!(f64::from_bits(#bits))
        };
        let name = s(&self.name);
        let spec = os(&self.spec);
        let inputs = self.inputs.iter().map(|i| {
            let (name, symbol, unit, doc) = (s(&i.name), os(&i.symbol), s(&i.unit), s(&i.doc));
            let (lo, hi) = (f(i.domain[0]), f(i.domain[1]));
            let role = match i.role {
                None => quote!(::core::option::Option::None),
                Some(r) => {
                    let r = match r {
                        InputRole::Q => quote!(Q),
                        InputRole::QDot => quote!(QDot),
                        InputRole::Zeta => quote!(Zeta),
                        InputRole::D => quote!(D),
                    };
                    quote!(::core::option::Option::Some(#c::ir::InputRole::#r))
                }
            };
            let guarded = i.guarded;
            quote!(#c::ir::InputDecl {
                name: #name, symbol: #symbol, unit: #unit, doc: #doc,
                domain: [#lo, #hi], role: #role, guarded: #guarded,
            })
        });
        let params = self.params.iter().map(|p| {
            let (name, unit, doc, default) = (s(&p.name), s(&p.unit), s(&p.doc), f(p.default));
            let kind = match p.kind {
                ParamKind::Physical => quote!(Physical),
                ParamKind::Gain => quote!(Gain),
            };
            let constraint = match p.constraint {
                Constraint::Positive => quote!(Positive),
                Constraint::Nonnegative => quote!(Nonnegative),
                Constraint::Any => quote!(Any),
            };
            let role = match p.role {
                None => quote!(::core::option::Option::None),
                Some(ParamRole::Integral) => {
                    quote!(::core::option::Option::Some(#c::ir::ParamRole::Integral))
                }
                Some(ParamRole::SwingUp) => {
                    quote!(::core::option::Option::Some(#c::ir::ParamRole::SwingUp))
                }
            };
            quote!(#c::ir::ParamDecl {
                name: #name, unit: #unit, doc: #doc, default: #default,
                kind: #c::ir::ParamKind::#kind,
                constraint: #c::ir::Constraint::#constraint,
                role: #role,
            })
        });
        let functions = self.functions.iter().map(|fun| {
            let name = s(&fun.name);
            let role = match fun.role {
                Role::Model => quote!(Model),
                Role::Control => quote!(Control),
                Role::Residual => quote!(Residual),
                Role::Check => quote!(Check),
            };
            let outputs = fun.outputs.iter().map(|o| {
                let (name, rows, cols, unit) = (s(&o.name), o.rows, o.cols, os(&o.unit));
                quote!(#c::meta::OutputMeta { name: #name, rows: #rows, cols: #cols, unit: #unit })
            });
            let depends = &fun.depends;
            quote!(#c::meta::FunctionMeta::__from_table(
                #name, #c::ir::Role::#role, ::std::vec![#(#outputs),*], ::std::vec![#(#depends),*]
            ))
        });
        let rig = match &self.rig {
            None => quote!(::core::option::Option::None),
            Some(r) => {
                let what = s(&r.what);
                let (supply, rate) = (f(r.supply), f(r.rate_hz));
                let counts = &r.counts_per_rev;
                let per_rev = r.per_rev.iter().map(|&v| f(v));
                let max_rate = r.max_rate.iter().map(|&v| f(v));
                let dead_zone = match r.dead_zone {
                    None => quote!(::core::option::Option::None),
                    Some(v) => {
                        let v = f(v);
                        quote!(::core::option::Option::Some(#v))
                    }
                };
                quote!(::core::option::Option::Some(#c::ir::Rig {
                    what: #what, supply: #supply, rate_hz: #rate,
                    counts_per_rev: ::std::vec![#(#counts),*],
                    per_rev: ::std::vec![#(#per_rev),*],
                    max_rate: ::std::vec![#(#max_rate),*],
                    dead_zone: #dead_zone,
                }))
            }
        };
        quote!(#c::meta::Meta {
            name: #name,
            spec: #spec,
            inputs: ::std::vec![#(#inputs),*],
            params: ::std::vec![#(#params),*],
            functions: ::std::vec![#(#functions),*],
            rig: #rig,
        })
    }
}

impl FunctionMeta {
    /// For [`Meta::tokens`]'s code only: a function's entry as the table states it.
    #[doc(hidden)]
    pub fn __from_table(
        name: String,
        role: Role,
        outputs: Vec<OutputMeta>,
        depends: Vec<bool>,
    ) -> FunctionMeta {
        FunctionMeta {
            name,
            role,
            outputs,
            depends,
        }
    }
}
