//! Physical parameters of the UIPS and the modelling convention (spec §1).

use serde::{Deserialize, Serialize};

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

/// Parameters of (9), SI units. Field names are the spec's symbols.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantParams {
    /// Gravity (m/s²).
    pub g: f64,
    /// Pulley radius (m).
    pub r: f64,
    /// Armature resistance (Ω).
    pub R: f64,
    /// Motor viscous friction (N m s).
    pub B: f64,
    /// Motor torque / back-EMF constant (N m/A).
    pub kt: f64,
    /// Pendulum length (pivot to centre of mass) (m).
    pub l: f64,
    /// Cart viscous friction (N s/m).
    pub b1: f64,
    /// Pivot viscous friction (N m s).
    pub b2: f64,
    /// Motor and pulley inertia (kg m²).
    pub J: f64,
    /// Pendulum mass (kg).
    pub m: f64,
    /// Cart mass (kg).
    pub M: f64,
}

/// A parameter set that cannot describe a physical plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("parameter {name} is not finite ({value})")]
    NonFinite { name: &'static str, value: f64 },
    #[error("parameter {name} must be > 0, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error("parameter {name} must be >= 0, got {value}")]
    Negative { name: &'static str, value: f64 },
}

impl PlantParams {
    /// The paper's simulation values (spec §1 table).
    pub const fn paper() -> Self {
        Self {
            g: 9.81,
            r: 0.019099,
            R: 0.32828,
            B: 5.4207e-4,
            kt: 0.077166,
            l: 0.12419,
            b1: 0.85151,
            b2: 2.0887e-5,
            J: 4.6843e-5,
            m: 0.040796,
            M: 0.029392,
        }
    }

    /// The paper's rig: `M`, `J`, `kt`, `R` as printed for the experiment;
    /// the paper gives no other rig values, so the rest are the simulation
    /// values of [`PlantParams::paper`] (spec §1).
    pub const fn rig() -> Self {
        Self {
            M: 0.1293,
            J: 3.8704e-5,
            kt: 0.065,
            R: 0.7878,
            ..Self::paper()
        }
    }

    /// `(name, value)` for every field, in the spec's table order.
    pub fn fields(&self) -> [(&'static str, f64); 11] {
        [
            ("g", self.g),
            ("r", self.r),
            ("R", self.R),
            ("B", self.B),
            ("kt", self.kt),
            ("l", self.l),
            ("b1", self.b1),
            ("b2", self.b2),
            ("J", self.J),
            ("m", self.m),
            ("M", self.M),
        ]
    }

    /// All finite; `g, r, R, kt, l, m, M > 0` (they divide or set the scale);
    /// frictions `B, b1, b2` and the inertia `J` may be 0 but not negative.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, value) in self.fields() {
            if !value.is_finite() {
                return Err(ParamError::NonFinite { name, value });
            }
            let may_be_zero = matches!(name, "B" | "b1" | "b2" | "J");
            if may_be_zero {
                if value < 0.0 {
                    return Err(ParamError::Negative { name, value });
                }
            } else if value <= 0.0 {
                return Err(ParamError::NotPositive { name, value });
            }
        }
        Ok(())
    }
}

impl Default for PlantParams {
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_rig_differs_only_where_printed() {
        PlantParams::paper().validate().unwrap();
        PlantParams::rig().validate().unwrap();
        let (p, q) = (PlantParams::paper(), PlantParams::rig());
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
        let mut p = PlantParams::paper();
        p.l = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(ParamError::NonFinite { name: "l", .. })
        ));
        let mut p = PlantParams::paper();
        p.M = 0.0;
        assert!(matches!(
            p.validate(),
            Err(ParamError::NotPositive { name: "M", .. })
        ));
        let mut p = PlantParams::paper();
        p.b2 = -1e-6;
        assert!(matches!(
            p.validate(),
            Err(ParamError::Negative { name: "b2", .. })
        ));
        let mut p = PlantParams::paper();
        p.B = 0.0;
        assert!(p.validate().is_ok());
    }
}
