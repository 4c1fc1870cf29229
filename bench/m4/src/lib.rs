//! The harness shared by the binaries: the 1024 states of the host benchmark (`bench/src/lib.rs`,
//! same generator, rounded to f32), timed with SysTick under `qemu-system-arm -icount shift=0`
//! (one instruction per ns of virtual time; SysTick runs on the 25 MHz CPU clock, so one tick
//! is 40 instructions), REPS repetitions per state, and the results printed over semihosting:
//!
//! ```text
//! m4 <name> reps <R> states <N>
//! s <k> <ticks for R steps of state k> <v bits> <zeta_dot bits> <u1 bits> <H_d bits>
//! stack <bytes of stack the step used at most>
//! end
//! ```
//!
//! `bench/m4/run.sh` subtracts the `bare` binary's ticks (the same loop around a step that
//! only moves its inputs to its outputs) state by state.

#![no_std]

use core::hint::black_box;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_semihosting::{debug, hprintln};

/// Repetitions of each state.
pub const REPS: u32 = 64;
/// States.
pub const STATES: usize = 1024;

/// One step: (x, θ, ẋ, θ̇, ζ) → (v, ζ̇, u1, H_d).
pub trait Step {
    /// Evaluates the step.
    fn step(&mut self, s: &[f32; 5]) -> [f32; 4];
}

/// The cart-pole's half-widths: the host benchmark's states (`idapbc_bench::states`).
pub const HALF_UIPS: [f64; 5] = [0.5, 1.2, 2.0, 6.0, 20.0];
/// The other systems: the half-widths of their JSON's input domains (`controller/model/<name>.json`).
pub const HALF_IWP: [f64; 5] = [1.5, 100.0, 10.0, 400.0, 5.0];
/// Furuta: (θ, α, θ̇, α̇, ζ).
pub const HALF_FURUTA: [f64; 5] = [1.5, 0.45, 10.0, 10.0, 1.0];
/// NXT: (φ, ψ, φ̇, ψ̇, ζ); ψ inside the guard (0.99 rounds above the f32 guard).
pub const HALF_NXT: [f64; 5] = [20.0, 0.98, 20.0, 10.0, 1.0];

/// STATES uniform states in [−half, half] (the host benchmark's generator and order; with
/// [`HALF_UIPS`] its states), rounded to f32.
pub fn states(half: [f64; 5]) -> [[f32; 5]; STATES] {
    let mut rng = idapbc_rng::SplitMix64::new(0x1da9_bc00_5eed_0001);
    let mut next = move || (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
    let mut out = [[0.0f32; 5]; STATES];
    for s in out.iter_mut() {
        for (v, h) in s.iter_mut().zip(half) {
            *v = (h * next()) as f32;
        }
    }
    out
}

/// Where `bench/m4/trace.py` has QEMU's `loader` device write [`TRACE_MAGIC`] before reset
/// (in the 4 MiB RAM, far from `.data`/`.bss` at its start and the stack at its end).
const MODE_ADDR: usize = 0x2020_0000;
/// The trace mode: every state once, with [`m4_trace_mark`] before each step and after the
/// last, then exit (the trace of `qemu -d exec` is cut at the mark's address).
const TRACE_MAGIC: u32 = 0x7ace_0001;
static MARKS: core::sync::atomic::AtomicU32 = core::sync::atomic::AtomicU32::new(0);

/// The trace's delimiter: one call before each step and one after the last.
#[no_mangle]
#[inline(never)]
pub extern "C" fn m4_trace_mark() {
    MARKS.fetch_add(1, core::sync::atomic::Ordering::Relaxed);
}

/// The stack region painted before the runs, below the current stack pointer.
const PAINT: usize = 8192;
const PATTERN: u32 = 0xdead_beef;

fn sp() -> usize {
    let x = 0u32;
    core::ptr::addr_of!(x) as usize
}

#[inline(never)]
fn paint() -> usize {
    let top = sp() - 64;
    let bottom = top - PAINT;
    let mut a = bottom & !3;
    while a < top {
        // SAFETY: the words below the live stack (64 bytes under this frame) and above the
        // 4 KiB mark are unused stack of the 4 MiB RAM; nothing else lives there.
        unsafe { core::ptr::write_volatile(a as *mut u32, PATTERN) };
        a += 4;
    }
    bottom & !3
}

#[inline(never)]
fn lowest_touched(bottom: usize) -> usize {
    let mut a = bottom;
    // SAFETY: the same painted words as `paint`.
    while a < bottom + PAINT && unsafe { core::ptr::read_volatile(a as *const u32) } == PATTERN {
        a += 4;
    }
    a
}

/// Calls the step below a 512-byte pad; returns the pad's lowest address.
#[inline(never)]
fn deep(step: &mut dyn Step, s: &[f32; 5]) -> usize {
    let pad = black_box([0u8; 512]);
    black_box(step.step(black_box(s)));
    black_box(&pad).as_ptr() as usize
}

/// Runs every state REPS times through `step`, prints the ticks and outputs, exits (in the
/// trace mode: every state once between marks, then exits).
pub fn run(name: &str, half: [f64; 5], step: &mut dyn Step) -> ! {
    let states = states(half);
    // SAFETY: MODE_ADDR is in the RAM, outside every section and the stack (memory.x); only
    // QEMU's loader device writes it.
    if unsafe { core::ptr::read_volatile(MODE_ADDR as *const u32) } == TRACE_MAGIC {
        hprintln!("m4 {} trace states {}", name, STATES);
        for s in states.iter() {
            m4_trace_mark();
            black_box(step.step(black_box(s)));
        }
        m4_trace_mark();
        hprintln!("end");
        debug::exit(debug::EXIT_SUCCESS);
        loop {}
    }
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00ff_ffff);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();
    hprintln!("m4 {} reps {} states {}", name, REPS, STATES);
    // The stack: paint below this frame, run every state once through `deep` (which puts the
    // step's frames 512 bytes further down, inside the painted region), see how deep the paint
    // was overwritten below `deep`'s pad.
    let bottom = paint();
    let mut base = usize::MAX;
    for s in states.iter() {
        base = base.min(deep(step, s));
    }
    let stack_used = base.saturating_sub(lowest_touched(bottom));
    for (k, s) in states.iter().enumerate() {
        let t0 = cortex_m::peripheral::SYST::get_current();
        let mut out = [0.0f32; 4];
        for _ in 0..REPS {
            out = step.step(black_box(s));
            black_box(&out);
        }
        let t1 = cortex_m::peripheral::SYST::get_current();
        let ticks = t0.wrapping_sub(t1) & 0x00ff_ffff;
        hprintln!(
            "s {} {} {:08x} {:08x} {:08x} {:08x}",
            k,
            ticks,
            out[0].to_bits(),
            out[1].to_bits(),
            out[2].to_bits(),
            out[3].to_bits()
        );
    }
    hprintln!("stack {}", stack_used);
    hprintln!("end");
    debug::exit(debug::EXIT_SUCCESS);
    loop {}
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}
