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

/// The host benchmark's states (`idapbc_bench::states`), rounded to f32.
pub fn states() -> [[f32; 5]; STATES] {
    let mut rng = idapbc_rng::SplitMix64::new(0x1da9_bc00_5eed_0001);
    let mut next = move || (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
    let mut out = [[0.0f32; 5]; STATES];
    for s in out.iter_mut() {
        *s = [
            (0.5 * next()) as f32,
            (1.2 * next()) as f32,
            (2.0 * next()) as f32,
            (6.0 * next()) as f32,
            (20.0 * next()) as f32,
        ];
    }
    out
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

/// Runs every state REPS times through `step`, prints the ticks and outputs, exits.
pub fn run(name: &str, step: &mut dyn Step) -> ! {
    let states = states();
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
