//! The controllers: [`IdaPbc`] (13)-(17) and [`IIdaPbc`] (24)-(37).

use crate::error::{names, ParamError, StepError};
use crate::law::{Diagnostics, Kernel, Law, Raw, SwingUp};
use crate::real::Real;

/// What the controllers need besides the parameters and the model's guard.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Config<T> {
    /// Saturate the voltage at ±v_max; `None` applies it unsaturated.
    pub v_max: Option<T>,
    /// Push the commanded voltage past a motor dead zone; `None` leaves it as the law gives it.
    pub dead_zone: Option<DeadZone<T>>,
}

/// Dead-zone compensation (docs/math/general.md §6): a motor that does not move for
/// |v_m| < `v_dz` gets `v + sign(v − c) v_dz` once |v − c| ≥ `band`, and a ramp of slope
/// 1 + v_dz/band inside the band, so the commanded voltage stays a continuous, increasing
/// function of the law's. The centre `c` is 0, or the integral action's estimate of the
/// voltage offset ([`Centre`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeadZone<T> {
    /// The width of the motor's dead zone (V), ≥ 0.
    pub v_dz: T,
    /// The half-width of the ramp around the centre (V), > 0.
    pub band: T,
    pub centre: Centre,
}

/// Where the compensation's ramp is centred.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Centre {
    /// At v = 0: `v + sign(v) v_dz`, right when nothing sits between the controller and the
    /// dead zone.
    #[default]
    Zero,
    /// At c = (∂v/∂ζ) ζ, the voltage the integral action adds: iIDA-PBC's estimate of the
    /// voltage that cancels a constant matched disturbance, so of −v_d for a voltage offset
    /// v_d at the terminals, where the motor's own zero is. The same as `Zero` for plain
    /// IDA-PBC (ζ = 0).
    Integral,
}

impl<T: Real> DeadZone<T> {
    /// The compensated voltage for the law's `v`, the ramp centred at `centre`. Increasing in
    /// `v`; with `centre` = (∂v/∂ζ) ζ, ∂/∂ζ of the result is still ∂v/∂ζ, so anti-windup
    /// reads the law's sign either way.
    pub fn apply(&self, v: T, centre: T) -> T {
        let r = (v - centre) / self.band;
        let ramp = if r > T::ONE {
            T::ONE
        } else if r < -T::ONE {
            -T::ONE
        } else {
            r
        };
        v + self.v_dz * ramp
    }
}

impl<T: Real> Config<T> {
    fn validate(&self) -> Result<(), ParamError> {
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
        if let Some(dz) = self.dead_zone {
            let (v_dz, band) = (dz.v_dz.to_f64(), dz.band.to_f64());
            if !(v_dz.is_finite() && v_dz >= 0.0) {
                return Err(ParamError {
                    name: "v_dz",
                    value: v_dz,
                    requirement: "finite and >= 0",
                });
            }
            if !(band.is_finite() && band > 0.0) {
                return Err(ParamError {
                    name: "band",
                    value: band,
                    requirement: "finite and > 0",
                });
            }
            if self.v_max.is_some_and(|m| v_dz >= m.to_f64()) {
                return Err(ParamError {
                    name: "v_dz",
                    value: v_dz,
                    requirement: "below v_max",
                });
            }
        }
        Ok(())
    }

    /// The commanded voltage for the law's voltage (10) at `zeta`: compensated if
    /// configured.
    fn command(&self, v: T, zeta: T, dv_dzeta: T) -> T {
        match self.dead_zone {
            Some(dz) => {
                let centre = match dz.centre {
                    Centre::Zero => T::ZERO,
                    Centre::Integral => dv_dzeta * zeta,
                };
                dz.apply(v, centre)
            }
            None => v,
        }
    }
}

/// The continuous-time law: what the ODE right-hand side of a simulation needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<T> {
    /// The commanded voltage: v = (u1 − f1)/g1 (10), dead-zone compensated if configured,
    /// unsaturated.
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
    /// The voltage before saturation (after any dead-zone compensation).
    pub v_unsaturated: T,
    /// Whether saturation was active (and ζ was held by anti-windup).
    pub saturated: bool,
    /// ζ used for this step's voltage.
    pub zeta: T,
    pub u1: T,
    pub h_d: T,
}

/// Every state input and ζ finite, every guarded input inside the certified domain.
fn check_state<M: Kernel>(model: &M, s: &M::State, zeta: M::T) -> Result<(), StepError> {
    check_inputs(s.as_ref(), model.state_names(), model.guard(), zeta)
}

/// The law's test of its inputs, on slices (for a law whose state is not a [`Kernel`]'s, as
/// the Python package's runtime law): every state input and `zeta` finite, every input inside
/// its closed interval of `guard` (the certified domain; ±∞ for an unguarded one).
pub fn check_inputs<T: Real>(
    state: &[T],
    state_names: &[&'static str],
    guard: &[[T; 2]],
    zeta: T,
) -> Result<(), StepError> {
    for ((&v, &name), &[lo, hi]) in state.iter().zip(state_names).zip(guard) {
        if !v.is_finite() {
            return Err(StepError::NonFiniteInput {
                name,
                value: v.to_f64(),
            });
        }
        if !(lo <= v && v <= hi) {
            return Err(StepError::OutOfDomain {
                name,
                value: v.to_f64(),
                lo: lo.to_f64(),
                hi: hi.to_f64(),
            });
        }
    }
    if !zeta.is_finite() {
        return Err(StepError::NonFiniteInput {
            name: names::ZETA,
            value: zeta.to_f64(),
        });
    }
    Ok(())
}

fn check_output<T: Real>(r: &Raw<T>) -> Result<(), StepError> {
    for (name, v) in [(names::VOLTAGE, r.v), (names::ZETA_DOT, r.zeta_dot)] {
        if !v.is_finite() {
            return Err(StepError::NonFiniteOutput {
                name,
                value: v.to_f64(),
            });
        }
    }
    // H_d ≥ 0 may overflow to +inf for absurd states while v is finite; a NaN (terms of both
    // signs overflowing, as in ½ pᵀ M_d⁻¹ p with a non-diagonal M_d) is never passed on.
    if r.h_d.is_nan() {
        return Err(StepError::NonFiniteOutput {
            name: names::H_D,
            value: r.h_d.to_f64(),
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
pub struct IdaPbc<M: Kernel> {
    model: M,
    config: Config<M::T>,
}

impl<M: Law> IdaPbc<M> {
    /// Builds the law; the integral gains of `params` are ignored (set to 0). Hoisting happens
    /// here.
    pub fn new(params: &M::Params, config: Config<<M as Law>::T>) -> Result<Self, ParamError> {
        let p = M::without_integral(params);
        M::validate(&p)?;
        config.validate()?;
        Ok(IdaPbc {
            model: M::build(&p),
            config,
        })
    }
}

impl<M: Kernel> IdaPbc<M> {
    /// The continuous-time law at a measured state.
    pub fn eval(&self, s: &M::State) -> Result<Output<M::T>, StepError> {
        check_state(&self.model, s, M::T::ZERO)?;
        let r = self.model.raw(s, M::T::ZERO);
        check_output(&r)?;
        Ok(Output {
            v: self.config.command(r.v, M::T::ZERO, M::T::ZERO),
            zeta_dot: M::T::ZERO,
            u1: r.u1,
            h_d: r.h_d,
        })
    }

    /// The voltage to apply now, saturated if configured.
    pub fn step(&self, s: &M::State) -> Result<Step<M::T>, StepError> {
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
    pub fn diagnostics(&self, s: &M::State) -> Result<Diagnostics<M::T>, StepError> {
        check_state(&self.model, s, M::T::ZERO)?;
        Ok(self.model.raw_diag(s, M::T::ZERO))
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
pub struct IIdaPbc<M: Kernel> {
    model: M,
    config: Config<M::T>,
    zeta: M::T,
    dv_dzeta: M::T,
}

impl<M: Law> IIdaPbc<M> {
    /// Builds the law with ζ(0) = 0. Hoisting happens here.
    pub fn new(params: &M::Params, config: Config<<M as Law>::T>) -> Result<Self, ParamError> {
        M::validate(params)?;
        IIdaPbc::with_kernel(M::build(params), config)
    }
}

impl<M: Kernel> IIdaPbc<M> {
    /// The controller of a law already built at its parameters, with ζ(0) = 0: a law loaded
    /// at run time, whose parameters its loader has checked. Only the config is validated.
    pub fn with_kernel(model: M, config: Config<M::T>) -> Result<Self, ParamError> {
        config.validate()?;
        let dv_dzeta = model.raw_dv_dzeta();
        Ok(IIdaPbc {
            model,
            config,
            zeta: M::T::ZERO,
            dv_dzeta,
        })
    }

    /// The continuous-time law at a measured state and a given ζ: v (10) with u1 (37), and ζ̇ (25).
    pub fn eval(&self, s: &M::State, zeta: M::T) -> Result<Output<M::T>, StepError> {
        check_state(&self.model, s, zeta)?;
        let r = self.model.raw(s, zeta);
        check_output(&r)?;
        Ok(Output {
            v: self.config.command(r.v, zeta, self.dv_dzeta),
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
    pub fn step(&mut self, s: &M::State, dt: M::T) -> Result<Step<M::T>, StepError> {
        if !(dt.is_finite() && dt > M::T::ZERO) {
            return Err(StepError::BadTimeStep { dt: dt.to_f64() });
        }
        let o = self.eval(s, self.zeta)?;
        let (v, saturated) = saturate(o.v, self.config.v_max);
        let zeta = self.zeta;
        // dv/dt from ζ alone is dv_dzeta · ζ̇ (times the compensation's positive slope, or
        // exactly, with the integral centre); it winds up when it has the sign of the excess.
        let push = self.dv_dzeta * o.zeta_dot;
        let winds_up =
            saturated && ((o.v > v && push > M::T::ZERO) || (o.v < v && push < M::T::ZERO));
        if !winds_up {
            let next = zeta + dt * o.zeta_dot;
            if !next.is_finite() {
                return Err(StepError::NonFiniteOutput {
                    name: names::ZETA,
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
    pub fn diagnostics(&self, s: &M::State) -> Result<Diagnostics<M::T>, StepError> {
        check_state(&self.model, s, self.zeta)?;
        Ok(self.model.raw_diag(s, self.zeta))
    }

    /// The integral state ζ.
    pub fn zeta(&self) -> M::T {
        self.zeta
    }

    /// Restarts the integral state (ζ(0) = 0 in the paper).
    pub fn reset(&mut self, zeta: M::T) {
        self.zeta = zeta;
    }

    /// ∂v/∂ζ (hoisted; for the cart-pole c1 c3 g_d / g1).
    pub fn dv_dzeta(&self) -> M::T {
        self.dv_dzeta
    }

    /// The model's swing-up at a state (docs/math/swingup.md), saturated as the law's voltage
    /// is; `Ok(None)` for a model without one. It runs outside the law's domain (it brings the
    /// state into it), so only a non-finite input or voltage is an error.
    pub fn swingup(&self, s: &M::State) -> Result<Option<SwingUp<M::T>>, StepError> {
        for (&v, &name) in s.as_ref().iter().zip(self.model.state_names()) {
            if !v.is_finite() {
                return Err(StepError::NonFiniteInput {
                    name,
                    value: v.to_f64(),
                });
            }
        }
        let Some(o) = self.model.raw_swingup(s) else {
            return Ok(None);
        };
        if !o.v.is_finite() {
            return Err(StepError::NonFiniteOutput {
                name: names::VOLTAGE,
                value: o.v.to_f64(),
            });
        }
        Ok(Some(SwingUp {
            v: saturate(o.v, self.config.v_max).0,
            e: o.e,
        }))
    }
}
