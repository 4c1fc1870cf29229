//! From hanging to balanced on the board (docs/math/swingup.md; docs/firmware.md, "The
//! swing-up"): the model's energy-pumping swing-up until the measured state is inside the
//! region that `idapbc verify --certify --loop real` proved, then iIDA-PBC, and at no other
//! time. [`crate::ControlLoop::with_swingup`] turns it on.
//!
//! After the hand-over the loop must stay in the region: leaving it latches
//! [`crate::Fault::LeftRegion`], or, with [`SwingUpConfig::recover`], hands the loop back to
//! the swing-up. A state outside the law's domain is the law's own fault, as without a
//! supervisor.

use crate::{Float, ParamError};

/// The dimension of the region's state: `(q₁, q₂, q̇₁, q̇₂, ζ)`.
pub const DIM: usize = 5;

/// The hand-over region `{x : V(x) < c}`, `V(x) = (x − x*)ᵀ P (x − x*)`, of the certificate
/// (its `x_star`, `p` and `c`), in the loop's float type.
///
/// [`Region::contains`] says yes only where `V < c` holds for the exact `V` of the
/// certificate's f64 `P` and `x*` at the state as given: the rounding of `P`, `x*` and `c` to
/// `T` and of the evaluation of `V` in `T` are bounded at run time (the running error bound
/// of docs/firmware.md, "The region in f32").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region<T> {
    x_star: [T; DIM],
    p: [[T; DIM]; DIM],
    /// `c` rounded down by more than `T`'s rounding.
    c: T,
    /// The unit roundoff of `T`.
    u: T,
}

impl<T: Float> Region<T> {
    /// The region of the certificate's `x*`, `P` (row-major) and `c`: every entry finite, `P`
    /// symmetric, `c > 0`.
    #[allow(clippy::needless_range_loop)] // p[i][j] against p[j][i]
    pub fn new(x_star: [f64; DIM], p: [[f64; DIM]; DIM], c: f64) -> Result<Self, ParamError> {
        let bad = |name, value, requirement| ParamError {
            name,
            value,
            requirement,
        };
        if let Some(&v) = x_star.iter().find(|v| !v.is_finite()) {
            return Err(bad("region.x_star", v, "finite"));
        }
        for i in 0..DIM {
            for j in 0..DIM {
                let v = p[i][j];
                if !v.is_finite() {
                    return Err(bad("region.p", v, "finite"));
                }
                if v != p[j][i] {
                    return Err(bad("region.p", v, "symmetric (p[i][j] = p[j][i])"));
                }
            }
        }
        if !(c.is_finite() && c > 0.0) {
            return Err(bad("region.c", c, "finite and > 0"));
        }
        let t = T::from_f64;
        Ok(Region {
            x_star: x_star.map(t),
            p: p.map(|row| row.map(t)),
            // Rounded to nearest after a cut far larger than T's rounding (2⁻²⁴ for f32): the
            // result is below c, with room for the rounding of the final comparison's sum.
            c: t(c * (1.0 - 1e-6)),
            u: T::UNIT_ROUNDOFF,
        })
    }

    /// `V(x)` in `T`.
    pub fn value(&self, x: &[T; DIM]) -> T {
        let e: [T; DIM] = core::array::from_fn(|i| x[i] - self.x_star[i]);
        let mut v = T::ZERO;
        for (i, row) in self.p.iter().enumerate() {
            let mut r = T::ZERO;
            for (j, &pij) in row.iter().enumerate() {
                r = r + pij * e[j];
            }
            v = v + e[i] * r;
        }
        v
    }

    /// Whether `V(x) < c` is certain for the certificate's exact `V`: `x` is finite and
    /// `fl(V) + 32u B + 8u D < c↓`, with `B = Σ|P_ij||ẽ_i||ẽ_j|` and `D = Σ|P_ij||x*_i||ẽ_j|`
    /// evaluated alongside (docs/firmware.md: the rounding of `P` and of the evaluation is at
    /// most `(γ₁₀ + u) B`, that of `ẽ = fl(x − x*)` at most `4.1u (B + D)`).
    pub fn contains(&self, x: &[T; DIM]) -> bool {
        if !x.iter().all(|v| v.is_finite()) {
            return false;
        }
        let e: [T; DIM] = core::array::from_fn(|i| x[i] - self.x_star[i]);
        let (mut v, mut b, mut d) = (T::ZERO, T::ZERO, T::ZERO);
        for (i, row) in self.p.iter().enumerate() {
            let (mut r, mut ra) = (T::ZERO, T::ZERO);
            for (j, &pij) in row.iter().enumerate() {
                r = r + pij * e[j];
                ra = ra + pij.abs() * e[j].abs();
            }
            v = v + e[i] * r;
            b = b + e[i].abs() * ra;
            d = d + self.x_star[i].abs() * ra;
        }
        let k = T::from_f64;
        let bound = v + k(32.0) * self.u * b + k(8.0) * self.u * d;
        bound.is_finite() && bound < self.c
    }
}

/// The swing-up's settings: the certified region, and how the measured state is seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingUpConfig {
    /// The certificate's `x*` (`q*`, `0`, `ζ*`), in the model's state order and then ζ.
    pub x_star: [f64; DIM],
    /// Its `P`, row-major.
    pub p: [[f64; DIM]; DIM],
    /// Its level `c`.
    pub c: f64,
    /// The hand-over level as a fraction of `c`, in (0, 1]: the loop is handed over where
    /// `V < handover · c`, inside the certified region, and must stay in `V < c` after it.
    /// The certificate is about the exact state; the board's is estimated (encoder counts,
    /// the filtered rates), and `V` of the estimate moves by several per cent from one sample
    /// to the next at a swing-up's speed (docs/firmware.md, "The swing-up"): a hand-over at
    /// `c` itself leaves the region at the next sample.
    pub handover: f64,
    /// After the hand-over, leaving the region hands the loop back to the swing-up instead of
    /// latching [`crate::Fault::LeftRegion`].
    pub recover: bool,
    /// The guarded angle (a configuration coordinate, 0 or 1) and its encoder's counts per
    /// revolution: the law, the swing-up and the region see it wrapped into half a
    /// revolution either side of `x*` (in whole counts, so exactly), while the rate filter
    /// follows the raw counts.
    pub wrap: Option<(usize, u32)>,
    /// A configuration coordinate the plant does not depend on (the inertia wheel's angle):
    /// the hand-over ignores it, and the law then takes its count at the hand-over as `x*`'s.
    /// The closed loop is the certified one translated along it.
    pub free: Option<usize>,
}

/// Which law has the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The energy pumping.
    SwingUp,
    /// iIDA-PBC, since the hand-over.
    Balance,
}

/// The supervisor's state inside [`crate::ControlLoop`].
#[derive(Clone, Debug)]
pub(crate) struct Supervisor<T> {
    pub(crate) region: Region<T>,
    /// The region at the hand-over level.
    pub(crate) inner: Region<T>,
    pub(crate) recover: bool,
    /// `(coordinate, counts per revolution, x*'s count)`.
    pub(crate) wrap: Option<(usize, i32, i32)>,
    /// `(coordinate, x*'s count)`.
    pub(crate) free: Option<(usize, i32)>,
    /// The free coordinate's count at which the law sees `x*` (set at the hand-over).
    pub(crate) origin: i32,
    pub(crate) mode: Mode,
    pub(crate) zeta_star: T,
    pub(crate) x_star: [T; DIM],
}

impl<T: Float> Supervisor<T> {
    pub(crate) fn new(cfg: &SwingUpConfig, per_count: [f64; 2]) -> Result<Self, ParamError> {
        let region = Region::new(cfg.x_star, cfg.p, cfg.c)?;
        if !(cfg.handover > 0.0 && cfg.handover <= 1.0) {
            return Err(ParamError {
                name: "swingup.handover",
                value: cfg.handover,
                requirement: "in (0, 1]: a fraction of the certified level c",
            });
        }
        let inner = Region::new(cfg.x_star, cfg.p, cfg.c * cfg.handover)?;
        let coordinate = |name, i: usize| {
            if i < 2 {
                Ok(i)
            } else {
                Err(ParamError {
                    name,
                    value: i as f64,
                    requirement: "a configuration coordinate: 0 or 1",
                })
            }
        };
        let count_of = |i: usize| libm::round(cfg.x_star[i] / per_count[i]) as i32;
        let wrap = match cfg.wrap {
            Some((i, n)) => {
                let i = coordinate("swingup.wrap", i)?;
                let rev = f64::from(n) * per_count[i];
                if n < 2 || n > (i32::MAX as u32) || (rev - core::f64::consts::TAU).abs() > 1e-9 {
                    return Err(ParamError {
                        name: "swingup.wrap",
                        value: f64::from(n),
                        requirement:
                            "the wrapped angle's counts per revolution: n · per_count = 2π",
                    });
                }
                Some((i, n as i32, count_of(i)))
            }
            None => None,
        };
        let free = match cfg.free {
            Some(i) => {
                let i = coordinate("swingup.free", i)?;
                if wrap.is_some_and(|(w, _, _)| w == i) {
                    return Err(ParamError {
                        name: "swingup.free",
                        value: i as f64,
                        requirement: "not the wrapped angle",
                    });
                }
                Some((i, count_of(i)))
            }
            None => None,
        };
        Ok(Supervisor {
            region,
            inner,
            recover: cfg.recover,
            wrap,
            free,
            origin: 0,
            mode: Mode::SwingUp,
            zeta_star: T::from_f64(cfg.x_star[4]),
            x_star: cfg.x_star.map(T::from_f64),
        })
    }

    /// The counts as the law sees them: the wrapped angle within half a revolution of `x*`
    /// (`(x* − N/2, x* + N/2]` in counts), the free coordinate from its origin.
    pub(crate) fn view(&self, counts: [i32; 2]) -> [i32; 2] {
        let mut c = counts;
        if let Some((i, n, centre)) = self.wrap {
            // d' ≡ d (mod n) in (−n/2, n/2]: (d + h) mod n − h with h = ⌊(n − 1)/2⌋.
            let (d, n) = (i64::from(c[i]) - i64::from(centre), i64::from(n));
            let h = (n - 1) / 2;
            let w = (d + h).rem_euclid(n) - h + i64::from(centre);
            // |w − centre| ≤ n/2 < 2³¹ and centre is an i32 count: w fits unless the centre is
            // within half a revolution of i32's range, where the counts wrap anyway.
            c[i] = i32::try_from(w).unwrap_or(c[i]);
        }
        if let Some((i, _)) = self.free {
            c[i] = c[i].wrapping_sub(self.origin);
        }
        c
    }

    /// The region's state at the law's view `s` (q, q̇) and `zeta`.
    pub(crate) fn x(s: &[T], zeta: T) -> [T; DIM] {
        core::array::from_fn(|i| {
            if i < 4 {
                s.get(i).copied().unwrap_or(T::ZERO)
            } else {
                zeta
            }
        })
    }

    /// The hand-over test at the view `s`: ζ = ζ*, and the free coordinate at `x*`'s, inside
    /// the hand-over level.
    pub(crate) fn may_take_over(&self, s: &[T]) -> bool {
        let mut x = Self::x(s, self.zeta_star);
        if let Some((i, _)) = self.free {
            x[i] = self.x_star[i];
        }
        self.inner.contains(&x)
    }

    /// At the hand-over: the free coordinate's origin where it is now (`view` is relative to
    /// the previous origin, so the new one adds to it).
    pub(crate) fn take_over(&mut self, view: [i32; 2]) {
        if let Some((i, star)) = self.free {
            self.origin = self.origin.wrapping_add(view[i].wrapping_sub(star));
        }
        self.mode = Mode::Balance;
    }
}
