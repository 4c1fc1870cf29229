"""The two-wheeled robot's design against the closed forms of docs/math/nxt.md section 2, typed
here independently with numpy: γ = (C M12, −g_g), M_d, z, V_d at many ψ and for perturbed
parameters; the plain IDA-PBC equilibrium φ* = −d/(P β₀) and Remark 6; the M_d > 0 domain."""

import numpy as np
import pytest

from conftest import eval_expr, param_sets
from idapbc_design import sampling

PSI = np.linspace(-1.0, 1.0, 201)


@pytest.fixture(scope="module")
def design(designs):
    return designs["nxt"]


def spec(p, psi):
    """Section 1 and 2 of docs/math/nxt.md, from Yamamoto's parameters: M's entries, γ, M_d,
    the shift Z(ψ) of z = φ + Z(ψ), and the part of V_d that depends on ψ alone."""
    m, R, Mb, H, J_m, n, g = (p[k] for k in ("m", "R", "M", "H", "J_m", "n", "g"))
    g_g, C, a = p["g_g"], p["C"], p["a"]
    J_w, L = m * R**2 / 2, H / 2
    J_psi = Mb * L**2 / 3
    E11 = (2 * m + Mb) * R**2 + 2 * J_w + 2 * n**2 * J_m
    E12 = Mb * L * R * np.cos(psi) - 2 * n**2 * J_m
    E22 = Mb * L**2 + J_psi + 2 * n**2 * J_m
    M11, M12, M22 = E11 + 0 * psi, E11 + E12, E11 + 2 * E12 + E22
    gamma = np.stack([C * M12, -g_g + 0 * psi], axis=-1)
    Md = np.empty(psi.shape + (2, 2))
    Md[..., 0, 0] = a
    Md[..., 0, 1] = Md[..., 1, 0] = M12 * (C * M11 - g_g)
    Md[..., 1, 1] = C * M12**2 - g_g * M22
    c0 = (2 * m + Mb) * R**2 + 2 * J_w
    Z = C / g_g * (c0 * psi + Mb * L * R * np.sin(psi))
    Vpsi = Mb * g * L / g_g * (1 - np.cos(psi))
    Mm = np.empty(psi.shape + (2, 2))
    Mm[..., 0, 0], Mm[..., 0, 1], Mm[..., 1, 0], Mm[..., 1, 1] = M11, M12, M12, M22
    return Mm, gamma, Md, Z, Vpsi


def q_pts(phi, psi):
    return {"phi": np.full_like(psi, phi), "psi": psi}


def test_gamma_and_md_are_section_2(design):
    for p in param_sets(design):
        Mm, gamma, Md, _, _ = spec(p, PSI)
        M = eval_expr(design, dict(design.fn("M").outputs)["M"], ("phi", "psi"), q_pts(0.3, PSI), p)
        M_d = eval_expr(design, dict(design.fn("M_d").outputs)["M_d"], ("phi", "psi"), q_pts(0.3, PSI), p)
        np.testing.assert_allclose(M, Mm, rtol=1e-13, atol=0)
        np.testing.assert_allclose(M_d, Md, rtol=1e-10, atol=1e-12 * np.abs(Md).max())
        # γ = M⁻¹ M_d G⊥ᵀ, G⊥ = (0, 1): the design's, read back through its own M and M_d.
        g = np.linalg.solve(M, M_d[..., :, 1:2])[..., 0]
        np.testing.assert_allclose(g, gamma, rtol=1e-9, atol=1e-12 * np.abs(gamma).max())


def test_z_and_v_d_are_section_2(design):
    """∇_φ V_d = P z (at rest H_d's φ-gradient is V_d's), and V_d − (P/2) z² is the ψ part."""
    grad = dict(design.fn("grad_H_d").outputs)["grad_H_d"]
    vd = dict(design.fn("V_d").outputs)["V_d"]
    qp = ("phi", "psi", "phi_dot", "psi_dot")
    for p in param_sets(design):
        _, _, _, Z, Vpsi = spec(p, PSI)
        for phi in (-3.0, 0.0, 0.7):
            pts = {**q_pts(phi, PSI), "phi_dot": 0 * PSI, "psi_dot": 0 * PSI}
            z = eval_expr(design, grad, qp, pts, p)[:, 0, 0] / p["P"]
            np.testing.assert_allclose(z, phi + Z, rtol=1e-10, atol=1e-12 * np.abs(Z).max())
            v = eval_expr(design, vd, ("phi", "psi"), q_pts(phi, PSI), p)[:, 0, 0]
            want = Vpsi + p["P"] / 2 * (phi + Z) ** 2
            np.testing.assert_allclose(v, want, rtol=1e-10, atol=1e-13 * np.abs(want).max())


def test_predictions(design):
    fn = design.fn("predictions")
    ds = np.array([-0.1, -0.02, 0.0, 0.02, 0.0473841554559043])
    for p in param_sets(design):
        Mm, _, Md, _, _ = spec(p, np.zeros(1))
        # β₀ = e₁ᵀ M_d M⁻¹ (1, C M12(0)/g_g)ᵀ at ψ = 0; φ* = θ* = −d/(P β₀).
        beta0 = (Md[0] @ np.linalg.inv(Mm[0]) @ np.array([1.0, p["C"] * Mm[0, 0, 1] / p["g_g"]]))[0]
        out = dict(zip([n for n, _ in fn.outputs],
                       sampling.evaluate(design.system, design.s, ("d",), [e for _, e in fn.outputs],
                                         {"d": ds}, p)))
        x = out["x_ida"][:, :, 0]
        np.testing.assert_allclose(x[:, 0], -ds / (p["P"] * beta0), rtol=1e-12, atol=1e-300)
        assert np.all(x[:, 1:] == 0)
        assert np.all(out["x_iida"] == 0)
        alpha = p["n"] * p["K_t"] / p["R_m"]
        np.testing.assert_allclose(out["zeta_star"][:, 0, 0], ds / (p["c1"] * p["c3"]), rtol=1e-14)
        np.testing.assert_allclose(out["u_star"][:, 0, 0], ds, rtol=1e-15)
        np.testing.assert_allclose(out["v_star"][:, 0, 0], ds / (2 * alpha), rtol=1e-14)
    # At the defaults: β₀ = −15.447, φ* = 12.948 d (0.2590 rad under nxt-cs2's d = 0.02 N m).
    p = param_sets(design)[0]
    x = sampling.evaluate(design.system, design.s, ("d",), [dict(fn.outputs)["x_ida"]], {"d": np.array([0.02])}, p)
    assert abs(x[0][0, 0, 0] - 0.25895) < 1e-4


def test_md_positive_on_the_domain_with_the_margin_and_not_far_beyond(design):
    p = param_sets(design)[0]
    fn = dict(design.fn("M_d").outputs)["M_d"]

    def min_eig(psi):
        return np.linalg.eigvalsh(eval_expr(design, fn, ("phi", "psi"), q_pts(0.0, psi), p))[:, 0]

    lam0 = min_eig(np.zeros(1))[0]
    lo, hi = next(i.domain for i in design.system.inputs if i.name == "psi")
    inside = min_eig(np.linspace(lo, hi, 2001))
    assert np.all(inside >= 0.05 * lam0)  # constructive.md §5's margin
    # det M_d = 0 at |ψ| = 1.0286: M_d > 0 fails just past the domain, on both sides.
    assert np.all(min_eig(np.array([-1.03, 1.03])) < 0)
    assert np.all(min_eig(np.array([-1.028, 1.028])) > 0)


def test_the_domain_of_psi_is_computed_and_bounded_by_md_positive(design):
    """The module declares none: the engine's interval ends where det M_d = 0 (|ψ| = 1.02855),
    and it writes the 5 % margin interval rounded inwards (constructive.md §5)."""
    psi = next(i for i in design.system.inputs if i.name == "psi")
    assert design.domain_source == "computed"
    assert psi.guarded and psi.domain == (-0.99, 0.99)
    lo, hi = design.interval.strict()
    assert design.interval.hi.condition == "M_d > 0" and abs(hi - 1.028552) < 1e-6 and lo == -hi
    assert [i.name for i in design.system.inputs if i.guarded] == ["psi"]
    assert design.j2_kept == (True, True) and design.j2_solve.pivot == 0
