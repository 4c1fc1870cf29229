"""The rotary (Furuta) pendulum on Quanser QUBE-Servo 2 parameters (docs/math/furuta.md).

The first system whose inertia matrix depends on the unactuated angle in the PCH form
itself: M(α) and M_d(α) are not constant, so the core's solve of the kinetic PDE (14) gives
J_2 ≠ 0; the potential's z(q) has an arctangent. The law, J_2 and the checks are the core's:
this module only declares.
"""

from __future__ import annotations

import casadi as ca

from ..core import law_gains, swingup_gains, z_gain
from ..system import Construction, Input, K1, Model, Parameter, Rig, System

INPUTS = (
    Input("theta", "rad", "arm angle (actuated), q1", (-1.5, 1.5), "q", symbol="θ"),
    Input("alpha", "rad", "pendulum angle from upright (unactuated), q2; M_d > 0 needs |α| ≤ 0.45",
          (-0.45, 0.45), "q", guarded=True, symbol="α"),
    Input("theta_dot", "rad/s", "arm rate", (-10.0, 10.0), "q_dot", symbol="θ\u0307"),
    Input("alpha_dot", "rad/s", "pendulum rate", (-10.0, 10.0), "q_dot", symbol="α\u0307"),
    Input("zeta", "N*m", "iIDA-PBC integral state ζ, the estimate of c2 Gᵀ p (25), (26)",
          (-1.0, 1.0), "zeta", symbol="ζ"),
    Input("d", "N*m", "constant matched disturbance torque on the arm, for the predicted equilibria only",
          (-0.05, 0.05), "d", symbol="d"),
)

# Quanser's qube2_rotpen_param.m (docs/math/furuta.md, parameter table); the gains of
# docs/math/furuta.md section 2 and furuta-cs2 case 4.
PARAMETERS = (
    Parameter("Rm", "ohm", "motor armature resistance", 8.4, "physical", "positive"),
    Parameter("kt", "N*m/A", "motor torque constant", 0.042, "physical", "positive"),
    Parameter("km", "V*s/rad", "motor back-EMF constant", 0.042, "physical", "positive"),
    Parameter("Mr", "kg", "arm mass", 0.095, "physical", "positive"),
    Parameter("Lr", "m", "arm length", 0.085, "physical", "positive"),
    Parameter("Mp", "kg", "pendulum mass", 0.024, "physical", "positive"),
    Parameter("Lp", "m", "pendulum length", 0.129, "physical", "positive"),
    Parameter("Dr", "N*m*s/rad", "arm viscous friction", 0.0015, "physical", "nonnegative"),
    Parameter("Dp", "N*m*s/rad", "pendulum viscous friction", 0.0005, "physical", "nonnegative"),
    Parameter("g", "m/s^2", "gravitational acceleration", 9.81, "physical", "positive"),
    Parameter("g_g", "1", "γ2 = −g_g of the prescribed γ = G⊥ M_d M⁻¹, g_g > 0", 1.0, "gain", "positive"),
    Parameter("A", "1", "constant of the inertia ODE's solution, A > 0", 0.4, "gain", "positive"),
    Parameter("a", "kg*m^2", "M_d₁₁, a constant", 1.65e-3, "gain", "positive"),
    Parameter("P", "1", "potential shaping gain on z², P > 0", 5e-4, "gain", "positive"),
    *law_gains(K_v=0.05, K_v_hat=0.05, c1=0.1, c2=10.0, c3=10.0),
    *swingup_gains(k_E=50.0, a_max=100.0, k_a=20.0, k_ad=5.0),
)


def model(s) -> Model:
    al, th_dot = s["alpha"], s["theta_dot"]
    Rm, kt, km, Mr, Lr, Mp, Lp, Dr, Dp, g = (
        s[n] for n in ("Rm", "kt", "km", "Mr", "Lr", "Mp", "Lp", "Dr", "Dp", "g"))
    g_g, A, a, P = (s[n] for n in ("g_g", "A", "a", "P"))
    cos = ca.cos(al)
    # The derived constants of docs/math/furuta.md section 1.
    J0 = Mr * Lr**2 / 12 + Mp * Lr**2
    Js = Mp * Lp**2 / 4
    Ja = Mp * Lp**2 / 12 + Mp * Lp**2 / 4
    K = Mp * Lr * Lp / 2
    mgl = Mp * g * Lp / 2
    M = ca.blockcat([[J0 + Js * ca.sin(al) ** 2, -K * cos], [-K * cos, Ja]])

    return Model(
        M=M,
        V=mgl * cos,
        G=ca.vertcat(1, 0),
        G_perp=ca.horzcat(0, 1),
        D=ca.diag(ca.vertcat(Dr, Dp)),
        g_d=ca.SX(1),
        # docs/math/furuta.md section 2 as K1 (constructive.md §2): γ = (γ1(α), −g_g) with
        # γ1(0) = −1/A, and the free entry M_d₁₁ = a; the engine solves (K), a Bernoulli ODE.
        construction=Construction("alpha", K1(gamma_s=-g_g, gamma_o0=-1 / A, free=a)),
        # τ = (kt/Rm)(v − km θ̇); the feedback equivalence v = (Rm/kt) u + km θ̇ gives τ = u.
        voltage=lambda u: Rm / kt * u + km * th_dot,
        input_of=lambda v: kt / Rm * (v - km * th_dot),
        # Plain IDA-PBC rests at α* = 0, θ* = −g_d d/(P β), β = e1ᵀ M_d M⁻¹ (1, −γ1/γ2)ᵀ at α = 0
        # (furuta.md §3), which is G⁺ M_d M⁻¹ ∇z there (core.z_gain).
        q_ida=lambda d, des: ca.vertcat(-d / (P * z_gain(des)), 0),
        input_unit="N*m",
    )


RIG = Rig(
    what="Quanser's QUBE-Servo 2: 2048-count encoders on the arm and the pendulum, its 10 V "
         "amplifier; at most 300 rad/s on the arm (no-load speed at 10 V about 240 rad/s) and "
         "100 rad/s on the pendulum",
    supply=10.0, encoders={"theta": 2048, "alpha": 2048}, max_rate={"theta": 300.0, "alpha": 100.0},
    rate_hz=1000.0,
)


SYSTEM = System(
    name="furuta",
    title="the rotary (Furuta) pendulum on Quanser QUBE-Servo 2 parameters",
    spec="docs/math/furuta.md",
    inputs=INPUTS,
    parameters=PARAMETERS,
    model=model,
    rig=RIG,
)
