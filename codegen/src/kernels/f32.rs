//! Float-only math kernels for f32 code on single-precision FPUs (Cortex-M4F and the like).
//!
//! Every operation here is an `f32` or `u32`/`i32` operation: no `f64`, so nothing becomes a
//! soft-double call on an FPU without double precision. The generated code of
//! [`Math::Kernels`](crate::Math::Kernels) contains the items of this file that it calls,
//! copied verbatim by [`crate::kernels`] into a private module `kernels`; this file is also
//! compiled as [`crate::kernels::f32`] so that the very same code is tested exhaustively
//! (`codegen/kernel-tests`: every f32 of each accurate domain against the f64 `std` function
//! rounded to f32).
//!
//! | kernel | accurate domain | bound (ulp, against the correctly rounded value) |
//! |---|---|---|
//! | `sincos` (`sin`, `cos` are its two halves) | \|x\| ≤ `SINCOS_MAX` | see `docs/kernels.md` |
//! | `log` | every positive finite f32 (subnormals too) | see `docs/kernels.md` |
//! | `atan` | every f32 | see `docs/kernels.md` |
//!
//! Outside the accurate domain every kernel still returns a sane value and never panics:
//! `sin`/`cos` of a finite |x| > `SINCOS_MAX` are finite and in [−1, 1] (their argument
//! reduction loses accuracy there), NaN or ±∞ give NaN; `log` follows IEEE 754 (−∞ at ±0,
//! NaN below 0 and at NaN, +∞ at +∞). The coefficients come from
//! `codegen/src/kernels/fit.py` (Chebyshev fits of the reduced functions).
//!
//! Nothing here is `unsafe`, indexes, or can overflow: integer arithmetic on bit patterns is
//! wrapping, and float-to-int conversions saturate.

/// 2/π.
const FRAC_2_PI: f32 = 6.3661975e-1;
/// 1.5 · 2^23: `t + MAGIC − MAGIC` is `t` rounded to an integer for |t| < 2^22, and the low
/// bits of `t + MAGIC` are that integer's.
const MAGIC: f32 = 12582912.0;
/// π/2 = PIO2_1 + PIO2_2 + PIO2_3 + PIO2_4; the first three have 11 significant bits, so
/// `k · PIO2_i` is exact for |k| < 2^13.
const PIO2_1: f32 = 1.5703125;
/// See `PIO2_1`.
const PIO2_2: f32 = 4.837512969970703125e-4;
/// See `PIO2_1`.
const PIO2_3: f32 = 7.5495336204767227172851562e-8;
/// See `PIO2_1`.
const PIO2_4: f32 = 2.563344e-12;
/// The largest |x| for which the argument reduction of [`sincos`] is accurate (tested).
pub const SINCOS_MAX: f32 = 256.0;
/// The largest |x| of [`sincos`]'s inlined path, `reduce_near` (k = round(x · 2/π) is −1, 0
/// or 1 there); larger ones go through the cold `sincos_wide`.
pub const SINCOS_NEAR: f32 = 2.0;
/// π/2 = PIO2_HI + PIO2_LO + PIO2_LO2 (24 significant bits each), for `reduce_near`.
const PIO2_LO2: f32 = -1.7151245e-15;
/// sin r = r + r z (S1 + z (S2 + z S3)), z = r², |r| ≤ π/4.
const S1: f32 = -1.6666664e-1;
/// See `S1`.
const S2: f32 = 8.332748e-3;
/// See `S1`.
const S3: f32 = -1.9587841e-4;
/// cos r = 1 − z/2 + z² (C1 + z (C2 + z C3)), z = r², |r| ≤ π/4.
const C1: f32 = 4.1666664e-2;
/// See `C1`.
const C2: f32 = -1.3888302e-3;
/// See `C1`.
const C3: f32 = 2.4547891e-5;

/// x = k π/2 + r + r_lo with |r| ≲ π/4: returns (r, r_lo, k mod 4). r_lo is what r lost to
/// rounding (|r_lo| ≤ ulp(r)/2 or so). For |x| ≤ `SINCOS_MAX`.
#[inline(always)]
fn reduce_pio2(x: f32) -> (f32, f32, u32) {
    let big = x * FRAC_2_PI + MAGIC;
    let q = big.to_bits() & 3;
    let k = big - MAGIC;
    // Cody–Waite: x − k·PIO2_1 and the products k·PIO2_{2,3} are exact; each of the next two
    // subtractions is exact when r is small (Sterbenz), and otherwise its rounding error e is
    // recovered exactly (Fast2Sum); the errors and the last, tiny part go into r_lo.
    let t1 = x - k * PIO2_1;
    let p2 = k * PIO2_2;
    let r2 = t1 - p2;
    let e2 = (t1 - r2) - p2;
    let p3 = k * PIO2_3;
    let r3 = r2 - p3;
    let e3 = (r2 - r3) - p3;
    let lo = (e2 + e3) - k * PIO2_4;
    let r = r3 + lo;
    let r_lo = (r3 - r) + lo;
    (r, r_lo, q)
}

/// x = k π/2 + r + r_lo for |x| ≤ `SINCOS_NEAR`, where k is −1, 0 or 1: returns (r, r_lo,
/// k mod 4). With |k| ≤ 1 the products k·PIO2_HI and k·PIO2_LO are exact, and so is
/// t1 = x − k·PIO2_HI (x and PIO2_HI are multiples of 2^-24 and |t1| < 1); r = t1 − k·PIO2_LO
/// rounds once, and its error is recovered exactly (Fast2Sum: t1 is 0 or at least 2^-24 in
/// magnitude, above |PIO2_LO|) into r_lo together with the last part, so
/// |r_lo| ≤ ulp(r)/2 + 2^-49. x = k π/2 + r + r_lo to within 2^-73 or so.
#[inline(always)]
fn reduce_near(x: f32) -> (f32, f32, u32) {
    let big = x * FRAC_2_PI + MAGIC;
    let q = big.to_bits() & 3;
    let k = big - MAGIC;
    let t1 = x - k * PIO2_HI;
    let p2 = k * PIO2_LO;
    let r = t1 - p2;
    let r_lo = ((t1 - r) - p2) - k * PIO2_LO2;
    (r, r_lo, q)
}

/// sin(r + r_lo) for |r| ≤ π/4 (with z = r²): sin r + r_lo cos r, cos r ≈ 1.
#[inline(always)]
fn sin_poly(r: f32, r_lo: f32, z: f32) -> f32 {
    r + (r * z * (S1 + z * (S2 + z * S3)) + r_lo)
}

/// cos(r + r_lo) for |r| ≤ π/4 (with z = r²): cos r − r_lo sin r, sin r ≈ r.
#[inline(always)]
fn cos_poly(r: f32, r_lo: f32, z: f32) -> f32 {
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    // w + the rounding error of 1 − hz + the polynomial's tail − r_lo r.
    w + ((((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * C3))) - r * r_lo)
}

/// The bits of 2^-12: below it, sin x rounds to x and cos x to 1.
const SINCOS_TINY_BITS: u32 = 0x3980_0000;

/// 2^-12 ≤ |x| ≤ `SINCOS_NEAR`, as one unsigned compare on the bits (false for NaN).
#[inline(always)]
fn sincos_near(x: f32) -> bool {
    (x.to_bits() & 0x7fff_ffff).wrapping_sub(SINCOS_TINY_BITS)
        <= SINCOS_NEAR.to_bits() - SINCOS_TINY_BITS
}

/// (sin x, cos x) off the main path. |x| < 2^-12: (x, 1), the correctly rounded values
/// (|sin x − x| ≤ |x|³/6 and x²/2 are below half an ulp). `SINCOS_NEAR` < |x| ≤ `SINCOS_MAX`:
/// the four-part reduction `reduce_pio2`, as accurate. NaN and ±∞: NaN. A finite
/// |x| > `SINCOS_MAX`: the same reduction with k rounded by a saturating conversion and r
/// clamped to [−π/4, π/4], so both values are finite and in [−1, 1] (but inaccurate).
#[cold]
#[inline(never)]
fn sincos_wide(x: f32) -> (f32, f32) {
    let ax = x.to_bits() & 0x7fff_ffff;
    if ax < SINCOS_TINY_BITS {
        return (x, 1.0);
    }
    if ax >= 0x7f80_0000 {
        return (f32::NAN, f32::NAN);
    }
    if ax <= SINCOS_MAX.to_bits() {
        let (r, r_lo, q) = reduce_pio2(x);
        let z = r * r;
        return quadrant(sin_poly(r, r_lo, z), cos_poly(r, r_lo, z), q);
    }
    let t = x * FRAC_2_PI;
    let k = (t + if t < 0.0 { -0.5 } else { 0.5 }) as i32;
    let kf = k as f32;
    let mut r = x - kf * PIO2_1 - kf * PIO2_2 - kf * PIO2_3 - kf * PIO2_4;
    if !(r <= 0.785_398_2) {
        r = 0.785_398_2;
    }
    if !(r >= -0.785_398_2) {
        r = -0.785_398_2;
    }
    let z = r * r;
    quadrant(sin_poly(r, 0.0, z), cos_poly(r, 0.0, z), (k & 3) as u32)
}

/// (sin x, cos x) from (sin r, cos r) and q = k mod 4.
#[inline(always)]
fn quadrant(s: f32, c: f32, q: u32) -> (f32, f32) {
    let (s, c) = if q & 1 == 0 { (s, c) } else { (c, -s) };
    if q & 2 == 0 {
        (s, c)
    } else {
        (-s, -c)
    }
}

/// sin x and cos x with one argument reduction. Accurate for |x| ≤ `SINCOS_MAX`; the inlined
/// path is 2^-12 ≤ |x| ≤ `SINCOS_NEAR` (every shipped law's angle), the rest is `sincos_wide`.
#[inline]
pub fn sincos(x: f32) -> (f32, f32) {
    if !sincos_near(x) {
        return sincos_wide(x);
    }
    let (r, r_lo, q) = reduce_near(x);
    let z = r * r;
    quadrant(sin_poly(r, r_lo, z), cos_poly(r, r_lo, z), q)
}

/// sin x: `sincos(x).0`, so it has the bits (and the tested bound) of `sincos`.
#[inline]
pub fn sin(x: f32) -> f32 {
    sincos(x).0
}

/// cos x: `sincos(x).1`.
#[inline]
pub fn cos(x: f32) -> f32 {
    sincos(x).1
}

/// ln 2 = LN2_HI + LN2_LO; LN2_HI has 12 significant bits, so `e · LN2_HI` is exact.
const LN2_HI: f32 = 6.93115234375e-1;
/// See `LN2_HI`.
const LN2_LO: f32 = 3.1946183e-5;
/// log(1 + f) = f − s (f − z (L1 + z (L2 + z L3))), s = f/(2 + f), z = s².
const L1: f32 = 6.6666687e-1;
/// See `L1`.
const L2: f32 = 3.9988777e-1;
/// See `L1`.
const L3: f32 = 2.9580158e-1;
/// The bits of √½: the mantissa range [√½, √2) is brought to exponent 0.
const SQRT_HALF_BITS: u32 = 0x3f35_04f3;

/// The natural logarithm. Accurate for every positive finite f32, subnormals included; IEEE
/// 754 values elsewhere (−∞ at ±0, NaN below 0 and at NaN, +∞ at +∞).
#[inline]
pub fn log(x: f32) -> f32 {
    let ix = x.to_bits();
    // Positive, normal and finite: 0x0080_0000 <= ix < 0x7f80_0000.
    if ix.wrapping_sub(0x0080_0000) >= 0x7f00_0000 {
        return log_special(x);
    }
    log_normal(ix, 0)
}

/// log x for the bits `ix` of a positive normal x, minus `bias` · ln 2 (see `log_special`).
#[inline(always)]
fn log_normal(ix: u32, bias: i32) -> f32 {
    // x = 2^e m with m in [√½, √2).
    let iy = ix.wrapping_add(0x3f80_0000 - SQRT_HALF_BITS);
    let e = ((iy >> 23) as i32) - 127 - bias;
    let m = f32::from_bits((iy & 0x007f_ffff).wrapping_add(SQRT_HALF_BITS));
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let z = s * s;
    let lm = f - s * (f - z * (L1 + z * (L2 + z * L3)));
    let ef = e as f32;
    (lm + ef * LN2_LO) + ef * LN2_HI
}

/// log x for subnormal, zero, negative, infinite or NaN x.
#[cold]
#[inline(never)]
fn log_special(x: f32) -> f32 {
    let ix = x.to_bits();
    if ix & 0x7fff_ffff == 0 {
        return f32::NEG_INFINITY;
    }
    if ix >= 0x8000_0000 || ix > 0x7f80_0000 {
        return f32::NAN;
    }
    if ix == 0x7f80_0000 {
        return f32::INFINITY;
    }
    // Subnormal: scale by 2^25 (exact), then take 25 ln 2 off.
    log_normal((x * 33554432.0).to_bits(), 25)
}

/// π/2 = PIO2_HI + PIO2_LO (+ PIO2_LO2).
const PIO2_HI: f32 = 1.5707964;
/// See `PIO2_HI`.
const PIO2_LO: f32 = -4.371139e-8;
/// π/4 = PIO4_HI + PIO4_LO.
const PIO4_HI: f32 = 7.853982e-1;
/// See `PIO4_HI`.
const PIO4_LO: f32 = -2.1855694e-8;
/// tan(π/8) and tan(3π/8): the bounds of the three reduction intervals.
const TAN_PI_8: f32 = 4.1421357e-1;
/// See `TAN_PI_8`.
const TAN_3PI_8: f32 = 2.4142137;
/// atan t = t + t z (A1 + z (A2 + z (A3 + z (A4 + z A5)))), z = t², |t| ≤ tan(π/8).
const A1: f32 = -3.333333e-1;
/// See `A1`.
const A2: f32 = 1.999954e-1;
/// See `A1`.
const A3: f32 = -1.4263944e-1;
/// See `A1`.
const A4: f32 = 1.0743605e-1;
/// See `A1`.
const A5: f32 = -6.451509e-2;

/// The arctangent, in (−π/2, π/2). Accurate for every f32; NaN gives NaN.
#[inline]
pub fn atan(x: f32) -> f32 {
    let sign = x.to_bits() & 0x8000_0000;
    let a = f32::from_bits(x.to_bits() & 0x7fff_ffff);
    // |x| < 2^-13: atan x rounds to x (|atan x − x| < |x|³/3 < half an ulp of x), and the
    // polynomial would only compute subnormal squares.
    if a < 1.220_703_1e-4 {
        return x;
    }
    // atan a = off + atan t, |t| ≤ tan(π/8).
    let (t, hi, lo) = if a > TAN_3PI_8 {
        (-1.0 / a, PIO2_HI, PIO2_LO)
    } else if a > TAN_PI_8 {
        ((a - 1.0) / (a + 1.0), PIO4_HI, PIO4_LO)
    } else {
        (a, 0.0, 0.0)
    };
    let z = t * t;
    let p = t * z * (A1 + z * (A2 + z * (A3 + z * (A4 + z * A5))));
    let v = hi + ((p + lo) + t);
    f32::from_bits(v.to_bits() ^ sign)
}

/// ln(1 + x), accurate near 0 where `log(1.0 + x)` is not. Goldberg's composition of
/// [`log`]: with u = 1 + x rounded, ln(1 + x) = ln(u) · x/(u − 1) (u − 1 is exact), which
/// cancels the rounding of u to first order. x < 2^-24 or so (u = 1): x itself (ln(1 + x) =
/// x − x²/2 + …, so x is within an ulp). IEEE values elsewhere: −∞ at −1, NaN below −1 and
/// at NaN, +∞ at +∞.
#[inline]
pub fn log1p(x: f32) -> f32 {
    let u = 1.0 + x;
    if u == 1.0 {
        return x;
    }
    if u == f32::INFINITY {
        return u;
    }
    log(u) * (x / (u - 1.0))
}

/// f32 with the sign bit of `sign` (its other bits ignored) on the magnitude `a ≥ 0`.
#[inline(always)]
fn with_sign(a: f32, sign: u32) -> f32 {
    f32::from_bits(a.to_bits() | (sign & 0x8000_0000))
}

/// The inverse hyperbolic sine, musl's composition over [`log`] and [`log1p`] on |x|, the
/// sign put back last: |x| < 2^-12: x (asinh x = x − x³/6 + …); |x| < 2:
/// log1p(|x| + x²/(√(x² + 1) + 1)); |x| < 2^12: log(2|x| + 1/(√(x² + 1) + |x|)); |x| < 2^126:
/// log(2|x|); above: log(|x|) + ln 2 (with ln 2 in two parts). NaN gives NaN, ±∞ gives ±∞.
#[inline]
pub fn asinh(x: f32) -> f32 {
    let sign = x.to_bits();
    let a = f32::from_bits(sign & 0x7fff_ffff);
    let v = if a < 2.44140625e-4 {
        a
    } else if a < 2.0 {
        log1p(a + a * a / (::libm::sqrtf(a * a + 1.0) + 1.0))
    } else if a < 4096.0 {
        log(2.0 * a + 1.0 / (::libm::sqrtf(a * a + 1.0) + a))
    } else if a < 8.507059e37 {
        // 2^12 ≤ |x| < 2^126: log(2|x|), 2|x| exact (one rounding fewer than log + ln 2).
        log(2.0 * a)
    } else {
        // Also NaN (log(NaN) is NaN) and +∞.
        (log(a) + LN2_LO) + LN2_HI
    };
    with_sign(v, sign)
}

/// The inverse hyperbolic cosine, musl's composition over [`log`] and [`log1p`]: x < 2:
/// log1p(t + √(t (t + 2))), t = x − 1 (exact); x < 2^12: log(2x − 1/(x + √(x² − 1)));
/// x < 2^126: log(2x); above: log(x) + ln 2. NaN for x < 1 and for NaN; +∞ at +∞.
#[inline]
pub fn acosh(x: f32) -> f32 {
    if !(x >= 1.0) {
        return f32::NAN;
    }
    if x < 2.0 {
        let t = x - 1.0;
        log1p(t + ::libm::sqrtf(t * (t + 2.0)))
    } else if x < 4096.0 {
        log(2.0 * x - 1.0 / (x + ::libm::sqrtf(x * x - 1.0)))
    } else if x < 8.507059e37 {
        log(2.0 * x)
    } else {
        (log(x) + LN2_LO) + LN2_HI
    }
}

/// The inverse hyperbolic tangent, musl's composition over [`log1p`] on |x|, the sign put
/// back last: |x| < 2^-12: x (atanh x = x + x³/3 + …); |x| < ½: ½ log1p(2|x| + 2x²/(1 − |x|));
/// else ½ log1p(2|x|/(1 − |x|)). ±∞ at ±1, NaN for |x| > 1 and for NaN.
#[inline]
pub fn atanh(x: f32) -> f32 {
    let sign = x.to_bits();
    let a = f32::from_bits(sign & 0x7fff_ffff);
    let v = if a < 2.44140625e-4 {
        a
    } else if a < 0.5 {
        let a2 = a + a;
        0.5 * log1p(a2 + a2 * a / (1.0 - a))
    } else {
        // Also NaN, and |x| ≥ 1 (+∞ at 1, NaN above: log1p of a value below −1).
        0.5 * log1p((a + a) / (1.0 - a))
    };
    with_sign(v, sign)
}

/// Dekker's split constant 2^12 + 1: `a = hi + lo` with 12-bit halves.
const SPLIT: f32 = 4097.0;

/// `a · b = p + e` exactly (Dekker's product without fma; no overflow for |a|, |b| < 2^100).
#[inline(always)]
fn two_prod(a: f32, b: f32) -> (f32, f32) {
    let p = a * b;
    let (ca, cb) = (SPLIT * a, SPLIT * b);
    let (ah, bh) = (ca - (ca - a), cb - (cb - b));
    let (al, bl) = (a - ah, b - bh);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// 2^k for an integer −126 ≤ k ≤ 127 (exact, normal).
#[inline(always)]
fn pow2(k: i32) -> f32 {
    f32::from_bits(((k + 127) as u32) << 23)
}

/// √(x² + y²) without overflow or underflow, symmetric in its arguments (bit for bit). The
/// larger magnitude a is scaled by an exact power of two into [1, 2); then h = √(a² + b²) in
/// f32 is corrected once by the exact residual (a² + b² − h²)/(2h), the squares split exactly
/// by [`two_prod`]. When b < 2^-25 a, a itself (the correctly rounded value). IEEE 754 values
/// elsewhere: +∞ if either is infinite (even with a NaN), else NaN if either is NaN.
#[inline]
pub fn hypot(x: f32, y: f32) -> f32 {
    let (ix, iy) = (x.to_bits() & 0x7fff_ffff, y.to_bits() & 0x7fff_ffff);
    let (ia, ib) = if ix >= iy { (ix, iy) } else { (iy, ix) };
    if ia >= 0x7f80_0000 {
        // ∞ beats NaN (IEEE 754 hypot).
        return if ia == 0x7f80_0000 || ib == 0x7f80_0000 {
            f32::INFINITY
        } else {
            f32::NAN
        };
    }
    let (mut a, mut b) = (f32::from_bits(ia), f32::from_bits(ib));
    if ib == 0 || (ia >> 23) - (ib >> 23) > 25 {
        return a;
    }
    // Subnormal or tiny a: scale both by 2^100 first (exact).
    let mut e = 0i32;
    if ia < 0x0d80_0000 {
        a *= pow2(100);
        b *= pow2(100);
        e = -100;
    }
    let ea = ((a.to_bits() >> 23) as i32) - 127;
    let s = if ea > 126 {
        pow2(-126) * 0.5
    } else {
        pow2(-ea)
    };
    let (a, b) = (a * s, b * s);
    let (pa, ea2) = two_prod(a, a);
    let (pb, eb2) = two_prod(b, b);
    let h = ::libm::sqrtf(pa + pb);
    let (ph, eh) = two_prod(h, h);
    // a² + b² − h², exactly up to the last additions (pa − ph is exact: Sterbenz).
    let r = (((pa - ph) + pb) - eh) + (ea2 + eb2);
    let h = h + r / (h + h);
    // Undo the scaling in two exact steps (2^(ea + e) may be outside the normal range).
    let k = ea + e;
    h * pow2(k / 2) * pow2(k - k / 2)
}
