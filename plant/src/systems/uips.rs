//! The paper's cart-pole (UIPS) with its DC motor: the plant (9), written from
//! `docs/math/uips.md` section 1 independently of the design script and the controller.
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

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::actuator::Actuator;
use crate::model::{apply_overrides, Family, PlantError, PlantModel, PlantSpec, State};

/// The cart-pole's plant family: presets `paper` (the simulation values) and `rig`; option
/// `convention`; actuator `rig` (12 V supply, 2 V dead zone).
pub const FAMILY: Family = Family {
    name: "uips",
    presets: &["paper", "rig"],
    build,
    actuators: &[("rig", RIG_ACTUATOR)],
};

/// The paper's rig (docs/math/uips.md section 5): 12 V supply, no motion below about 2 V.
pub const RIG_ACTUATOR: Actuator = Actuator {
    v_max: Some(12.0),
    v_dz: Some(2.0),
};

fn build(spec: &PlantSpec) -> Result<Box<dyn PlantModel>, PlantError> {
    let mut p = match FAMILY.preset(spec)? {
        "rig" => UipsParams::rig(),
        _ => UipsParams::paper(),
    };
    let options = FAMILY.options(spec, &[("convention", &["paper", "first_principles"])])?;
    let convention = match options.get("convention") {
        Some(&"first_principles") => Convention::FirstPrinciples,
        _ => Convention::Paper,
    };
    apply_overrides(FAMILY.name, &mut p.fields_mut(), &spec.overrides)?;
    Ok(Box::new(Uips::new(p, convention)?))
}

/// How the motor, pulley and drive enter the cart equation (9).
///
/// The spec's numbers (section 5) follow only from [`Convention::Paper`], so it
/// is the default. [`Convention::FirstPrinciples`] is offered as a named option
/// and is never picked silently.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Convention {
    /// The paper's (9): `J/r`, `B/r`, back-EMF `kt²/(R r)`, input gain `kt/R`.
    #[default]
    Paper,
    /// A force balance on the cart through a pulley of radius `r`:
    /// `J/r²`, `B/r²`, back-EMF `kt²/(R r²)`, input gain `kt/(R r)`.
    FirstPrinciples,
}

params! {
    /// Parameters of (9), SI units. Field names are the spec's symbols. Defaults: the paper's
    /// simulation values (docs/math/uips.md §1 table). `g, r, R, kt, l, m, M > 0` (they divide
    /// or set the scale); frictions `B, b1, b2` and the inertia `J` may be 0.
    pub struct UipsParams {
        /// Gravity (m/s²).
        g: Positive = 9.81,
        /// Pulley radius (m).
        r: Positive = 0.019099,
        /// Armature resistance (Ω).
        R: Positive = 0.32828,
        /// Motor viscous friction (N m s).
        B: Nonnegative = 5.4207e-4,
        /// Motor torque / back-EMF constant (N m/A).
        kt: Positive = 0.077166,
        /// Pendulum length (pivot to centre of mass) (m).
        l: Positive = 0.12419,
        /// Cart viscous friction (N s/m).
        b1: Nonnegative = 0.85151,
        /// Pivot viscous friction (N m s).
        b2: Nonnegative = 2.0887e-5,
        /// Motor and pulley inertia (kg m²).
        J: Nonnegative = 4.6843e-5,
        /// Pendulum mass (kg).
        m: Positive = 0.040796,
        /// Cart mass (kg).
        M: Positive = 0.029392,
    }
}

impl UipsParams {
    /// The paper's simulation values (docs/math/uips.md §1 table).
    pub const fn paper() -> Self {
        Self::DEFAULT
    }

    /// The paper's rig: `M`, `J`, `kt`, `R` as printed for the experiment;
    /// the paper gives no other rig values, so the rest are the simulation
    /// values of [`UipsParams::paper`] (docs/math/uips.md §1).
    pub const fn rig() -> Self {
        Self {
            M: 0.1293,
            J: 3.8704e-5,
            kt: 0.065,
            R: 0.7878,
            ..Self::paper()
        }
    }
}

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
pub struct Uips {
    params: UipsParams,
    convention: Convention,
    /// `J_e`, `B_e + b1 + k_emf = b_x`, `k_in` (module doc).
    j_e: f64,
    b_x: f64,
    k_in: f64,
}

impl Uips {
    pub fn new(params: UipsParams, convention: Convention) -> Result<Self, PlantError> {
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

    pub fn uips_params(&self) -> &UipsParams {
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
    /// (docs/math/uips.md §1): `g1 (v + v_d) = g1 v − g_d d`.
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
}

impl PlantModel for Uips {
    fn state_names(&self) -> [&'static str; 4] {
        ["x", "theta", "x_dot", "theta_dot"]
    }

    /// `(ẍ, θ̈)` of (9) for motor voltage `v` and matched disturbance `d`.
    fn accel(&self, s: &State, v: f64, d: f64) -> [f64; 2] {
        let t = self.terms(s);
        let cs = s[1].cos();
        [
            t.f1 + t.g1 * v - t.g_d * d,
            t.f2 + t.g2 * v - cs / self.params.l * t.g_d * d,
        ]
    }

    fn voltage_to_d(&self) -> f64 {
        self.k_in
    }

    /// x through the motor's pulley (2π r per revolution), θ directly.
    fn per_rev(&self) -> [f64; 2] {
        [TAU * self.params.r, TAU]
    }

    fn params(&self) -> Vec<(&'static str, f64)> {
        self.params.fields().to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is the spec's printed u1, not π
    fn paper_gd0_matches_spec_prediction() {
        // docs/math/uips.md §5 CS2: u1 → g_d(0) d ≈ 3.14 with d = 0.1, x* ≈ 0.1256 with P k = 50.
        let plant = Uips::new(UipsParams::paper(), Convention::Paper).unwrap();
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
            let plant = Uips::new(UipsParams::paper(), conv).unwrap();
            let ds = plant.derivative(&[0.3, 0.0, 0.0, 0.0], 0.0, 0.0);
            assert_eq!(ds, [0.0; 4]);
        }
    }

    #[test]
    fn voltage_offset_is_the_matched_disturbance() {
        // g1 (v + v_d) must equal g1 v − g_d d with d = −k_in v_d (docs/math/uips.md §1).
        for conv in [Convention::Paper, Convention::FirstPrinciples] {
            let plant = Uips::new(UipsParams::rig(), conv).unwrap();
            let s = [0.02, 0.2, -0.3, 0.7];
            let (v, v_d) = (1.3, -2.0);
            let a = plant.accel(&s, v + v_d, 0.0);
            let b = plant.accel(&s, v, plant.voltage_offset_to_d(v_d));
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        }
        let plant = Uips::new(UipsParams::paper(), Convention::Paper).unwrap();
        let p = UipsParams::paper();
        assert_eq!(plant.voltage_offset_to_d(-2.0), 2.0 * p.kt / p.R);
    }

    #[test]
    fn conventions_differ_by_the_documented_factors() {
        let p = UipsParams::paper();
        let a = Uips::new(p, Convention::Paper).unwrap();
        let b = Uips::new(p, Convention::FirstPrinciples).unwrap();
        assert!((a.input_gain() / b.input_gain() - p.r).abs() < 1e-15);
        let s = [0.0; 4];
        let (da, db) = (a.terms(&s).delta, b.terms(&s).delta);
        assert!((da - (p.M + p.J / p.r)).abs() < 1e-15);
        assert!((db - (p.M + p.J / (p.r * p.r))).abs() < 1e-12);
        assert!((a.b_x() - (p.b1 + p.B / p.r + p.kt * p.kt / (p.R * p.r))).abs() < 1e-12);
    }

    #[test]
    fn presets_validate_and_rig_differs_only_where_printed() {
        UipsParams::paper().validate().unwrap();
        UipsParams::rig().validate().unwrap();
        let (p, q) = (UipsParams::paper(), UipsParams::rig());
        let differ: Vec<_> = p
            .fields()
            .iter()
            .zip(q.fields())
            .filter(|(a, b)| a.1 != b.1)
            .map(|(a, _)| a.0)
            .collect();
        assert_eq!(differ, ["R", "kt", "J", "M"]);
        assert_eq!(q.M, 0.1293);
        assert_eq!(q.r, 0.019099);
    }

    #[test]
    fn validation_names_the_bad_field() {
        let mut p = UipsParams::paper();
        p.l = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(PlantError::NonFinite { name: "l", .. })
        ));
        let mut p = UipsParams::paper();
        p.M = 0.0;
        assert!(matches!(
            p.validate(),
            Err(PlantError::NotPositive { name: "M", .. })
        ));
        let mut p = UipsParams::paper();
        p.b2 = -1e-6;
        assert!(matches!(
            p.validate(),
            Err(PlantError::Negative { name: "b2", .. })
        ));
        let mut p = UipsParams::paper();
        p.B = 0.0;
        assert!(p.validate().is_ok());
    }

    fn spec(text: &str) -> PlantSpec {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn the_family_builds_from_presets_overrides_and_options() {
        let plant =
            (FAMILY.build)(&spec("preset = \"rig\"\n[overrides]\nM = 0.2\nb1 = 0.5")).unwrap();
        let params: std::collections::BTreeMap<_, _> = plant.params().into_iter().collect();
        assert_eq!(
            (params["M"], params["b1"], params["J"]),
            (0.2, 0.5, UipsParams::rig().J)
        );
        let fp = (FAMILY.build)(&spec("convention = \"first_principles\"")).unwrap();
        let paper = (FAMILY.build)(&spec("")).unwrap();
        let p = UipsParams::paper();
        assert!((paper.voltage_to_d() / fp.voltage_to_d() - p.r).abs() < 1e-15);
        for (text, what) in [
            ("preset = \"lab\"", "unknown preset"),
            ("[overrides]\nMM = 1.0", "unknown parameter \"MM\""),
            ("convention = \"sideways\"", "convention = \"sideways\""),
            ("mass = 1.0", "mass = 1.0"),
            ("[overrides]\nl = -1.0", "parameter l must be > 0"),
        ] {
            let e = (FAMILY.build)(&spec(text)).unwrap_err().to_string();
            assert!(e.contains(what), "{text}: {e}");
        }
        assert_eq!(FAMILY.actuator("rig"), Some(RIG_ACTUATOR));
        assert_eq!(FAMILY.actuator("ideal"), Some(Actuator::ideal()));
        assert_eq!(FAMILY.actuator("lab"), None);
    }
}
