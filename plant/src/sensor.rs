//! Measurement model: encoder quantisation and seeded Gaussian noise, for any 2-DOF state.
//! Only used with a sampled-data controller (see the experiment crate).

use std::f64::consts::TAU;

use crate::model::State;

/// What the controller sees of `(q1, q2, q̇1, q̇2)`. Ideal by default.
///
/// * `q_i`: an encoder of `counts_per_rev[i]` counts per revolution; what a revolution
///   measures is the plant's [`per_rev`](crate::PlantModel::per_rev) (2π for an angle, the
///   pulley's circumference for a cart), so the resolution is `per_rev[i] / counts`.
/// * Quantisation rounds to the nearest count (zero-mean error, ±half a count).
/// * Rates are not quantised (no velocity estimator is modelled).
/// * Noise: `noise_std[i]` (SI units) of zero-mean Gaussian noise added to
///   channel `i` after quantisation. Sample `k` of channel `i` is a pure
///   function of `(seed, i, k)`, so runs are reproducible bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensor {
    pub counts_per_rev: [Option<u32>; 2],
    pub noise_std: [f64; 4],
    pub seed: u64,
}

/// A sensor that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    #[error("encoder counts per revolution must be > 0")]
    ZeroCounts,
    #[error("noise standard deviation of channel {channel} must be finite and >= 0, got {value}")]
    BadNoise { channel: usize, value: f64 },
}

impl Sensor {
    /// Exact measurement.
    pub const fn ideal() -> Self {
        Self {
            counts_per_rev: [None; 2],
            noise_std: [0.0; 4],
            seed: 0,
        }
    }

    pub fn validate(&self) -> Result<(), SensorError> {
        if self.counts_per_rev.contains(&Some(0)) {
            return Err(SensorError::ZeroCounts);
        }
        for (channel, &value) in self.noise_std.iter().enumerate() {
            if !value.is_finite() || value < 0.0 {
                return Err(SensorError::BadNoise { channel, value });
            }
        }
        Ok(())
    }

    pub fn is_ideal(&self) -> bool {
        self.counts_per_rev.iter().all(Option::is_none) && self.noise_std.iter().all(|&s| s == 0.0)
    }

    /// The resolution of each configuration coordinate, `None` where not quantised.
    pub fn resolution(&self, per_rev: [f64; 2]) -> [Option<f64>; 2] {
        [0, 1].map(|i| self.counts_per_rev[i].map(|n| per_rev[i] / f64::from(n)))
    }

    /// The measurement of `s` at sample `k`, for a plant whose encoders measure `per_rev`.
    pub fn measure(&self, s: &State, per_rev: [f64; 2], k: u64) -> State {
        let mut m = *s;
        for (i, q) in self.resolution(per_rev).into_iter().enumerate() {
            if let Some(q) = q {
                m[i] = (m[i] / q).round() * q;
            }
        }
        for (i, mi) in m.iter_mut().enumerate() {
            let sd = self.noise_std[i];
            if sd > 0.0 {
                *mi += sd * gaussian(self.seed, i as u64, k);
            }
        }
        m
    }
}

/// A uniform draw in `[0, 1)` with 53 random bits: splitmix64 as a counter-based hash
/// ([`idapbc_rng::hash`]), so that each noise sample is a pure function of
/// `(seed, channel, k)`, independent of how many samples were drawn before.
fn uniform(seed: u64, channel: u64, k: u64, j: u64) -> f64 {
    use idapbc_rng::hash;
    idapbc_rng::unit_f64(hash(hash(hash(seed ^ (channel << 2 | j)) ^ k)))
}

/// A standard normal draw by Box–Muller.
pub(crate) fn gaussian(seed: u64, channel: u64, k: u64) -> f64 {
    let u1 = 1.0 - uniform(seed, channel, k, 0); // (0, 1]: ln is finite
    let u2 = uniform(seed, channel, k, 1);
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn gaussian_moments_and_determinism() {
        let n = 200_000u64;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let z = gaussian(7, 1, k);
            assert!(z.is_finite());
            s1 += z;
            s2 += z * z;
            s4 += z * z * z * z;
        }
        let nf = n as f64;
        let mean = s1 / nf;
        let var = s2 / nf - mean * mean;
        // Standard errors: mean 1/sqrt(n) ≈ 0.0022, var sqrt(2/n) ≈ 0.0032.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "var {var}");
        assert!((s4 / nf - 3.0).abs() < 0.1, "kurtosis {}", s4 / nf);
        assert_eq!(gaussian(7, 1, 12345), gaussian(7, 1, 12345));
        assert_ne!(gaussian(7, 1, 12345), gaussian(8, 1, 12345));
        assert_ne!(gaussian(7, 1, 12345), gaussian(7, 2, 12345));
    }

    #[test]
    fn quantisation_rounds_to_counts() {
        let s = Sensor {
            counts_per_rev: [Some(1000), Some(4096)],
            ..Sensor::ideal()
        };
        let r = 0.019099;
        let per_rev = [TAU * r, TAU];
        let [qx, qth] = s.resolution(per_rev);
        let (qx, qth) = (qx.unwrap(), qth.unwrap());
        assert!((qth - TAU / 4096.0).abs() < 1e-18);
        assert!((qx - TAU * r / 1000.0).abs() < 1e-18);
        let m = s.measure(&[0.1, 0.3, 0.25, -0.5], per_rev, 0);
        assert!((m[0] - 0.1).abs() <= qx / 2.0 && m[0] != 0.1);
        assert!((m[1] - 0.3).abs() <= qth / 2.0);
        assert!(((m[1] / qth).round() - m[1] / qth).abs() < 1e-9);
        assert_eq!((m[2], m[3]), (0.25, -0.5));
    }

    #[test]
    fn noise_only_on_chosen_channels_and_validation() {
        let s = Sensor {
            noise_std: [0.0, 1e-3, 0.0, 0.0],
            seed: 3,
            ..Sensor::ideal()
        };
        let m = s.measure(&[0.1, 0.2, 0.3, 0.4], [0.02, TAU], 5);
        assert_eq!(m[0], 0.1);
        assert_ne!(m[1], 0.2);
        assert!((m[1] - 0.2).abs() < 6e-3);
        assert!(Sensor {
            noise_std: [0.0, -1.0, 0.0, 0.0],
            ..Sensor::ideal()
        }
        .validate()
        .is_err());
        assert!(Sensor::ideal().is_ideal() && !s.is_ideal());
    }
}
