//! `iida_step` of `controller/model/furuta.json` as `idapbc codegen --float f32` writes it (the
//! float-only kernels), with the opt-in, inexact `reciprocals` pass on (build.rs): a measured
//! proposal, not the firmware's file. Parameters hoisted once by `Model::new`.
#![no_std]
#![no_main]
use idapbc_bench_m4::{run, Step};

#[rustfmt::skip]
#[allow(dead_code, missing_docs, non_snake_case, non_camel_case_types, rustdoc::broken_intra_doc_links, clippy::all, clippy::pedantic)]
mod law {
    include!(concat!(env!("OUT_DIR"), "/furuta_recip.rs"));
}
use law::{Model, Params};

#[no_mangle]
#[inline(never)]
pub fn m4_step_ours_recip_furuta(m: &Model, s: &[f32; 5]) -> [f32; 4] {
    let o = m.iida_step(s[0], s[1], s[2], s[3], s[4]);
    [o.v, o.zeta_dot, o.u1, o.H_d]
}

struct Ours(Model);
impl Step for Ours {
    fn step(&mut self, s: &[f32; 5]) -> [f32; 4] {
        m4_step_ours_recip_furuta(&self.0, s)
    }
}

#[cortex_m_rt::entry]
fn main() -> ! {
    run(
        "ours_recip_furuta",
        idapbc_bench_m4::HALF_FURUTA,
        &mut Ours(Model::new(&Params::DEFAULT)),
    )
}
