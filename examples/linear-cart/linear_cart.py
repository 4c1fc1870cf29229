"""A cart-pole on a linear motor: a worked example of a system module outside the package.

The rig: a pendulum on a cart that a linear DC motor (a voice coil on a rail) pushes with
F = (K_f/R)(v − K_f ẋ), no belt, no pulley. θ is the pendulum angle from upright, the
pendulum's centre of mass at (x − l sin θ, l cos θ), as the shipped cart-pole writes it, so
the PCH form after the feedback equivalence u1 = ẍ is the same class: M = I, G = (1, cos θ/l).

From the Lagrangian T = ½(M+m)ẋ² − m l cos θ ẋ θ̇ + ½ m l² θ̇², V = m g l cos θ, with viscous
frictions b1 on the cart and b2 at the pivot:

    (M + m sin²θ) ẍ = F − b1 ẋ − m l sin θ θ̇² + cos θ (m g l sin θ − b2 θ̇)/l
    θ̈ = (g sin θ + cos θ ẍ)/l − b2 θ̇/(m l²)

The design is the engine's (a K2 construction with φ = k sin θ); this module only declares.
It imports the engine by name (``from idapbc_design...``), as any module outside it must.
"""

from __future__ import annotations

import math

import casadi as ca

from idapbc_design.core import law_gains
from idapbc_design.system import K2, Construction, Input, Model, Parameter, Rig, System

INPUTS = (
    Input("x", "m", "cart position on the rail, q1", (-0.5, 0.5), "q", symbol="x"),
    Input("theta", "rad", "pendulum angle from upright, q2", (-1.4, 1.4), "q", guarded=True,
          symbol="θ"),
    Input("x_dot", "m/s", "cart velocity", (-2.0, 2.0), "q_dot", symbol="x\u0307"),
    Input("theta_dot", "rad/s", "pendulum rate", (-8.0, 8.0), "q_dot", symbol="θ\u0307"),
    Input("zeta", "m/s", "iIDA-PBC integral state ζ", (-20.0, 20.0), "zeta", symbol="ζ"),
    Input("d", "N", "constant matched force on the cart, for the predicted equilibria only",
          (-1.0, 1.0), "d", symbol="d"),
)

# A bench rig: a 0.6 kg carriage, a 0.3 m aluminium rod with a 0.08 kg bob.
PARAMETERS = (
    Parameter("g", "m/s^2", "gravitational acceleration", 9.81, "physical", "positive"),
    Parameter("M", "kg", "carriage mass, the motor's moving part included", 0.6, "physical", "positive"),
    Parameter("m", "kg", "pendulum mass", 0.08, "physical", "positive"),
    Parameter("l", "m", "pivot to the pendulum's centre of mass", 0.3, "physical", "positive"),
    Parameter("b1", "N*s/m", "rail friction", 0.4, "physical", "nonnegative"),
    Parameter("b2", "N*m*s/rad", "pivot friction", 1e-4, "physical", "nonnegative"),
    Parameter("K_f", "N/A", "motor force constant (= back-EMF constant, V*s/m)", 6.0, "physical", "positive"),
    Parameter("R", "ohm", "coil resistance", 4.0, "physical", "positive"),
    Parameter("k", "1", "inertia shaping gain, φ(θ) = k sin θ, k > 0", 5.0, "gain", "positive"),
    Parameter("P", "1", "potential shaping gain, P > 0", 10.0, "gain", "positive"),
    *law_gains(K_v=25.0, K_v_hat=25.0, c1=0.2, c2=0.2, c3=0.2),
)


def model(s) -> Model:
    th, xd, thd = s["theta"], s["x_dot"], s["theta_dot"]
    g, M, m, l, b1, b2, K_f, R = (s[n] for n in ("g", "M", "m", "l", "b1", "b2", "K_f", "R"))
    k, P = s["k"], s["P"]
    sin, cos = ca.sin(th), ca.cos(th)
    delta = M + m * sin**2
    grav = m * g * l * sin - b2 * thd
    # ẍ = f1 + g1 v: the force law F = (K_f/R)(v − K_f ẋ) in the cart's equation.
    f1 = (-m * l * thd**2 * sin - (b1 + K_f**2 / R) * xd + cos * grav / l) / delta
    g1 = K_f / R / delta
    g_d0 = 1 / M  # g_d at θ = 0
    return Model(
        M=ca.SX.eye(2),
        V=g / l * cos,
        G=ca.vertcat(1, cos / l),
        G_perp=ca.horzcat(-cos / l, 1),
        D=ca.diag(ca.vertcat(0, b2 / (m * l**2))),
        g_d=1 / delta,
        construction=Construction("theta", K2(phi=k * sin, s0=math.pi / 2, M_d0=ca.SX.zeros(2, 2))),
        voltage=lambda u1: (u1 - f1) / g1,
        input_of=lambda v: f1 + g1 * v,
        q_ida=lambda d, _: ca.vertcat(2 * g_d0 * d / (P * k), 0),
        input_unit="m/s^2",
    )


# The bench: a linear scale of 5 µm (2000 counts per 10 mm of travel) on the carriage, a
# 4096-count encoder at the pivot, a 24 V amplifier, control at 500 Hz.
RIG = Rig(
    what="the linear-motor cart-pole bench: a 5 µm linear scale on the carriage, a 4096-count "
         "encoder at the pivot, 24 V; at most 5 m/s and 50 rad/s",
    supply=24.0, encoders={"x": 2000, "theta": 4096}, per_rev={"x": 0.01},
    max_rate={"x": 5.0, "theta": 50.0}, rate_hz=500.0,
)


SYSTEM = System(
    name="linear_cart",
    title="a cart-pole on a linear motor (worked example)",
    spec="examples/linear-cart/README.md",
    inputs=INPUTS,
    parameters=PARAMETERS,
    model=model,
    rig=RIG,
)
