//! The rotary (Furuta) pendulum on Quanser QUBE-Servo 2 parameters, written from the
//! Euler-Lagrange equations of `docs/math/furuta.md` section 1 (not from its Hamiltonian),
//! independently of the design script and the controller.
//!
//! θ is the arm angle (actuated), α the pendulum angle from upright. With
//! `T = ½ q̇ᵀ M(α) q̇`, `M = [J0 + Js sin²α, −K cos α; −K cos α, Ja]`, `V = mgl cos α`:
//!
//! ```text
//! (J0 + Js s²) θ̈ − K c α̈ + 2 Js s c θ̇ α̇ + K s α̇² = τ − d − Dr θ̇
//! −K c θ̈ + Ja α̈ − Js s c θ̇² − mgl s          = −Dp α̇
//! τ = (kt/Rm)(v − km θ̇)                               (armature inductance neglected)
//! ```
//!
//! with `s = sin α`, `c = cos α`, `J0 = Jr + Mp Lr²`, `Js = Mp Lp²/4`, `Ja = Jp + Mp Lp²/4`,
//! `K = Mp Lr Lp/2`, `mgl = Mp g Lp/2`, `Jr = Mr Lr²/12`, `Jp = Mp Lp²/12` (Quanser's file).
//! `d` is the matched disturbance torque on the arm; a voltage offset `v_d` is
//! `d = −(kt/Rm) v_d`.

use std::f64::consts::TAU;

use crate::actuator::Actuator;
use crate::model::{apply_overrides, Family, PlantError, PlantModel, PlantSpec, State};

/// The rotary pendulum's plant family: preset `qube` (Quanser's `qube2_rotpen_param.m`),
/// actuator `qube` (the amplifier's ±10 V).
pub const FAMILY: Family = Family {
    name: "furuta",
    presets: &["qube"],
    build,
    actuators: &[("qube", QUBE_AMPLIFIER)],
};

/// The QUBE-Servo 2 amplifier: ±10 V, no dead zone modelled.
pub const QUBE_AMPLIFIER: Actuator = Actuator {
    v_max: Some(10.0),
    v_dz: None,
};

fn build(spec: &PlantSpec) -> Result<Box<dyn PlantModel>, PlantError> {
    FAMILY.preset(spec)?;
    FAMILY.options(spec, &[])?;
    let mut p = FurutaParams::default();
    apply_overrides(FAMILY.name, &mut p.fields_mut(), &spec.overrides)?;
    Ok(Box::new(Furuta::new(p)?))
}

params! {
    /// Parameters of the QUBE-Servo 2 rotary pendulum, SI units; the spec's symbols. Defaults:
    /// Quanser's `qube2_rotpen_param.m` (docs/math/furuta.md).
    pub struct FurutaParams {
        /// Armature resistance (Ω).
        Rm: Positive = 8.4,
        /// Torque constant (N m/A).
        kt: Positive = 0.042,
        /// Back-EMF constant (V s/rad).
        km: Positive = 0.042,
        /// Arm mass (kg) and length (m).
        Mr: Positive = 0.095,
        Lr: Positive = 0.085,
        /// Pendulum mass (kg) and length (m).
        Mp: Positive = 0.024,
        Lp: Positive = 0.129,
        /// Arm and pendulum viscous friction (N m s/rad).
        Dr: Nonnegative = 0.0015,
        Dp: Nonnegative = 0.0005,
        /// Gravity (m/s²).
        g: Positive = 9.81,
    }
}

/// A validated rotary pendulum, with its derived inertias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Furuta {
    p: FurutaParams,
    j0: f64,
    js: f64,
    ja: f64,
    k: f64,
    mgl: f64,
}

impl Furuta {
    pub fn new(p: FurutaParams) -> Result<Self, PlantError> {
        p.validate()?;
        let jr = p.Mr * p.Lr * p.Lr / 12.0;
        let jp = p.Mp * p.Lp * p.Lp / 12.0;
        Ok(Self {
            p,
            j0: jr + p.Mp * p.Lr * p.Lr,
            js: p.Mp * p.Lp * p.Lp / 4.0,
            ja: jp + p.Mp * p.Lp * p.Lp / 4.0,
            k: p.Mp * p.Lr * p.Lp / 2.0,
            mgl: p.Mp * p.g * p.Lp / 2.0,
        })
    }

    pub fn furuta_params(&self) -> &FurutaParams {
        &self.p
    }

    /// `(J0, Js, Ja, K, mgl)`.
    pub fn inertias(&self) -> (f64, f64, f64, f64, f64) {
        (self.j0, self.js, self.ja, self.k, self.mgl)
    }
}

impl PlantModel for Furuta {
    fn state_names(&self) -> [&'static str; 4] {
        ["theta", "alpha", "theta_dot", "alpha_dot"]
    }

    fn accel(&self, s: &State, v: f64, d: f64) -> [f64; 2] {
        let p = &self.p;
        let (sn, c) = s[1].sin_cos();
        let (thd, ald) = (s[2], s[3]);
        let tau = p.kt / p.Rm * (v - p.km * thd);
        // M(α) q̈ = r, by Cramer.
        let (a11, a12, a22) = (self.j0 + self.js * sn * sn, -self.k * c, self.ja);
        let r1 =
            tau - d - p.Dr * thd - 2.0 * self.js * sn * c * thd * ald - self.k * sn * ald * ald;
        let r2 = -p.Dp * ald + self.js * sn * c * thd * thd + self.mgl * sn;
        let det = a11 * a22 - a12 * a12;
        [(r1 * a22 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det]
    }

    fn voltage_to_d(&self) -> f64 {
        self.p.kt / self.p.Rm
    }

    fn per_rev(&self) -> [f64; 2] {
        [TAU, TAU]
    }

    fn params(&self) -> Vec<(&'static str, f64)> {
        self.p.fields().to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> Furuta {
        Furuta::new(FurutaParams::default()).unwrap()
    }

    /// The energy T + V changes only by the work of the input and friction: with no
    /// friction and no input, it is conserved along an RK4 run.
    #[test]
    fn energy_is_conserved_without_friction_or_input() {
        let p = FurutaParams {
            Dr: 0.0,
            Dp: 0.0,
            kt: 1e-12, // no motor: neither torque nor back-EMF
            ..FurutaParams::default()
        };
        let f = Furuta::new(p).unwrap();
        let (j0, js, ja, k, mgl) = f.inertias();
        let energy = |s: &State| {
            let (sn, c) = s[1].sin_cos();
            let m = [[j0 + js * sn * sn, -k * c], [-k * c, ja]];
            let t = 0.5
                * (s[2] * (m[0][0] * s[2] + m[0][1] * s[3])
                    + s[3] * (m[1][0] * s[2] + m[1][1] * s[3]));
            t + mgl * s[1].cos()
        };
        let mut s = [0.0, 0.3, 2.0, -1.0];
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
        assert!((0.5 * k - 0.0025).abs() < 1e-15); // v_d = −0.5 V is d = 0.0025 N m
    }

    #[test]
    fn the_family_builds_and_names_its_errors() {
        let spec: PlantSpec = toml::from_str("[overrides]\nDp = 0.0").unwrap();
        assert!((FAMILY.build)(&spec)
            .unwrap()
            .params()
            .contains(&("Dp", 0.0)));
        let spec: PlantSpec = toml::from_str("preset = \"paper\"").unwrap();
        assert!(matches!(
            (FAMILY.build)(&spec),
            Err(PlantError::UnknownPreset { .. })
        ));
        assert_eq!(FAMILY.actuator("qube"), Some(QUBE_AMPLIFIER));
    }
}
