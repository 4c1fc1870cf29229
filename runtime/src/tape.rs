//! Flat register tapes: a graph of codegen's IR compiled into a list of instructions over one
//! `f64` register file, evaluated in order.
//!
//! Every value (an input, a parameter, a constant, a hoisted value, a temporary) has its own
//! register, so an instruction reads and writes registers by index only: there is no tree to
//! walk, no operand kind to test and nothing to allocate while evaluating. The op semantics
//! are codegen's ([`idapbc_codegen::interp`]), so with the same passes a tape returns the bits
//! the generated f64 code returns.

use std::collections::HashMap;

use idapbc_codegen::emit::sin_cos_pairs;
use idapbc_codegen::interp::{apply_binary, apply_unary};
use idapbc_codegen::ir::{BinOp, Const, Graph, Id, InputId, Node, ParamId, Slot, UnOp};

/// A register: an index into a register file of the [`Layout`] that handed it out.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Reg(u32);

impl Reg {
    /// Its position in the register file.
    #[inline(always)]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One instruction. The frequent ops have their own variants (one dispatch each); the others
/// go through codegen's op semantics. `SinCos` is the pair `sin a`, `cos a` in one call, as
/// the generated code emits it. `d` (and `s`, `c`) is the register written, `a` and `b` the
/// registers read.
#[allow(missing_docs)]
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Instr {
    /// `d = a + b`.
    Add { d: Reg, a: Reg, b: Reg },
    /// `d = a − b`.
    Sub { d: Reg, a: Reg, b: Reg },
    /// `d = a · b`.
    Mul { d: Reg, a: Reg, b: Reg },
    /// `d = a / b`.
    Div { d: Reg, a: Reg, b: Reg },
    /// `d = −a`.
    Neg { d: Reg, a: Reg },
    /// `d = a · a`.
    Sq { d: Reg, a: Reg },
    /// `d = a + a`.
    Twice { d: Reg, a: Reg },
    /// `d = 1 / a`.
    Inv { d: Reg, a: Reg },
    /// `d = sin a`.
    Sin { d: Reg, a: Reg },
    /// `d = cos a`.
    Cos { d: Reg, a: Reg },
    /// `(s, c) = sincos a`.
    SinCos { s: Reg, c: Reg, a: Reg },
    /// `d = √a`.
    Sqrt { d: Reg, a: Reg },
    /// Any other unary op.
    Unary { op: UnOp, d: Reg, a: Reg },
    /// Any other binary op.
    Binary { op: BinOp, d: Reg, a: Reg, b: Reg },
}

/// A compiled graph: its instructions, in an order where every register is written before it
/// is read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tape {
    code: Vec<Instr>,
}

impl Tape {
    /// Runs the tape on `r`, a register file of the layout it was compiled in.
    ///
    /// Every register index is below the layout's size, which is the length of every register
    /// file the crate makes (`Layout::len`), so no index is out of range.
    #[inline]
    pub fn run(&self, r: &mut [f64]) {
        for ins in &self.code {
            match *ins {
                Instr::Add { d, a, b } => r[d.index()] = r[a.index()] + r[b.index()],
                Instr::Sub { d, a, b } => r[d.index()] = r[a.index()] - r[b.index()],
                Instr::Mul { d, a, b } => r[d.index()] = r[a.index()] * r[b.index()],
                Instr::Div { d, a, b } => r[d.index()] = r[a.index()] / r[b.index()],
                Instr::Neg { d, a } => r[d.index()] = -r[a.index()],
                Instr::Sq { d, a } => {
                    let x = r[a.index()];
                    r[d.index()] = x * x
                }
                Instr::Twice { d, a } => {
                    let x = r[a.index()];
                    r[d.index()] = x + x
                }
                Instr::Inv { d, a } => r[d.index()] = 1.0 / r[a.index()],
                Instr::Sin { d, a } => r[d.index()] = libm::sin(r[a.index()]),
                Instr::Cos { d, a } => r[d.index()] = libm::cos(r[a.index()]),
                Instr::SinCos { s, c, a } => {
                    let (sv, cv) = libm::sincos(r[a.index()]);
                    r[s.index()] = sv;
                    r[c.index()] = cv;
                }
                Instr::Sqrt { d, a } => r[d.index()] = libm::sqrt(r[a.index()]),
                Instr::Unary { op, d, a } => r[d.index()] = apply_unary(op, r[a.index()]),
                Instr::Binary { op, d, a, b } => {
                    r[d.index()] = apply_binary(op, r[a.index()], r[b.index()])
                }
            }
        }
    }

    /// The instructions.
    pub fn instructions(&self) -> &[Instr] {
        &self.code
    }
}

/// The register file's layout, built while compiling: the inputs and the parameters at fixed
/// places, then each distinct constant once, then one register per operation.
#[derive(Debug)]
pub(crate) struct Layout {
    len: u32,
    inputs: Vec<Reg>,
    params: Vec<Reg>,
    consts: HashMap<Const, Reg>,
    /// The constants' values, to write into a fresh register file.
    pub(crate) const_values: Vec<(Reg, f64)>,
}

/// More registers than a `u32` indexes.
#[derive(Debug)]
pub(crate) struct Overflow;

impl Layout {
    /// A layout with `n_inputs` input registers and `n_params` parameter registers.
    pub(crate) fn new(n_inputs: usize, n_params: usize) -> Result<Self, Overflow> {
        let mut l = Layout {
            len: 0,
            inputs: Vec::with_capacity(n_inputs),
            params: Vec::with_capacity(n_params),
            consts: HashMap::new(),
            const_values: Vec::new(),
        };
        for _ in 0..n_inputs {
            let r = l.fresh()?;
            l.inputs.push(r);
        }
        for _ in 0..n_params {
            let r = l.fresh()?;
            l.params.push(r);
        }
        Ok(l)
    }

    /// The number of registers.
    pub(crate) fn len(&self) -> usize {
        self.len as usize
    }

    fn fresh(&mut self) -> Result<Reg, Overflow> {
        let r = Reg(self.len);
        self.len = self.len.checked_add(1).ok_or(Overflow)?;
        Ok(r)
    }

    /// The register of model input `id` (an id of the model this layout was made for).
    pub(crate) fn input(&self, id: InputId) -> Reg {
        self.inputs[id.index()]
    }

    /// The register of parameter `id`.
    pub(crate) fn param(&self, id: ParamId) -> Reg {
        self.params[id.index()]
    }

    fn constant(&mut self, c: Const) -> Result<Reg, Overflow> {
        if let Some(&r) = self.consts.get(&c) {
            return Ok(r);
        }
        let r = self.fresh()?;
        self.consts.insert(c, r);
        self.const_values.push((r, c.value()));
        Ok(r)
    }

    /// Compiles `graph` into a tape over this layout; `hoisted` gives the register of each
    /// slot (empty for the prelude, which has no hoisted leaves). Returns the tape and the
    /// register of every node of `graph`.
    ///
    /// A live `sin a` and `cos a` of the same `a` become one [`Instr::SinCos`] at the place of
    /// the first, as in the generated code.
    pub(crate) fn compile(
        &mut self,
        graph: &Graph,
        hoisted: &[Reg],
    ) -> Result<(Tape, Vec<Reg>), Overflow> {
        let live = vec![true; graph.len()];
        let mut partner: HashMap<Id, Id> = HashMap::new();
        for (s, c) in sin_cos_pairs(graph, &live) {
            partner.insert(s, c);
            partner.insert(c, s);
        }
        // The register of the second of a pair, allocated with the first.
        let mut pending: HashMap<Id, Reg> = HashMap::new();
        let mut regs: Vec<Reg> = Vec::with_capacity(graph.len());
        let mut code = Vec::new();
        for (id, node) in graph.iter() {
            // Children come earlier, so their registers are known.
            let r = |c: Id| regs[c.index()];
            let reg = match *node {
                Node::Const(c) => self.constant(c)?,
                Node::Input(i) => self.input(i),
                Node::Param(p) => self.param(p),
                // A slot the program does not have is not a hoisting result: read it as NaN
                // rather than fail (it cannot happen for a program of codegen's `compile`).
                Node::Hoisted(s) => match hoisted.get(Slot::index(s)) {
                    Some(&h) => h,
                    None => self.constant(Const::new(f64::NAN))?,
                },
                Node::Unary(op, a) => {
                    if let Some(d) = pending.remove(&id) {
                        d
                    } else {
                        let d = self.fresh()?;
                        let a = r(a);
                        code.push(match (op, partner.get(&id)) {
                            (UnOp::Sin | UnOp::Cos, Some(&other)) => {
                                let o = self.fresh()?;
                                pending.insert(other, o);
                                if op == UnOp::Sin {
                                    Instr::SinCos { s: d, c: o, a }
                                } else {
                                    Instr::SinCos { s: o, c: d, a }
                                }
                            }
                            (UnOp::Neg, _) => Instr::Neg { d, a },
                            (UnOp::Sq, _) => Instr::Sq { d, a },
                            (UnOp::Twice, _) => Instr::Twice { d, a },
                            (UnOp::Inv, _) => Instr::Inv { d, a },
                            (UnOp::Sin, _) => Instr::Sin { d, a },
                            (UnOp::Cos, _) => Instr::Cos { d, a },
                            (UnOp::Sqrt, _) => Instr::Sqrt { d, a },
                            (op, _) => Instr::Unary { op, d, a },
                        });
                        d
                    }
                }
                Node::Binary(op, a, b) => {
                    let d = self.fresh()?;
                    let (a, b) = (r(a), r(b));
                    code.push(match op {
                        BinOp::Add => Instr::Add { d, a, b },
                        BinOp::Sub => Instr::Sub { d, a, b },
                        BinOp::Mul => Instr::Mul { d, a, b },
                        BinOp::Div => Instr::Div { d, a, b },
                        op => Instr::Binary { op, d, a, b },
                    });
                    d
                }
            };
            regs.push(reg);
        }
        Ok((Tape { code }, regs))
    }
}
