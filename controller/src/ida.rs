//! The controllers: [`IdaPbc`] (13)-(17) and [`IIdaPbc`] (24)-(37).

use crate::error::{ParamError, Quantity, StepError};
use crate::law::{Diagnostics, Law, Raw};
use crate::real::Real;

/// A measured state (x, θ, ẋ, θ̇) in SI units: m, rad, m/s, rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<T> {
    pub x: T,
    pub theta: T,
    pub x_dot: T,
    pub theta_dot: T,
}

impl<T: Real> State<T> {
    pub fn new(x: T, theta: T, x_dot: T, theta_dot: T) -> Self {
        State {
            x,
            theta,
            x_dot,
            theta_dot,
        }
    }
    fn array(&self) -> [T; 4] {
        [self.x, self.theta, self.x_dot, self.theta_dot]
    }
}

/// What the controllers need besides the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<T> {
    /// Steps with |θ| ≥ θ_max are refused. Must be in (0, π/2): M_d loses rank at ±π/2 (Remark 3).
    pub theta_max: T,
    /// Saturate the voltage at ±v_max; `None` applies it unsaturated.
    pub v_max: Option<T>,
}

impl<T: Real> Default for Config<T> {
    /// θ_max = 1.5 rad, the domain the design is checked on; no saturation.
    fn default() -> Self {
        Config {
            theta_max: T::from_f64(1.5),
            v_max: None,
        }
    }
}

impl<T: Real> Config<T> {
    fn validate(&self) -> Result<(), ParamError> {
        let tm = self.theta_max.to_f64();
        if !(tm.is_finite() && tm > 0.0 && tm < core::f64::consts::FRAC_PI_2) {
            return Err(ParamError {
                name: "theta_max",
                value: tm,
                requirement: "in (0, pi/2)",
            });
        }
        if let Some(v) = self.v_max {
            let v = v.to_f64();
            if !(v.is_finite() && v > 0.0) {
                return Err(ParamError {
                    name: "v_max",
                    value: v,
                    requirement: "finite and > 0",
                });
            }
        }
        Ok(())
    }
}

/// The continuous-time law: what the ODE right-hand side of a simulation needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<T> {
    /// Motor voltage v = (u1 − f1)/g1 (10), unsaturated.
    pub v: T,
    /// ζ̇ of (25); zero for plain IDA-PBC.
    pub zeta_dot: T,
    /// u1 = u_es + u_di + u (37).
    pub u1: T,
    /// H_d (17), for logging.
    pub h_d: T,
}

/// One discrete step's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<T> {
    /// The voltage to apply, saturated if the config says so.
    pub v: T,
    /// The voltage before saturation.
    pub v_unsaturated: T,
    /// Whether saturation was active (and ζ was held by anti-windup).
    pub saturated: bool,
    /// ζ used for this step's voltage.
    pub zeta: T,
    pub u1: T,
    pub h_d: T,
}

fn check_state<T: Real>(s: &State<T>, zeta: T, theta_max: T) -> Result<(), StepError> {
    let named = [
        (Quantity::X, s.x),
        (Quantity::Theta, s.theta),
        (Quantity::XDot, s.x_dot),
        (Quantity::ThetaDot, s.theta_dot),
        (Quantity::Zeta, zeta),
    ];
    for (quantity, v) in named {
        if !v.is_finite() {
            return Err(StepError::NonFiniteInput {
                quantity,
                value: v.to_f64(),
            });
        }
    }
    if !(s.theta.abs() < theta_max) {
        return Err(StepError::OutOfDomain {
            theta: s.theta.to_f64(),
            theta_max: theta_max.to_f64(),
        });
    }
    Ok(())
}

fn check_output<T: Real>(r: &Raw<T>) -> Result<(), StepError> {
    if !r.v.is_finite() {
        return Err(StepError::NonFiniteOutput {
            quantity: Quantity::Voltage,
            value: r.v.to_f64(),
        });
    }
    if !r.zeta_dot.is_finite() {
        return Err(StepError::NonFiniteOutput {
            quantity: Quantity::ZetaDot,
            value: r.zeta_dot.to_f64(),
        });
    }
    Ok(())
}

fn saturate<T: Real>(v: T, v_max: Option<T>) -> (T, bool) {
    match v_max {
        Some(m) if v > m => (m, true),
        Some(m) if v < -m => (-m, true),
        _ => (v, false),
    }
}

/// Plain IDA-PBC: u1 = u_es + u_di (13), applied through (10). Stateless.
#[derive(Clone, Debug)]
pub struct IdaPbc<M: Law> {
    model: M,
    config: Config<M::T>,
}

impl<M: Law> IdaPbc<M> {
    /// Builds the law; c1, c2, c3 of `params` are ignored (set to 0). Hoisting happens here.
    pub fn new(params: &M::Params, config: Config<M::T>) -> Result<Self, ParamError> {
        let p = M::without_integral(params);
        M::validate(&p)?;
        config.validate()?;
        Ok(IdaPbc {
            model: M::build(&p),
            config,
        })
    }

    /// The continuous-time law at a measured state.
    pub fn eval(&self, s: &State<M::T>) -> Result<Output<M::T>, StepError> {
        check_state(s, M::T::ZERO, self.config.theta_max)?;
        let r = self.model.step(s.array(), M::T::ZERO);
        check_output(&r)?;
        Ok(Output {
            v: r.v,
            zeta_dot: M::T::ZERO,
            u1: r.u1,
            h_d: r.h_d,
        })
    }

    /// The voltage to apply now, saturated if configured.
    pub fn step(&self, s: &State<M::T>) -> Result<Step<M::T>, StepError> {
        let o = self.eval(s)?;
        let (v, saturated) = saturate(o.v, self.config.v_max);
        Ok(Step {
            v,
            v_unsaturated: o.v,
            saturated,
            zeta: M::T::ZERO,
            u1: o.u1,
            h_d: o.h_d,
        })
    }

    /// u_es, u_di, H_d at a state (u = 0, ε = 0), for logging.
    pub fn diagnostics(&self, s: &State<M::T>) -> Result<Diagnostics<M::T>, StepError> {
        check_state(s, M::T::ZERO, self.config.theta_max)?;
        Ok(self.model.diag(s.array(), M::T::ZERO))
    }
}

/// Integral IDA-PBC: rejects a constant matched disturbance (24)-(37).
///
/// The discrete interface integrates ζ by forward Euler: ζ_{k+1} = ζ_k + dt ζ̇_k,
/// with v_k computed from ζ_k. This is the rule consistent with a zero-order
/// hold: ζ̇ (25) does not depend on ζ (the design script proves it), so holding
/// ζ̇_k over the sample like v_k is exactly what the sampled loop sees, every
/// output of a step belongs to the same ζ_k, and it is causal without a second
/// evaluation. Its lag of dt/2 is small against the slow ζ dynamics (c1 c3 g_d).
#[derive(Clone, Debug)]
pub struct IIdaPbc<M: Law> {
    model: M,
    config: Config<M::T>,
    zeta: M::T,
    dv_dzeta: M::T,
}

impl<M: Law> IIdaPbc<M> {
    /// Builds the law with ζ(0) = 0. Hoisting happens here.
    pub fn new(params: &M::Params, config: Config<M::T>) -> Result<Self, ParamError> {
        M::validate(params)?;
        config.validate()?;
        let model = M::build(params);
        let dv_dzeta = model.dv_dzeta();
        Ok(IIdaPbc {
            model,
            config,
            zeta: M::T::ZERO,
            dv_dzeta,
        })
    }

    /// The continuous-time law at a measured state and a given ζ: v (10) with u1 (37), and ζ̇ (25).
    pub fn eval(&self, s: &State<M::T>, zeta: M::T) -> Result<Output<M::T>, StepError> {
        check_state(s, zeta, self.config.theta_max)?;
        let r = self.model.step(s.array(), zeta);
        check_output(&r)?;
        Ok(Output {
            v: r.v,
            zeta_dot: r.zeta_dot,
            u1: r.u1,
            h_d: r.h_d,
        })
    }

    /// One sampled step: the voltage for this sample, then ζ advanced by `dt`.
    ///
    /// With saturation on, ζ is held while the voltage is saturated and integrating
    /// would push it further out (conditional integration, anti-windup). On error
    /// nothing changes.
    pub fn step(&mut self, s: &State<M::T>, dt: M::T) -> Result<Step<M::T>, StepError> {
        if !(dt.is_finite() && dt > M::T::ZERO) {
            return Err(StepError::BadTimeStep { dt: dt.to_f64() });
        }
        let o = self.eval(s, self.zeta)?;
        let (v, saturated) = saturate(o.v, self.config.v_max);
        let zeta = self.zeta;
        // dv/dt from ζ alone is dv_dzeta · ζ̇; it winds up when it has the sign of the excess.
        let push = self.dv_dzeta * o.zeta_dot;
        let winds_up =
            saturated && ((o.v > v && push > M::T::ZERO) || (o.v < v && push < M::T::ZERO));
        if !winds_up {
            let next = zeta + dt * o.zeta_dot;
            if !next.is_finite() {
                return Err(StepError::NonFiniteOutput {
                    quantity: Quantity::Zeta,
                    value: next.to_f64(),
                });
            }
            self.zeta = next;
        }
        Ok(Step {
            v,
            v_unsaturated: o.v,
            saturated,
            zeta,
            u1: o.u1,
            h_d: o.h_d,
        })
    }

    /// u_es, u_di, u, H_d and ε at a state with the current ζ, for logging.
    pub fn diagnostics(&self, s: &State<M::T>) -> Result<Diagnostics<M::T>, StepError> {
        check_state(s, self.zeta, self.config.theta_max)?;
        Ok(self.model.diag(s.array(), self.zeta))
    }

    /// The integral state ζ.
    pub fn zeta(&self) -> M::T {
        self.zeta
    }

    /// Restarts the integral state (ζ(0) = 0 in the paper).
    pub fn reset(&mut self, zeta: M::T) {
        self.zeta = zeta;
    }

    /// ∂v/∂ζ = c1 c3 g_d / g1 (hoisted).
    pub fn dv_dzeta(&self) -> M::T {
        self.dv_dzeta
    }
}
