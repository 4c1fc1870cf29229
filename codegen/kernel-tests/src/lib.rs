//! The f32 math kernels of `idapbc-codegen` (`codegen/src/kernels/f32.rs`), compiled here
//! from the same file so that their exhaustive tests (`tests/exhaustive.rs`) run optimised
//! (`[profile.dev.package.idapbc-kernel-tests]` in the workspace manifest) without making
//! the code generator itself an optimised build.

#![forbid(unsafe_code)]
#![allow(rustdoc::broken_intra_doc_links)]

#[path = "../../src/kernels/f32.rs"]
#[allow(
    clippy::excessive_precision,
    clippy::unreadable_literal,
    clippy::neg_cmp_op_on_partial_ord,
    clippy::approx_constant
)]
pub mod f32;

/// The error of `got` against the exact value `exact` (an f64 approximation of it), in ulps of
/// f32 at `exact`: |got − exact| / ulp(exact), where ulp(y) = 2^(⌊log2 |y|⌋ − 23) for normal
/// |y| and 2^−149 below. 0 when both are the same NaN class or the same infinity.
pub fn ulp_error(got: f32, exact: f64) -> f64 {
    if exact.is_nan() {
        return if got.is_nan() { 0.0 } else { f64::INFINITY };
    }
    if exact.is_infinite() || got.is_infinite() || got.is_nan() {
        return if f64::from(got) == exact {
            0.0
        } else {
            f64::INFINITY
        };
    }
    let a = exact.abs();
    // floor(log2 |exact|), from the f64 exponent (exact is never subnormal in f64 here: the
    // results of interest are at least 2^-149).
    let binade = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let e = if binade < -126 { -149 } else { binade - 23 };
    (f64::from(got) - exact).abs() * f64::from_bits(((1023 - e) as u64) << 52)
}

/// The worst case of one kernel over a range: the largest ulp error, where, and how many
/// results differ from the reference rounded to f32.
#[derive(Clone, Copy, Debug, Default)]
pub struct Worst {
    /// The largest [`ulp_error`].
    pub ulp: f64,
    /// The argument of that error.
    pub at: f32,
    /// Results that are not the f32 nearest to the reference.
    pub not_nearest: u64,
    /// Results that are not finite where the reference is, or differ in NaN-ness.
    pub bad: u64,
    /// Arguments tested.
    pub count: u64,
}

impl Worst {
    /// Records `got` against the reference `exact` at `x`. Only a result that is not the
    /// reference rounded to f32 has its error measured (the others are within half an ulp).
    #[inline]
    pub fn add(&mut self, x: f32, got: f32, exact: f64) {
        self.count += 1;
        let nearest = exact as f32;
        if got.to_bits() == nearest.to_bits() || (got.is_nan() && nearest.is_nan()) {
            return;
        }
        self.not_nearest += 1;
        let e = ulp_error(got, exact);
        if !e.is_finite() {
            self.bad += 1;
        }
        if e > self.ulp {
            self.ulp = e;
            self.at = x;
        }
    }

    /// The worse of two.
    pub fn merge(self, o: Worst) -> Worst {
        let (ulp, at) = if o.ulp > self.ulp {
            (o.ulp, o.at)
        } else {
            (self.ulp, self.at)
        };
        Worst {
            ulp,
            at,
            not_nearest: self.not_nearest + o.not_nearest,
            bad: self.bad + o.bad,
            count: self.count + o.count,
        }
    }
}

/// Runs `f` on every f32 whose bit pattern is in `lo..=hi`, split over the machine's cores;
/// `f` returns one [`Worst`] per kernel it checks (`N` of them), merged over the range.
pub fn sweep<const N: usize>(
    lo: u32,
    hi: u32,
    f: impl Fn(f32, &mut [Worst; N]) + Sync,
) -> [Worst; N] {
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .clamp(1, 8) as u64;
    // Interleaved chunks, so that every thread gets tiny and large arguments alike.
    let chunk: u64 = 1 << 20;
    let total = u64::from(hi - lo) + 1;
    let chunks = total.div_ceil(chunk);
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                s.spawn(move || {
                    let mut w = [Worst::default(); N];
                    let mut c = t;
                    while c < chunks {
                        let a = u64::from(lo) + c * chunk;
                        let b = (a + chunk - 1).min(u64::from(hi));
                        for bits in a..=b {
                            f(f32::from_bits(bits as u32), &mut w);
                        }
                        c += threads;
                    }
                    w
                })
            })
            .collect();
        let mut acc = [Worst::default(); N];
        for h in handles {
            let w = h.join().expect("a sweep thread panicked");
            for k in 0..N {
                acc[k] = acc[k].merge(w[k]);
            }
        }
        acc
    })
}
