//! `iida_step` of `firmware/src/systems/iwp.rs` (`idapbc codegen --float f32`, the float-only
//! kernels), parameters hoisted once by `Model::new`.
#![no_std]
#![no_main]
use idapbc_bench_m4::{run, Step, HALF_IWP};
use idapbc_firmware::systems::iwp::{Model, Params};

#[no_mangle]
#[inline(never)]
pub fn m4_step_ours_iwp(m: &Model, s: &[f32; 5]) -> [f32; 4] {
    let o = m.iida_step(s[0], s[1], s[2], s[3], s[4]);
    [o.v, o.zeta_dot, o.u1, o.H_d]
}

struct Ours(Model);
impl Step for Ours {
    fn step(&mut self, s: &[f32; 5]) -> [f32; 4] {
        m4_step_ours_iwp(&self.0, s)
    }
}

#[cortex_m_rt::entry]
fn main() -> ! {
    run("ours_iwp", HALF_IWP, &mut Ours(Model::new(&Params::DEFAULT)))
}
