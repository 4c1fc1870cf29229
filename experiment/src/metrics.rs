//! Performance metrics of the paper's tables (docs/math/uips.md §5, end), plus settling
//! time, overshoot, steady-state value and oscillation amplitude.
//!
//! Signals are sampled on a uniform grid; every function rejects empty,
//! mismatched or non-finite input with a [`MetricError`] instead of
//! returning NaN.

/// Why a metric is undefined for the given signal.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    #[error("empty signal")]
    Empty,
    #[error("signal lengths differ: {0} vs {1}")]
    LengthMismatch(usize, usize),
    #[error("non-finite sample at index {0}")]
    NonFinite(usize),
    /// `max y − min y = 0`: NMAE and NRMSE divide by it. A constant signal
    /// has no range to normalise by, so this is an error, not 0 or ∞.
    #[error("signal range max y − min y is 0: normalised error undefined")]
    ZeroRange,
    #[error("window {0} s must be > 0 and finite")]
    BadWindow(f64),
    #[error("band fraction {0} must be in (0, 1)")]
    BadBand(f64),
    #[error("still outside the settling band at the last sample (t = {0})")]
    NotSettled(f64),
    #[error("final value equals the initial value: relative overshoot undefined")]
    NoStep,
}

type R<T> = Result<T, MetricError>;

fn check(y: &[f64]) -> R<()> {
    if y.is_empty() {
        return Err(MetricError::Empty);
    }
    match y.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(MetricError::NonFinite(i)),
        None => Ok(()),
    }
}

fn check2(a: &[f64], b: &[f64]) -> R<()> {
    if a.len() != b.len() {
        return Err(MetricError::LengthMismatch(a.len(), b.len()));
    }
    check(a)?;
    check(b)
}

/// `max y − min y` (the normaliser of NMAE and NRMSE).
pub fn range(y: &[f64]) -> R<f64> {
    check(y)?;
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    Ok(hi - lo)
}

fn normaliser(y: &[f64]) -> R<f64> {
    let r = range(y)?;
    if r > 0.0 {
        Ok(r)
    } else {
        Err(MetricError::ZeroRange)
    }
}

/// NMAE = mean |y − y_ref| / (max y − min y), a plain fraction (docs/math/uips.md §5).
/// The range is that of `y`, the signal under test.
pub fn nmae(y: &[f64], y_ref: &[f64]) -> R<f64> {
    check2(y, y_ref)?;
    let mae = y.iter().zip(y_ref).map(|(a, b)| (a - b).abs()).sum::<f64>() / y.len() as f64;
    Ok(mae / normaliser(y)?)
}

/// NRMSE = sqrt(mean (y − y_ref)²) / (max y − min y), a plain fraction.
pub fn nrmse(y: &[f64], y_ref: &[f64]) -> R<f64> {
    check2(y, y_ref)?;
    let mse = y
        .iter()
        .zip(y_ref)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / y.len() as f64;
    Ok(mse.sqrt() / normaliser(y)?)
}

/// NMAE against a constant set point (0 in the paper's tables).
pub fn nmae_setpoint(y: &[f64], setpoint: f64) -> R<f64> {
    nmae(y, &vec![setpoint; y.len()])
}

/// NRMSE against a constant set point.
pub fn nrmse_setpoint(y: &[f64], setpoint: f64) -> R<f64> {
    nrmse(y, &vec![setpoint; y.len()])
}

/// Index of the first sample with `t ≥ t_end − window`.
fn window_start(t: &[f64], window: f64) -> R<usize> {
    check(t)?;
    if !(window.is_finite() && window > 0.0) {
        return Err(MetricError::BadWindow(window));
    }
    let t0 = t[t.len() - 1] - window;
    // Tolerance so that "the last 5 s" of a 1 ms grid includes t_end − 5.
    let eps = 1e-9 * window;
    Ok(t.iter()
        .position(|&ti| ti >= t0 - eps)
        .unwrap_or(t.len() - 1))
}

/// Steady-state value: the mean of `y` over the last `window` seconds.
pub fn steady_state(t: &[f64], y: &[f64], window: f64) -> R<f64> {
    check2(t, y)?;
    let i = window_start(t, window)?;
    Ok(y[i..].iter().sum::<f64>() / (y.len() - i) as f64)
}

/// Oscillation amplitude over the last `window` seconds, `(max − min)/2`
/// (CS4: the residual oscillation against `c3`).
pub fn oscillation_amplitude(t: &[f64], y: &[f64], window: f64) -> R<f64> {
    check2(t, y)?;
    let i = window_start(t, window)?;
    Ok(range(&y[i..])? / 2.0)
}

/// Settling time into a band around `final_value`.
///
/// The band half-width is `band · max_i |y_i − final_value|` (2 % of the
/// largest deviation for `band = 0.02`): relative to the deviation, not to
/// the final value, because the paper's set points are 0. The settling time
/// is the time of the first sample after the last one outside the band;
/// `t[0]` if the signal never leaves it. Fails with
/// [`MetricError::NotSettled`] if the last sample is outside.
pub fn settling_time(t: &[f64], y: &[f64], final_value: f64, band: f64) -> R<f64> {
    check2(t, y)?;
    if !final_value.is_finite() {
        return Err(MetricError::NonFinite(y.len()));
    }
    if !(band > 0.0 && band < 1.0) {
        return Err(MetricError::BadBand(band));
    }
    let dev = |v: f64| (v - final_value).abs();
    let max_dev = y.iter().map(|&v| dev(v)).fold(0.0, f64::max);
    let half = band * max_dev;
    match y.iter().rposition(|&v| dev(v) > half) {
        None => Ok(t[0]),
        Some(i) if i + 1 == y.len() => Err(MetricError::NotSettled(t[i])),
        Some(i) => Ok(t[i + 1]),
    }
}

/// Overshoot past the final value, away from the initial value `y[0]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overshoot {
    /// `max(0, max_i (y_i − y_f) · sign(y_f − y_0))`, in the signal's unit.
    pub absolute: f64,
    /// `absolute / |y_f − y_0|`, a plain fraction.
    pub fraction: f64,
}

/// Overshoot of `y` relative to the step from `y[0]` to `final_value`
/// (for `x` from 0.1 m to 0: how far it swings below 0, over 0.1 m).
pub fn overshoot(y: &[f64], final_value: f64) -> R<Overshoot> {
    check(y)?;
    if !final_value.is_finite() {
        return Err(MetricError::NonFinite(y.len()));
    }
    let step = final_value - y[0];
    if step == 0.0 {
        return Err(MetricError::NoStep);
    }
    let dir = step.signum();
    let absolute = y
        .iter()
        .map(|&v| (v - final_value) * dir)
        .fold(0.0, f64::max);
    Ok(Overshoot {
        absolute,
        fraction: absolute / step.abs(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn grid(t1: f64, n: usize) -> Vec<f64> {
        (0..=n).map(|i| t1 * i as f64 / n as f64).collect()
    }

    #[test]
    fn constant_signal_has_no_range() {
        let y = vec![0.3; 100];
        assert_eq!(nmae_setpoint(&y, 0.0), Err(MetricError::ZeroRange));
        assert_eq!(nrmse(&y, &y), Err(MetricError::ZeroRange));
        assert_eq!(range(&y), Ok(0.0));
    }

    #[test]
    fn ramp_exact_values() {
        // y_i = i/N on [0, 1]: mean |y| = 1/2, mean y² = (2N+1)/(6N), range 1.
        let n = 1000;
        let y = grid(1.0, n);
        let nf = n as f64;
        assert!((nmae_setpoint(&y, 0.0).unwrap() - 0.5).abs() < 1e-12);
        let want = ((2.0 * nf + 1.0) / (6.0 * nf)).sqrt();
        assert!((nrmse_setpoint(&y, 0.0).unwrap() - want).abs() < 1e-12);
        // Against itself shifted by 0.1: NMAE = 0.1 exactly, range still 1.
        let r: Vec<f64> = y.iter().map(|v| v - 0.1).collect();
        assert!((nmae(&y, &r).unwrap() - 0.1).abs() < 1e-12);
        assert!((nrmse(&y, &r).unwrap() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn sine_nmae_is_one_over_pi() {
        // Whole periods: mean |sin| = 2/π, range 2 → NMAE = 1/π;
        // rms = 1/√2 → NRMSE = 1/(2√2).
        let n = 100_000;
        let t = grid(4.0 * PI, n);
        let y: Vec<f64> = t[..n].iter().map(|t| t.sin()).collect();
        let e = nmae_setpoint(&y, 0.0).unwrap();
        assert!((e - 1.0 / PI).abs() < 1e-6, "{e}");
        let e = nrmse_setpoint(&y, 0.0).unwrap();
        assert!((e - 0.5 / 2f64.sqrt()).abs() < 1e-6, "{e}");
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(nmae(&[], &[]), Err(MetricError::Empty));
        assert_eq!(
            nmae(&[1.0, 2.0], &[0.0]),
            Err(MetricError::LengthMismatch(2, 1))
        );
        assert_eq!(
            nrmse(&[1.0, f64::NAN], &[0.0, 0.0]),
            Err(MetricError::NonFinite(1))
        );
        let t = grid(1.0, 10);
        assert_eq!(steady_state(&t, &t, 0.0), Err(MetricError::BadWindow(0.0)));
        assert_eq!(
            settling_time(&t, &t, 0.0, 1.5),
            Err(MetricError::BadBand(1.5))
        );
    }

    #[test]
    fn settling_of_a_decaying_exponential() {
        // y = e^{−t}: max deviation 1 at t = 0, band 0.02 → settles at
        // t = ln 50 ≈ 3.912 (the first grid point after).
        let t = grid(10.0, 10_000);
        let y: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
        let ts = settling_time(&t, &y, 0.0, 0.02).unwrap();
        assert!((ts - 50f64.ln()).abs() <= 1e-3 + 1e-12, "{ts}");
        // Never outside: settled from the start.
        let flat = vec![0.0; t.len()];
        assert_eq!(settling_time(&t, &flat, 0.0, 0.02), Ok(0.0));
        // A ramp never settles onto its mean.
        assert!(matches!(
            settling_time(&t, &t, 5.0, 0.02),
            Err(MetricError::NotSettled(_))
        ));
    }

    #[test]
    fn overshoot_of_a_damped_response() {
        // y = 0.1 e^{−t} cos(3t): from 0.1 to 0; first undershoot near t = π/3.
        let t = grid(10.0, 100_000);
        let y: Vec<f64> = t
            .iter()
            .map(|t| 0.1 * (-t).exp() * (3.0 * t).cos())
            .collect();
        let o = overshoot(&y, 0.0).unwrap();
        // Extremum of e^{−t}cos 3t after π/3: t* = (π − atan(1/3))/3.
        let ts = (PI - (1.0f64 / 3.0).atan()) / 3.0;
        let want = -0.1 * (-ts).exp() * (3.0 * ts).cos();
        assert!((o.absolute - want).abs() < 1e-9, "{o:?} vs {want}");
        assert!((o.fraction - want / 0.1).abs() < 1e-8);
        // Monotone approach: no overshoot.
        let m: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
        assert_eq!(overshoot(&m, 1.0).unwrap().absolute, 0.0);
        assert_eq!(overshoot(&[1.0, 2.0], 1.0), Err(MetricError::NoStep));
    }

    #[test]
    fn steady_state_and_amplitude_over_a_window() {
        // y = 2 + 0.5 sin(2t) + (a transient killed before the window).
        let t = grid(30.0, 30_000);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 2.0 + 0.5 * (2.0 * t).sin() + if t < 10.0 { 5.0 } else { 0.0 })
            .collect();
        let a = oscillation_amplitude(&t, &y, 10.0).unwrap();
        assert!((a - 0.5).abs() < 1e-5, "{a}");
        // Last 10π/2·… : a window of 5 periods (5π s) averages the sine away.
        let ss = steady_state(&t, &y, 5.0 * PI).unwrap();
        assert!((ss - 2.0).abs() < 2e-4, "{ss}");
        // The window includes its left end: the last 1 s of a 1 ms grid is 1001 rows.
        assert_eq!(window_start(&t, 1.0).unwrap(), 30_000 - 1000);
    }
}
