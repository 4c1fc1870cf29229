"""J_2 derived from the kinetic matching PDE (14), never typed in.

With M_t = I, (14) reads, for every p,

    G⊥ [ −M_d ∇_q(pᵀ M_d⁻¹ p) + 2 J_2 M_d⁻¹ p ] = 0.

Table II step 5 gives J_2 the skew form J_2 = a(q) (pᵀ M_d⁻¹ G) W with
W = [0 1; −1 0] and an unknown scalar coefficient a. The left side is then a
quadratic form in p, and so in y = M_d⁻¹ p (M_d is invertible on the domain,
and symmetric, so p = M_d y, pᵀ M_d⁻¹ G = yᵀ G, and by ∂(M_d⁻¹) = −M_d⁻¹ (∂M_d) M_d⁻¹,
∂(pᵀ M_d⁻¹ p)/∂q_i = −yᵀ (∂M_d/∂q_i) y). S, ½ of its Hessian in y, is affine in a: each
of its three distinct entries gives one linear equation e₀ + a e₁ = 0. We solve
the y₁² one, whose coefficient is −4 G₁² = −4 (checks.check_j2_coefficient measures
its margin). The other two equations then hold only if the design is consistent,
which is exactly what ``res_kinetic`` checks, in p: a wrong M_d is refused there.

Working in y rather than p keeps M_d⁻¹ (an adjugate over a determinant, whose
quotients SX cannot cancel) out of the coefficient: one equation in y gives
a(θ) in a handful of operations, where the p₁² equation gave a rational
expression of some fifty.
"""

from __future__ import annotations

import casadi as ca


def kinetic_coefficients(q: ca.SX, p: ca.SX, M_d: ca.SX, M_d_inv: ca.SX, G: ca.SX, G_perp: ca.SX):
    """(a, e₀, e₁, J_2(a)): the symbol a, the coefficient equations of (14) in y = M_d⁻¹ p, and J_2 in a."""
    if not all(ca.is_equal(M_d[i, j], M_d[j, i], 2) for i in range(2) for j in range(2)):
        raise AssertionError("M_d is not symmetric")
    a = ca.SX.sym("a")
    y = ca.SX.sym("y", 2)
    W = ca.SX(ca.DM([[0, 1], [-1, 0]]))
    dM = [ca.reshape(ca.jacobian(ca.vec(M_d), q[i]), 2, 2) for i in range(2)]
    grad_kin = ca.vertcat(*[-ca.mtimes([y.T, dM[i], y]) for i in range(2)])  # ∇_q(pᵀ M_d⁻¹ p) at p = M_d y
    J2_y = a * ca.mtimes(y.T, G) * W  # J_2 at p = M_d y
    lhs = ca.mtimes(G_perp, -ca.mtimes(M_d, grad_kin) + 2 * ca.mtimes(J2_y, y))
    S2, _ = ca.hessian(lhs, y)  # = 2 S(a), free of y since lhs is quadratic in y
    e = ca.vertcat(S2[0, 0], S2[0, 1], S2[1, 1])
    if ca.depends_on(e, y) or ca.depends_on(ca.jacobian(e, a), a):
        raise AssertionError("kinetic PDE (14) is not a quadratic form in p, affine in a")
    e0 = ca.substitute(e, a, 0)
    e1 = ca.jacobian(e, a)
    J2 = a * ca.mtimes([p.T, M_d_inv, G]) * W
    return a, e0, e1, J2


def derive_j2(q: ca.SX, p: ca.SX, M_d: ca.SX, M_d_inv: ca.SX, G: ca.SX, G_perp: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Return (J_2, a, e₁) solving the y₁² coefficient equation of (14) for a."""
    a, e0, e1, J2 = kinetic_coefficients(q, p, M_d, M_d_inv, G, G_perp)
    a_sol = -e0[0] / e1[0]
    return ca.substitute(J2, a, a_sol), a_sol, e1
