"""The UIPS model and its IDA-PBC / iIDA-PBC controllers, in CasADi SX.

Everything here restates ``shared/spec/uips-iida-pbc.md``; equation numbers
are the paper's. The only quantity not typed in is J_2: it is derived from
the kinetic PDE (14) in :mod:`idapbc_design.derive`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca

from .derive import derive_j2
from .symbols import Symbols

CONVENTIONS = ("paper", "first-principles")

# Builders for the two designer-chosen quantities of Table II. A test may pass
# a deliberately wrong one to show that the pipeline refuses it.
InertiaFn = Callable[[ca.SX, ca.SX, ca.SX], ca.SX]  # (θ, k, l) -> M_d
PotentialFn = Callable[[ca.SX, ca.SX, "Symbols"], ca.SX]  # (x, θ, symbols) -> Ω_d


def table2_inertia(theta: ca.SX, k: ca.SX, l: ca.SX) -> ca.SX:
    """M_d(θ) of Table II step 2 with φ(θ) = k sin θ (spec section 3)."""
    c = ca.cos(theta)
    m12 = k / (2 * l) * c**2
    return ca.blockcat([[k * c, m12], [m12, k / (3 * l**2) * c**3]])


def table2_z(x: ca.SX, theta: ca.SX, l: ca.SX) -> ca.SX:
    """z(q) = x − 3 l ln(sec θ + tan θ) (Table II step 4).

    Written with sec θ + tan θ = (1 + sin θ)/cos θ: the same z, without a call to tan.
    """
    return x - 3 * l * ca.log((1 + ca.sin(theta)) / ca.cos(theta))


def table2_potential(x: ca.SX, theta: ca.SX, s: Symbols) -> ca.SX:
    """Ω_d(q) = (3 g l / k)(sec²θ − 1) + (P/2) z(q)² (Table II step 4)."""
    g, l, k, P = s["g"], s["l"], s["k"], s["P"]
    sec = 1 / ca.cos(theta)
    return 3 * g * l / k * (sec**2 - 1) + P / 2 * table2_z(x, theta, l) ** 2


@dataclass
class Fn:
    """One function to export: its outputs are SX expressions of the symbols."""

    name: str
    doc: str
    equation: str
    role: str
    inputs: tuple[str, ...]
    outputs: list[tuple[str, ca.SX]]


@dataclass
class Design:
    """The symbolic design: the named expressions and the functions to export."""

    convention: str
    s: Symbols
    ex: dict[str, ca.SX] = field(default_factory=dict)
    functions: list[Fn] = field(default_factory=list)


Q = ("x", "theta")
QP = ("x", "theta", "x_dot", "theta_dot")
QPZ = ("x", "theta", "x_dot", "theta_dot", "zeta")


def _abs(e: ca.SX) -> ca.SX:
    return ca.fabs(e)


def build(
    convention: str = "paper",
    inertia: InertiaFn = table2_inertia,
    potential: PotentialFn = table2_potential,
) -> Design:
    """Build the plant (9), (10), (12), the IDA-PBC (13)-(17) and the iIDA-PBC (24)-(37)."""
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown convention {convention!r}; expected one of {CONVENTIONS}")
    s = Symbols()
    d = Design(convention, s)
    ex = d.ex
    x, th, xd, thd, zeta = (s[n] for n in QPZ)
    dist = s["d"]
    g, r, R, B, kt, l, b1, b2, J, m, M = (
        s[n] for n in ("g", "r", "R", "B", "kt", "l", "b1", "b2", "J", "m", "M")
    )
    k, P, K_v, K_v_hat, c1, c2, c3 = (s[n] for n in ("k", "P", "K_v", "K_v_hat", "c1", "c2", "c3"))
    q = ca.vertcat(x, th)
    p = ca.vertcat(xd, thd)
    xp = ca.vertcat(q, p)
    sin, cos = ca.sin(th), ca.cos(th)

    # --- Plant (9). The paper writes J/r, B/r, kt/R where first principles give
    # J/r², B/r², kt/(R r) (spec section 1); the paper's numbers need the former.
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

    # --- PCH form (12), M_t = I.
    G = ca.vertcat(1, cos / l)
    G_perp = ca.horzcat(-cos / l, 1)
    G_plus = ca.mtimes(ca.inv(ca.mtimes(G.T, G)), G.T)
    Omega = g / l * cos
    H = 0.5 * ca.dot(p, p) + Omega
    D = ca.diag(ca.vertcat(0, b2 / (m * l**2)))
    grad_q_H = ca.gradient(H, q)

    # --- IDA-PBC, Table II. M_d and Ω_d are entered; J_2 is derived from (14).
    M_d = inertia(th, k, l)
    M_d_inv = _inv2(M_d)
    Omega_d = potential(x, th, s)
    z = table2_z(x, th, l)
    kinetic = ca.mtimes([p.T, M_d_inv, p])
    H_d = 0.5 * kinetic + Omega_d  # (17)
    # ∇H_d in closed form rather than by AD through M_d⁻¹ (an adjugate over a determinant,
    # whose quotient rule SX cannot cancel): ∇_p H_d = M_d⁻¹ p, and, by
    # ∂(M_d⁻¹) = −M_d⁻¹ (∂M_d) M_d⁻¹ with ∂_θ M_d = −φ G Gᵀ, φ = k sin θ (the inertia ODE of
    # Table II step 2, which res_inertia checks; M_d does not depend on x),
    # ∂_θ(½ pᵀ M_d⁻¹ p) = ½ φ (Gᵀ M_d⁻¹ p)². checks.check_gradient compares it with SX's
    # own gradient of H_d over the domain.
    M_d_inv_p = ca.mtimes(M_d_inv, p)
    Gt_M_d_inv_p = ca.mtimes(G.T, M_d_inv_p)
    grad_kin_q = ca.vertcat(0, 0.5 * (k * sin) * Gt_M_d_inv_p**2)
    grad_H_d = ca.vertcat(ca.gradient(Omega_d, q) + grad_kin_q, M_d_inv_p)
    grad_q_H_d = grad_H_d[0:2]
    grad_p_H_d = grad_H_d[2:4]  # = M_d⁻¹ p
    J2, a_j2, e1_j2 = derive_j2(q, p, M_d, M_d_inv, G, G_perp)

    u_es = ca.mtimes(G_plus, grad_q_H - ca.mtimes(M_d, grad_q_H_d) + ca.mtimes(J2, M_d_inv_p))  # (13)
    u_di = -K_v * ca.mtimes(G.T, grad_p_H_d)  # (5)

    def xi(kv: ca.SX) -> ca.SX:
        """Closed-loop matrix ξ of (16) with damping gain kv."""
        z2 = ca.SX.zeros(2, 2)
        lower = J2 - kv * ca.mtimes(G, G.T) - ca.mtimes(D, M_d)
        return ca.blockcat([[z2, M_d], [-M_d, lower]])

    # --- iIDA-PBC (24)-(37).
    G_c = ca.vertcat(0, 0, G)
    Gc_xp = ca.mtimes(G_c.T, xp)  # = Gᵀ p
    Gc_dot_xp = ca.mtimes(ca.jacobian(G, th).T * thd, p)  # Ġ_cᵀ x_p = d/dt(Gᵀ) p
    u_c = -c1 * c3 * g_d * (c2 * Gc_xp - zeta)  # (24)
    def xi_times(kv: ca.SX, grad: ca.SX) -> ca.SX:
        """ξ(kv) ∇, block by block: the product mtimes(xi(kv), grad), without forming ξ."""
        g_q, g_p = grad[0:2], grad[2:4]
        M_g_p = ca.mtimes(M_d, g_p)
        lower = -ca.mtimes(M_d, g_q) + ca.mtimes(J2, g_p) - G * (kv * ca.mtimes(G.T, g_p)) - ca.mtimes(D, M_g_p)
        return ca.vertcat(M_g_p, lower)

    # (25), distributed: G_cᵀ (c2 ξ̂ − c1 g_d I₄) ∇H_d = c2 G_cᵀ (ξ̂ ∇H_d) − c1 g_d G_cᵀ ∇H_d.
    zeta_dot = (c2 * ca.mtimes(G_c.T, xi_times(K_v_hat, grad_H_d)) - c1 * g_d * ca.mtimes(G_c.T, grad_H_d)
                + c2 * Gc_dot_xp)  # (25)
    eps = c2 * Gc_xp - zeta  # (26)
    u1 = u_es + u_di + u_c  # (37)
    v = (u1 - f1) / g1  # (10)

    ex.update(
        f1=f1, g1=g1, f2=f2, g2=g2, g_d=g_d, G=G, G_perp=G_perp, D=D, Omega=Omega, H=H,
        M_d=M_d, M_d_inv=M_d_inv, Omega_d=Omega_d, z=z, H_d=H_d, grad_H_d=grad_H_d, J2=J2,
        a_j2=a_j2, e1_j2=e1_j2, u_es=u_es, u_di=u_di, u_c=u_c, zeta_dot=zeta_dot, eps=eps, u1=u1, v=v,
    )

    # --- Residuals. Each has `residual` (≡ 0) and `scale`, the sum of the magnitudes
    # of the terms that cancel, products bounded as |A||b|, so that |residual|/scale
    # is a relative error (docs/graph-format.md).
    A = _abs
    grad_q_kin = ca.gradient(kinetic, q)
    kin_terms = -ca.mtimes(M_d, grad_q_kin) + 2 * ca.mtimes(J2, M_d_inv_p)
    res_kin = ca.mtimes(G_perp, kin_terms)
    res_kin_scale = ca.mtimes(
        A(G_perp),
        ca.mtimes(A(M_d), A(grad_q_kin)) + 2 * ca.mtimes(A(J2), ca.mtimes(A(M_d_inv), A(p))),
    )
    grad_q_Omega = ca.gradient(Omega, q)
    grad_q_Omega_d = ca.gradient(Omega_d, q)
    res_pot = ca.mtimes(G_perp, grad_q_Omega - ca.mtimes(M_d, grad_q_Omega_d))
    res_pot_scale = ca.mtimes(A(G_perp), A(grad_q_Omega) + ca.mtimes(A(M_d), A(grad_q_Omega_d)))
    dM_d = ca.jacobian(ca.vec(M_d), th).reshape((2, 2))
    ggT = ca.mtimes(G, G.T)
    res_in = dM_d + k * sin * ggT
    res_in_scale = A(dM_d) + A(k * sin) * ca.mtimes(A(G), A(G).T)
    xi_kv = xi(K_v)
    u_ol = u_es + u_di
    open_loop = ca.vertcat(p, -grad_q_H - ca.mtimes(D, p) + G * u_ol)  # (12) under u_es + u_di, d = 0
    res_match = open_loop - ca.mtimes(xi_kv, grad_H_d)  # minus (16)
    res_match_scale = (
        ca.vertcat(A(p), A(grad_q_H) + ca.mtimes(A(D), A(p)) + A(G) * (A(u_es) + A(u_di)))
        + ca.mtimes(A(xi_kv), A(grad_H_d))
    )

    # --- equilibrium_check: q* = 0 is a strict minimum of Ω_d (spec section 3).
    Omega_d_q = potential(x, th, s)
    hess_Omega_d, grad_Omega_d = ca.hessian(Omega_d_q, q)
    at0 = lambda e: ca.substitute(e, q, ca.DM.zeros(2, 1))  # noqa: E731

    F = d.functions.append
    F(Fn("f1", "Drift of ẍ in the plant (9).", "(9)", "model", QP, [("f1", f1)]))
    F(Fn("g1", "Input gain of ẍ in the plant (9): (kt/R)/Δ.", "(9)", "model", Q, [("g1", g1)]))
    F(Fn("f2", "Drift of θ̈ in the plant (9).", "(9)", "model", QP, [("f2", f2)]))
    F(Fn("g2", "Input gain of θ̈ in the plant (9): (cos θ / l) g1.", "(9)", "model", Q, [("g2", g2)]))
    F(Fn("g_d", "Matched disturbance gain g_d = 1/Δ of (9).", "(9)", "model", Q, [("g_d", g_d)]))
    F(Fn("M_d", "Desired inertia matrix M_d(θ).", "Table II step 2", "model", Q, [("M_d", M_d)]))
    F(Fn("M_d_inv", "Inverse of the desired inertia M_d(θ).", "Table II step 2", "model", Q, [("M_d_inv", M_d_inv)]))
    F(Fn("Omega_d", "Desired potential energy Ω_d(q).", "Table II step 4", "model", Q, [("Omega_d", Omega_d)]))
    F(Fn("H_d", "Desired total energy H_d = ½ pᵀ M_d⁻¹ p + Ω_d.", "(17)", "model", QP, [("H_d", H_d)]))
    F(Fn("grad_H_d", "Gradient of H_d in (q, p): (∇_q H_d, M_d⁻¹ p).", "(16), (17)", "model", QP, [("grad_H_d", grad_H_d)]))
    F(Fn("J2", "Skew interconnection J_2(q, p), derived from the kinetic PDE (14).", "(14), Table II step 5", "model", QP, [("J2", J2)]))
    F(Fn("u_es", "Energy-shaping input u_es.", "(13)", "control", QP, [("u_es", u_es)]))
    F(Fn("u_di", "Damping-injection input u_di = −K_v Gᵀ M_d⁻¹ p.", "(5), (13)", "control", QP, [("u_di", u_di)]))
    F(Fn("u_c", "iIDA-PBC compensation input u.", "(24)", "control", QPZ, [("u_c", u_c)]))
    F(Fn("zeta_dot", "iIDA-PBC integral state rate ζ̇.", "(25)", "control", QPZ, [("zeta_dot", zeta_dot)]))
    F(Fn("u1", "Total input u1 = u_es + u_di + u.", "(37)", "control", QPZ, [("u1", u1)]))
    F(Fn("voltage", "Motor voltage v = (u1 − f1)/g1 of the feedback equivalence.", "(10), (37)", "control", QPZ, [("v", v)]))
    F(Fn(
        "iida_step", "One iIDA-PBC step, fused: v, ζ̇, u1 and H_d sharing subexpressions.",
        "(10), (17), (24), (25), (37)", "control", QPZ,
        [("v", v), ("zeta_dot", zeta_dot), ("u1", u1), ("H_d", H_d)],
    ))
    F(Fn(
        "iida_diag", "Diagnostics of one iIDA-PBC step: u_es, u_di, u_c, H_d and ε.",
        "(13), (5), (24), (17), (26)", "control", QPZ,
        [("u_es", u_es), ("u_di", u_di), ("u_c", u_c), ("H_d", H_d), ("eps", eps)],
    ))
    # v is affine in ζ with a slope c1 c3 g_d/g1 in which Δ cancels, so the slope is
    # parameter-only. SX cannot cancel Δ, so it is exported at rest and
    # checks.check_zeta_structure proves the slope state-free over the domain.
    at_rest = lambda e: ca.substitute(e, ca.vertcat(q, p), ca.DM.zeros(4, 1))  # noqa: E731
    ex["dv_dzeta_full"] = ca.jacobian(v, zeta)
    F(Fn(
        "dv_dzeta", "∂v/∂ζ = c1 c3 g_d / g1, state-free: v is affine in ζ, and ζ̇ does not depend on ζ.",
        "(10), (24), (25)", "control", (), [("dv_dzeta", at_rest(ex["dv_dzeta_full"]))],
    ))
    g_d0 = at_rest(g_d)
    F(Fn(
        "predictions", "Equilibria under a constant d: x* of (21) for IDA-PBC; ζ*, u* of Remark 6 (ζ* needs c1 c3 > 0).",
        "(21), Remark 6", "check", ("d",),
        [("x_star", 2 * g_d0 * dist / (P * k)), ("zeta_star", dist / (c1 * c3)), ("u_star", g_d0 * dist)],
    ))
    F(Fn("res_kinetic", "Kinetic matching PDE residual G⊥[−M_d ∇_q(pᵀM_d⁻¹p) + 2 J_2 M_d⁻¹ p].", "(14)", "residual", QP,
         [("residual", res_kin), ("scale", res_kin_scale)]))
    F(Fn("res_potential", "Potential matching PDE residual G⊥[∇_q Ω − M_d ∇_q Ω_d].", "(15)", "residual", Q,
         [("residual", res_pot), ("scale", res_pot_scale)]))
    F(Fn("res_inertia", "Inertia ODE residual dM_d/dθ + k sin θ G Gᵀ.", "Table II step 2", "residual", Q,
         [("residual", res_in), ("scale", res_in_scale)]))
    F(Fn("res_matching", "Open loop (12) under u_es + u_di minus the target ξ ∇H_d of (16).", "(12), (16)", "residual", QP,
         [("residual", res_match), ("scale", res_match_scale)]))
    F(Fn("equilibrium_check", "∇Ω_d and ∇²Ω_d at q* = 0: zero and positive definite.", "(17), Table II step 4", "check", (),
         [("grad", at0(grad_Omega_d)), ("hessian", at0(hess_Omega_d))]))
    return d


def _inv2(A: ca.SX) -> ca.SX:
    """Inverse of a 2×2 matrix by its adjugate: short and branch-free."""
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return ca.blockcat([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]]) / det
