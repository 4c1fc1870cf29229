//! The inertia-wheel pendulum with a DC motor on the wheel, written from
//! `docs/math/iwp.md` section 1 independently of the design script and the controller.
//!
//! θ is the pendulum angle from upright, φ the absolute wheel angle; the motor on the
//! pendulum drives the wheel at the relative speed ω = φ̇ − θ̇:
//!
//! ```text
//! I1 θ̈ = m3 sin θ − b1 θ̇ − τ + d
//! I2 φ̈ = −b2 φ̇ + τ − d
//! τ    = (kt/R)(v − kt ω)          (armature inductance neglected)
//! ```
//!
//! `v` is the voltage at the motor terminals (a voltage offset included), `d` the matched
//! disturbance torque. A voltage offset `v_d` is `d = −(kt/R) v_d`.

use std::f64::consts::TAU;

use crate::actuator::Actuator;
use crate::model::{apply_overrides, Family, PlantError, PlantModel, PlantSpec, State};

/// The inertia-wheel pendulum's plant family: preset `default` (docs/math/iwp.md's table),
/// actuator `supply` (the assumed 24 V supply, no dead zone).
pub const FAMILY: Family = Family {
    name: "iwp",
    presets: &["default"],
    build,
    actuators: &[("supply", SUPPLY)],
};

/// The assumed 24 V supply as a saturation (docs/math/iwp.md, parameter table).
pub const SUPPLY: Actuator = Actuator {
    v_max: Some(24.0),
    v_dz: None,
};

fn build(spec: &PlantSpec) -> Result<Box<dyn PlantModel>, PlantError> {
    FAMILY.preset(spec)?;
    FAMILY.options(spec, &[])?;
    let mut p = IwpParams::default();
    apply_overrides(FAMILY.name, &mut p.fields_mut(), &spec.overrides)?;
    Ok(Box::new(Iwp::new(p)?))
}

params! {
    /// Parameters of the inertia-wheel pendulum, SI units; field names are the spec's symbols.
    /// Defaults: Sirichotiyakul and Satici's reaction-wheel pendulum; kt of the same group's
    /// rig; R assumed (docs/math/iwp.md).
    pub struct IwpParams {
        /// Pendulum inertia about the pivot, the wheel's mass included (kg m²).
        I1: Positive = 0.0455,
        /// Wheel inertia (kg m²).
        I2: Positive = 0.00425,
        /// m g l of the whole pendulum (N m).
        m3: Positive = 0.183 * 9.81,
        /// Pivot friction on θ̇ (N m s).
        b1: Nonnegative = 0.005,
        /// Wheel friction on the absolute speed φ̇ (N m s).
        b2: Nonnegative = 0.01,
        /// Motor torque constant = back-EMF constant (N m/A = V s/rad).
        kt: Positive = 0.230,
        /// Armature resistance (Ω), assumed.
        R: Positive = 2.0,
    }
}

/// A validated inertia-wheel pendulum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iwp {
    p: IwpParams,
}

impl Iwp {
    pub fn new(p: IwpParams) -> Result<Self, PlantError> {
        p.validate()?;
        Ok(Self { p })
    }

    pub fn iwp_params(&self) -> &IwpParams {
        &self.p
    }

    /// The motor torque on the wheel for the terminal voltage `v` at state `s`.
    pub fn torque(&self, s: &State, v: f64) -> f64 {
        let p = &self.p;
        let omega = s[3] - s[2];
        p.kt / p.R * (v - p.kt * omega)
    }
}

impl PlantModel for Iwp {
    fn state_names(&self) -> [&'static str; 4] {
        ["theta", "phi", "theta_dot", "phi_dot"]
    }

    fn accel(&self, s: &State, v: f64, d: f64) -> [f64; 2] {
        let p = &self.p;
        let tau = self.torque(s, v);
        [
            (p.m3 * s[0].sin() - p.b1 * s[2] - tau + d) / p.I1,
            (-p.b2 * s[3] + tau - d) / p.I2,
        ]
    }

    fn voltage_to_d(&self) -> f64 {
        self.p.kt / self.p.R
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

    fn plant() -> Iwp {
        Iwp::new(IwpParams::default()).unwrap()
    }

    #[test]
    fn upright_at_rest_with_no_input_is_an_equilibrium_at_any_wheel_angle() {
        let ds = plant().derivative(&[0.0, 3.7, 0.0, 0.0], 0.0, 0.0);
        assert_eq!(ds, [0.0; 4]);
    }

    #[test]
    fn the_motor_torque_acts_on_the_two_bodies_with_opposite_signs() {
        // Momentum balance: I1 θ̈ + I2 φ̈ does not see τ (it is internal).
        let p = IwpParams::default();
        let s = [0.2, 1.0, 0.5, -40.0];
        let a0 = plant().accel(&s, 0.0, 0.0);
        let a1 = plant().accel(&s, 10.0, 0.0);
        let total = |a: [f64; 2]| p.I1 * a[0] + p.I2 * a[1];
        assert!((total(a0) - total(a1)).abs() < 1e-12);
        assert!(a1[1] > a0[1] && a1[0] < a0[0]);
    }

    #[test]
    fn a_voltage_offset_is_the_matched_disturbance() {
        let s = [0.1, 0.4, -0.3, 12.0];
        let (v, v_d) = (3.0, -2.0);
        let k = plant().voltage_to_d();
        let a = plant().accel(&s, v + v_d, 0.0);
        let b = plant().accel(&s, v, -k * v_d);
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        assert!((k * 2.0 - 0.23).abs() < 1e-15); // v_d = −2 V is d = 0.23 N m
    }

    #[test]
    fn the_family_builds_and_names_its_errors() {
        let spec: PlantSpec = toml::from_str("[overrides]\nR = 1.5").unwrap();
        let p = (FAMILY.build)(&spec).unwrap();
        assert!(p.params().contains(&("R", 1.5)));
        let spec: PlantSpec = toml::from_str("[overrides]\nI3 = 1.0").unwrap();
        assert!(matches!(
            (FAMILY.build)(&spec),
            Err(PlantError::UnknownParam { .. })
        ));
        let spec: PlantSpec = toml::from_str("convention = \"paper\"").unwrap();
        assert!(matches!(
            (FAMILY.build)(&spec),
            Err(PlantError::BadOption { .. })
        ));
        assert_eq!(FAMILY.actuator("supply"), Some(SUPPLY));
    }
}
