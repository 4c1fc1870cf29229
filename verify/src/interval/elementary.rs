//! The elementary functions over an interval: `libm` at the ends (or at the extrema a
//! periodic function may reach inside), moved [`ULPS`] ulps outward and clamped to the
//! function's range (the module's doc: why this encloses).

use super::*;

impl Interval {
    /// An increasing `libm` function `f` over `self`, widened, clamped to `range`.
    fn increasing(self, f: fn(f64) -> f64, exact: Option<(f64, f64)>, range: Interval) -> Interval {
        let lo = widen_down(f, self.lo, exact);
        let hi = widen_up(f, self.hi, exact);
        clamp(Interval::new(lo, hi), range)
    }

    /// A decreasing `libm` function.
    fn decreasing(self, f: fn(f64) -> f64, exact: Option<(f64, f64)>, range: Interval) -> Interval {
        let lo = widen_down(f, self.hi, exact);
        let hi = widen_up(f, self.lo, exact);
        clamp(Interval::new(lo, hi), range)
    }

    /// `eˣ`.
    pub fn exp(self) -> Interval {
        self.increasing(
            libm::exp,
            Some((0.0, 1.0)),
            Interval::new(0.0, f64::INFINITY),
        )
    }

    /// `ln x` over the part of `x` that is > 0.
    pub fn log(self) -> Interval {
        if self.hi <= 0.0 {
            return Interval::ENTIRE;
        }
        let lo = if self.lo <= 0.0 {
            f64::NEG_INFINITY
        } else {
            widen_down(libm::log, self.lo, Some((1.0, 0.0)))
        };
        Interval::new(lo, widen_up(libm::log, self.hi, Some((1.0, 0.0))))
    }

    /// `sin x`.
    pub fn sin(self) -> Interval {
        // Maxima at π/2 + 2kπ, minima at 3π/2 + 2kπ.
        self.periodic(libm::sin, 0.5, 1.5, Some((0.0, 0.0)))
    }

    /// `cos x`.
    pub fn cos(self) -> Interval {
        // Maxima at 2kπ, minima at π + 2kπ.
        self.periodic(libm::cos, 0.0, 1.0, Some((0.0, 1.0)))
    }

    /// `f = sin` or `cos` over `self`: maxima at `(max_at + 2k)π`, minima at `(min_at + 2k)π`.
    fn periodic(
        self,
        f: fn(f64) -> f64,
        max_at: f64,
        min_at: f64,
        exact: Option<(f64, f64)>,
    ) -> Interval {
        let unit = Interval::new(-1.0, 1.0);
        if !self.is_finite() || self.mag() > 1e9 || self.hi - self.lo >= 6.0 {
            return unit;
        }
        // Between two consecutive extrema the function is monotone, so without an extremum
        // inside, the range is the hull of the two end values.
        let mut lo = widen_down(f, self.lo, exact).min(widen_down(f, self.hi, exact));
        let mut hi = widen_up(f, self.lo, exact).max(widen_up(f, self.hi, exact));
        if may_contain_multiple(self, max_at) {
            hi = 1.0;
        }
        if may_contain_multiple(self, min_at) {
            lo = -1.0;
        }
        clamp(Interval::new(lo, hi), unit)
    }

    /// `tan x`; [`Interval::ENTIRE`] if `x` may contain a pole (π/2 + kπ).
    pub fn tan(self) -> Interval {
        if !self.is_finite()
            || self.mag() > 1e9
            || self.hi - self.lo >= 3.0
            || may_contain_tan_pole(self)
        {
            return Interval::ENTIRE;
        }
        self.increasing(libm::tan, Some((0.0, 0.0)), Interval::ENTIRE)
    }

    /// `asin x` over `x ∩ [−1, 1]`.
    pub fn asin(self) -> Interval {
        let Some(x) = self.intersect(Interval::new(-1.0, 1.0)) else {
            return Interval::ENTIRE;
        };
        x.increasing(
            libm::asin,
            Some((0.0, 0.0)),
            Interval::new(-HALF_PI_HI, HALF_PI_HI),
        )
    }

    /// `acos x` over `x ∩ [−1, 1]`.
    pub fn acos(self) -> Interval {
        let Some(x) = self.intersect(Interval::new(-1.0, 1.0)) else {
            return Interval::ENTIRE;
        };
        x.decreasing(libm::acos, Some((1.0, 0.0)), Interval::new(0.0, PI_IV.hi))
    }

    /// `atan x`.
    pub fn atan(self) -> Interval {
        self.increasing(
            libm::atan,
            Some((0.0, 0.0)),
            Interval::new(-HALF_PI_HI, HALF_PI_HI),
        )
    }

    /// `sinh x`.
    pub fn sinh(self) -> Interval {
        self.increasing(libm::sinh, Some((0.0, 0.0)), Interval::ENTIRE)
    }

    /// `cosh x` (≥ 1, smallest at 0).
    pub fn cosh(self) -> Interval {
        let range = Interval::new(1.0, f64::INFINITY);
        if self.lo >= 0.0 {
            self.increasing(libm::cosh, Some((0.0, 1.0)), range)
        } else if self.hi <= 0.0 {
            self.decreasing(libm::cosh, Some((0.0, 1.0)), range)
        } else {
            let hi = widen_up(libm::cosh, self.lo, None).max(widen_up(libm::cosh, self.hi, None));
            clamp(Interval::new(1.0, hi), range)
        }
    }

    /// `tanh x`.
    pub fn tanh(self) -> Interval {
        self.increasing(libm::tanh, Some((0.0, 0.0)), Interval::new(-1.0, 1.0))
    }

    /// `asinh x`.
    pub fn asinh(self) -> Interval {
        self.increasing(libm::asinh, Some((0.0, 0.0)), Interval::ENTIRE)
    }

    /// `acosh x` over `x ∩ [1, ∞)` (≥ 0).
    pub fn acosh(self) -> Interval {
        let Some(x) = self.intersect(Interval::new(1.0, f64::INFINITY)) else {
            return Interval::ENTIRE;
        };
        x.increasing(
            libm::acosh,
            Some((1.0, 0.0)),
            Interval::new(0.0, f64::INFINITY),
        )
    }

    /// `atanh x` over `x ∩ [−1, 1]` (±∞ at ±1).
    pub fn atanh(self) -> Interval {
        let Some(x) = self.intersect(Interval::new(-1.0, 1.0)) else {
            return Interval::ENTIRE;
        };
        x.increasing(libm::atanh, Some((0.0, 0.0)), Interval::ENTIRE)
    }

    /// `ln(1 + x)` over the part of `x` that is > −1 (−∞ at −1).
    pub fn log1p(self) -> Interval {
        if self.hi <= -1.0 {
            return Interval::ENTIRE;
        }
        let lo = if self.lo <= -1.0 {
            f64::NEG_INFINITY
        } else {
            widen_down(libm::log1p, self.lo, Some((0.0, 0.0)))
        };
        Interval::new(lo, widen_up(libm::log1p, self.hi, Some((0.0, 0.0))))
    }

    /// `eˣ − 1` (> −1).
    pub fn expm1(self) -> Interval {
        self.increasing(
            libm::expm1,
            Some((0.0, 0.0)),
            Interval::new(-1.0, f64::INFINITY),
        )
    }

    /// `erf x` (in [−1, 1]).
    pub fn erf(self) -> Interval {
        self.increasing(libm::erf, Some((0.0, 0.0)), Interval::new(-1.0, 1.0))
    }

    /// `√(x² + y²)`: increasing in |x| and |y|, so its range is from the smallest magnitudes
    /// to the largest.
    pub fn hypot(self, y: Interval) -> Interval {
        let h = |a: f64, b: f64| libm::hypot(a, b);
        let (mx, my) = (self.mig(), y.mig());
        let lo = if mx == 0.0 && my == 0.0 {
            0.0
        } else {
            let v = h(mx, my);
            if v.is_nan() {
                0.0
            } else {
                down_n(v, ULPS).max(0.0)
            }
        };
        let v = h(self.mag(), y.mag());
        let hi = if v.is_nan() {
            f64::INFINITY
        } else if self.mag() == 0.0 && y.mag() == 0.0 {
            0.0
        } else {
            up_n(v, ULPS)
        };
        Interval::new(lo, hi)
    }

    /// `xⁿ` for an integer `n` (`x` must exclude 0 when `n < 0`; else [`Interval::ENTIRE`]).
    pub fn powi(self, n: i32) -> Interval {
        if n == 0 {
            return Interval::ONE;
        }
        if n < 0 {
            if self.contains_zero() {
                return Interval::ENTIRE;
            }
            return self.powi(-n).inv();
        }
        if n == 1 {
            return self;
        }
        if n == 2 {
            return self.sq();
        }
        let p = |x: f64| libm::pow(x, f64::from(n));
        if n % 2 == 0 {
            let (m, g) = (self.mig(), self.mag());
            let lo = if m == 0.0 {
                0.0
            } else {
                down_n(p(m), ULPS).max(0.0)
            };
            Interval::new(lo, up_n(p(g), ULPS))
        } else {
            let lo = if self.lo == 0.0 {
                0.0
            } else {
                down_n(p(self.lo), ULPS)
            };
            let hi = if self.hi == 0.0 {
                0.0
            } else {
                up_n(p(self.hi), ULPS)
            };
            Interval::new(lo, hi)
        }
    }

    /// `xʸ` for `x > 0` (over the part of `x` that is ≥ 0, `0ʸ = 0` for `y > 0`).
    pub fn pow(self, y: Interval) -> Interval {
        if self.hi < 0.0 || (self.lo <= 0.0 && y.lo <= 0.0) {
            return Interval::ENTIRE;
        }
        let x = Interval::new(self.lo.max(0.0), self.hi);
        // Monotone in each argument on x > 0: the extremes are at the corners.
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for a in [x.lo, x.hi] {
            for b in [y.lo, y.hi] {
                let v = libm::pow(a, b);
                if v.is_nan() {
                    return Interval::ENTIRE;
                }
                let exact = a == 1.0 || b == 0.0 || a == 0.0;
                lo = lo.min(if exact { v } else { down_n(v, ULPS) });
                hi = hi.max(if exact { v } else { up_n(v, ULPS) });
            }
        }
        Interval::new(lo.max(0.0), hi)
    }
}

/// Clamps an enclosure to the function's known range.
fn clamp(x: Interval, range: Interval) -> Interval {
    x.intersect(range).unwrap_or(x)
}

/// `f(x)` moved [`ULPS`] down, unless `(x, f(x))` is an exact pair such as `sin 0 = 0`.
fn widen_down(f: fn(f64) -> f64, x: f64, exact: Option<(f64, f64)>) -> f64 {
    if let Some((ex, ey)) = exact {
        if x == ex {
            return ey;
        }
    }
    let y = f(x);
    if y.is_nan() {
        f64::NEG_INFINITY
    } else {
        down_n(y, ULPS)
    }
}

fn widen_up(f: fn(f64) -> f64, x: f64, exact: Option<(f64, f64)>) -> f64 {
    if let Some((ex, ey)) = exact {
        if x == ex {
            return ey;
        }
    }
    let y = f(x);
    if y.is_nan() {
        f64::INFINITY
    } else {
        up_n(y, ULPS)
    }
}

/// Whether `x` may contain a pole of `tan`, `π/2 + kπ` (false only if surely not).
pub fn may_contain_tan_pole(x: Interval) -> bool {
    !x.is_finite() || x.mag() > 1e9 || x.hi - x.lo >= 3.0 || may_contain_multiple_mod(x, 0.5, 1.0)
}

/// Whether `x` may contain a point `(at + 2k)π` for an integer `k` (false only if surely not).
fn may_contain_multiple(x: Interval, at: f64) -> bool {
    may_contain_multiple_mod(x, at, 2.0)
}

/// Whether `x` may contain `(at + period·k)π`: `k` ranges over
/// `[(x.lo/π − at)/period, (x.hi/π − at)/period]`, computed outward.
fn may_contain_multiple_mod(x: Interval, at: f64, period: f64) -> bool {
    let t = x
        .div(PI_IV)
        .sub(Interval::point(at))
        .div(Interval::point(period));
    // A little more outward, for safety against the bounds' own rounding.
    let (klo, khi) = (down_n(t.lo, 4), up_n(t.hi, 4));
    klo.ceil() <= khi.floor()
}
