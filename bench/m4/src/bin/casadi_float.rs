//! CasADi's C of `iida_step` with `casadi_real` = float (`bench/casadi_c.py --float`),
//! compiled by arm-none-eabi-gcc (bench/m4/run.sh), with `sinf`, `cosf`, `logf` for `sin`, `cos`, `log`, newlib's libm.
//! The 18 parameters are inputs, passed at every call, as a CasADi user does.
#![no_std]
#![no_main]
use idapbc_bench_m4::{run, Step};
use idapbc_firmware::systems::uips::Params;

extern "C" {
    fn casadi_iida_step_float(
        arg: *const *const f32,
        res: *const *mut f32,
        iw: *mut i32,
        w: *mut f32,
        mem: i32,
    ) -> i32;
}

#[no_mangle]
#[inline(never)]
pub fn m4_step_casadi_float(p: &[f32; Params::NAMES.len()], s: &[f32; 5]) -> [f32; 4] {
    let mut out = [0.0f32; 4];
    let [o0, o1, o2, o3] = &mut out;
    let arg = [s.as_ptr(), p.as_ptr()];
    let res = [
        o0 as *mut f32,
        o1 as *mut f32,
        o2 as *mut f32,
        o3 as *mut f32,
    ];
    // SAFETY: CasADi's function reads arg[0][0..5] and arg[1][0..18] and writes one value
    // through each res pointer; it needs no iw or w (sz_iw = sz_w = 0).
    unsafe {
        casadi_iida_step_float(
            arg.as_ptr(),
            res.as_ptr(),
            core::ptr::null_mut(),
            core::ptr::null_mut(),
            0,
        );
    }
    out
}

struct Casadi([f32; Params::NAMES.len()]);
impl Step for Casadi {
    fn step(&mut self, s: &[f32; 5]) -> [f32; 4] {
        m4_step_casadi_float(&self.0, s)
    }
}

#[cortex_m_rt::entry]
fn main() -> ! {
    run("casadi_float", idapbc_bench_m4::HALF_UIPS, &mut Casadi(Params::DEFAULT.to_array()))
}
