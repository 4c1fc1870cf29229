//! The UIPS model (9), written from the spec §1 independently of the
//! controller crates.
//!
//! Both conventions share one structure. With an effective drive inertia
//! `J_e`, drive damping `B_e`, back-EMF damping `k_emf` and input gain `k_in`:
//!
//! ```text
//! Δ   = M + J_e + m sin²θ
//! b_x = b1 + B_e + k_emf
//! f1  = ( −m l θ̇² sinθ − b_x ẋ + cosθ (m g l sinθ − b2 θ̇)/l ) / Δ
//! g1  = k_in / Δ
//! f2  = ( (M + m + J_e)(m g l sinθ − b2 θ̇)/(m l) − m l θ̇² sinθ cosθ − b_x ẋ cosθ ) / (l Δ)
//! g2  = (cosθ / l) g1,     g_d = 1/Δ
//! ```
//!
//! * Paper (9): `J_e = J/r`, `B_e = B/r`, `k_emf = kt²/(R r)`, `k_in = kt/R`.
//! * First principles: the motor torque `kt i`, `i = (v − kt ẋ/r)/R`, acts on
//!   the cart through the pulley as the force `kt i / r`; the rotor's inertia
//!   and viscous torque reflect as `J/r²` and `B/r²`. So `J_e = J/r²`,
//!   `B_e = B/r²`, `k_emf = kt²/(R r²)`, `k_in = kt/(R r)`; nothing else
//!   changes. The matched disturbance `d` is still a force on the cart.
//!
//! The identity `f2 − (cosθ/l) f1 = (g/l) sinθ − (b2/(m l²)) θ̇` holds for any
//! `J_e, B_e, k_emf` (the pendulum equation does not see the drive), so it
//! holds in both conventions; the tests check both.

use crate::params::{Convention, ParamError, PlantParams};

/// Plant state `(x, θ, ẋ, θ̇)` (spec §1).
pub type State = [f64; 4];

/// The terms of (9) at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelTerms {
    pub delta: f64,
    pub f1: f64,
    pub g1: f64,
    pub f2: f64,
    pub g2: f64,
    pub g_d: f64,
}

/// A validated plant: parameters plus convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    params: PlantParams,
    convention: Convention,
    /// `J_e`, `B_e + b1 + k_emf = b_x`, `k_in` (module doc).
    j_e: f64,
    b_x: f64,
    k_in: f64,
}

impl Plant {
    pub fn new(params: PlantParams, convention: Convention) -> Result<Self, ParamError> {
        params.validate()?;
        let p = &params;
        let (j_e, b_e, k_emf, k_in) = match convention {
            Convention::Paper => (p.J / p.r, p.B / p.r, p.kt * p.kt / (p.R * p.r), p.kt / p.R),
            Convention::FirstPrinciples => {
                let r2 = p.r * p.r;
                (
                    p.J / r2,
                    p.B / r2,
                    p.kt * p.kt / (p.R * r2),
                    p.kt / (p.R * p.r),
                )
            }
        };
        Ok(Self {
            params,
            convention,
            j_e,
            b_x: p.b1 + b_e + k_emf,
            k_in,
        })
    }

    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// Effective cart damping `b_x` (9).
    pub fn b_x(&self) -> f64 {
        self.b_x
    }

    /// Voltage-to-force gain: `kt/R` (paper) or `kt/(R r)` (first principles).
    pub fn input_gain(&self) -> f64 {
        self.k_in
    }

    /// A motor voltage offset `v_d` is the matched disturbance `d = −k_in v_d`
    /// (spec §1): `g1 (v + v_d) = g1 v − g_d d`.
    pub fn voltage_offset_to_d(&self, v_d: f64) -> f64 {
        -self.k_in * v_d
    }

    /// `Δ, f1, g1, f2, g2, g_d` of (9) at `s = (x, θ, ẋ, θ̇)`.
    pub fn terms(&self, s: &State) -> ModelTerms {
        let p = &self.params;
        let (_, th, xd, thd) = (s[0], s[1], s[2], s[3]);
        let (sn, cs) = th.sin_cos();
        let delta = p.M + self.j_e + p.m * sn * sn;
        let grav = p.m * p.g * p.l * sn - p.b2 * thd;
        let f1 = (-p.m * p.l * thd * thd * sn - self.b_x * xd + cs * grav / p.l) / delta;
        let g1 = self.k_in / delta;
        let f2 = ((p.M + p.m + self.j_e) * grav / (p.m * p.l)
            - p.m * p.l * thd * thd * sn * cs
            - self.b_x * xd * cs)
            / (p.l * delta);
        let g2 = cs / p.l * g1;
        ModelTerms {
            delta,
            f1,
            g1,
            f2,
            g2,
            g_d: 1.0 / delta,
        }
    }

    /// `(ẍ, θ̈)` of (9) for motor voltage `v` and matched disturbance `d`.
    pub fn accel(&self, s: &State, v: f64, d: f64) -> (f64, f64) {
        let t = self.terms(s);
        let cs = s[1].cos();
        (
            t.f1 + t.g1 * v - t.g_d * d,
            t.f2 + t.g2 * v - cs / self.params.l * t.g_d * d,
        )
    }

    /// `d/dt (x, θ, ẋ, θ̇)` of (9).
    pub fn derivative(&self, s: &State, v: f64, d: f64) -> State {
        let (xdd, thdd) = self.accel(s, v, d);
        [s[2], s[3], xdd, thdd]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is the spec's printed u1, not π
    fn paper_gd0_matches_spec_prediction() {
        // spec §5 CS2: u1 → g_d(0) d ≈ 3.14 with d = 0.1, x* ≈ 0.1256 with P k = 50.
        let plant = Plant::new(PlantParams::paper(), Convention::Paper).unwrap();
        let gd0 = plant.terms(&[0.0; 4]).g_d;
        let spec_u1 = 3.14;
        assert!(
            (gd0 * 0.1 - spec_u1).abs() < 0.005,
            "g_d(0) d = {}",
            gd0 * 0.1
        );
        assert!((2.0 * gd0 * 0.1 / 50.0 - 0.1256).abs() < 5e-5);
    }

    #[test]
    fn upright_rest_with_zero_input_is_an_equilibrium() {
        for conv in [Convention::Paper, Convention::FirstPrinciples] {
            let plant = Plant::new(PlantParams::paper(), conv).unwrap();
            let ds = plant.derivative(&[0.3, 0.0, 0.0, 0.0], 0.0, 0.0);
            assert_eq!(ds, [0.0; 4]);
        }
    }

    #[test]
    fn voltage_offset_is_the_matched_disturbance() {
        // g1 (v + v_d) must equal g1 v − g_d d with d = −k_in v_d (spec §1).
        for conv in [Convention::Paper, Convention::FirstPrinciples] {
            let plant = Plant::new(PlantParams::rig(), conv).unwrap();
            let s = [0.02, 0.2, -0.3, 0.7];
            let (v, v_d) = (1.3, -2.0);
            let a = plant.accel(&s, v + v_d, 0.0);
            let b = plant.accel(&s, v, plant.voltage_offset_to_d(v_d));
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
        }
        let plant = Plant::new(PlantParams::paper(), Convention::Paper).unwrap();
        let p = PlantParams::paper();
        assert_eq!(plant.voltage_offset_to_d(-2.0), 2.0 * p.kt / p.R);
    }

    #[test]
    fn conventions_differ_by_the_documented_factors() {
        let p = PlantParams::paper();
        let a = Plant::new(p, Convention::Paper).unwrap();
        let b = Plant::new(p, Convention::FirstPrinciples).unwrap();
        assert!((a.input_gain() / b.input_gain() - p.r).abs() < 1e-15);
        let s = [0.0; 4];
        let (da, db) = (a.terms(&s).delta, b.terms(&s).delta);
        assert!((da - (p.M + p.J / p.r)).abs() < 1e-15);
        assert!((db - (p.M + p.J / (p.r * p.r))).abs() < 1e-12);
        assert!((a.b_x() - (p.b1 + p.B / p.r + p.kt * p.kt / (p.R * p.r))).abs() < 1e-12);
    }
}
