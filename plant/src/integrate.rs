//! ODE integrators: adaptive Dormand–Prince 5(4) with dense output, and
//! fixed-step classical RK4.
//!
//! Written by hand rather than taken from `ode_solvers`: the simulation needs
//! a right-hand side that returns a `Result` (a controller out of its domain
//! must stop the run with its own error, the time and the state, never a
//! panic or a NaN carried on), output on a fixed 1 ms grid whatever the step
//! (dense output), and restarts at zero-order-hold and disturbance-onset
//! events with the step size carried over. Dormand–Prince coefficients and
//! the dense-output formula are those of Hairer, Nørsett & Wanner, *Solving
//! ODEs I*, §II.5/II.6 (DOPRI5).

use serde::{Deserialize, Serialize};

/// `ẏ = f(t, y)` with a fallible right-hand side.
pub trait OdeSystem<const N: usize> {
    type Error;
    fn rhs(&mut self, t: f64, y: &[f64; N]) -> Result<[f64; N], Self::Error>;
}

/// Which integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4), dense output of order 4.
    #[default]
    Dopri5,
    /// Classical RK4 with step `h`, shortened so each output time and event
    /// is hit exactly.
    Rk4,
}

/// Integrator settings. `rtol, atol, h_min, h_max` apply to Dopri5; `h` to
/// RK4; `max_steps` to both (per solver, over the whole run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntegratorConfig {
    pub method: Method,
    pub rtol: f64,
    pub atol: f64,
    /// A step proposal below this is an error ([`IntegrateError::StepSizeUnderflow`]).
    pub h_min: f64,
    pub h_max: f64,
    /// RK4 step (s).
    pub h: f64,
    pub max_steps: u64,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self {
            method: Method::Dopri5,
            rtol: 1e-8,
            atol: 1e-10,
            h_min: 1e-12,
            h_max: 0.05,
            h: 1e-4,
            max_steps: 20_000_000,
        }
    }
}

/// Bad integrator settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("integrator setting {name} must be finite and > 0, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error("integrator h_min {h_min} exceeds h_max {h_max}")]
    MinAboveMax { h_min: f64, h_max: f64 },
    #[error("integrator max_steps must be > 0")]
    ZeroMaxSteps,
}

impl IntegratorConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, value) in [
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("h_min", self.h_min),
            ("h", self.h),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::NotPositive { name, value });
            }
        }
        // h_max may be +inf (no limit).
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(ConfigError::NotPositive {
                name: "h_max",
                value: self.h_max,
            });
        }
        if self.h_min > self.h_max {
            return Err(ConfigError::MinAboveMax {
                h_min: self.h_min,
                h_max: self.h_max,
            });
        }
        if self.max_steps == 0 {
            return Err(ConfigError::ZeroMaxSteps);
        }
        Ok(())
    }
}

/// Why an integration stopped. Every variant names the time and the state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError<E, const N: usize> {
    #[error("step size {h:e} fell below h_min {h_min:e} at t = {t}, state {y:?}")]
    StepSizeUnderflow {
        t: f64,
        h: f64,
        h_min: f64,
        y: [f64; N],
    },
    #[error("non-finite state or derivative at t = {t}, state {y:?}")]
    NonFinite { t: f64, y: [f64; N] },
    #[error("right-hand side failed at t = {t}, state {y:?}")]
    Rhs { t: f64, y: [f64; N], source: E },
    #[error("more than {max_steps} steps at t = {t}, state {y:?}")]
    TooManySteps { t: f64, y: [f64; N], max_steps: u64 },
    #[error("output times must be sorted and lie in [{t0}, {t1}]")]
    BadOutputs { t0: f64, t1: f64 },
}

type Res<T, E, const N: usize> = Result<T, IntegrateError<E, N>>;

/// An integrator that can be driven segment by segment; Dopri5 carries its
/// step size across segments.
#[derive(Debug, Clone)]
pub struct Solver {
    cfg: IntegratorConfig,
    h_next: Option<f64>,
    steps: u64,
}

fn all_finite<const N: usize>(y: &[f64; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// `y + h Σ a_j k_j`.
fn comb<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (i, o) in out.iter_mut().enumerate() {
        let s: f64 = terms.iter().map(|(a, k)| a * k[i]).sum();
        *o += h * s;
    }
    out
}

// DOPRI5 tableau (Hairer, Nørsett & Wanner, Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error weights: b5 − b4.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// What went wrong in a rejected trial step, kept to name the cause if the
/// step size then underflows.
enum TrialFailure<E, const N: usize> {
    Rhs { t: f64, y: [f64; N], source: E },
    NonFinite { t: f64, y: [f64; N] },
}

impl Solver {
    pub fn new(cfg: IntegratorConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            h_next: None,
            steps: 0,
        })
    }

    pub fn config(&self) -> &IntegratorConfig {
        &self.cfg
    }

    /// Steps taken so far (accepted and rejected).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Integrates from `(t0, y0)` to `t1 ≥ t0` and returns `y(t1)`. For each
    /// time in `outputs` (sorted, within `[t0, t1]`) pushes `y(t)` to `out`.
    pub fn solve<S, const N: usize>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: [f64; N],
        t1: f64,
        outputs: &[f64],
        out: &mut Vec<[f64; N]>,
    ) -> Res<[f64; N], S::Error, N>
    where
        S: OdeSystem<N>,
    {
        let sorted = outputs.windows(2).all(|w| w[0] <= w[1]);
        let inside = outputs.iter().all(|&t| t >= t0 && t <= t1);
        if t1.is_nan() || t0.is_nan() || t1 < t0 || !sorted || !inside {
            return Err(IntegrateError::BadOutputs { t0, t1 });
        }
        if !all_finite(&y0) {
            return Err(IntegrateError::NonFinite { t: t0, y: y0 });
        }
        match self.cfg.method {
            Method::Dopri5 => self.dopri5(sys, t0, y0, t1, outputs, out),
            Method::Rk4 => self.rk4(sys, t0, y0, t1, outputs, out),
        }
    }

    fn eval<S, const N: usize>(sys: &mut S, t: f64, y: &[f64; N]) -> Res<[f64; N], S::Error, N>
    where
        S: OdeSystem<N>,
    {
        let k = sys
            .rhs(t, y)
            .map_err(|source| IntegrateError::Rhs { t, y: *y, source })?;
        if !all_finite(&k) {
            return Err(IntegrateError::NonFinite { t, y: *y });
        }
        Ok(k)
    }

    fn count_step<E, const N: usize>(&mut self, t: f64, y: &[f64; N]) -> Res<(), E, N> {
        self.steps += 1;
        if self.steps > self.cfg.max_steps {
            return Err(IntegrateError::TooManySteps {
                t,
                y: *y,
                max_steps: self.cfg.max_steps,
            });
        }
        Ok(())
    }

    fn rk4<S, const N: usize>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: [f64; N],
        t1: f64,
        outputs: &[f64],
        out: &mut Vec<[f64; N]>,
    ) -> Res<[f64; N], S::Error, N>
    where
        S: OdeSystem<N>,
    {
        let (mut t, mut y) = (t0, y0);
        // Targets: each output time, then t1; equal sub-steps ≤ h in between.
        for target in outputs.iter().map(|&o| (o, true)).chain([(t1, false)]) {
            let (target, is_output) = target;
            let span = target - t;
            if span > 0.0 {
                let n = (span / self.cfg.h * (1.0 - 1e-12)).ceil().max(1.0);
                let h = span / n;
                let n = n as u64;
                for i in 0..n {
                    self.count_step(t, &y)?;
                    let k1 = Self::eval(sys, t, &y)?;
                    let y2 = comb(&y, 0.5 * h, &[(1.0, &k1)]);
                    let k2 = Self::eval(sys, t + 0.5 * h, &y2)?;
                    let y3 = comb(&y, 0.5 * h, &[(1.0, &k2)]);
                    let k3 = Self::eval(sys, t + 0.5 * h, &y3)?;
                    let y4 = comb(&y, h, &[(1.0, &k3)]);
                    let k4 = Self::eval(sys, t + h, &y4)?;
                    let yn = comb(
                        &y,
                        h / 6.0,
                        &[(1.0, &k1), (2.0, &k2), (2.0, &k3), (1.0, &k4)],
                    );
                    t = if i + 1 == n { target } else { t + h };
                    if !all_finite(&yn) {
                        return Err(IntegrateError::NonFinite { t, y: yn });
                    }
                    y = yn;
                }
            }
            if is_output {
                out.push(y);
            }
        }
        Ok(y)
    }

    /// Weighted RMS norm with scale `atol + rtol max(|a|, |b|)`.
    fn norm<const N: usize>(&self, v: &[f64; N], a: &[f64; N], b: &[f64; N]) -> f64 {
        let s: f64 = (0..N)
            .map(|i| {
                let sk = self.cfg.atol + self.cfg.rtol * a[i].abs().max(b[i].abs());
                (v[i] / sk).powi(2)
            })
            .sum();
        (s / N.max(1) as f64).sqrt()
    }

    /// Initial step (Hairer's HINIT, order 5).
    fn initial_step<S, const N: usize>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: &[f64; N],
        f0: &[f64; N],
        t1: f64,
    ) -> f64
    where
        S: OdeSystem<N>,
    {
        let zero = [0.0; N];
        let d0 = self.norm(y0, y0, &zero);
        let d1 = self.norm(f0, y0, &zero);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(self.cfg.h_max).min(t1 - t0);
        let y1 = comb(y0, h0, &[(1.0, f0)]);
        let h1 = match sys.rhs(t0 + h0, &y1) {
            Ok(f1) if all_finite(&f1) => {
                let mut df = [0.0; N];
                for i in 0..N {
                    df[i] = f1[i] - f0[i];
                }
                let d2 = self.norm(&df, y0, &zero) / h0;
                let dm = d1.max(d2);
                if dm <= 1e-15 {
                    (h0 * 1e-3).max(1e-6)
                } else {
                    (0.01 / dm).powf(0.2)
                }
            }
            _ => h0,
        };
        (100.0 * h0).min(h1).min(self.cfg.h_max).max(self.cfg.h_min)
    }

    fn dopri5<S, const N: usize>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: [f64; N],
        t1: f64,
        outputs: &[f64],
        out: &mut Vec<[f64; N]>,
    ) -> Res<[f64; N], S::Error, N>
    where
        S: OdeSystem<N>,
    {
        let (mut t, mut y) = (t0, y0);
        let mut oi = 0;
        while oi < outputs.len() && outputs[oi] <= t0 {
            out.push(y0);
            oi += 1;
        }
        if t1 == t0 {
            return Ok(y0);
        }
        // The state at t is accepted: a failure here cannot be stepped around.
        let mut k1 = Self::eval(sys, t, &y)?;
        let mut h = match self.h_next {
            Some(h) => h,
            None => self.initial_step(sys, t0, &y0, &k1, t1),
        };
        let mut rejected_last = false;
        let mut failure: Option<TrialFailure<S::Error, N>> = None;
        while t < t1 {
            self.count_step(t, &y)?;
            h = h.min(self.cfg.h_max);
            let h_floor = self.cfg.h_min.max(8.0 * f64::EPSILON * t.abs());
            if h < h_floor {
                return Err(match failure {
                    Some(TrialFailure::Rhs { t, y, source }) => {
                        IntegrateError::Rhs { t, y, source }
                    }
                    Some(TrialFailure::NonFinite { t, y }) => IntegrateError::NonFinite { t, y },
                    None => IntegrateError::StepSizeUnderflow {
                        t,
                        h,
                        h_min: h_floor,
                        y,
                    },
                });
            }
            // Land exactly on t1, without leaving a sliver of a last step.
            let proposed = h;
            let last = t + 1.01 * h >= t1;
            let hs = if last { t1 - t } else { h };

            match self.dopri5_trial(sys, t, &y, &k1, hs) {
                Err(f) => {
                    failure = Some(f);
                    h = 0.25 * hs;
                    rejected_last = true;
                }
                Ok((y_new, k, err)) => {
                    if err.is_finite() && err <= 1.0 {
                        let t_new = if last { t1 } else { t + hs };
                        while oi < outputs.len() && outputs[oi] <= t_new {
                            let th = (outputs[oi] - t) / hs;
                            out.push(dense(&y, &y_new, &k, hs, th));
                            oi += 1;
                        }
                        t = t_new;
                        y = y_new;
                        k1 = k[6];
                        failure = None;
                        let fac = (0.9 * err.max(1e-10).powf(-0.2)).clamp(0.2, 10.0);
                        let fac = if rejected_last { fac.min(1.0) } else { fac };
                        // A clipped last step says little: keep the proposal.
                        h = if last {
                            proposed.max(hs * fac)
                        } else {
                            hs * fac
                        };
                        rejected_last = false;
                    } else {
                        let fac = if err.is_finite() {
                            (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
                        } else {
                            0.25
                        };
                        h = hs * fac;
                        rejected_last = true;
                    }
                }
            }
        }
        self.h_next = Some(h);
        Ok(y)
    }

    /// One trial step: `(y(t+h), [k1..k7], error norm)`.
    #[allow(clippy::type_complexity)]
    fn dopri5_trial<S, const N: usize>(
        &self,
        sys: &mut S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> Result<([f64; N], [[f64; N]; 7], f64), TrialFailure<S::Error, N>>
    where
        S: OdeSystem<N>,
    {
        let mut stage = |tt: f64, yy: [f64; N]| -> Result<[f64; N], TrialFailure<S::Error, N>> {
            if !all_finite(&yy) {
                return Err(TrialFailure::NonFinite { t: tt, y: yy });
            }
            match sys.rhs(tt, &yy) {
                Ok(k) if all_finite(&k) => Ok(k),
                Ok(_) => Err(TrialFailure::NonFinite { t: tt, y: yy }),
                Err(source) => Err(TrialFailure::Rhs {
                    t: tt,
                    y: yy,
                    source,
                }),
            }
        };
        let k2 = stage(t + C2 * h, comb(y, h, &[(A21, k1)]))?;
        let k3 = stage(t + C3 * h, comb(y, h, &[(A31, k1), (A32, &k2)]))?;
        let k4 = stage(t + C4 * h, comb(y, h, &[(A41, k1), (A42, &k2), (A43, &k3)]))?;
        let k5 = stage(
            t + C5 * h,
            comb(y, h, &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
        )?;
        let k6 = stage(
            t + h,
            comb(
                y,
                h,
                &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
            ),
        )?;
        let y_new = comb(
            y,
            h,
            &[(A71, k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
        );
        let k7 = stage(t + h, y_new)?;
        let e = comb(
            &[0.0; N],
            h,
            &[
                (E1, k1),
                (E3, &k3),
                (E4, &k4),
                (E5, &k5),
                (E6, &k6),
                (E7, &k7),
            ],
        );
        let err = self.norm(&e, y, &y_new);
        Ok((y_new, [*k1, k2, k3, k4, k5, k6, k7], err))
    }
}

/// Dopri5 dense output at `t + θ h`, `θ ∈ [0, 1]` (Hairer's CONTD5).
fn dense<const N: usize>(
    y: &[f64; N],
    y_new: &[f64; N],
    k: &[[f64; N]; 7],
    h: f64,
    th: f64,
) -> [f64; N] {
    if th >= 1.0 {
        return *y_new;
    }
    let mut out = [0.0; N];
    let th1 = 1.0 - th;
    for i in 0..N {
        let ydiff = y_new[i] - y[i];
        let bspl = h * k[0][i] - ydiff;
        let r4 = ydiff - h * k[6][i] - bspl;
        let r5 = h
            * (D1 * k[0][i]
                + D3 * k[2][i]
                + D4 * k[3][i]
                + D5 * k[4][i]
                + D6 * k[5][i]
                + D7 * k[6][i]);
        out[i] = y[i] + th * (ydiff + th1 * (bspl + th * (r4 + th1 * r5)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ÿ = −ω² y`: `y = cos ωt`, `ẏ = −ω sin ωt`.
    struct Oscillator {
        omega: f64,
        evals: u64,
    }

    impl OdeSystem<2> for Oscillator {
        type Error = std::convert::Infallible;
        fn rhs(&mut self, _t: f64, y: &[f64; 2]) -> Result<[f64; 2], Self::Error> {
            self.evals += 1;
            Ok([y[1], -self.omega * self.omega * y[0]])
        }
    }

    fn grid(t1: f64, n: usize) -> Vec<f64> {
        (0..=n).map(|i| t1 * i as f64 / n as f64).collect()
    }

    fn max_err(ts: &[f64], ys: &[[f64; 2]], omega: f64) -> f64 {
        ts.iter()
            .zip(ys)
            .map(|(&t, y)| {
                let e0 = (y[0] - (omega * t).cos()).abs();
                let e1 = (y[1] + omega * (omega * t).sin()).abs();
                e0.max(e1)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn dopri5_oscillator_end_and_dense_output() {
        let omega = 3.0;
        let ts = grid(10.0, 10_000); // 1 ms grid, far finer than the steps
        for (rtol, bound) in [(1e-6, 2e-4), (1e-10, 2e-8)] {
            let cfg = IntegratorConfig {
                rtol,
                atol: rtol * 1e-2,
                h_max: f64::INFINITY,
                ..Default::default()
            };
            let mut s = Solver::new(cfg).unwrap();
            let mut sys = Oscillator { omega, evals: 0 };
            let mut out = vec![];
            let y1 = s
                .solve(&mut sys, 0.0, [1.0, 0.0], 10.0, &ts, &mut out)
                .unwrap();
            assert_eq!(out.len(), ts.len());
            assert_eq!(out.last().unwrap(), &y1);
            let e = max_err(&ts, &out, omega);
            assert!(e < bound, "rtol {rtol}: dense max error {e}");
            // Steps are much longer than the 1 ms grid: the dense output is
            // really interpolating.
            assert!(s.steps() < 2000, "steps {}", s.steps());
        }
    }

    #[test]
    fn dopri5_tighter_tolerance_is_more_accurate() {
        let omega = 2.0;
        let ts = grid(20.0, 2000);
        let mut errs = vec![];
        for rtol in [1e-4, 1e-7, 1e-10] {
            let cfg = IntegratorConfig {
                rtol,
                atol: rtol,
                h_max: f64::INFINITY,
                ..Default::default()
            };
            let mut s = Solver::new(cfg).unwrap();
            let mut out = vec![];
            s.solve(
                &mut Oscillator { omega, evals: 0 },
                0.0,
                [1.0, 0.0],
                20.0,
                &ts,
                &mut out,
            )
            .unwrap();
            errs.push(max_err(&ts, &out, omega));
        }
        assert!(
            errs[0] > 10.0 * errs[1] && errs[1] > 10.0 * errs[2],
            "{errs:?}"
        );
    }

    #[test]
    fn rk4_is_fourth_order() {
        let omega = 1.0;
        let ts = grid(5.0, 50);
        let run = |h: f64| {
            let cfg = IntegratorConfig {
                method: Method::Rk4,
                h,
                ..Default::default()
            };
            let mut s = Solver::new(cfg).unwrap();
            let mut out = vec![];
            s.solve(
                &mut Oscillator { omega, evals: 0 },
                0.0,
                [1.0, 0.0],
                5.0,
                &ts,
                &mut out,
            )
            .unwrap();
            assert_eq!(out.len(), ts.len());
            max_err(&ts, &out, omega)
        };
        let (e1, e2) = (run(0.02), run(0.01));
        let ratio = e1 / e2;
        assert!(
            (ratio - 16.0).abs() < 1.5,
            "ratio {ratio} (e1 {e1}, e2 {e2})"
        );
        assert!(e2 < 1e-8, "e2 {e2}");
    }

    #[test]
    fn rk4_hits_uneven_outputs_and_counts_evals() {
        let cfg = IntegratorConfig {
            method: Method::Rk4,
            h: 0.1,
            ..Default::default()
        };
        let mut s = Solver::new(cfg).unwrap();
        let mut sys = Oscillator {
            omega: 1.0,
            evals: 0,
        };
        let ts = [0.0, 0.05, 0.33, 1.0];
        let mut out = vec![];
        s.solve(&mut sys, 0.0, [1.0, 0.0], 1.0, &ts, &mut out)
            .unwrap();
        // 0→0.05: 1 step, 0.05→0.33: 3, 0.33→1.0: 7; 4 evals each.
        assert_eq!(sys.evals, 4 * 11);
        assert!(max_err(&ts, &out, 1.0) < 1e-6);
    }

    /// `ẏ = y²`, `y(0) = 1`: `y = 1/(1 − t)` blows up at `t = 1`.
    struct BlowUp;
    impl OdeSystem<1> for BlowUp {
        type Error = std::convert::Infallible;
        fn rhs(&mut self, _t: f64, y: &[f64; 1]) -> Result<[f64; 1], Self::Error> {
            Ok([y[0] * y[0]])
        }
    }

    #[test]
    fn diverging_ode_stops_with_time_and_state() {
        let mut s = Solver::new(IntegratorConfig::default()).unwrap();
        let err = s
            .solve(&mut BlowUp, 0.0, [1.0], 2.0, &[], &mut vec![])
            .unwrap_err();
        let (t, y) = match err {
            IntegrateError::StepSizeUnderflow { t, y, .. } | IntegrateError::NonFinite { t, y } => {
                (t, y)
            }
            other => panic!("unexpected {other:?}"),
        };
        // The numerical solution blows up within rounding of the true t = 1.
        assert!((t - 1.0).abs() < 1e-6, "t = {t}: {err}");
        assert!(y[0] > 1e3, "y = {y:?}");
        let msg = format!("{err}");
        assert!(msg.contains(&format!("t = {t}")), "{msg}");
        assert!(msg.contains(&format!("{y:?}")), "{msg}");

        let cfg = IntegratorConfig {
            method: Method::Rk4,
            h: 0.01,
            ..Default::default()
        };
        let mut s = Solver::new(cfg).unwrap();
        let err = s
            .solve(&mut BlowUp, 0.0, [1.0], 2.0, &[], &mut vec![])
            .unwrap_err();
        assert!(
            matches!(err, IntegrateError::NonFinite { t, .. } if t > 0.99 && t < 2.0),
            "{err:?}"
        );
    }

    /// Fails for `y ≥ 2` (a domain limit, like |θ| ≥ θ_max).
    struct Domain;
    impl OdeSystem<1> for Domain {
        type Error = &'static str;
        fn rhs(&mut self, _t: f64, y: &[f64; 1]) -> Result<[f64; 1], Self::Error> {
            if y[0] >= 2.0 {
                Err("out of domain")
            } else {
                Ok([1.0])
            }
        }
    }

    #[test]
    fn rhs_error_is_reported_near_the_boundary() {
        for method in [Method::Dopri5, Method::Rk4] {
            let cfg = IntegratorConfig {
                method,
                h: 1e-3,
                ..Default::default()
            };
            let mut s = Solver::new(cfg).unwrap();
            let err = s
                .solve(&mut Domain, 0.0, [0.0], 5.0, &[], &mut vec![])
                .unwrap_err();
            match err {
                IntegrateError::Rhs { t, y, source } => {
                    assert_eq!(source, "out of domain");
                    assert!(y[0] >= 2.0 && y[0] < 2.0 + 1e-2, "{method:?} y {y:?}");
                    assert!((t - 2.0).abs() < 1e-2, "{method:?} t {t}");
                }
                other => panic!("{method:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut s = Solver::new(IntegratorConfig::default()).unwrap();
        let mut sys = Oscillator {
            omega: 1.0,
            evals: 0,
        };
        let e = s.solve(&mut sys, 0.0, [1.0, 0.0], 1.0, &[0.5, 0.2], &mut vec![]);
        assert!(matches!(e, Err(IntegrateError::BadOutputs { .. })));
        let e = s.solve(&mut sys, 0.0, [f64::NAN, 0.0], 1.0, &[], &mut vec![]);
        assert!(matches!(e, Err(IntegrateError::NonFinite { t: 0.0, .. })));
        let bad = IntegratorConfig {
            rtol: -1.0,
            ..Default::default()
        };
        assert!(Solver::new(bad).is_err());
        let bad = IntegratorConfig {
            max_steps: 10,
            ..Default::default()
        };
        let mut s = Solver::new(bad).unwrap();
        let e = s.solve(&mut sys, 0.0, [1.0, 0.0], 100.0, &[], &mut vec![]);
        assert!(matches!(e, Err(IntegrateError::TooManySteps { .. })));
    }
}
