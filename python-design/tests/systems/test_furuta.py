"""The rotary pendulum's design against docs/math/furuta.md: J_2 ≠ 0 from the general
two-unknown solve equals (S₁₁/2, S₁₂), the inertia ODE holds, and M_d > 0 exactly on the
domain."""

import casadi as ca
import numpy as np
import pytest

from conftest import eval_expr, param_sets
from idapbc_design import sampling


@pytest.fixture(scope="module")
def design(designs):
    return designs["furuta"]


def test_j2_solve_gives_s11_half_and_s12(design):
    """S = M_d (dM⁻¹/dα) M_d + γ2 dM_d/dα, built here from M and M_d alone."""
    s, ex = design.s, design.ex
    al = s["alpha"]
    M, M_d = ex["M"], ex["M_d"]
    dMinv = ca.reshape(ca.jacobian(ca.vec(ca.inv(M)), al), 2, 2)
    dMd = ca.reshape(ca.jacobian(ca.vec(M_d), al), 2, 2)
    S = ca.mtimes([M_d, dMinv, M_d]) - s["g_g"] * dMd
    assert design.j2_kept == (True, True) and design.j2_solve.pivot == 0
    alphas = np.linspace(-0.45, 0.45, 19)
    pts = {"theta": np.zeros_like(alphas), "alpha": alphas}
    q = ("theta", "alpha")
    for params in param_sets(design):
        S_v = eval_expr(design, S, q, pts, params)
        a = eval_expr(design, ex["j2_a"], q, pts, params)[:, 0, 0]
        b = eval_expr(design, ex["j2_b"], q, pts, params)[:, 0, 0]
        scale = np.abs(S_v).max()
        np.testing.assert_allclose(a, S_v[:, 0, 0] / 2, rtol=1e-10, atol=1e-12 * scale)
        np.testing.assert_allclose(b, S_v[:, 0, 1], rtol=1e-10, atol=1e-12 * scale)
        # S₂₂ = 0 is the inertia ODE: the equation the solve did not use.
        assert np.abs(S_v[:, 1, 1]).max() < 1e-12 * scale


def test_md_positive_on_the_domain_only(design):
    p = param_sets(design)[0]
    fn = dict(design.fn("M_d").outputs)["M_d"]

    def min_eig(alpha):
        m = eval_expr(design, fn, ("theta", "alpha"), {"theta": np.zeros_like(alpha), "alpha": alpha}, p)
        return np.linalg.eigvalsh(m)[:, 0]

    assert np.all(min_eig(np.linspace(-0.45, 0.45, 901)) > 0)
    assert np.any(min_eig(np.linspace(0.45, 0.62, 171)) <= 0)  # and not much further


def test_z_is_the_integral_of_gamma1_over_gamma2(design):
    p = param_sets(design)[0]
    al = np.linspace(0, 0.45, 4501)
    J0 = p["Mr"] * p["Lr"] ** 2 / 12 + p["Mp"] * p["Lr"] ** 2
    Js, K = p["Mp"] * p["Lp"] ** 2 / 4, p["Mp"] * p["Lr"] * p["Lp"] / 2
    kappa = Js / (K * p["g_g"])
    g1 = np.cos(al) / (kappa * np.cos(al) ** 2 - kappa - p["A"])
    Z = np.concatenate([[0], np.cumsum((g1[1:] + g1[:-1]) / 2 * np.diff(al))]) / -p["g_g"]
    # V_d's z = θ − Z(α): at θ = 0, P/2 z² = V_d − (mgl/g_g)(1 − cos α).
    mgl = p["Mp"] * p["g"] * p["Lp"] / 2
    vd = eval_expr(design, design.ex["V_d"], ("theta", "alpha"), {"theta": np.zeros_like(al), "alpha": al}, p)
    z2 = (vd[:, 0, 0] - mgl / p["g_g"] * (1 - np.cos(al))) * 2 / p["P"]
    np.testing.assert_allclose(np.sqrt(np.maximum(z2, 0)), np.abs(Z), rtol=1e-6, atol=1e-9)
    assert J0 > 0


def test_the_checked_domain_is_the_guarded_one(design):
    alpha = next(i for i in design.system.inputs if i.name == "alpha")
    assert alpha.guarded and alpha.domain == (-0.45, 0.45)
    pts = sampling.sample(design.system, 3, 0)
    assert list(pts["alpha"]) == [-0.45, 0.45, 0.0]
