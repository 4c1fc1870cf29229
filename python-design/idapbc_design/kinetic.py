"""J_2 derived from the kinetic matching PDE (14), never typed in (docs/math/general.md).

For two coordinates J_2 = j W with W = [0 1; −1 0] and j linear in p. In y = M_d⁻¹ p
(M_d symmetric and invertible on the domain, so p = M_d y) the left side of (14),

    G⊥ [ ∇_q(pᵀ M⁻¹ p) − M_d M⁻¹ ∇_q(pᵀ M_d⁻¹ p) + 2 J_2 M_d⁻¹ p ],

is a quadratic form in y, with ∇_q(pᵀ M_d⁻¹ p)_i = −yᵀ (∂M_d/∂q_i) y and
2 J_2 M_d⁻¹ p = 2 j W y. Its three coefficients (y₁², y₁y₂, y₂²) must vanish.

Since G⊥ G = 0, w = (G⊥ W)ᵀ is parallel to G. With the ansatz j = (a G + b e_o)ᵀ y, where
the pivot k is the coordinate on which |G_k| stays away from 0 over the domain and o is the
other one, the y_k² equation holds a alone, with a coefficient ∝ G_k², the y₁y₂ equation
then gives b, and the y_o² equation is left over: it is not solved for, so it is exactly
what ``res_kinetic`` still has to show to vanish. A wrong M_d is refused there.

Working in y rather than p keeps M_d⁻¹ (an adjugate over a determinant, whose quotients SX
cannot cancel) out of the coefficients: a and b take a handful of operations.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

W = ca.DM([[0, 1], [-1, 0]])


def is_zero(e) -> bool:
    """Whether an SX expression is structurally zero (CasADi's simplifications included)."""
    return ca.SX(e).is_zero()


@dataclass
class KineticSolve:
    """The symbolic solution of (14) for j = a (Gᵀy) + b y_o, before simplification."""

    pivot: int  # k: the y_k² equation gives a
    other: int  # o
    a: ca.SX
    b: ca.SX
    coefficient: ca.SX  # the coefficient of a in the y_k² equation (never 0 on the domain)
    b_terms: tuple[ca.SX, ca.SX]  # b = −(t₀ + t₁)/c: the two terms that must cancel if b ≡ 0


def jacobians(M: ca.SX, q: ca.SX) -> list[ca.SX]:
    """∂M/∂q_i for each coordinate, as 2×2 matrices."""
    return [ca.reshape(ca.jacobian(ca.vec(M), q[i]), 2, 2) for i in range(q.numel())]


def solve(q: ca.SX, M_inv: ca.SX, M_d: ca.SX, G: ca.SX, G_perp: ca.SX, pivot: int) -> KineticSolve:
    """Solve the y_k² and y₁y₂ coefficient equations of (14) for a and b (k = ``pivot``)."""
    if not all(ca.is_equal(M_d[i, j], M_d[j, i], 2) for i in range(2) for j in range(2)):
        raise AssertionError("M_d is not symmetric")
    other = 1 - pivot
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    ab = ca.vertcat(a, b)
    y = ca.SX.sym("y", 2)
    p = ca.mtimes(M_d, y)
    dM_inv = jacobians(M_inv, q)
    dM_d = jacobians(M_d, q)
    grad_kin = ca.vertcat(*[ca.mtimes([p.T, dM_inv[i], p]) for i in range(2)])  # ∇_q(pᵀ M⁻¹ p)
    grad_kin_d = ca.vertcat(*[-ca.mtimes([y.T, dM_d[i], y]) for i in range(2)])  # ∇_q(pᵀ M_d⁻¹ p)
    J2_y = (a * ca.mtimes(y.T, G) + b * y[other]) * W
    lhs = ca.mtimes(G_perp, grad_kin - ca.mtimes(ca.mtimes(M_d, M_inv), grad_kin_d) + 2 * ca.mtimes(J2_y, y))
    S2, _ = ca.hessian(lhs, y)  # = 2 S, free of y since lhs is quadratic in y
    e = ca.vertcat(S2[0, 0], S2[0, 1], S2[1, 1])
    jac = ca.jacobian(e, ab)
    if ca.depends_on(e, y) or ca.depends_on(jac, ab):
        raise AssertionError("kinetic PDE (14) is not a quadratic form in p, affine in (a, b)")
    e0 = ca.substitute(e, ab, ca.DM.zeros(2, 1))
    k = 0 if pivot == 0 else 2  # the y_k² entry of e
    if not is_zero(jac[k, 1]):
        raise AssertionError("the y_k² equation of (14) depends on b")
    coefficient = jac[k, 0]
    a_sol = -e0[k] / coefficient
    t0, t1 = e0[1], a_sol * jac[1, 0]
    b_sol = -(t0 + t1) / jac[1, 1]
    return KineticSolve(pivot, other, a_sol, b_sol, coefficient, (t0, t1))


def j2(a: ca.SX | None, b: ca.SX | None, M_d_inv: ca.SX, G: ca.SX, P: ca.SX, other: int) -> ca.SX:
    """J_2 = (a pᵀ M_d⁻¹ G + b (M_d⁻¹ p)_o) W, leaving out a component that is None."""
    if a is None and b is None:
        return ca.SX(2, 2)
    if b is None:
        return a * ca.mtimes([P.T, M_d_inv, G]) * W
    y_o = ca.mtimes(M_d_inv, P)[other]
    if a is None:
        return b * y_o * W
    return (a * ca.mtimes([P.T, M_d_inv, G]) + b * y_o) * W
