"""The inertia-wheel pendulum's design against docs/math/iwp.md: the engine derives the constant
M_d and J_2 = 0, V_d up to iwp.md's constant m3/γ1, and the predictions are section 3's."""

import numpy as np
import pytest

from conftest import eval_expr, param_sets, points
from idapbc_design import kinetic


@pytest.fixture(scope="module")
def design(designs):
    return designs["iwp"]


def test_j2_is_derived_as_zero(design):
    """Constant M and M_d: every coefficient of (14) is structurally 0, so a = b = 0."""
    assert design.j2_kept == (False, False)
    assert kinetic.is_zero(design.ex["J2"])
    assert kinetic.is_zero(dict(design.fn("res_kinetic").outputs)["residual"])


def test_potential_and_its_minimum(design):
    p = param_sets(design)[0]
    g1 = (p["a1"] + p["a2"]) / p["I1"]
    g2 = (p["a2"] + p["a3"]) / p["I2"]
    pts = points(design, 500, 5)
    th, phi = pts["theta"], pts["phi"]
    # The engine's V_d is zero at q* (constructive.md §3); iwp.md's differs by m3/γ1.
    ref = p["m3"] / g1 * (np.cos(th) - 1) + p["P"] / 2 * (phi - g2 / g1 * th) ** 2
    got = eval_expr(design, design.ex["V_d"], ("theta", "phi"), pts, p)[:, 0, 0]
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)
    assert g1 < 0  # a1 + a2 < 0: the origin is a minimum
    grad, hess = (eval_expr(design, e, (), {"_": np.zeros(1)}, p)[0] for _, e in
                  design.fn("equilibrium_check").outputs)
    assert np.all(grad == 0)
    assert np.linalg.det(hess) == pytest.approx(-p["P"] * p["m3"] / g1, rel=1e-12)
    v0 = eval_expr(design, design.ex["V_d"], ("theta", "phi"), {"theta": np.zeros(1), "phi": np.zeros(1)}, p)
    assert v0[0, 0, 0] == 0  # V_d(q*) = 0 by the construction


def test_predictions_are_section_3(design):
    p = param_sets(design)[0]
    out = dict(design.fn("predictions").outputs)
    pts = {"d": np.array([0.1, 0.23])}
    x_ida = eval_expr(design, out["x_ida"], ("d",), pts, p)[:, :, 0]
    det = p["a1"] * p["a3"] - p["a2"] ** 2
    phi_star = -p["I2"] * (p["a1"] + p["a2"]) * pts["d"] / (p["P"] * det)
    np.testing.assert_allclose(x_ida[:, 1], phi_star, rtol=1e-14)
    assert np.all(x_ida[:, [0, 2, 3]] == 0)
    v = eval_expr(design, out["v_star"], ("d",), pts, p)[:, 0, 0]
    np.testing.assert_allclose(v, p["R"] / p["kt"] * pts["d"], rtol=1e-14)
    u = eval_expr(design, out["u_star"], ("d",), pts, p)[:, 0, 0]
    np.testing.assert_allclose(u, pts["d"], rtol=1e-15)
