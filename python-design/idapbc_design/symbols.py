"""The named symbols of the UIPS design: state inputs and parameters.

Every physical constant and every gain is a CasADi symbol, never a number, so
that a parameter change needs no regeneration. Each carries its unit, a
one-line meaning, and its default: the paper's simulation value for the
plant (spec section 1), case study 2 for the gains (spec section 5, CS2 case 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca


@dataclass(frozen=True)
class Input:
    """A state-like input: it changes at every control step."""

    name: str
    unit: str
    doc: str
    domain: tuple[float, float]


@dataclass(frozen=True)
class Parameter:
    """A parameter: set once, hoisted out of the per-step path by codegen.

    ``constraint`` is the admissible range the tools enforce (``verify``, the
    controllers): k, P > 0; K_v, K̂_v, c1, c2, c3 ≥ 0; masses, lengths, g, r, R, kt > 0;
    frictions and J ≥ 0.
    """

    name: str
    unit: str
    doc: str
    default: float
    kind: str  # "physical" or "gain"
    constraint: str  # "positive", "nonnegative" or "any": what the controllers accept


# Canonical order of the state inputs: q = (x, θ), p = (ẋ, θ̇) with M_t = I (12), then ζ (25).
INPUTS: tuple[Input, ...] = (
    Input("x", "m", "cart position, q1", (-1.0, 1.0)),
    Input("theta", "rad", "pendulum angle from upright, q2; the law needs |θ| < π/2", (-1.5, 1.5)),
    Input("x_dot", "m/s", "cart velocity, p1 = ẋ since M_t = I (12)", (-2.0, 2.0)),
    Input("theta_dot", "rad/s", "pendulum rate, p2 = θ̇ since M_t = I (12)", (-6.0, 6.0)),
    Input("zeta", "m/s", "iIDA-PBC integral state ζ, the estimate of c2 G_cᵀ x_p (25), (26)", (-20.0, 20.0)),
    Input("d", "N", "constant matched disturbance of (9), for the predicted equilibria only", (-1.0, 1.0)),
)

PARAMETERS: tuple[Parameter, ...] = (
    Parameter("g", "m/s^2", "gravitational acceleration", 9.81, "physical", "positive"),
    Parameter("r", "m", "motor pulley radius", 0.019099, "physical", "positive"),
    Parameter("R", "ohm", "motor armature resistance", 0.32828, "physical", "positive"),
    Parameter("B", "N*m*s/rad", "motor viscous friction", 5.4207e-4, "physical", "nonnegative"),
    Parameter("kt", "N*m/A", "motor torque constant", 0.077166, "physical", "positive"),
    Parameter("l", "m", "pivot to pendulum centre of mass", 0.12419, "physical", "positive"),
    Parameter("b1", "N*s/m", "cart viscous friction", 0.85151, "physical", "nonnegative"),
    Parameter("b2", "N*m*s/rad", "pendulum pivot friction", 2.0887e-5, "physical", "nonnegative"),
    Parameter("J", "kg*m^2", "motor and pulley inertia", 4.6843e-5, "physical", "nonnegative"),
    Parameter("m", "kg", "pendulum mass", 0.040796, "physical", "positive"),
    Parameter("M", "kg", "cart mass", 0.029392, "physical", "positive"),
    Parameter("k", "1", "inertia shaping gain, φ(θ) = k sin θ, k > 0 (Table II step 2)", 5.0, "gain", "positive"),
    Parameter("P", "1", "potential shaping gain, P > 0 (Table II step 4)", 10.0, "gain", "positive"),
    Parameter("K_v", "1", "damping injection gain of u_di (5), K_v ≥ 0", 25.0, "gain", "nonnegative"),
    Parameter("K_v_hat", "1", "model damping gain in ξ̂ of (25), K̂_v ≥ 0", 25.0, "gain", "nonnegative"),
    Parameter("c1", "1", "iIDA-PBC gain c1 of (24)-(25)", 0.2, "gain", "nonnegative"),
    Parameter("c2", "1", "iIDA-PBC gain c2 of (24)-(26)", 0.2, "gain", "nonnegative"),
    Parameter("c3", "1", "iIDA-PBC gain c3 of (24), (29)", 0.2, "gain", "nonnegative"),
)


class Symbols:
    """One SX scalar per input and per parameter, looked up by name."""

    def __init__(self) -> None:
        self.inputs = {i.name: ca.SX.sym(i.name) for i in INPUTS}
        self.params = {p.name: ca.SX.sym(p.name) for p in PARAMETERS}

    def __getitem__(self, name: str) -> ca.SX:
        if name in self.inputs:
            return self.inputs[name]
        return self.params[name]

    def param_list(self) -> list[ca.SX]:
        return [self.params[p.name] for p in PARAMETERS]


def default_params() -> dict[str, float]:
    return {p.name: p.default for p in PARAMETERS}
