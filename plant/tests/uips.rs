//! The cart-pole's (9) checked two ways at ≥ 1000 seeded random states per convention: the
//! spec's identity, and an independent solve of the Lagrangian mass-matrix
//! system.

use plant::systems::uips::{Convention, Uips, UipsParams};
use plant::PlantModel;
use std::f64::consts::PI;

/// xorshift64*: a seeded, dependency-free stream for test states.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    fn state(&mut self) -> [f64; 4] {
        [
            self.uniform(-1.0, 1.0),
            self.uniform(-PI, PI),
            self.uniform(-5.0, 5.0),
            self.uniform(-20.0, 20.0),
        ]
    }
}

const N: usize = 5000;

fn identity_residual(plant: &Uips, s: &[f64; 4]) -> (f64, f64) {
    let p = plant.uips_params();
    let t = plant.terms(s);
    let lhs = t.f2 - s[1].cos() / p.l * t.f1;
    let rhs = p.g / p.l * s[1].sin() - p.b2 / (p.m * p.l * p.l) * s[3];
    let scale = 1.0 + t.f2.abs() + (s[1].cos() / p.l * t.f1).abs();
    ((lhs - rhs).abs(), scale)
}

#[test]
fn identity_holds_in_both_conventions() {
    // The identity does not involve the drive, so it holds in both.
    for params in [UipsParams::paper(), UipsParams::rig()] {
        for conv in [Convention::Paper, Convention::FirstPrinciples] {
            let plant = Uips::new(params, conv).unwrap();
            let mut rng = Rng(0x1234_5678_9abc_def1);
            let mut worst: f64 = 0.0;
            for _ in 0..N {
                let s = rng.state();
                let (r, scale) = identity_residual(&plant, &s);
                worst = worst.max(r / scale);
                // g2 = (cosθ/l) g1 is part of (9) too.
                let t = plant.terms(&s);
                assert!((t.g2 - s[1].cos() / params.l * t.g1).abs() <= 1e-12 * t.g1.abs());
            }
            assert!(worst < 1e-13, "{conv:?}: worst relative residual {worst}");
        }
    }
}

#[test]
fn identity_detects_a_wrong_f2() {
    // Sensitivity: f2 of one convention with f1 of the other breaks the
    // identity by far more than the tolerance above, so the test can fail.
    let p = UipsParams::paper();
    let a = Uips::new(p, Convention::Paper).unwrap();
    let b = Uips::new(p, Convention::FirstPrinciples).unwrap();
    let mut rng = Rng(99);
    let mut broken = 0;
    for _ in 0..N {
        let s = rng.state();
        let lhs = b.terms(&s).f2 - s[1].cos() / p.l * a.terms(&s).f1;
        let rhs = p.g / p.l * s[1].sin() - p.b2 / (p.m * p.l * p.l) * s[3];
        if (lhs - rhs).abs() > 1e-6 * (1.0 + rhs.abs()) {
            broken += 1;
        }
    }
    assert!(broken > N * 9 / 10, "only {broken} of {N} states flagged");
}

/// Cart: `(M + J_e + m) ẍ − m l cosθ θ̈ = k_in v − d − b_x ẋ − m l sinθ θ̇²`;
/// pendulum: `m l² θ̈ − m l cosθ ẍ = m g l sinθ − b2 θ̇`. Solved by Cramer.
fn lagrange_accel(p: &UipsParams, conv: Convention, s: &[f64; 4], v: f64, d: f64) -> (f64, f64) {
    let (j_e, b_e, k_emf, k_in) = match conv {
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
    let b_x = p.b1 + b_e + k_emf;
    let (sn, c) = s[1].sin_cos();
    let (a11, a12) = (p.M + j_e + p.m, -p.m * p.l * c);
    let (a21, a22) = (-p.m * p.l * c, p.m * p.l * p.l);
    let r1 = k_in * v - d - b_x * s[2] - p.m * p.l * sn * s[3] * s[3];
    let r2 = p.m * p.g * p.l * sn - p.b2 * s[3];
    let det = a11 * a22 - a12 * a21;
    ((r1 * a22 - a12 * r2) / det, (a11 * r2 - a21 * r1) / det)
}

#[test]
fn accelerations_match_an_independent_lagrangian_solve() {
    for params in [UipsParams::paper(), UipsParams::rig()] {
        for conv in [Convention::Paper, Convention::FirstPrinciples] {
            let plant = Uips::new(params, conv).unwrap();
            let mut rng = Rng(0xfeed_beef);
            for _ in 0..N {
                let s = rng.state();
                let v = rng.uniform(-12.0, 12.0);
                let d = rng.uniform(-0.5, 0.5);
                let [xa, ta] = plant.accel(&s, v, d);
                let (xb, tb) = lagrange_accel(&params, conv, &s, v, d);
                assert!(
                    (xa - xb).abs() <= 1e-10 * (1.0 + xb.abs()),
                    "{conv:?} {s:?}: xdd {xa} vs {xb}"
                );
                assert!(
                    (ta - tb).abs() <= 1e-10 * (1.0 + tb.abs()),
                    "{conv:?} {s:?}: thdd {ta} vs {tb}"
                );
            }
        }
    }
}
