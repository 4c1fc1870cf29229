"""The inertia-wheel pendulum with a DC motor on the wheel (docs/math/iwp.md).

An instance of the general class with a constant M, a constant G acting on both coordinates
and a constant M_d (Ortega, Spong, Gómez-Estern and Blankenstein, IEEE TAC 2002), so the core
derives J_2 = 0. M_d, z and V_d are derived by the constructive engine from the K1 choices
below (docs/math/constructive.md); the law, J_2 and the checks are the core's: this module
only declares.
"""

from __future__ import annotations

import casadi as ca

from ..core import law_gains, swingup_gains
from ..system import Construction, Input, K1, Model, Parameter, Rig, System

INPUTS = (
    Input("theta", "rad", "pendulum angle from upright, q1", (-1.5, 1.5), "q", guarded=True, symbol="θ"),
    Input("phi", "rad", "absolute wheel angle, q2", (-100.0, 100.0), "q", symbol="φ"),
    Input("theta_dot", "rad/s", "pendulum rate", (-10.0, 10.0), "q_dot", symbol="θ\u0307"),
    Input("phi_dot", "rad/s", "absolute wheel speed", (-400.0, 400.0), "q_dot", symbol="φ\u0307"),
    Input("zeta", "N*m", "iIDA-PBC integral state ζ, the estimate of c2 Gᵀ p (25), (26)",
          (-5.0, 5.0), "zeta", symbol="ζ"),
    Input("d", "N*m", "constant matched disturbance torque, for the predicted equilibria only",
          (-1.0, 1.0), "d", symbol="d"),
)

# Sirichotiyakul and Satici's reaction-wheel pendulum, kt of the same group's rig; R and the
# supply are assumed (docs/math/iwp.md, parameter table). Gains of docs/math/iwp.md section 2
# and iwp-cs2 case 4.
PARAMETERS = (
    Parameter("I1", "kg*m^2", "pendulum inertia about the pivot, with the wheel", 0.0455, "physical", "positive"),
    Parameter("I2", "kg*m^2", "wheel inertia", 0.00425, "physical", "positive"),
    Parameter("m3", "N*m", "gravity torque m g l of the whole pendulum", 1.79523, "physical", "positive"),
    Parameter("b1", "N*m*s/rad", "pivot friction on θ̇", 0.005, "physical", "nonnegative"),
    Parameter("b2", "N*m*s/rad", "wheel friction on the absolute speed φ̇", 0.01, "physical", "nonnegative"),
    Parameter("kt", "N*m/A", "motor torque constant (= back-EMF constant, V*s/rad)", 0.230, "physical", "positive"),
    Parameter("R", "ohm", "motor armature resistance (assumed)", 2.0, "physical", "positive"),
    Parameter("a1", "kg*m^2", "M_d₁₁, a1 > 0", 1.0, "gain", "positive"),
    Parameter("a2", "kg*m^2", "M_d₁₂; a1 + a2 < 0 for a minimum of V_d, a1 a3 > a2²", -3.0, "gain", "any"),
    Parameter("a3", "kg*m^2", "M_d₂₂", 13.5, "gain", "positive"),
    Parameter("P", "1", "potential shaping gain on z², P > 0", 5e-5, "gain", "positive"),
    *law_gains(K_v=5.0, K_v_hat=5.0, c1=2.0, c2=1.0, c3=1.0),
    *swingup_gains(k_E=300.0, a_max=300.0, k_a=0.0, k_ad=2.0),
)


def model(s) -> Model:
    th, th_dot, phi_dot = s["theta"], s["theta_dot"], s["phi_dot"]
    I1, I2, m3, b1, b2, kt, R = (s[n] for n in ("I1", "I2", "m3", "b1", "b2", "kt", "R"))
    a1, a2, a3, P = (s[n] for n in ("a1", "a2", "a3", "P"))
    omega = phi_dot - th_dot  # the motor's relative speed
    det = a1 * a3 - a2**2
    return Model(
        M=ca.diag(ca.vertcat(I1, I2)),
        V=m3 * ca.cos(th),
        G=ca.vertcat(-1, 1),
        G_perp=ca.horzcat(1, 1),
        D=ca.diag(ca.vertcat(b1, b2)),
        g_d=ca.SX(1),
        # docs/math/iwp.md section 2 as K1 (constructive.md §2): M is constant, so any constant
        # γ = M⁻¹ M_d G⊥ᵀ solves (K); γ = ((a1 + a2)/I1, (a2 + a3)/I2) and the free entry
        # Gᵀ M_d G = a1 − 2 a2 + a3 give the constant M_d [[a1, a2], [a2, a3]].
        construction=Construction("theta", K1(gamma_s=(a1 + a2) / I1, gamma_o0=(a2 + a3) / I2,
                                              free=a1 - 2 * a2 + a3)),
        # τ = (kt/R)(v − kt ω); the feedback equivalence v = (R/kt) u + kt ω gives τ = u.
        voltage=lambda u: R / kt * u + kt * omega,
        input_of=lambda v: kt / R * (v - kt * omega),
        q_ida=lambda d, _: ca.vertcat(0, -I2 * (a1 + a2) * d / (P * det)),
        input_unit="N*m",
    )


RIG = Rig(
    what="the inertia-wheel pendulum: 4096-count encoders on the pendulum and the wheel, 24 V "
         "(docs/math/iwp.md); at most 50 rad/s and 200 rad/s (the wheel's no-load speed at 24 V is "
         "about 105 rad/s)",
    supply=24.0, encoders={"theta": 4096, "phi": 4096}, max_rate={"theta": 50.0, "phi": 200.0},
    rate_hz=1000.0,
)


SYSTEM = System(
    name="iwp",
    title="the inertia-wheel pendulum with a DC motor on the wheel",
    spec="docs/math/iwp.md",
    inputs=INPUTS,
    parameters=PARAMETERS,
    model=model,
    rig=RIG,
)
