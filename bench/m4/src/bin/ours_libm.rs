//! The same JSON with `math = libm` (the f32 code before the kernels: the `libm` crate's
//! `sincosf` and `logf`).
#![no_std]
#![no_main]
use idapbc_bench_m4::{run, Step};

mod gen {
    idapbc_derive::model!("../../controller/model/uips.json", float = f32, math = libm);
}
use gen::{Model, Params};

#[no_mangle]
#[inline(never)]
pub fn m4_step_ours_libm(m: &Model, s: &[f32; 5]) -> [f32; 4] {
    let o = m.iida_step(s[0], s[1], s[2], s[3], s[4]);
    [o.v, o.zeta_dot, o.u1, o.H_d]
}

struct Ours(Model);
impl Step for Ours {
    fn step(&mut self, s: &[f32; 5]) -> [f32; 4] {
        m4_step_ours_libm(&self.0, s)
    }
}

#[cortex_m_rt::entry]
fn main() -> ! {
    run("ours_libm", idapbc_bench_m4::HALF_UIPS, &mut Ours(Model::new(&Params::DEFAULT)))
}
