//! Native code for a tape: each bound [`Tape`](crate::tape::Tape) compiled at load time by
//! Cranelift into one straight-line function from the state and ζ to the tape's outputs.
//!
//! Why: the interpreter pays a dispatch per instruction and keeps every value in memory, about
//! 2.3 ns an instruction, five to seven times the compiled law's step (BENCHMARKS.md, "The
//! runtime path"). The native function keeps values in machine registers and has no dispatch.
//!
//! What it computes is the interpreter's, bit for bit: the four operations, negation and the
//! square root are IEEE operations in both (Cranelift fuses nothing unless asked), and every
//! other op calls the function the interpreter calls (libm, or codegen's op semantics) through
//! its address. The tests of `tests/against_compiled.rs` hold both to the compiled law's bits.
//!
//! The function is `f(image, s, ζ, out)`: it reads the tape's inputs from the state `s` and
//! from ζ, the constants, parameters and hoisted values from the image (a register file that
//! stays immutable), keeps every value it computes in SSA values (Cranelift's register
//! allocator decides where they live), and stores the tape's outputs into `out`. So a call
//! touches no per-thread register file and copies nothing: its memory traffic is the
//! compiled law's.
//!
//! Safety rests on two facts, each checked where it is used:
//! * the function reads `image[..image_len]`, `s[..n_state]` and writes `out[..n_out]` only,
//!   and [`Native::call`] refuses shorter slices;
//! * the code's memory is freed only when the last [`Native`] that calls it is dropped.

#![allow(unsafe_code)]

use std::sync::{Arc, Mutex};

use cranelift_codegen::ir::{self, types, AbiParam, InstBuilder, MemFlagsData, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, Linkage, Module};
use idapbc_codegen::interp::{apply_binary, apply_unary};
use idapbc_codegen::ir::{BinOp, UnOp};

use crate::tape::{Instr, Reg};

/// The compiled function: `f(image, s, ζ, out)`.
type Entry = unsafe extern "C" fn(*const f64, *const f64, f64, *mut f64);

/// A tape's native code. Clones share the code.
#[derive(Clone)]
pub(crate) struct Native {
    entry: Entry,
    /// The registers of the image it reads are below this.
    image_len: usize,
    n_state: usize,
    n_out: usize,
    /// Keeps the code's memory alive (and frees it when the last clone goes).
    _code: Arc<Code>,
}

impl std::fmt::Debug for Native {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Native")
            .field("image_len", &self.image_len)
            .field("n_state", &self.n_state)
            .field("n_out", &self.n_out)
            .finish_non_exhaustive()
    }
}

/// The module that owns the code's memory. The mutex makes it `Sync`; it is locked only to
/// be dropped.
struct Code(Mutex<Option<JITModule>>);

impl Drop for Code {
    fn drop(&mut self) {
        let module = match self.0.get_mut() {
            Ok(m) => m.take(),
            Err(poisoned) => poisoned.into_inner().take(),
        };
        if let Some(m) = module {
            // SAFETY: this is the last owner of the code (every `Native` holds the `Arc`), so
            // no function of the module is running or can be called afterwards.
            unsafe { m.free_memory() }
        }
    }
}

impl Native {
    /// The tape's outputs at state `s` and `zeta`, into `out`; `image` is the register file
    /// of a parameter set of the layout the tape was compiled in.
    ///
    /// # Panics
    /// If a slice is shorter than the code reads or writes: only a caller that breaks the
    /// tape's binding can pass one, and none in the crate does.
    #[inline]
    pub(crate) fn call(&self, image: &[f64], s: &[f64], zeta: f64, out: &mut [f64]) {
        assert!(
            image.len() >= self.image_len && s.len() >= self.n_state && out.len() >= self.n_out,
            "a register file, state or output of another binding"
        );
        // SAFETY: the code reads `image[..image_len]` and `s[..n_state]` and writes
        // `out[..n_out]` only (`compile` emits no other address), and the slices are at least
        // that long; it calls only the `extern "C"` functions below, which do not unwind.
        unsafe { (self.entry)(image.as_ptr(), s.as_ptr(), zeta, out.as_mut_ptr()) }
    }
}

/// Why a tape has no native code: the host has no Cranelift backend, or Cranelift refused the
/// function. The tape then runs on the interpreter ([`crate::Runtime::is_native`] says so).
#[derive(Debug)]
pub(crate) struct Unsupported(
    #[allow(dead_code, reason = "read through Debug only")] pub(crate) String,
);

// The functions the code calls: the interpreter's op semantics, with the C ABI.

extern "C" fn call_sin(x: f64) -> f64 {
    libm::sin(x)
}

extern "C" fn call_cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(*s, *c) = sincos x`.
///
/// # Safety
/// `s` and `c` are valid for writes (the halves of a stack slot of the calling code).
unsafe extern "C" fn call_sincos(x: f64, s: *mut f64, c: *mut f64) {
    let (sv, cv) = libm::sincos(x);
    // SAFETY: as the function's contract says.
    unsafe {
        *s = sv;
        *c = cv;
    }
}

/// Unary op number `k` of `UnOp::ALL`.
extern "C" fn call_unary(k: u32, x: f64) -> f64 {
    UnOp::ALL
        .get(k as usize)
        .map_or(f64::NAN, |&op| apply_unary(op, x))
}

/// Binary op number `k` of `BinOp::ALL`.
extern "C" fn call_binary(k: u32, a: f64, b: f64) -> f64 {
    BinOp::ALL
        .get(k as usize)
        .map_or(f64::NAN, |&op| apply_binary(op, a, b))
}

/// What a tape reads and writes: `state[k]` is the register of `s[k]`, `zeta` the register
/// of ζ (if the tape has one), `outputs[j]` the register `out[j]` receives. Every other
/// register the code reads is the image's.
pub(crate) struct Binding<'a> {
    pub(crate) state: &'a [Reg],
    pub(crate) zeta: Option<Reg>,
    pub(crate) outputs: &'a [Reg],
}

/// Compiles `code` (in the order it runs) into native code for this host.
pub(crate) fn compile(code: &[Instr], bind: &Binding<'_>) -> Result<Native, Unsupported> {
    let unsupported = |e: &dyn std::fmt::Display| Unsupported(e.to_string());
    let len = code
        .iter()
        .flat_map(|i| i.registers())
        .chain(
            bind.state
                .iter()
                .chain(bind.zeta.iter())
                .chain(bind.outputs)
                .map(|r| r.index() as u32),
        )
        .max()
        .map_or(0, |r| r as usize + 1);
    // Every address is an `i32` offset from the start of its slice.
    if len.checked_mul(8).is_none_or(|b| b > i32::MAX as usize) {
        return Err(Unsupported(
            "more registers than an i32 offset reaches".into(),
        ));
    }
    let mut flags = settings::builder();
    for (k, v) in [("opt_level", "speed"), ("is_pic", "false")] {
        flags.set(k, v).map_err(|e| unsupported(&e))?;
    }
    let isa = cranelift_native::builder()
        .map_err(|e| unsupported(&e))?
        .finish(settings::Flags::new(flags))
        .map_err(|e| unsupported(&e))?;
    let ptr = isa.pointer_type();
    let cc = isa.default_call_conv();
    let mut module = JITModule::new(JITBuilder::with_isa(isa, default_libcall_names()));

    let mut sig = module.make_signature();
    for t in [ptr, ptr, types::F64, ptr] {
        sig.params.push(AbiParam::new(t));
    }
    let id = module
        .declare_function("tape", Linkage::Local, &sig)
        .map_err(|e| unsupported(&e))?;
    let frontend = module.target_config();
    let mut ctx = module.make_context();
    ctx.func.signature = sig;
    let mut fctx = FunctionBuilderContext::new();
    // The registers of the image the code reads are below this.
    let mut image_len = 0usize;
    {
        let mut b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
        let block = b.create_block();
        b.append_block_params_for_function_params(block);
        b.switch_to_block(block);
        b.seal_block(block);
        let &[image, state, zeta, out] = b.block_params(block) else {
            unreachable!("the signature has four parameters")
        };
        let mem = MemFlagsData::trusted();
        let f64_sig = |params: &[ir::Type], ret: bool| {
            let mut s = ir::Signature::new(cc);
            s.params.extend(params.iter().map(|&t| AbiParam::new(t)));
            if ret {
                s.returns.push(AbiParam::new(types::F64));
            }
            s
        };
        let un_sig = b.import_signature(f64_sig(&[types::F64], true));
        let op_un_sig = b.import_signature(f64_sig(&[types::I32, types::F64], true));
        let op_bin_sig = b.import_signature(f64_sig(&[types::I32, types::F64, types::F64], true));
        let sincos_sig = b.import_signature(f64_sig(&[types::F64, ptr, ptr], false));

        // Where each register comes from when it is first read: the state, ζ or the image.
        #[derive(Clone, Copy)]
        enum From {
            Image,
            State(usize),
            Zeta,
        }
        let mut from = vec![From::Image; len];
        for (k, r) in bind.state.iter().enumerate() {
            from[r.index()] = From::State(k);
        }
        if let Some(z) = bind.zeta {
            from[z.index()] = From::Zeta;
        }
        // The value of each register, once read or computed.
        let mut val: Vec<Option<Value>> = vec![None; len];
        let off = |k: usize| (k * 8) as i32;
        let sincos_slot = b.create_sized_stack_slot(ir::StackSlotData::new(
            ir::StackSlotKind::ExplicitSlot,
            16,
            3,
        ));
        macro_rules! get {
            ($r:expr) => {{
                let r: Reg = $r;
                match val[r.index()] {
                    Some(v) => v,
                    None => {
                        let v = match from[r.index()] {
                            From::State(k) => b.ins().load(types::F64, mem, state, off(k)),
                            From::Zeta => zeta,
                            From::Image => {
                                image_len = image_len.max(r.index() + 1);
                                b.ins().load(types::F64, mem, image, off(r.index()))
                            }
                        };
                        val[r.index()] = Some(v);
                        v
                    }
                }
            }};
        }
        macro_rules! set {
            ($d:expr, $v:expr) => {{
                let (d, v): (Reg, Value) = ($d, $v);
                val[d.index()] = Some(v);
            }};
        }
        macro_rules! call {
            ($sig:expr, $f:expr, $args:expr) => {{
                let callee = b.ins().iconst(ptr, $f as usize as i64);
                let inst = b.ins().call_indirect($sig, callee, $args);
                b.inst_results(inst).first().copied()
            }};
        }
        for &ins in code {
            match ins {
                Instr::Add { d, a, b: c } => {
                    let (x, y) = (get!(a), get!(c));
                    let v = b.ins().fadd(x, y);
                    set!(d, v);
                }
                Instr::Sub { d, a, b: c } => {
                    let (x, y) = (get!(a), get!(c));
                    let v = b.ins().fsub(x, y);
                    set!(d, v);
                }
                Instr::Mul { d, a, b: c } => {
                    let (x, y) = (get!(a), get!(c));
                    let v = b.ins().fmul(x, y);
                    set!(d, v);
                }
                Instr::Div { d, a, b: c } => {
                    let (x, y) = (get!(a), get!(c));
                    let v = b.ins().fdiv(x, y);
                    set!(d, v);
                }
                Instr::Neg { d, a } => {
                    let x = get!(a);
                    let v = b.ins().fneg(x);
                    set!(d, v);
                }
                Instr::Sq { d, a } => {
                    let x = get!(a);
                    let v = b.ins().fmul(x, x);
                    set!(d, v);
                }
                Instr::Twice { d, a } => {
                    let x = get!(a);
                    let v = b.ins().fadd(x, x);
                    set!(d, v);
                }
                Instr::Inv { d, a } => {
                    let x = get!(a);
                    let one = b.ins().f64const(1.0);
                    let v = b.ins().fdiv(one, x);
                    set!(d, v);
                }
                Instr::Sqrt { d, a } => {
                    let x = get!(a);
                    let v = b.ins().sqrt(x);
                    set!(d, v);
                }
                Instr::Sin { d, a } | Instr::Cos { d, a } => {
                    let x = get!(a);
                    let f: extern "C" fn(f64) -> f64 = if matches!(ins, Instr::Sin { .. }) {
                        call_sin
                    } else {
                        call_cos
                    };
                    let v = call!(un_sig, f, &[x]);
                    set!(d, v.expect("the signature returns an f64"));
                }
                Instr::SinCos { s, c, a } => {
                    let x = get!(a);
                    let ps = b.ins().stack_addr(ptr, sincos_slot, 0);
                    let pc = b.ins().stack_addr(ptr, sincos_slot, 8);
                    let f: unsafe extern "C" fn(f64, *mut f64, *mut f64) = call_sincos;
                    let none = call!(sincos_sig, f, &[x, ps, pc]);
                    debug_assert!(none.is_none(), "sincos returns through memory");
                    let vs = b.ins().stack_load(ptr, types::F64, sincos_slot, 0);
                    let vc = b.ins().stack_load(ptr, types::F64, sincos_slot, 8);
                    set!(s, vs);
                    set!(c, vc);
                }
                Instr::Unary { op, d, a } => {
                    let x = get!(a);
                    let k = b.ins().iconst(types::I32, op_index(&UnOp::ALL, op));
                    let f: extern "C" fn(u32, f64) -> f64 = call_unary;
                    let v = call!(op_un_sig, f, &[k, x]);
                    set!(d, v.expect("the signature returns an f64"));
                }
                Instr::Binary { op, d, a, b: c } => {
                    let (x, y) = (get!(a), get!(c));
                    let k = b.ins().iconst(types::I32, op_index(&BinOp::ALL, op));
                    let f: extern "C" fn(u32, f64, f64) -> f64 = call_binary;
                    let v = call!(op_bin_sig, f, &[k, x, y]);
                    set!(d, v.expect("the signature returns an f64"));
                }
            }
        }
        for (j, &r) in bind.outputs.iter().enumerate() {
            let v = get!(r);
            b.ins().store(mem, v, out, off(j));
        }
        b.ins().return_(&[]);
        b.finalize(frontend);
    }
    module
        .define_function(id, &mut ctx)
        .map_err(|e| unsupported(&e))?;
    module.clear_context(&mut ctx);
    module.finalize_definitions().map_err(|e| unsupported(&e))?;
    let addr = module.get_finalized_function(id);
    // SAFETY: `addr` is the entry of the function just defined, whose signature is
    // `Entry`'s in the host's default calling convention.
    let entry = unsafe { std::mem::transmute::<*const u8, Entry>(addr) };
    Ok(Native {
        entry,
        image_len,
        n_state: bind.state.len(),
        n_out: bind.outputs.len(),
        _code: Arc::new(Code(Mutex::new(Some(module)))),
    })
}

/// The position of `op` in its table (`ALL` lists every op).
fn op_index<T: PartialEq>(all: &[T], op: T) -> i64 {
    all.iter().position(|o| *o == op).map_or(-1, |k| k as i64)
}

#[cfg(test)]
mod tests {
    use idapbc_codegen::{compile, parse, CompileOptions};

    use crate::regs::Image;
    use crate::tape::{Engine, Layout, Reg};

    /// Bitwise equal, or both NaN (a NaN's payload is not part of the op semantics).
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Every op of the vocabulary (codegen's `all_ops` fixture: each unary op of `x`, each
    /// binary op of `x, y`, and the same of the parameters, hoisted), native against the
    /// interpreter, at special and random arguments.
    #[test]
    fn native_code_computes_what_the_interpreter_computes_for_every_op() {
        let model = parse(include_bytes!("../../codegen/tests/fixtures/all_ops.json")).unwrap();
        let program = compile(&model, &CompileOptions::default()).unwrap();
        let mut layout = Layout::new(model.inputs.len(), model.params.len()).unwrap();
        let (prelude, pre) = layout.compile(&program.prelude, &[]).unwrap();
        let slots: Vec<Reg> = program.hoisted.iter().map(|id| pre[id.index()]).collect();
        let state: Vec<Reg> = model.input_ids().map(|(i, _)| layout.input(i)).collect();
        let mut tapes = Vec::new();
        for f in &program.functions {
            let (tape, regs) = layout.compile(&f.graph, &slots).unwrap();
            let outs: Vec<Reg> = (f.outputs.iter())
                .flat_map(|o| o.nodes.iter().map(|n| regs[n.index()]))
                .collect();
            let native = tape.clone().bind(Engine::Native, &state, None, &outs);
            let interp = tape.bind(Engine::Interpreter, &state, None, &outs);
            #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
            assert!(
                native.is_native(),
                "{}: no native code on this host",
                f.name
            );
            assert!(!interp.is_native());
            tapes.push((f.name.clone(), native, interp, outs.len()));
        }
        let image = |p: f64, q: f64| {
            let mut r = vec![0.0; layout.len()];
            for &(reg, v) in &layout.const_values {
                r[reg.index()] = v;
            }
            for ((id, _), v) in model.param_ids().zip([p, q]) {
                r[layout.param(id).index()] = v;
            }
            prelude.run(&mut r);
            Image::new(r)
        };
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            2.0,
            -3.5,
            1e-310,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut rng = idapbc_rng::SplitMix64::new(0x0F5);
        let mut args: Vec<[f64; 2]> = special
            .iter()
            .flat_map(|&a| special.iter().map(move |&b| [a, b]))
            .collect();
        args.extend((0..2000).map(|_| [rng.next_f64() * 8.0 - 4.0, rng.next_f64() * 8.0 - 4.0]));
        let mut compared = 0usize;
        for [x, y] in &args {
            let img = image(*x, *y);
            for (name, native, interp, n) in &tapes {
                let (mut a, mut b) = (vec![0.0; *n], vec![0.0; *n]);
                native.call(&img, &[*x, *y], 0.0, &mut a);
                interp.call(&img, &[*x, *y], 0.0, &mut b);
                for (k, (u, v)) in a.iter().zip(&b).enumerate() {
                    assert!(
                        same(*u, *v),
                        "{name}[{k}] at ({x}, {y}): native {u:e}, interpreter {v:e}"
                    );
                    compared += 1;
                }
            }
        }
        assert!(compared > 2000 * 90, "compared {compared} values");
    }
}
