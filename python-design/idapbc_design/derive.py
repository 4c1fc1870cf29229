"""J_2 derived from the kinetic matching PDE (14), never typed in.

With M_t = I, (14) reads, for every p,

    G⊥ [ −M_d ∇_q(pᵀ M_d⁻¹ p) + 2 J_2 M_d⁻¹ p ] = 0.

Table II step 5 gives J_2 the skew form J_2 = a(q) (pᵀ M_d⁻¹ G) W with
W = [0 1; −1 0] and an unknown scalar coefficient a. The left side is then a
quadratic form pᵀ S(a) p, and S, ½ of its Hessian in p, is affine in a: each
of its three distinct entries gives one linear equation e₀ + a e₁ = 0. We
solve the p₁² one, whose coefficient −4 ((M_d⁻¹ G)₁)² is nonzero wherever M_d is
invertible (checks.check_j2_coefficient measures its margin). The other
two equations then hold only if the design is consistent, which is exactly
what ``res_kinetic`` checks: a wrong M_d is refused there.

One equation instead of a least-squares fit of all three keeps the per-step
graph short (iida_step: 291 CasADi instructions against 365).
"""

from __future__ import annotations

import casadi as ca


def kinetic_coefficients(q: ca.SX, p: ca.SX, M_d: ca.SX, M_d_inv: ca.SX, G: ca.SX, G_perp: ca.SX):
    """(a, e₀, e₁, J_2(a)): the symbol a, the coefficient equations of (14), and J_2 in a."""
    a = ca.SX.sym("a")
    W = ca.SX(ca.DM([[0, 1], [-1, 0]]))
    J2 = a * ca.mtimes([p.T, M_d_inv, G]) * W
    kinetic = ca.mtimes([p.T, M_d_inv, p])
    lhs = ca.mtimes(G_perp, -ca.mtimes(M_d, ca.gradient(kinetic, q)) + 2 * ca.mtimes([J2, M_d_inv, p]))
    S2, _ = ca.hessian(lhs, p)  # = 2 S(a), free of p since lhs is quadratic in p
    e = ca.vertcat(S2[0, 0], S2[0, 1], S2[1, 1])
    if ca.depends_on(e, p) or ca.depends_on(ca.jacobian(e, a), a):
        raise AssertionError("kinetic PDE (14) is not a quadratic form in p, affine in a")
    e0 = ca.substitute(e, a, 0)
    e1 = ca.jacobian(e, a)
    return a, e0, e1, J2


def derive_j2(q: ca.SX, p: ca.SX, M_d: ca.SX, M_d_inv: ca.SX, G: ca.SX, G_perp: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Return (J_2, a, e₁) solving the p₁² coefficient equation of (14) for a."""
    a, e0, e1, J2 = kinetic_coefficients(q, p, M_d, M_d_inv, G, G_perp)
    a_sol = -e0[0] / e1[0]
    return ca.substitute(J2, a, a_sol), a_sol, e1
