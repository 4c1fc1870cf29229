"""The emitted quantities equal the spec's closed forms, typed here independently."""

import numpy as np
import pytest

from conftest import eval_expr, param_sets, random_points
from idapbc_design import checks
from idapbc_design.uips import QP, QPZ, Q

N = 1500


def spec(pts, p):
    """Spec sections 1, 3, 4, written out with numpy."""
    x, th, xd, thd, zeta = (pts[n] for n in QPZ)
    c, s = np.cos(th), np.sin(th)
    k, l, P, g = p["k"], p["l"], p["P"], p["g"]
    out = {}
    out["M_d"] = np.stack([np.stack([k * c, k / (2 * l) * c**2], -1),
                           np.stack([k / (2 * l) * c**2, k / (3 * l**2) * c**3], -1)], -2)
    out["det_M_d"] = k**2 * c**4 / (12 * l**2)
    out["z"] = x - 3 * l * np.log(1 / c + np.tan(th))
    out["Omega_d"] = 3 * g * l / k * (1 / c**2 - 1) + P / 2 * out["z"] ** 2
    Minv = np.linalg.inv(out["M_d"])
    pv = np.stack([xd, thd], -1)
    G = np.stack([np.ones_like(c), c / l], -1)
    a = k**2 / (12 * l**2) * s * c**3
    scal = a * np.einsum("ni,nij,nj->n", pv, Minv, G)
    W = np.array([[0.0, 1.0], [-1.0, 0.0]])
    out["J2"] = scal[:, None, None] * W
    out["a"] = a
    out["Minv"], out["G"], out["pv"] = Minv, G, pv
    return out


@pytest.mark.parametrize("params", param_sets())
def test_derived_j2_equals_spec_closed_form(design, params):
    pts = random_points(N, 11)
    ref = spec(pts, params)
    j2 = eval_expr(design, design.ex["J2"], QP, pts, params)
    scale = np.abs(ref["J2"]).max(axis=(1, 2)) + 1e-300
    rel = np.abs(j2 - ref["J2"]).max(axis=(1, 2)) / np.maximum(scale, 1e-12)
    assert rel.max() < 1e-9, rel.max()
    # The coefficient solved from (14) is the spec's a(θ) = (k²/(12 l²)) sin θ cos³θ.
    a = eval_expr(design, design.ex["a_j2"], Q, pts, params)[:, 0, 0]
    np.testing.assert_allclose(a, ref["a"], rtol=1e-9, atol=1e-12 * np.abs(ref["a"]).max())


@pytest.mark.parametrize("params", param_sets())
def test_inertia_potential_and_z_equal_spec(design, params):
    pts = random_points(N, 12)
    ref = spec(pts, params)
    np.testing.assert_allclose(eval_expr(design, design.ex["M_d"], Q, pts, params), ref["M_d"], rtol=1e-13)
    np.testing.assert_allclose(eval_expr(design, design.ex["z"], Q, pts, params)[:, 0, 0], ref["z"],
                               rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(eval_expr(design, design.ex["Omega_d"], Q, pts, params)[:, 0, 0], ref["Omega_d"],
                               rtol=1e-12, atol=1e-14)
    minv = eval_expr(design, design.ex["M_d_inv"], Q, pts, params)
    np.testing.assert_allclose(minv, ref["Minv"], rtol=1e-9)


@pytest.mark.parametrize("params", param_sets())
def test_zeta_dot_equals_the_expanded_form(design, params):
    """(25) is built from ξ̂ and Ġ_c; the spec also prints it expanded."""
    pts = random_points(N, 13)
    ref = spec(pts, params)
    ex = {n: eval_expr(design, design.ex[n], QPZ, pts, params) for n in ("grad_H_d", "J2", "M_d", "g_d")}
    gq, gp = ex["grad_H_d"][:, 0:2, 0], ex["grad_H_d"][:, 2:4, 0]
    th, thd = pts["theta"], pts["theta_dot"]
    l, m, b2, c1, c2, kvh = (params[n] for n in ("l", "m", "b2", "c1", "c2", "K_v_hat"))
    G = ref["G"]
    D = np.array([[0.0, 0.0], [0.0, b2 / (m * l**2)]])
    inner = (-np.einsum("nij,nj->ni", ex["M_d"], gq)
             + np.einsum("nij,nj->ni", ex["J2"] - kvh * np.einsum("ni,nj->nij", G, G) - D @ ex["M_d"], gp))
    expanded = (c2 * np.einsum("ni,ni->n", G, inner) - c1 * ex["g_d"][:, 0, 0] * np.einsum("ni,ni->n", G, gp)
                - c2 * np.sin(th) / l * thd**2)
    got = eval_expr(design, design.ex["zeta_dot"], QPZ, pts, params)[:, 0, 0]
    np.testing.assert_allclose(got, expanded, rtol=1e-9, atol=1e-9 * np.abs(expanded).max())


def test_plant_identity(design):
    """f2 − (cos θ / l) f1 = (g/l) sin θ − (b2/(m l²)) θ̇ (spec section 1)."""
    params = checks.parameter_sets(3, 0)[0]
    pts = random_points(N, 14)
    f1 = eval_expr(design, design.ex["f1"], QP, pts, params)[:, 0, 0]
    f2 = eval_expr(design, design.ex["f2"], QP, pts, params)[:, 0, 0]
    g, l, m, b2 = (params[n] for n in ("g", "l", "m", "b2"))
    lhs = f2 - np.cos(pts["theta"]) / l * f1
    rhs = g / l * np.sin(pts["theta"]) - b2 / (m * l**2) * pts["theta_dot"]
    np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10)
