"""J_2 derived from the kinetic matching PDE (14), never typed in.

With M_t = I, (14) reads, for every p,

    G⊥ [ −M_d ∇_q(pᵀ M_d⁻¹ p) + 2 J_2 M_d⁻¹ p ] = 0.

We take the standard skew ansatz J_2 = (pᵀ M_d⁻¹ α(q)) W, W = [0 1; −1 0],
with an unknown α ∈ R² (the spec's form has α = a(θ) G; we do not assume it).
The left side is then a quadratic form pᵀ S(α) p whose symmetric matrix S,
½ of the Hessian in p, is affine in α. Its three distinct entries must vanish:
three linear equations E α = −e₀ in two unknowns. They are consistent for a
correct M_d, so the normal equations EᵀE α = −Eᵀ e₀ give the exact solution
(EᵀE is invertible whenever E has full column rank, as it has on the domain).
Whether the third equation holds too is what ``res_kinetic`` checks.
"""

from __future__ import annotations

import casadi as ca


def derive_j2(q: ca.SX, p: ca.SX, M_d: ca.SX, M_d_inv: ca.SX, G_perp: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Return (J_2, α) solving (14) for the skew coefficient."""
    alpha = ca.SX.sym("alpha", 2)
    W = ca.SX(ca.DM([[0, 1], [-1, 0]]))
    j = ca.mtimes([p.T, M_d_inv, alpha])
    J2 = j * W
    kinetic = ca.mtimes([p.T, M_d_inv, p])
    lhs = ca.mtimes(G_perp, -ca.mtimes(M_d, ca.gradient(kinetic, q)) + 2 * ca.mtimes([J2, M_d_inv, p]))
    S2, _ = ca.hessian(lhs, p)  # = 2 S(α), free of p since lhs is quadratic in p
    e = ca.vertcat(S2[0, 0], S2[0, 1], S2[1, 1])
    E = ca.jacobian(e, alpha)
    if ca.depends_on(E, alpha) or ca.depends_on(e, p):
        raise AssertionError("kinetic PDE (14) is not a quadratic form in p, affine in α")
    e0 = ca.substitute(e, alpha, ca.DM.zeros(2, 1))
    a_sol = _solve2(ca.mtimes(E.T, E), -ca.mtimes(E.T, e0))
    return ca.substitute(J2, alpha, a_sol), a_sol


def _solve2(A: ca.SX, b: ca.SX) -> ca.SX:
    """Solve a symmetric 2×2 system by Cramer's rule (short, branch-free)."""
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return ca.vertcat(A[1, 1] * b[0] - A[0, 1] * b[1], A[0, 0] * b[1] - A[1, 0] * b[0]) / det
