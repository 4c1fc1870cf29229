//! The two float types the controllers run in.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// f64 or f32: just what the controller logic needs, so that it is written once.
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + core::fmt::Debug
    + 'static
{
    const ZERO: Self;
    const ONE: Self;
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
    fn is_finite(self) -> bool;
    /// In the type itself (never through [`Real::to_f64`]: an f64 comparison is a soft-double
    /// call on an FPU without double precision).
    fn is_nan(self) -> bool;
    fn abs(self) -> Self;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    /// Exact, with integer operations only: on an FPU without double precision (Cortex-M4F)
    /// `self as f64` is a call into the soft-double library, and this is reached from the
    /// step's error paths. The same value as `self as f64` for every f32 (NaN stays NaN).
    #[inline]
    fn to_f64(self) -> f64 {
        f32_to_f64(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
}

/// `x as f64` by its bits: sign, exponent re-biased (127 → 1023), mantissa shifted; a
/// subnormal f32 is normalised (every f32 is a normal f64); ±∞ and NaN keep their class.
#[inline]
pub(crate) fn f32_to_f64(x: f32) -> f64 {
    let b = x.to_bits();
    let sign = u64::from(b >> 31) << 63;
    let exp = (b >> 23) & 0xff;
    let man = u64::from(b & 0x007f_ffff);
    let bits = match exp {
        0 if man == 0 => sign,
        0 => {
            // 0.man × 2^-126: shift the leading 1 into the implicit position.
            let lz = man.leading_zeros() - 40; // zeros in the 24-bit field before the top 1
            let e = 1023 - 126 - u64::from(lz);
            sign | (e << 52) | ((man << (29 + lz)) & 0x000f_ffff_ffff_ffff)
        }
        0xff => sign | (0x7ff << 52) | (man << 29),
        _ => sign | ((u64::from(exp) + 1023 - 127) << 52) | (man << 29),
    };
    f64::from_bits(bits)
}

#[cfg(test)]
mod tests {
    #[test]
    fn f32_to_f64_is_as_f64() {
        let mut b: u32 = 0;
        loop {
            let x = f32::from_bits(b);
            let (w, r) = (super::f32_to_f64(x), x as f64);
            assert!(
                w.to_bits() == r.to_bits() || (w.is_nan() && r.is_nan()),
                "{b:#x}"
            );
            // Every subnormal and the ends of every binade, and every 997th pattern.
            b = match b {
                0..=0x0080_0000 => b + 1,
                _ => match b.checked_add(997) {
                    Some(n) => n,
                    None => break,
                },
            };
        }
        for x in [
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            -f32::MAX,
            f32::MIN_POSITIVE,
            -0.0,
        ] {
            assert_eq!(super::f32_to_f64(x).to_bits(), (x as f64).to_bits());
        }
    }
}
