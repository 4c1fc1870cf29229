//! Rates from encoder counts: a filtered backward difference.
//!
//! For one channel with resolution `q` (m or rad per count), sample period `T` and cut-off
//! `f_c`:
//!
//! ```text
//! ω̂_k = a ω̂_{k−1} + (1 − a) q (n_k − n_{k−1}) / T,      a = exp(−2π f_c T)
//! ```
//!
//! that is the backward difference `(1 − z⁻¹)/T` followed by the first-order low-pass
//! `(1 − a)/(1 − a z⁻¹)`, whose pole `a` is the exact (matched) image of `s = −2π f_c`:
//! together they approximate `s · ω_c/(s + ω_c)`, the usual "dirty derivative". Unit gain at DC,
//! so a constant rate is estimated without bias; a lag of about `T/2 + 1/(2π f_c)` at low
//! frequency; the ±½-count quantisation error of each sample enters as `(1 − a) q / T` per
//! count, instead of `q / T` for a raw difference.
//!
//! The count difference is taken with wrapping arithmetic, so a hardware counter that wraps
//! (a 16- or 32-bit timer in encoder mode, sign-extended to `i32`) gives the right rate
//! across the wrap, as long as it moves less than half its range per sample.

use crate::Float;

/// One channel's filtered difference (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityFilter<T> {
    /// The pole `a = exp(−2π f_c T)`.
    a: T,
    /// `(1 − a) q / T`: rate per count of difference, through the filter's input gain.
    b: T,
    prev: Option<i32>,
    rate: T,
}

impl<T: Float> VelocityFilter<T> {
    /// A filter for counts of `resolution` (SI units per count) sampled every `dt` seconds,
    /// with cut-off `cutoff_hz`. The arguments are checked by the caller
    /// ([`crate::Config::validate`]).
    pub fn new(resolution: f64, dt: f64, cutoff_hz: f64) -> Self {
        let a = libm::exp(-core::f64::consts::TAU * cutoff_hz * dt);
        VelocityFilter {
            a: T::from_f64(a),
            b: T::from_f64((1.0 - a) * resolution / dt),
            prev: None,
            rate: T::ZERO,
        }
    }

    /// Feeds the counts of this sample; returns the rate estimate. The first sample after
    /// [`VelocityFilter::reset`] only initialises the filter and gives 0.
    #[inline]
    pub fn update(&mut self, counts: i32) -> T {
        if let Some(prev) = self.prev {
            let diff = T::from_i32(counts.wrapping_sub(prev));
            self.rate = self.a * self.rate + self.b * diff;
        }
        self.prev = Some(counts);
        self.rate
    }

    /// The current estimate.
    pub fn rate(&self) -> T {
        self.rate
    }

    /// Forgets the past: the next sample restarts the estimate from rest.
    pub fn reset(&mut self) {
        self.prev = None;
        self.rate = T::ZERO;
    }

    /// The pole `a`.
    pub fn pole(&self) -> T {
        self.a
    }
}
