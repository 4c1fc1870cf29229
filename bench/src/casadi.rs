//! CasADi's own generated C for `iida_step`, called through FFI.
//!
//! `bench/build.rs` asks `bench/casadi_c.py` for the C (CasADi's `CodeGenerator`) and
//! compiles it with `-O3`. The parameters are symbols in the design, so they are inputs of
//! the C function: a CasADi user passes the fixed parameter values at every call, and the C
//! recomputes every parameter-only subexpression. [`CasadiHoisted`] is the same with that
//! part taken out once by CasADi's own `extract_parametric`.
//!
//! Without Python, casadi or a C compiler at build time, [`SKIP`] says why and the
//! constructors return `Err(SKIP)`.

use controller::systems::uips::f64::Params;

mod gen {
    include!(concat!(env!("OUT_DIR"), "/casadi_gen.rs"));
}
pub use gen::{CC_COMMAND, N_HOISTED, SKIP, STATS};

/// A value of [`STATS`] (`key=value` lines written by `bench/casadi_c.py`).
#[must_use]
pub fn stat(key: &str) -> Option<&'static str> {
    STATS
        .lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix('='))
}

/// `Ok(())` when the C is linked, else `Err(why)`.
pub fn available() -> Result<(), &'static str> {
    if cfg!(casadi_c) {
        Ok(())
    } else {
        Err(SKIP)
    }
}

#[cfg(casadi_c)]
mod ffi {
    use core::ffi::c_int;
    /// CasADi's `casadi_int` (`long long int`).
    pub type CasadiInt = i64;
    extern "C" {
        pub fn casadi_iida_step(
            arg: *const *const f64,
            res: *const *mut f64,
            iw: *mut CasadiInt,
            w: *mut f64,
            mem: c_int,
        ) -> c_int;
        pub fn casadi_iida_pre(
            arg: *const *const f64,
            res: *const *mut f64,
            iw: *mut CasadiInt,
            w: *mut f64,
            mem: c_int,
        ) -> c_int;
        pub fn casadi_iida_step_hoisted(
            arg: *const *const f64,
            res: *const *mut f64,
            iw: *mut CasadiInt,
            w: *mut f64,
            mem: c_int,
        ) -> c_int;
        pub fn casadi_iida_step_work(
            sz_arg: *mut CasadiInt,
            sz_res: *mut CasadiInt,
            sz_iw: *mut CasadiInt,
            sz_w: *mut CasadiInt,
        ) -> c_int;
    }
}

/// `casadi_iida_step(x[5], p[N]) -> (v, ζ̇, u1, H_d)`, the parameters passed at every call.
#[derive(Clone, Debug)]
pub struct Casadi {
    p: [f64; Params::NAMES.len()],
}

impl Casadi {
    /// With these parameters, or `Err(SKIP)` when the C is not built.
    pub fn new(p: &Params) -> Result<Casadi, &'static str> {
        available()?;
        Ok(Casadi { p: p.to_array() })
    }

    /// One step: `[v, zeta_dot, u1, H_d]`.
    #[inline]
    #[must_use]
    pub fn step(&self, s: &[f64; 5]) -> [f64; 4] {
        step_with(&self.p, s)
    }
}

/// `casadi_iida_pre(p) -> e` once, then `casadi_iida_step_hoisted(x, p, e)` per step.
#[derive(Clone, Debug)]
pub struct CasadiHoisted {
    p: [f64; Params::NAMES.len()],
    #[allow(dead_code)]
    e: [f64; N_HOISTED],
}

impl CasadiHoisted {
    /// With these parameters (computes the parameter-only values once).
    pub fn new(p: &Params) -> Result<CasadiHoisted, &'static str> {
        available()?;
        #[allow(unused_mut)]
        let mut h = CasadiHoisted {
            p: p.to_array(),
            e: [0.0; N_HOISTED],
        };
        #[cfg(casadi_c)]
        {
            let arg = [h.p.as_ptr()];
            let res = [h.e.as_mut_ptr()];
            // SAFETY: one input of 18 entries, one output of N_HOISTED entries.
            unsafe {
                ffi::casadi_iida_pre(
                    arg.as_ptr(),
                    res.as_ptr(),
                    core::ptr::null_mut(),
                    core::ptr::null_mut(),
                    0,
                );
            }
        }
        Ok(h)
    }

    /// One step: `[v, zeta_dot, u1, H_d]`.
    #[inline]
    #[must_use]
    pub fn step(&self, s: &[f64; 5]) -> [f64; 4] {
        #[cfg(casadi_c)]
        {
            let mut out = [0.0f64; 4];
            let o = out.as_mut_ptr();
            let arg = [s.as_ptr(), self.p.as_ptr(), self.e.as_ptr()];
            // SAFETY: inputs of 5, 18 and N_HOISTED entries, 4 scalar outputs.
            unsafe {
                let res = [o, o.add(1), o.add(2), o.add(3)];
                ffi::casadi_iida_step_hoisted(
                    arg.as_ptr(),
                    res.as_ptr(),
                    core::ptr::null_mut(),
                    core::ptr::null_mut(),
                    0,
                );
            }
            out
        }
        #[cfg(not(casadi_c))]
        {
            let _ = s;
            [f64::NAN; 4]
        }
    }
}

/// `casadi_iida_step` with the parameters `p` passed by the caller (what [`Casadi::step`] does
/// with its own copy); for `crate::systems`.
#[inline]
#[must_use]
pub fn step_with(p: &[f64; Params::NAMES.len()], s: &[f64; 5]) -> [f64; 4] {
    #[cfg(casadi_c)]
    {
        let mut out = [0.0f64; 4];
        let o = out.as_mut_ptr();
        // SX functions need no work vectors (casadi_iida_step_work: sz_iw = sz_w = 0).
        let arg = [s.as_ptr(), p.as_ptr()];
        // SAFETY: `arg` holds the 2 inputs (5 and 18 entries), `res` the 4 scalar outputs,
        // as the generated signature `(x[5], p[N]) -> (v, zeta_dot, u1, H_d)` needs.
        unsafe {
            let res = [o, o.add(1), o.add(2), o.add(3)];
            ffi::casadi_iida_step(
                arg.as_ptr(),
                res.as_ptr(),
                core::ptr::null_mut(),
                core::ptr::null_mut(),
                0,
            );
        }
        out
    }
    #[cfg(not(casadi_c))]
    {
        let _ = (p, s);
        [f64::NAN; 4]
    }
}

/// The work sizes CasADi reports for `casadi_iida_step` (`[sz_arg, sz_res, sz_iw, sz_w]`).
#[cfg(casadi_c)]
#[must_use]
pub fn work_sizes() -> [i64; 4] {
    let mut s = [0i64; 4];
    // SAFETY: four out-pointers to scalars.
    unsafe {
        let p = s.as_mut_ptr();
        ffi::casadi_iida_step_work(p, p.add(1), p.add(2), p.add(3));
    }
    s
}
