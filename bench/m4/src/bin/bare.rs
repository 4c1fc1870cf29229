//! The loop alone: a "step" that moves four of its inputs to its outputs (subtracted from the
//! other binaries' ticks, state by state).
#![no_std]
#![no_main]
use idapbc_bench_m4::{run, Step};

#[no_mangle]
#[inline(never)]
pub fn m4_step_bare(s: &[f32; 5]) -> [f32; 4] {
    [s[0], s[1], s[2], s[4]]
}

struct Bare;
impl Step for Bare {
    fn step(&mut self, s: &[f32; 5]) -> [f32; 4] {
        m4_step_bare(s)
    }
}

#[cortex_m_rt::entry]
fn main() -> ! {
    run("bare", idapbc_bench_m4::HALF_UIPS, &mut Bare)
}
