//! The standard interface: the names the toolchain gives a meaning to, in one place, and the
//! resolution of a model's roles into the [`Interface`] that the emitter turns into
//! `STATE`, `GUARD`, `INTEGRAL_GAINS`, `Params::without_integral`, `Model::law_step` and
//! `Model::law_diag` (graph-format.md, "The standard interface").
//!
//! A model opts in by giving every input a `role` (graph-format.md, "Roles"); a hand-made
//! generic graph without roles gets the plain generated API only. The role set is checked
//! here, at the boundary, with a named [`Error`] and a JSON path for every mistake, so that
//! emitting the interface of a parsed model cannot fail.

use crate::error::Error;
use crate::ir::{Function, InputDecl, InputId, InputRole, ParamDecl, ParamId, ParamRole};

/// The iIDA-PBC step: the voltage, ζ̇ and what the controllers log (a JSON function).
pub const STEP: &str = "iida_step";
/// The law's terms, for diagnostics (a JSON function).
pub const DIAG: &str = "iida_diag";
/// ∂v/∂ζ, for the controllers' anti-windup (a JSON function).
pub const DV_DZETA: &str = "dv_dzeta";
/// The predicted equilibria of the closed loop under a disturbance (a JSON function).
pub const PREDICTIONS: &str = "predictions";
/// The energy-pumping swing-up (docs/math/swingup.md), a JSON function of the state (q, q̇)
/// that a model which can swing up has, and its outputs.
pub mod swingup {
    /// The function.
    pub const FUNCTION: &str = "swingup";
    /// The voltage (S4).
    pub const V: &str = "v";
    /// The actuated coordinate's commanded acceleration (S3).
    pub const A: &str = "a";
    /// The unactuated coordinate's energy E_u (S1).
    pub const E: &str = "E";
    /// E_u at the upright, E* (S2).
    pub const E_STAR: &str = "E_star";
    /// E_u hanging at rest (S2).
    pub const E_HANG: &str = "E_hang";
}

/// The outputs of [`PREDICTIONS`] (Remark 6): the equilibria of plain IDA-PBC and of
/// iIDA-PBC under the constant disturbance d, ζ* and the input at rest.
pub mod prediction {
    /// Plain IDA-PBC's equilibrium (q, q̇), 4 × 1.
    pub const X_IDA: &str = "x_ida";
    /// iIDA-PBC's equilibrium (q*, 0), 4 × 1.
    pub const X_IIDA: &str = "x_iida";
    /// iIDA-PBC's ζ* (needs c1 c3 > 0).
    pub const ZETA_STAR: &str = "zeta_star";
    /// The generalised input at rest, u*.
    pub const U_STAR: &str = "u_star";
    /// The voltage at rest, v*.
    pub const V_STAR: &str = "v_star";
}
/// The desired inertia matrix M_d(q), which `idapbc verify` checks positive definite (a JSON
/// function).
pub const M_D: &str = "M_d";
/// The gradient and Hessian of V_d at q*, which `idapbc verify` checks (a JSON function).
pub const EQUILIBRIUM: &str = "equilibrium_check";

/// The primitive graphs of a design (JSON functions of role `model`), from which `idapbc
/// verify --certify` composes everything it proves (docs/math/certificate.md §6).
pub mod primitive {
    /// The inertia matrix M(q), p = M q̇.
    pub const M: &str = "M";
    /// The plant's potential energy V(q).
    pub const V: &str = "V";
    /// The input matrix G(q) (n × 1).
    pub const G: &str = "G";
    /// Its left annihilator G⊥(q) (1 × n).
    pub const G_PERP: &str = "G_perp";
    /// The friction matrix D(q).
    pub const D: &str = "D";
    /// The matched disturbance gain g_d(q).
    pub const G_D: &str = "g_d";
    /// The desired inertia M_d(q).
    pub const M_D: &str = "M_d";
    /// The desired potential V_d(q).
    pub const V_D: &str = "V_d";
    /// The skew interconnection J₂(q, q̇) of (14).
    pub const J2: &str = "J2";
    /// The plant q̈ = f + g v + g_dist d (outputs `f`, `g`, `g_dist`).
    pub const PLANT: &str = "plant";
}

/// Derived graphs a file may carry; `idapbc verify --certify` checks each against its own
/// composition and never uses it (docs/math/certificate.md §6).
pub mod derived {
    /// M_d⁻¹.
    pub const M_D_INV: &str = "M_d_inv";
    /// H_d(q, q̇) = ½ pᵀ M_d⁻¹ p + V_d.
    pub const H_D: &str = "H_d";
    /// ∇H_d in (q, p).
    pub const GRAD_H_D: &str = "grad_H_d";
    /// The dissipation's parts (outputs `damping_gain`, `G`, `friction`, `G_perp_D`).
    pub const R_D: &str = "R_d";
    /// The energy-shaping input u_es (13).
    pub const U_ES: &str = "u_es";
    /// The damping-injection input u_di (5).
    pub const U_DI: &str = "u_di";
    /// The total input u1 (37).
    pub const U1: &str = "u1";
    /// The voltage of the actuator map (10).
    pub const VOLTAGE: &str = "voltage";
}

/// The residual whose design proof covers the plant under the plain law that runs.
pub const RES_CLOSED_LOOP: &str = "res_closed_loop";
/// The residual whose design proof covers the plant under the integral law that runs.
pub const RES_CLOSED_LOOP_IIDA: &str = "res_closed_loop_iida";

/// The damping-injection gain K_v of (5) (a parameter).
pub const K_V: &str = "K_v";
/// The controller's belief K̂_v of it, in ζ̇ (25) (a parameter).
pub const K_V_HAT: &str = "K_v_hat";

/// The generated method that calls [`STEP`] on a state array and ζ.
pub const LAW_STEP: &str = "law_step";
/// The generated method that calls [`DIAG`] on a state array and ζ.
pub const LAW_DIAG: &str = "law_diag";
/// The generated method that calls [`swingup::FUNCTION`] on a state array: `Some([v, E])`,
/// or `None` for a model without a swing-up (every model with roles has the method).
pub const LAW_SWINGUP: &str = "law_swingup";

/// The law functions and the generated methods that call them, in emission order.
pub const LAWS: [(&str, &str); 2] = [(STEP, LAW_STEP), (DIAG, LAW_DIAG)];

/// The JSON names of the roles.
pub mod role {
    /// An input: a configuration coordinate.
    pub const Q: &str = "q";
    /// An input: the rate of a configuration coordinate.
    pub const Q_DOT: &str = "q_dot";
    /// An input: the iIDA-PBC integral state ζ.
    pub const ZETA: &str = "zeta";
    /// An input: the constant matched disturbance.
    pub const D: &str = "d";
    /// A parameter: an iIDA-PBC gain (c1, c2, c3).
    pub const INTEGRAL: &str = "integral";
    /// A parameter: a gain of the swing-up (docs/math/swingup.md).
    pub const SWINGUP: &str = "swingup";
}

/// A model's resolved roles: which inputs make up the state, which is ζ, which parameters
/// are the integral gains, and how the law functions' inputs map onto the state and ζ.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Interface {
    /// The `q` inputs, in JSON order (n ≥ 1).
    pub q: Vec<InputId>,
    /// The `q_dot` inputs, in JSON order (exactly n).
    pub q_dot: Vec<InputId>,
    /// The `zeta` input.
    pub zeta: InputId,
    /// The `d` input, if any.
    pub d: Option<InputId>,
    /// The parameters of role `integral`, in JSON order.
    pub integral: Vec<ParamId>,
    /// The law functions the model has ([`LAWS`] order), with their arguments resolved.
    pub laws: Vec<Law>,
    /// The model's swing-up ([`swingup::FUNCTION`]), if it has one.
    pub swingup: Option<SwingUp>,
}

/// The swing-up function, resolved: its arguments are state entries, and its outputs
/// [`swingup::V`] and [`swingup::E`] are scalars.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct SwingUp {
    /// One per declared input, in its order: the state entry that feeds it.
    pub args: Vec<InputId>,
    /// The position of the output `v` in the function's outputs.
    pub v: usize,
    /// The position of the output `E`.
    pub e: usize,
}

impl Interface {
    /// The state: the `q` inputs, then the `q_dot` inputs (the generated `STATE`).
    pub fn state(&self) -> impl Iterator<Item = InputId> + '_ {
        self.q.iter().chain(&self.q_dot).copied()
    }

    /// The length of the state, 2n.
    pub fn state_len(&self) -> usize {
        self.q.len() + self.q_dot.len()
    }

    /// The law that calls the JSON function `function`, if it is one.
    pub fn law(&self, function: &str) -> Option<&Law> {
        self.laws.iter().find(|l| l.function == function)
    }
}

/// A law function ([`STEP`] or [`DIAG`]) and how its declared inputs are fed.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Law {
    /// The JSON function ([`STEP`] or [`DIAG`]).
    pub function: &'static str,
    /// The generated method ([`LAW_STEP`] or [`LAW_DIAG`]).
    pub method: &'static str,
    /// One per declared input of the function, in its order.
    pub args: Vec<LawArg>,
}

/// Where a law function's argument comes from.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum LawArg {
    /// The entry of the state array that holds this input.
    State(InputId),
    /// The `zeta` argument.
    Zeta,
}

/// Checks the roles of `inputs` and `params` (already validated one by one) and resolves
/// them, with the law functions among `functions`. `None` when no input declares a role.
pub(crate) fn resolve(
    inputs: &[InputDecl],
    params: &[ParamDecl],
    functions: &[Function],
) -> Result<Option<Interface>, Error> {
    // `guarded` belongs to a state input.
    for (i, inp) in inputs.iter().enumerate() {
        if inp.guarded && !inp.role.is_some_and(InputRole::is_state) {
            return Err(Error::GuardedInput {
                path: format!("inputs[{i}].guarded"),
                name: inp.name.clone(),
                role: inp.role.map_or("none", InputRole::name),
            });
        }
    }
    // Roles on every input or on none.
    let Some(first) = inputs.iter().position(|i| i.role.is_some()) else {
        if let Some((i, p)) = params.iter().enumerate().find(|(_, p)| p.role.is_some()) {
            return Err(Error::IntegralGain {
                path: format!("parameters[{i}].role"),
                name: p.name.clone(),
                reason: "the inputs declare no roles, so the model has no integral state",
            });
        }
        return Ok(None);
    };
    if let Some(j) = inputs.iter().position(|i| i.role.is_none()) {
        return Err(Error::MixedRoles {
            path: format!("inputs[{j}]"),
            name: inputs[j].name.clone(),
            first: format!("inputs[{first}].role"),
        });
    }

    let of = |r: InputRole| -> Vec<usize> {
        inputs
            .iter()
            .enumerate()
            .filter(|(_, i)| i.role == Some(r))
            .map(|(k, _)| k)
            .collect()
    };
    let (q, q_dot, zeta, d) = (
        of(InputRole::Q),
        of(InputRole::QDot),
        of(InputRole::Zeta),
        of(InputRole::D),
    );
    // Too many: the first entry past the allowed count; too few: the list.
    let count = |r: InputRole, found: &[usize], max: usize, expected: String| {
        let path = match found.get(max) {
            Some(k) => format!("inputs[{k}].role"),
            None => "inputs".to_string(),
        };
        Error::RoleCount {
            path,
            role: r.name(),
            found: found.len(),
            expected,
        }
    };
    let n = q.len();
    if n == 0 {
        return Err(count(InputRole::Q, &q, 0, "at least 1".into()));
    }
    if q_dot.len() != n {
        return Err(count(
            InputRole::QDot,
            &q_dot,
            n,
            format!("{n}, one per q input"),
        ));
    }
    let [z] = zeta[..] else {
        return Err(count(InputRole::Zeta, &zeta, 1, "exactly 1".into()));
    };
    if d.len() > 1 {
        return Err(count(InputRole::D, &d, 1, "at most 1".into()));
    }

    let mut integral = Vec::new();
    for (i, p) in params.iter().enumerate() {
        if p.role == Some(ParamRole::Integral) {
            if !p.constraint.holds(0.0) {
                return Err(Error::IntegralGain {
                    path: format!("parameters[{i}].role"),
                    name: p.name.clone(),
                    reason: "its constraint excludes 0, which `Params::without_integral` sets",
                });
            }
            integral.push(ParamId::new(i));
        }
    }

    let mut laws = Vec::new();
    for (function, method) in LAWS {
        let Some(f) = functions.iter().find(|f| f.name == function) else {
            continue;
        };
        let mut args = Vec::with_capacity(f.inputs.len());
        for (k, &g) in f.inputs.iter().enumerate() {
            // Every input has a role here (checked above).
            args.push(match inputs[g.index()].role {
                Some(InputRole::Q | InputRole::QDot) => LawArg::State(g),
                Some(InputRole::Zeta) => LawArg::Zeta,
                other => {
                    return Err(Error::LawInput {
                        path: format!("{}.inputs[{k}]", f.json_path()),
                        function,
                        name: inputs[g.index()].name.clone(),
                        role: other.map_or("none", InputRole::name),
                    })
                }
            });
        }
        laws.push(Law {
            function,
            method,
            args,
        });
    }

    let swingup = match functions.iter().find(|f| f.name == swingup::FUNCTION) {
        None => None,
        Some(f) => {
            let mut args = Vec::with_capacity(f.inputs.len());
            for (k, &g) in f.inputs.iter().enumerate() {
                match inputs[g.index()].role {
                    Some(InputRole::Q | InputRole::QDot) => args.push(g),
                    other => {
                        return Err(Error::LawInput {
                            path: format!("{}.inputs[{k}]", f.json_path()),
                            function: swingup::FUNCTION,
                            name: inputs[g.index()].name.clone(),
                            role: other.map_or("none", InputRole::name),
                        })
                    }
                }
            }
            let scalar = |name: &'static str| {
                f.outputs
                    .iter()
                    .position(|o| o.name == name && (o.rows, o.cols) == (1, 1))
                    .ok_or_else(|| Error::SwingUpOutput {
                        path: format!("{}.outputs", f.json_path()),
                        output: name,
                    })
            };
            Some(SwingUp {
                args,
                v: scalar(swingup::V)?,
                e: scalar(swingup::E)?,
            })
        }
    };
    let ids = |v: Vec<usize>| v.into_iter().map(InputId::new).collect();
    Ok(Some(Interface {
        q: ids(q),
        q_dot: ids(q_dot),
        zeta: InputId::new(z),
        d: d.first().map(|&k| InputId::new(k)),
        integral,
        laws,
        swingup,
    }))
}
