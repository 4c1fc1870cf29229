"""The paper's cart-pole (UIPS) with its DC motor: model (9)-(12) and the Table II design.

Everything here restates ``docs/math/uips.md``; equation numbers are the paper's. M_d, z and
Ω_d are derived by the constructive engine from Table II's choices (K2 with φ = k sin θ,
docs/math/constructive.md); the law, J_2 and the checks are the core's: this module only
declares.
"""

from __future__ import annotations

import math

import casadi as ca

from ..core import law_gains, swingup_gains
from ..system import Construction, Extra, Input, K2, Model, Parameter, Rig, System

CONVENTIONS = ("paper", "first-principles")

INPUTS = (
    Input("x", "m", "cart position, q1", (-1.0, 1.0), "q", symbol="x"),
    Input("theta", "rad", "pendulum angle from upright, q2; the law needs |θ| < π/2", (-1.5, 1.5), "q",
          guarded=True, symbol="θ"),
    Input("x_dot", "m/s", "cart velocity, p1 = ẋ since M_t = I (12)", (-2.0, 2.0), "q_dot", symbol="x\u0307"),
    Input("theta_dot", "rad/s", "pendulum rate, p2 = θ̇ since M_t = I (12)", (-6.0, 6.0), "q_dot", symbol="θ\u0307"),
    Input("zeta", "m/s", "iIDA-PBC integral state ζ, the estimate of c2 G_cᵀ x_p (25), (26)", (-20.0, 20.0),
          "zeta", symbol="ζ"),
    Input("d", "N", "constant matched disturbance of (9), for the predicted equilibria only",
          (-1.0, 1.0), "d", symbol="d"),
)

# The paper's simulation values (docs/math/uips.md section 1); gains of CS2 case 5.
PARAMETERS = (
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
    *law_gains(K_v=25.0, K_v_hat=25.0, c1=0.2, c2=0.2, c3=0.2),
    *swingup_gains(k_E=20.0, a_max=8.0, k_a=15.0, k_ad=6.0),
)


# The paper's rig: the cart's encoder sits on the motor shaft, behind the pulley of radius r,
# so one revolution is 2π r of travel (at the module's default r).
RIG = Rig(
    what="the cart-pole rig: 4096-count encoders on the pendulum and on the motor shaft (behind "
         "the pulley), 12 V; at most 10 m/s and 50 rad/s",
    supply=12.0, encoders={"x": 4096, "theta": 4096}, max_rate={"x": 10.0, "theta": 50.0},
    rate_hz=1000.0, per_rev={"x": 2 * math.pi * 0.019099}, dead_zone=2.0,
)


def make() -> System:
    """The cart-pole system: model (9)-(12) and Table II's choices (K2, φ = k sin θ)."""

    def model(s, convention: str = "paper") -> Model:
        x, th, xd, thd = (s[n] for n in ("x", "theta", "x_dot", "theta_dot"))
        g, r, R, B, kt, l, b1, b2, J, m, M = (
            s[n] for n in ("g", "r", "R", "B", "kt", "l", "b1", "b2", "J", "m", "M")
        )
        k, P = s["k"], s["P"]
        sin, cos = ca.sin(th), ca.cos(th)

        # --- Plant (9). The paper writes J/r, B/r, kt/R where first principles give
        # J/r², B/r², kt/(R r) (docs/math/uips.md section 1); the paper's numbers need the former.
        if convention == "paper":
            j_eff, b_eff, k_u = J / r, B / r, kt / R
        else:
            j_eff, b_eff, k_u = J / r**2, B / r**2, kt / (R * r)
        delta = M + j_eff + m * sin**2
        b_x = b1 + b_eff + kt * k_u / r
        grav = m * g * l * sin - b2 * thd
        f1 = (-m * l * thd**2 * sin - b_x * xd + cos * grav / l) / delta
        g1 = k_u / delta
        f2 = ((M + m + j_eff) * grav / (m * l) - m * l * thd**2 * sin * cos - b_x * xd * cos) / (l * delta)
        g2 = cos / l * g1
        g_d = 1 / delta

        # --- PCH form (11)-(12) after the feedback equivalence (10): M_t = I.
        G = ca.vertcat(1, cos / l)
        g_d0 = ca.substitute(g_d, th, 0)
        return Model(
            M=ca.SX.eye(2),
            V=g / l * cos,
            G=G,
            G_perp=ca.horzcat(-cos / l, 1),
            D=ca.diag(ca.vertcat(0, b2 / (m * l**2))),
            g_d=g_d,
            # Table II steps 2 and 4 as a construction (constructive.md §2, K2): the engine
            # integrates dM_d/dθ = −k sin θ G Gᵀ down from M_d(π/2) = 0, and derives z and
            # Ω_d (= V_d) from (15).
            construction=Construction("theta", K2(phi=k * sin, s0=math.pi / 2, M_d0=ca.SX.zeros(2, 2))),
            voltage=lambda u1: (u1 - f1) / g1,  # (10)
            input_of=lambda v: f1 + g1 * v,
            q_ida=lambda d, _: ca.vertcat(2 * g_d0 * d / (P * k), 0),  # (21)
            extras=[
                Extra("f1", "Drift of ẍ in the plant (9).", "(9)", "qp", [("f1", f1)]),
                Extra("g1", "Input gain of ẍ in the plant (9): (kt/R)/Δ.", "(9)", "q", [("g1", g1)]),
                Extra("f2", "Drift of θ̈ in the plant (9).", "(9)", "qp", [("f2", f2)]),
                Extra("g2", "Input gain of θ̈ in the plant (9): (cos θ / l) g1.", "(9)", "q", [("g2", g2)]),
            ],
            equations={"M_d": "Table II step 2", "M_d_inv": "Table II step 2", "V_d": "Table II step 4",
                       "J2": "(14), Table II step 5", "equilibrium_check": "(17), Table II step 4",
                       "res_inertia": "Table II step 2"},
            input_unit="m/s^2",
        )

    return System(
        name="uips",
        title="the paper's cart-pole (underactuated inverted pendulum) with a DC motor",
        spec="docs/math/uips.md",
        inputs=INPUTS,
        parameters=PARAMETERS,
        model=model,
        options={"convention": CONVENTIONS},
        rig=RIG,
    )


SYSTEM = make()
