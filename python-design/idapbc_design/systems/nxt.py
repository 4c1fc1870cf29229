"""The two-wheeled self-balancing robot, LEGO NXTway-GS, in its pitch plane (docs/math/nxt.md).

Yamamoto's model (both wheels on the same voltage, no yaw) in the design coordinates
q = (φ, ψ): φ = θ − ψ the motor angle (actuated, body to wheel), ψ the body pitch (the shape
coordinate). M(ψ) depends on the unactuated angle, G = e₁ is constant, so the core's solve of
the kinetic PDE (14) gives J_2 ≠ 0. This module declares the model, the K1 choices and the
gains, and nothing else: the constructive engine derives M_d, z, V_d and the domain of ψ
(docs/math/constructive.md), the core J_2, the law and the checks.
"""

from __future__ import annotations

import casadi as ca

from ..core import law_gains, z_gain
from ..system import Construction, Input, K1, Model, Parameter, Rig, System

INPUTS = (
    Input("phi", "rad", "motor angle φ = θ − ψ, wheel relative to body (actuated), q1",
          (-20.0, 20.0), "q", symbol="φ"),
    # ψ's domain is the engine's (constructive.md §5): M_d > 0 bounds it (nxt.md §2).
    Input("psi", "rad", "body pitch from upright (unactuated), q2, the shape coordinate", None, "q",
          guarded=True, symbol="ψ"),
    # The motor's no-load speed on the 8 V battery is 8 V / (n K_b) = 17 rad/s.
    Input("phi_dot", "rad/s", "motor speed φ̇", (-20.0, 20.0), "q_dot", symbol="φ\u0307"),
    Input("psi_dot", "rad/s", "body pitch rate ψ̇", (-10.0, 10.0), "q_dot", symbol="ψ\u0307"),
    Input("zeta", "N*m", "iIDA-PBC integral state ζ, the estimate of c2 Gᵀ p (25), (26)",
          (-1.0, 1.0), "zeta", symbol="ζ"),
    Input("d", "N*m", "constant matched disturbance torque on the motor axis (−d on θ, +d on ψ), "
          "for the predicted equilibria only", (-0.1, 0.1), "d", symbol="d"),
)

# Yamamoto, "NXTway-GS Model-Based Design" (2008), section 3 (docs/math/nxt.md, parameter
# table); the gains of docs/math/nxt.md section 2 and nxt-cs2 case 2.
PARAMETERS = (
    Parameter("g", "m/s^2", "gravitational acceleration", 9.81, "physical", "positive"),
    Parameter("m", "kg", "wheel mass", 0.03, "physical", "positive"),
    Parameter("R", "m", "wheel radius", 0.04, "physical", "positive"),
    Parameter("M", "kg", "body mass", 0.6, "physical", "positive"),
    Parameter("H", "m", "body height (the centre of mass is L = H/2 above the axle)", 0.144, "physical",
              "positive"),
    Parameter("J_m", "kg*m^2", "DC motor inertia", 1e-5, "physical", "positive"),
    Parameter("R_m", "ohm", "DC motor resistance", 6.69, "physical", "positive"),
    Parameter("K_b", "V*s/rad", "DC motor back-EMF constant", 0.468, "physical", "positive"),
    Parameter("K_t", "N*m/A", "DC motor torque constant", 0.317, "physical", "positive"),
    Parameter("n", "1", "gear ratio", 1.0, "physical", "positive"),
    Parameter("f_m", "N*m*s/rad", "friction between body and motor, on φ̇", 0.0022, "physical", "nonnegative"),
    Parameter("f_w", "N*m*s/rad", "friction between wheel and floor, on θ̇", 0.0, "physical", "nonnegative"),
    Parameter("g_g", "1", "γ_ψ = −g_g of the prescribed γ = M⁻¹ M_d G⊥ᵀ, g_g > 0", 1.0, "gain", "positive"),
    Parameter("C", "1/(kg*m^2)", "initial value γ_φ(0) = C M12(0) of the γ-ODE", 2200.0, "gain",
              "positive"),
    Parameter("a", "kg*m^2", "the free entry (M_d)_φφ, a constant", 0.005, "gain", "positive"),
    Parameter("P", "N*m", "potential shaping gain of Φ(z) = (P/2) z², P > 0", 0.005, "gain", "positive"),
    *law_gains(K_v=1.0, K_v_hat=1.0, c1=1.0, c2=1.0, c3=1.0),
)


def model(s) -> Model:
    psi, phi_dot = s["psi"], s["phi_dot"]
    g, m, R, Mb, H, J_m, R_m, K_b, K_t, n, f_m, f_w = (
        s[k] for k in ("g", "m", "R", "M", "H", "J_m", "R_m", "K_b", "K_t", "n", "f_m", "f_w"))
    g_g, C, a, P = (s[k] for k in ("g_g", "C", "a", "P"))
    # The derived constants of docs/math/nxt.md section 1 (Yamamoto's J_w, L, J_ψ).
    J_w = m * R**2 / 2
    L = H / 2
    J_psi = Mb * L**2 / 3
    # Yamamoto's E(ψ) on (θ, ψ), and M = Tᵀ E T on (φ, ψ), T = [1 1; 0 1].
    E11 = (2 * m + Mb) * R**2 + 2 * J_w + 2 * n**2 * J_m
    E12 = Mb * L * R * ca.cos(psi) - 2 * n**2 * J_m
    E22 = Mb * L**2 + J_psi + 2 * n**2 * J_m
    M11, M12, M22 = E11, E11 + E12, E11 + 2 * E12 + E22
    M = ca.blockcat([[M11, M12], [M12, M22]])
    alpha = n * K_t / R_m  # Yamamoto's α: the motor's torque per volt

    return Model(
        M=M,
        V=Mb * g * L * ca.cos(psi),
        G=ca.vertcat(1, 0),
        G_perp=ca.horzcat(0, 1),
        # 2 f_m on φ̇ (body-motor), 2 f_w on θ̇ = φ̇ + ψ̇ (wheel-floor), both wheels.
        D=2 * f_m * ca.DM([[1, 0], [0, 0]]) + 2 * f_w * ca.DM([[1, 1], [1, 1]]),
        g_d=ca.SX(1),
        # K1 (constructive.md §2, nxt.md §2): s = ψ, γ_ψ ≡ −g_g, γ_φ(0) = C M12(0), the free entry
        # (M_d)_φφ = a, Φ = (P/2) z². M11 is constant, so (K) is linear: the engine finds
        # γ_φ = C M12(ψ), then M_d, z and V_d, and the domain of ψ.
        construction=Construction("psi", K1(gamma_s=-g_g, gamma_o0=C * ca.substitute(M12, psi, 0), free=a)),
        # Both motors: u = 2α (v − n K_b φ̇); the feedback equivalence v = u/(2α) + n K_b φ̇.
        voltage=lambda u: u / (2 * alpha) + n * K_b * phi_dot,
        input_of=lambda v: 2 * alpha * (v - n * K_b * phi_dot),
        # Plain IDA-PBC under a constant d (nxt.md §2): ψ* = 0 and φ* = −d/(P β₀), with
        # β₀ = e₁ᵀ M_d M⁻¹ (1, −γ_φ/γ_ψ)ᵀ at ψ = 0, which is G⁺ M_d M⁻¹ ∇z there (core.z_gain).
        q_ida=lambda d, des: ca.vertcat(-d / (P * z_gain(des)), 0),
        input_unit="N*m",
    )


RIG = Rig(
    what="LEGO NXTway-GS: the NXT motor's 360-count encoder on φ, ψ quantised to 2π/4096, the 8 V "
         "battery; at most 100 rad/s on φ (the motor's no-load speed at 8 V is about 17 rad/s) and "
         "50 rad/s on ψ",
    supply=8.0, encoders={"phi": 360, "psi": 4096}, max_rate={"phi": 100.0, "psi": 50.0},
    rate_hz=1000.0,
)


SYSTEM = System(
    name="nxt",
    title="the two-wheeled self-balancing robot LEGO NXTway-GS (pitch plane)",
    spec="docs/math/nxt.md",
    inputs=INPUTS,
    parameters=PARAMETERS,
    model=model,
    rig=RIG,
)
