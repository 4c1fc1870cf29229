//! Outward-rounded interval arithmetic on `f64`: every operation returns an interval that
//! contains the exact real result for every real in its arguments (docs/certificate.md,
//! "Enclosures").
//!
//! * `+ − × ÷ √` are correctly rounded in IEEE 754, so moving the rounded bound one ulp
//!   outward (`next_down`/`next_up`) encloses the exact value. A zero operand, where the
//!   result is exact, is not moved: exact zeros stay exact (a frictionless model's friction
//!   is `[0, 0]`).
//! * The elementary functions come from the `libm` crate (the musl and FreeBSD algorithms,
//!   whose documented error is below 1 ulp) and are moved [`ULPS`] ulps outward, then clamped
//!   to the function's range. `verify/oracle/enclosures.py` checks them against mpmath at
//!   many points and intervals, box edges and extrema included.
//! * Over an interval, a monotone function is evaluated at the two ends; `sin` and `cos` also
//!   take ±1 whenever the interval may contain an extremum.
//!
//! An interval is `lo ≤ hi`, never NaN; a bound may be infinite. Whether an operation is
//! defined on its arguments (a denominator excluding 0, a logarithm's argument > 0) is the
//! caller's question ([`crate::tape`]); here an undefined case returns [`Interval::ENTIRE`].

mod elementary;

pub use elementary::may_contain_tan_pole;

use core::f64::consts::PI;

/// How many ulps the result of a `libm` elementary function is moved outward.
pub const ULPS: u32 = 4;

/// A closed interval `[lo, hi]` of the extended reals, `lo ≤ hi`.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Interval {
    /// The lower bound.
    pub lo: f64,
    /// The upper bound.
    pub hi: f64,
}

/// The next `f64` above `x` (`+∞` stays; `−∞` goes to `−MAX`).
pub fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        x
    } else if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// The next `f64` below `x`.
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

fn down_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = next_down(x);
    }
    x
}

fn up_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = next_up(x);
    }
    x
}

/// π as an enclosing interval (`PI` is below π by less than one ulp).
pub const PI_IV: Interval = Interval {
    lo: PI,
    hi: 3.141_592_653_589_793_6,
};
/// π/2 enclosed.
const HALF_PI_HI: f64 = 1.570_796_326_794_896_8;

// Named methods rather than operator traits: every one rounds outward, and the call reads as
// the interval operation it is.
#[allow(clippy::should_implement_trait)]
impl Interval {
    /// The whole extended line.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    /// `[0, 0]`.
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };
    /// `[1, 1]`.
    pub const ONE: Interval = Interval { lo: 1.0, hi: 1.0 };

    /// `[lo, hi]`; a NaN bound or `lo > hi` gives [`Interval::ENTIRE`].
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval::ENTIRE
        }
    }

    /// `[x, x]`.
    pub fn point(x: f64) -> Interval {
        Interval::new(x, x)
    }

    /// True if `x` is in the interval.
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// True if 0 is in the interval.
    pub fn contains_zero(self) -> bool {
        self.contains(0.0)
    }

    /// True for `[0, 0]`.
    pub fn is_zero(self) -> bool {
        self.lo == 0.0 && self.hi == 0.0
    }

    /// True if both bounds are finite.
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// True for a single point.
    pub fn is_point(self) -> bool {
        self.lo == self.hi
    }

    /// `hi − lo` (rounded up).
    pub fn width(self) -> f64 {
        next_up(self.hi - self.lo).max(0.0)
    }

    /// A point inside (the midpoint, for finite bounds).
    pub fn mid(self) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => {
                let m = 0.5 * self.lo + 0.5 * self.hi;
                m.clamp(self.lo, self.hi)
            }
            (true, false) => self.lo.max(0.0),
            (false, true) => self.hi.min(0.0),
            (false, false) => 0.0,
        }
    }

    /// The largest magnitude, `max(|lo|, |hi|)`.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The smallest magnitude (0 if the interval contains 0).
    pub fn mig(self) -> f64 {
        if self.contains_zero() {
            0.0
        } else {
            self.lo.abs().min(self.hi.abs())
        }
    }

    /// The smallest interval containing both.
    pub fn hull(self, o: Interval) -> Interval {
        Interval {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    /// The intersection, or `None` if it is empty.
    pub fn intersect(self, o: Interval) -> Option<Interval> {
        let (lo, hi) = (self.lo.max(o.lo), self.hi.min(o.hi));
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// `−x` (exact).
    pub fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }

    /// `x + y`.
    pub fn add(self, o: Interval) -> Interval {
        Interval::new(add_down(self.lo, o.lo), add_up(self.hi, o.hi))
    }

    /// `x − y`.
    pub fn sub(self, o: Interval) -> Interval {
        self.add(o.neg())
    }

    /// `x · y`.
    pub fn mul(self, o: Interval) -> Interval {
        let (a, b, c, d) = (self.lo, self.hi, o.lo, o.hi);
        let p = [(a, c), (a, d), (b, c), (b, d)];
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (x, y) in p {
            lo = lo.min(mul_down(x, y));
            hi = hi.max(mul_up(x, y));
        }
        Interval::new(lo, hi)
    }

    /// `2x` (exact unless it overflows).
    pub fn twice(self) -> Interval {
        self.add(self)
    }

    /// `x · x`, which is never negative.
    pub fn sq(self) -> Interval {
        let m = self.mig();
        let lo = if m == 0.0 { 0.0 } else { mul_down(m, m) };
        let mg = self.mag();
        Interval::new(lo, mul_up(mg, mg))
    }

    /// `1/x`; [`Interval::ENTIRE`] if `x` contains 0.
    pub fn inv(self) -> Interval {
        Interval::ONE.div(self)
    }

    /// `x / y`; [`Interval::ENTIRE`] if `y` contains 0.
    pub fn div(self, o: Interval) -> Interval {
        if o.contains_zero() {
            return Interval::ENTIRE;
        }
        let (a, b, c, d) = (self.lo, self.hi, o.lo, o.hi);
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (x, y) in [(a, c), (a, d), (b, c), (b, d)] {
            lo = lo.min(div_down(x, y));
            hi = hi.max(div_up(x, y));
        }
        Interval::new(lo, hi)
    }

    /// `√x` over the part of `x` that is ≥ 0 ([`Interval::ENTIRE`] if there is none).
    pub fn sqrt(self) -> Interval {
        if self.hi < 0.0 {
            return Interval::ENTIRE;
        }
        let lo = if self.lo <= 0.0 {
            0.0
        } else {
            let s = self.lo.sqrt();
            next_down(s).max(0.0)
        };
        let s = self.hi.sqrt();
        let hi = if self.hi == 0.0 { 0.0 } else { next_up(s) };
        Interval::new(lo, hi)
    }

    /// `|x|` (exact).
    pub fn abs(self) -> Interval {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            self.neg()
        } else {
            Interval::new(0.0, self.mag())
        }
    }

    /// The smaller of the two, elementwise.
    pub fn min(self, o: Interval) -> Interval {
        Interval::new(self.lo.min(o.lo), self.hi.min(o.hi))
    }

    /// The larger of the two, elementwise.
    pub fn max(self, o: Interval) -> Interval {
        Interval::new(self.lo.max(o.lo), self.hi.max(o.hi))
    }
}

/// The rounding error of `s = a + b` (Knuth's TwoSum: exact for finite `s`), so that the
/// exact sum is `s + err`.
fn two_sum_err(a: f64, b: f64, s: f64) -> f64 {
    let bb = s - a;
    (a - (s - bb)) + (b - bb)
}

/// `a + b` rounded down: exact when the sum is (TwoSum), in particular when an operand is 0.
fn add_down(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        return b;
    }
    if b == 0.0 {
        return a;
    }
    let s = a + b;
    if s.is_nan() {
        return f64::NEG_INFINITY;
    }
    if s.is_finite() && two_sum_err(a, b, s) >= 0.0 {
        return s;
    }
    next_down(s)
}

fn add_up(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        return b;
    }
    if b == 0.0 {
        return a;
    }
    let s = a + b;
    if s.is_nan() {
        return f64::INFINITY;
    }
    if s.is_finite() && two_sum_err(a, b, s) <= 0.0 {
        return s;
    }
    next_up(s)
}

/// `a · b` rounded down: 0 when an operand is 0 (even against an infinite bound), exact for
/// ±1.
fn mul_down(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        return 0.0;
    }
    let p = a * b;
    if a.abs() == 1.0 || b.abs() == 1.0 {
        return p;
    }
    next_down(p)
}

fn mul_up(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        return 0.0;
    }
    let p = a * b;
    if a.abs() == 1.0 || b.abs() == 1.0 {
        return p;
    }
    next_up(p)
}

/// `a / b` rounded down (`b ≠ 0`): exact for `a = 0` and `b = ±1`.
fn div_down(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        return 0.0;
    }
    let q = a / b;
    if q.is_nan() {
        // ±∞/±∞: the bound could be anything of that sign.
        return if (a < 0.0) != (b < 0.0) {
            f64::NEG_INFINITY
        } else {
            0.0
        };
    }
    if b.abs() == 1.0 {
        return q;
    }
    next_down(q)
}

fn div_up(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        return 0.0;
    }
    let q = a / b;
    if q.is_nan() {
        return if (a < 0.0) != (b < 0.0) {
            0.0
        } else {
            f64::INFINITY
        };
    }
    if b.abs() == 1.0 {
        return q;
    }
    next_up(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_up_and_down_step_one_ulp_and_saturate() {
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(next_down(1.0), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(next_up(0.0), f64::from_bits(1));
        assert_eq!(next_down(0.0), -f64::from_bits(1));
        assert_eq!(next_up(-f64::from_bits(1)), -0.0);
        assert_eq!(next_down(f64::INFINITY), f64::MAX);
        assert_eq!(next_up(f64::NEG_INFINITY), -f64::MAX);
        assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn zeros_stay_exact_and_overflow_is_enclosed() {
        let z = Interval::ZERO;
        let x = Interval::new(-3.0, 7.5);
        assert_eq!(z.mul(x), z);
        assert_eq!(z.mul(Interval::ENTIRE), z);
        assert_eq!(z.add(z), z);
        assert_eq!(z.div(x.add(Interval::point(10.0))), z);
        let big = Interval::point(f64::MAX);
        let s = big.add(big);
        assert_eq!((s.lo, s.hi), (f64::MAX, f64::INFINITY));
    }

    #[test]
    fn a_denominator_containing_zero_gives_the_whole_line() {
        assert_eq!(
            Interval::ONE.div(Interval::new(-1.0, 1.0)),
            Interval::ENTIRE
        );
        let l = Interval::new(-1.0, 2.0).log();
        assert_eq!(l.lo, f64::NEG_INFINITY);
        assert!(l.hi >= libm::log(2.0));
        assert_eq!(Interval::new(-2.0, -1.0).sqrt(), Interval::ENTIRE);
    }

    #[test]
    fn sin_and_cos_take_their_extrema_inside_an_interval() {
        let s = Interval::new(1.0, 2.0).sin();
        assert_eq!(s.hi, 1.0);
        assert!(s.lo <= libm::sin(1.0) && s.lo > 0.8);
        let c = Interval::new(-0.5, 0.5).cos();
        assert_eq!(c.hi, 1.0);
        assert!(c.lo <= libm::cos(0.5));
        let c = Interval::new(3.0, 3.5).cos();
        assert_eq!(c.lo, -1.0);
        assert_eq!(Interval::point(0.0).sin(), Interval::ZERO);
        assert_eq!(Interval::point(0.0).cos(), Interval::ONE);
        assert_eq!(Interval::new(0.0, 10.0).sin(), Interval::new(-1.0, 1.0));
    }

    #[test]
    fn the_inverse_hyperbolic_log1p_expm1_erf_and_hypot_enclose_their_values() {
        // Points and intervals against values computed independently (mpmath at 30 digits,
        // the f64 nearest): each must lie inside, and the enclosure of a point be tight.
        let cases: [(&str, f64, f64); 8] = [
            ("asinh", 0.5, 0.481_211_825_059_603_47),
            ("asinh", -3.0, -1.818_446_459_232_066_8),
            ("acosh", 2.0, 1.316_957_896_924_816_8),
            ("atanh", 0.5, 0.549_306_144_334_054_9),
            ("log1p", 1e-10, 9.999_999_999_500_001e-11),
            ("expm1", 1e-10, 1.000_000_000_05e-10),
            ("expm1", -2.0, -0.864_664_716_763_387_3),
            ("erf", 0.5, 0.520_499_877_813_046_5),
        ];
        for (op, x, want) in cases {
            let p = Interval::point(x);
            let e = match op {
                "asinh" => p.asinh(),
                "acosh" => p.acosh(),
                "atanh" => p.atanh(),
                "log1p" => p.log1p(),
                "expm1" => p.expm1(),
                _ => p.erf(),
            };
            assert!(e.contains(want), "{op}({x}) = {want} not in {e:?}");
            assert!(
                e.hi - e.lo <= 16.0 * f64::EPSILON * want.abs(),
                "{op}({x}): {e:?}"
            );
        }
        // Exact values stay exact; the domains' ends and outsides.
        assert_eq!(Interval::point(0.0).asinh(), Interval::ZERO);
        assert_eq!(Interval::point(1.0).acosh(), Interval::ZERO);
        assert_eq!(Interval::point(0.0).log1p(), Interval::ZERO);
        assert_eq!(Interval::point(0.0).expm1(), Interval::ZERO);
        assert_eq!(Interval::point(0.0).erf(), Interval::ZERO);
        assert_eq!(Interval::new(-3.0, 0.5).acosh(), Interval::ENTIRE);
        assert_eq!(Interval::new(1.5, 2.0).atanh(), Interval::ENTIRE);
        assert_eq!(Interval::new(-3.0, -1.0).log1p(), Interval::ENTIRE);
        assert_eq!(Interval::new(-2.0, 0.0).log1p().lo, f64::NEG_INFINITY);
        assert_eq!(Interval::new(0.5, 1.0).atanh().hi, f64::INFINITY);
        // Over intervals: the ends' values (the functions are increasing), clamped.
        let a = Interval::new(-1.0, 2.0);
        let s = a.asinh();
        assert!(s.lo <= libm::asinh(-1.0) && s.hi >= libm::asinh(2.0));
        let e = Interval::new(-800.0, 1.0).expm1();
        assert!(e.lo >= -1.0 && e.hi >= libm::expm1(1.0));
        let r = Interval::new(-40.0, 40.0).erf();
        assert_eq!((r.lo, r.hi), (-1.0, 1.0));
        // hypot: from the smallest magnitudes to the largest; exact 0 at the origin.
        let h = Interval::new(-3.0, 1.0).hypot(Interval::new(2.0, 4.0));
        assert!(
            h.lo <= 2.0 && h.lo > 1.99 && h.hi >= 5.0 && h.hi < 5.01,
            "{h:?}"
        );
        assert_eq!(Interval::ZERO.hypot(Interval::ZERO), Interval::ZERO);
        let h = Interval::new(-1.0, 1.0).hypot(Interval::new(-1.0, 1.0));
        assert_eq!(h.lo, 0.0);
        assert!(h.hi >= core::f64::consts::SQRT_2);
        let big = Interval::point(f64::MAX).hypot(Interval::point(f64::MAX));
        assert_eq!(big.hi, f64::INFINITY);
    }

    #[test]
    fn tan_refuses_a_pole() {
        assert_eq!(Interval::new(1.5, 1.6).tan(), Interval::ENTIRE);
        assert!(Interval::new(-1.0, 1.0).tan().is_finite());
    }
}
