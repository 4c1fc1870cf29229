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

use crate::jit::{self, Native};
use crate::regs::Image;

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

/// What a block of a [`Tape`] runs: one instruction kind.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
enum Kind {
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    Sq,
    Twice,
    Inv,
    Sin,
    Cos,
    SinCos,
    Sqrt,
    Unary(UnOp),
    Binary(BinOp),
}

impl Instr {
    /// Its kind and its registers: `[d, a, b]`, `[d, a, _]` or, for `SinCos`, `[s, c, a]`.
    fn split(self) -> (Kind, [u32; 3]) {
        let un = |d: Reg, a: Reg| [d.0, a.0, 0];
        let bin = |d: Reg, a: Reg, b: Reg| [d.0, a.0, b.0];
        match self {
            Instr::Add { d, a, b } => (Kind::Add, bin(d, a, b)),
            Instr::Sub { d, a, b } => (Kind::Sub, bin(d, a, b)),
            Instr::Mul { d, a, b } => (Kind::Mul, bin(d, a, b)),
            Instr::Div { d, a, b } => (Kind::Div, bin(d, a, b)),
            Instr::Neg { d, a } => (Kind::Neg, un(d, a)),
            Instr::Sq { d, a } => (Kind::Sq, un(d, a)),
            Instr::Twice { d, a } => (Kind::Twice, un(d, a)),
            Instr::Inv { d, a } => (Kind::Inv, un(d, a)),
            Instr::Sin { d, a } => (Kind::Sin, un(d, a)),
            Instr::Cos { d, a } => (Kind::Cos, un(d, a)),
            Instr::SinCos { s, c, a } => (Kind::SinCos, [s.0, c.0, a.0]),
            Instr::Sqrt { d, a } => (Kind::Sqrt, un(d, a)),
            Instr::Unary { op, d, a } => (Kind::Unary(op), un(d, a)),
            Instr::Binary { op, d, a, b } => (Kind::Binary(op), bin(d, a, b)),
        }
    }

    /// The registers it reads.
    fn reads(self) -> impl Iterator<Item = u32> {
        let (k, r) = self.split();
        let (a, b) = match k {
            Kind::SinCos => (r[2], None),
            Kind::Add | Kind::Sub | Kind::Mul | Kind::Div | Kind::Binary(_) => (r[1], Some(r[2])),
            _ => (r[1], None),
        };
        std::iter::once(a).chain(b)
    }

    /// Every register it reads or writes.
    pub(crate) fn registers(self) -> impl Iterator<Item = u32> {
        self.reads().chain(self.writes())
    }

    /// The registers it writes.
    fn writes(self) -> impl Iterator<Item = u32> {
        let (k, r) = self.split();
        std::iter::once(r[0]).chain((k == Kind::SinCos).then_some(r[1]))
    }
}

/// A run of instructions of one kind: `ops[start..end]`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Block {
    kind: Kind,
    start: u32,
    end: u32,
}

/// A compiled graph: its instructions, in an order where every register is written before it
/// is read, grouped into blocks of one kind.
///
/// Every register is written by one instruction only, so any order that respects the data
/// dependencies computes the same values; the tape uses the one with the fewest changes of
/// kind (greedily), because a change of kind is an indirect branch the processor may not
/// predict, while a block is a tight loop that it does.
///
/// With [`Engine::Native`] the tape also has native code for the host ([`crate::jit`]),
/// which [`Tape::run`] runs instead: the same values, bit for bit.
#[derive(Clone, Debug, Default)]
pub struct Tape {
    code: Vec<Instr>,
    blocks: Vec<Block>,
    ops: Vec<[u32; 3]>,
    /// What [`Tape::call`] reads and writes: the registers of the state, of ζ, of the outputs.
    state: Vec<Reg>,
    zeta: Option<Reg>,
    outputs: Vec<Reg>,
    native: Option<Native>,
}

/// How a tape runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Engine {
    /// Native code compiled at load time (Cranelift), where the host has a backend; the
    /// interpreter elsewhere ([`Tape::is_native`] says which).
    #[default]
    Native,
    /// The register interpreter alone: the reference the native code is tested against.
    Interpreter,
}

impl Tape {
    /// The tape of `code` (in an order where every register is written before it is read):
    /// rescheduled into blocks.
    fn new(code: Vec<Instr>) -> Tape {
        let n = code.len();
        // Who writes each register (only tape-written registers have a writer).
        let mut writer: HashMap<u32, usize> = HashMap::new();
        for (i, ins) in code.iter().enumerate() {
            for w in ins.writes() {
                writer.insert(w, i);
            }
        }
        let mut succ: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut pending = vec![0usize; n];
        for (i, ins) in code.iter().enumerate() {
            for r in ins.reads() {
                if let Some(&j) = writer.get(&r) {
                    succ[j].push(i);
                    pending[i] += 1;
                }
            }
        }
        let kinds: Vec<Kind> = code.iter().map(|i| i.split().0).collect();
        // The ready instructions of each kind, smallest index first.
        let mut ready: HashMap<Kind, std::collections::BTreeSet<usize>> = HashMap::new();
        for i in (0..n).filter(|&i| pending[i] == 0) {
            ready.entry(kinds[i]).or_default().insert(i);
        }
        let mut order = Vec::with_capacity(n);
        let mut blocks: Vec<Block> = Vec::new();
        while order.len() < n {
            // The kind with the most ready instructions (ties: the earliest instruction).
            let Some(kind) = ready
                .iter()
                .filter_map(|(k, s)| s.first().map(|&f| (s.len(), std::cmp::Reverse(f), *k)))
                .max_by_key(|&(len, first, _)| (len, first))
                .map(|(_, _, k)| k)
            else {
                break; // unreachable for a topologically ordered `code`
            };
            let start = order.len() as u32;
            // The block is the instructions ready now: independent of each other, so that
            // the processor overlaps them.
            let now = ready.remove(&kind).unwrap_or_default();
            for i in now {
                order.push(i);
                for &j in &succ[i] {
                    pending[j] -= 1;
                    if pending[j] == 0 {
                        ready.entry(kinds[j]).or_default().insert(j);
                    }
                }
            }
            blocks.push(Block {
                kind,
                start,
                end: order.len() as u32,
            });
        }
        let code: Vec<Instr> = order.iter().map(|&i| code[i]).collect();
        let ops = code.iter().map(|i| i.split().1).collect();
        Tape {
            code,
            blocks,
            ops,
            state: Vec::new(),
            zeta: None,
            outputs: Vec::new(),
            native: None,
        }
    }

    /// The tape as a function for [`Tape::call`]: `s[k]` goes to register `state[k]`, ζ to
    /// `zeta`, and `out[j]` receives register `outputs[j]`. With [`Engine::Native`] on a host
    /// Cranelift has a backend for, it also gets native code (otherwise it runs on the
    /// interpreter).
    pub(crate) fn bind(
        mut self,
        engine: Engine,
        state: &[Reg],
        zeta: Option<Reg>,
        outputs: &[Reg],
    ) -> Self {
        if engine == Engine::Native {
            let b = jit::Binding {
                state,
                zeta,
                outputs,
            };
            self.native = jit::compile(&self.code, &b).ok();
        }
        self.state = state.to_vec();
        self.zeta = zeta;
        self.outputs = outputs.to_vec();
        self
    }

    /// True if [`Tape::call`] runs native code.
    pub fn is_native(&self) -> bool {
        self.native.is_some()
    }

    /// The outputs of the bound function ([`Tape::bind`]) at state `s` and `zeta`, into `out`
    /// (in the order of the binding's outputs), at the parameter set of `image`.
    #[inline]
    pub(crate) fn call(&self, image: &Image, s: &[f64], zeta: f64, out: &mut [f64]) {
        match &self.native {
            Some(n) if s.len() >= self.state.len() && out.len() >= self.outputs.len() => {
                n.call(image.values(), s, zeta, out)
            }
            _ => image.with(|r| {
                for (&reg, &x) in self.state.iter().zip(s) {
                    r[reg.index()] = x;
                }
                if let Some(z) = self.zeta {
                    r[z.index()] = zeta;
                }
                self.run(r);
                for (o, &reg) in out.iter_mut().zip(&self.outputs) {
                    *o = r[reg.index()];
                }
            }),
        }
    }

    /// Runs the tape on the interpreter, on `r`, a register file of the layout it was
    /// compiled in (the prelude runs this way, and a tape without native code in
    /// [`Tape::call`]).
    ///
    /// Every register index is below the layout's size, which is the length of every register
    /// file the crate makes (`Layout::len`), so no index is out of range.
    #[inline]
    pub fn run(&self, r: &mut [f64]) {
        for b in &self.blocks {
            let ops = &self.ops[b.start as usize..b.end as usize];
            macro_rules! each {
                (|$d:ident, $a:ident, $b:ident| $e:expr) => {
                    for &[$d, $a, $b] in ops {
                        let ($d, $a, $b) = ($d as usize, $a as usize, $b as usize);
                        $e
                    }
                };
            }
            match b.kind {
                Kind::Add => each!(|d, a, b| r[d] = r[a] + r[b]),
                Kind::Sub => each!(|d, a, b| r[d] = r[a] - r[b]),
                Kind::Mul => each!(|d, a, b| r[d] = r[a] * r[b]),
                Kind::Div => each!(|d, a, b| r[d] = r[a] / r[b]),
                Kind::Neg => each!(|d, a, _b| r[d] = -r[a]),
                Kind::Sq => each!(|d, a, _b| {
                    let x = r[a];
                    r[d] = x * x
                }),
                Kind::Twice => each!(|d, a, _b| {
                    let x = r[a];
                    r[d] = x + x
                }),
                Kind::Inv => each!(|d, a, _b| r[d] = 1.0 / r[a]),
                Kind::Sin => each!(|d, a, _b| r[d] = libm::sin(r[a])),
                Kind::Cos => each!(|d, a, _b| r[d] = libm::cos(r[a])),
                Kind::SinCos => each!(|s, c, a| {
                    let (sv, cv) = libm::sincos(r[a]);
                    r[s] = sv;
                    r[c] = cv;
                }),
                Kind::Sqrt => each!(|d, a, _b| r[d] = libm::sqrt(r[a])),
                Kind::Unary(op) => each!(|d, a, _b| r[d] = apply_unary(op, r[a])),
                Kind::Binary(op) => each!(|d, a, b| r[d] = apply_binary(op, r[a], r[b])),
            }
        }
    }

    /// The instructions, in the order they run.
    pub fn instructions(&self) -> &[Instr] {
        &self.code
    }

    /// The number of blocks (runs of one kind) the instructions run in.
    pub fn blocks(&self) -> usize {
        self.blocks.len()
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
        Ok((Tape::new(code), regs))
    }
}
