//! The two-wheeled self-balancing robot LEGO NXTway-GS in its pitch plane, written from
//! Yamamoto's equations of motion in his coordinates `(θ, ψ)` (`docs/math/nxt.md` section 1,
//! Yamamoto's (3.13)-(3.14) without yaw), not from the port-Hamiltonian form, independently
//! of the design script and the controller.
//!
//! θ is the mean wheel angle (the travel is `x = R θ`), ψ the body pitch from upright; both
//! motors get the same voltage `v` and act between body and wheel:
//!
//! ```text
//! E(ψ) [θ̈; ψ̈] − [M L R ψ̇² sin ψ; M g L sin ψ] = [F_θ − d; F_ψ + d]
//! E11 = (2m + M) R² + 2 J_w + 2 n² J_m,  E12 = M L R cos ψ − 2 n² J_m,  E22 = M L² + J_ψ + 2 n² J_m
//! F_θ =  2α v − 2(β + f_w) θ̇ + 2β ψ̇
//! F_ψ = −2α v + 2β θ̇ − 2β ψ̇
//! α = n K_t / R_m,  β = n K_t K_b / R_m + f_m,  J_w = m R²/2,  L = H/2,  J_ψ = M L²/3
//! ```
//!
//! (armature inductance neglected, as Yamamoto does). `d` is the matched torque on the motor
//! axis, `(−d, +d)` on `(θ, ψ)`; a voltage offset `v_d` is `d = −2α v_d`. The state the rest of
//! the toolchain sees is the controller's `(φ, ψ, φ̇, ψ̇)`, `φ = θ − ψ` the motor angle: the
//! conversion is [`coordinates`], and nowhere else.

use std::f64::consts::TAU;

use crate::actuator::Actuator;
use crate::model::{apply_overrides, Family, Observable, PlantError, PlantModel, PlantSpec, State};

/// The robot's plant family: preset `nxtway-gs` (Yamamoto's parameters), actuator `nxt` (the
/// NXT's ±8 V supply).
pub const FAMILY: Family = Family {
    name: "nxt",
    presets: &["nxtway-gs"],
    build,
    actuators: &[("nxt", NXT_SUPPLY)],
};

/// The NXT's battery: ±8 V, no dead zone modelled.
pub const NXT_SUPPLY: Actuator = Actuator {
    v_max: Some(8.0),
    v_dz: None,
};

fn build(spec: &PlantSpec) -> Result<Box<dyn PlantModel>, PlantError> {
    FAMILY.preset(spec)?;
    FAMILY.options(spec, &[])?;
    let mut p = NxtParams::default();
    apply_overrides(FAMILY.name, &mut p.fields_mut(), &spec.overrides)?;
    Ok(Box::new(Nxt::new(p)?))
}

/// The one place where Yamamoto's `(θ, ψ)` and the controller's `(φ, ψ)` meet: `φ = θ − ψ`,
/// that is `(θ, ψ) = T (φ, ψ)` with `T = [1 1; 0 1]`, on the coordinates and on the rates.
pub mod coordinates {
    use crate::model::State;

    /// `(θ, ψ, θ̇, ψ̇)` of the controller's state `(φ, ψ, φ̇, ψ̇)`.
    pub fn to_yamamoto(s: &State) -> State {
        [s[0] + s[1], s[1], s[2] + s[3], s[3]]
    }

    /// `(φ, ψ, φ̇, ψ̇)` of Yamamoto's `(θ, ψ, θ̇, ψ̇)`; being linear, also the controller's
    /// `d/dt` of Yamamoto's.
    pub fn to_design(y: &State) -> State {
        [y[0] - y[1], y[1], y[2] - y[3], y[3]]
    }
}

params! {
    /// Yamamoto's parameters (SI units; the field names are the design script's). Defaults:
    /// Yamamoto, "NXTway-GS Model-Based Design" (2008), section 3 (docs/math/nxt.md).
    pub struct NxtParams {
        /// Gravity (m/s²).
        g: Positive = 9.81,
        /// Wheel mass (kg) and radius (m).
        m: Positive = 0.03,
        R: Positive = 0.04,
        /// Body mass (kg) and height (m).
        M: Positive = 0.6,
        H: Positive = 0.144,
        /// DC motor inertia (kg m²).
        J_m: Positive = 1e-5,
        /// DC motor resistance (Ω), back-EMF constant (V s/rad), torque constant (N m/A).
        R_m: Positive = 6.69,
        K_b: Positive = 0.468,
        K_t: Positive = 0.317,
        /// Gear ratio.
        n: Positive = 1.0,
        /// Friction between body and motor, and between wheel and floor (N m s/rad).
        f_m: Nonnegative = 0.0022,
        f_w: Nonnegative = 0.0,
    }
}

/// What the report shows besides the state: the wheel angle and the travel.
const OBSERVABLES: [Observable; 2] = [
    Observable {
        name: "theta",
        unit: "rad",
        doc: "mean wheel angle θ = φ + ψ",
    },
    Observable {
        name: "x",
        unit: "m",
        doc: "travel x = R θ = R (φ + ψ)",
    },
];

/// A validated robot, with Yamamoto's derived constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nxt {
    p: NxtParams,
    /// E11, the constant part of E12 (−2 n² J_m), M L R, E22, M g L, α, β.
    e11: f64,
    e12_0: f64,
    mlr: f64,
    e22: f64,
    mgl: f64,
    alpha: f64,
    beta: f64,
}

impl Nxt {
    pub fn new(p: NxtParams) -> Result<Self, PlantError> {
        p.validate()?;
        let j_w = p.m * p.R * p.R / 2.0;
        let l = p.H / 2.0;
        let j_psi = p.M * l * l / 3.0;
        let nn_jm = p.n * p.n * p.J_m;
        Ok(Self {
            p,
            e11: (2.0 * p.m + p.M) * p.R * p.R + 2.0 * j_w + 2.0 * nn_jm,
            e12_0: -2.0 * nn_jm,
            mlr: p.M * l * p.R,
            e22: p.M * l * l + j_psi + 2.0 * nn_jm,
            mgl: p.M * p.g * l,
            alpha: p.n * p.K_t / p.R_m,
            beta: p.n * p.K_t * p.K_b / p.R_m + p.f_m,
        })
    }

    pub fn nxt_params(&self) -> &NxtParams {
        &self.p
    }

    /// `E(ψ)` of Yamamoto's (3.13)-(3.14), as `(E11, E12, E22)`.
    pub fn e(&self, psi: f64) -> (f64, f64, f64) {
        (self.e11, self.mlr * psi.cos() + self.e12_0, self.e22)
    }

    /// `(θ̈, ψ̈)` at Yamamoto's state `y = (θ, ψ, θ̇, ψ̇)`.
    pub fn yamamoto_accel(&self, y: &State, v: f64, d: f64) -> [f64; 2] {
        let (sn, _) = y[1].sin_cos();
        let (thd, psd) = (y[2], y[3]);
        let (a, b, fw) = (self.alpha, self.beta, self.p.f_w);
        let f_th = 2.0 * a * v - 2.0 * (b + fw) * thd + 2.0 * b * psd;
        let f_ps = -2.0 * a * v + 2.0 * b * thd - 2.0 * b * psd;
        let r1 = f_th - d + self.mlr * psd * psd * sn;
        let r2 = f_ps + d + self.mgl * sn;
        let (e11, e12, e22) = self.e(y[1]);
        let det = e11 * e22 - e12 * e12;
        [(r1 * e22 - e12 * r2) / det, (e11 * r2 - e12 * r1) / det]
    }
}

impl PlantModel for Nxt {
    fn state_names(&self) -> [&'static str; 4] {
        ["phi", "psi", "phi_dot", "psi_dot"]
    }

    fn accel(&self, s: &State, v: f64, d: f64) -> [f64; 2] {
        let y = coordinates::to_yamamoto(s);
        let [thdd, psdd] = self.yamamoto_accel(&y, v, d);
        let ds = coordinates::to_design(&[y[2], y[3], thdd, psdd]);
        [ds[2], ds[3]]
    }

    fn voltage_to_d(&self) -> f64 {
        2.0 * self.alpha
    }

    fn per_rev(&self) -> [f64; 2] {
        [TAU, TAU]
    }

    fn params(&self) -> Vec<(&'static str, f64)> {
        self.p.fields().to_vec()
    }

    fn observables(&self) -> &'static [Observable] {
        &OBSERVABLES
    }

    fn observe(&self, s: &State) -> Vec<f64> {
        let theta = coordinates::to_yamamoto(s)[0];
        vec![theta, self.p.R * theta]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> Nxt {
        Nxt::new(NxtParams::default()).unwrap()
    }

    /// Without friction and without the motors (K_t → 0: neither torque nor back-EMF), the
    /// energy ½ ẏᵀ E(ψ) ẏ + M g L cos ψ is conserved along an RK4 run in the controller's
    /// coordinates.
    #[test]
    fn energy_is_conserved_without_friction_or_input() {
        let p = NxtParams {
            f_m: 0.0,
            f_w: 0.0,
            K_t: 1e-12,
            ..NxtParams::default()
        };
        let f = Nxt::new(p).unwrap();
        let energy = |s: &State| {
            let y = coordinates::to_yamamoto(s);
            let (e11, e12, e22) = f.e(y[1]);
            let t = 0.5 * (e11 * y[2] * y[2] + 2.0 * e12 * y[2] * y[3] + e22 * y[3] * y[3]);
            t + f.mgl * y[1].cos()
        };
        let mut s = [0.2, 0.5, -3.0, 2.0];
        let e0 = energy(&s);
        let h = 1e-4;
        let add = |a: &State, b: &State, k: f64| [0, 1, 2, 3].map(|i| a[i] + k * b[i]);
        for _ in 0..20_000 {
            let k1 = f.derivative(&s, 0.0, 0.0);
            let k2 = f.derivative(&add(&s, &k1, h / 2.0), 0.0, 0.0);
            let k3 = f.derivative(&add(&s, &k2, h / 2.0), 0.0, 0.0);
            let k4 = f.derivative(&add(&s, &k3, h), 0.0, 0.0);
            s = [0, 1, 2, 3].map(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        assert!(
            (energy(&s) - e0).abs() < 1e-9 * e0.abs(),
            "{} vs {e0}",
            energy(&s)
        );
        // And the body did swing through a large angle: the test saw the nonlinear terms.
        assert!(s[1].abs() > 0.1 || s[3].abs() > 0.1);
    }

    #[test]
    fn upright_at_rest_is_an_equilibrium_and_a_voltage_offset_is_d() {
        assert_eq!(
            plant().derivative(&[0.4, 0.0, 0.0, 0.0], 0.0, 0.0),
            [0.0; 4]
        );
        let s = [0.1, 0.2, -0.5, 1.5];
        let k = plant().voltage_to_d();
        let a = plant().accel(&s, 1.0 - 0.5, 0.0);
        let b = plant().accel(&s, 1.0, 0.5 * k);
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        // v_off = −0.5 V is d = −2α v_off = 0.047384 N m.
        assert!((0.5 * k - 0.047_384_155_455_904_33).abs() < 1e-15);
    }

    /// A torque d on the motor axis pushes the wheel back and the body forward: at rest,
    /// upright, E [θ̈; ψ̈] = (−d, +d) in Yamamoto's equations.
    #[test]
    fn the_disturbance_acts_between_body_and_wheel() {
        let f = plant();
        let [thdd, psdd] = f.yamamoto_accel(&[0.0; 4], 0.0, 0.01);
        let (e11, e12, e22) = f.e(0.0);
        assert!(thdd < 0.0 && psdd > 0.0);
        let r1 = e11 * thdd + e12 * psdd;
        let r2 = e12 * thdd + e22 * psdd;
        assert!((r1 + 0.01).abs() < 1e-15 && (r2 - 0.01).abs() < 1e-15);
    }

    #[test]
    fn the_coordinates_round_trip_and_phi_is_theta_minus_psi() {
        let s = [0.5, -0.25, 1.5, 0.25];
        let y = coordinates::to_yamamoto(&s);
        assert_eq!(y[0] - y[1], s[0]);
        assert_eq!(y[2] - y[3], s[2]);
        assert_eq!(coordinates::to_design(&y), s);
        let o = plant().observe(&s);
        assert_eq!(o, vec![0.25, 0.04 * 0.25]);
        assert_eq!(plant().observables().len(), o.len());
    }

    #[test]
    fn the_family_builds_and_names_its_errors() {
        let spec: PlantSpec = toml::from_str("[overrides]\nf_w = 0.001").unwrap();
        assert!((FAMILY.build)(&spec)
            .unwrap()
            .params()
            .contains(&("f_w", 0.001)));
        let spec: PlantSpec = toml::from_str("[overrides]\nJ_w = 1.0").unwrap();
        assert!(matches!(
            (FAMILY.build)(&spec),
            Err(PlantError::UnknownParam { .. })
        ));
        let spec: PlantSpec = toml::from_str("[overrides]\nR_m = -1.0").unwrap();
        assert!(matches!(
            (FAMILY.build)(&spec),
            Err(PlantError::NotPositive { name: "R_m", .. })
        ));
        assert_eq!(FAMILY.actuator("nxt"), Some(NXT_SUPPLY));
    }
}
