"""The cart-pole's design against the closed forms of docs/math/uips.md, typed here independently."""

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from conftest import eval_expr, param_sets, points
from idapbc_design import checks, core
from idapbc_design.systems import uips

N = 1500


@pytest.fixture(scope="module")
def design(designs):
    return designs["uips"]


def spec(pts, p):
    """docs/math/uips.md sections 1, 3, 4, written out with numpy."""
    x, th, xd, thd = (pts[n] for n in ("x", "theta", "x_dot", "theta_dot"))
    c, s = np.cos(th), np.sin(th)
    k, l, P, g = p["k"], p["l"], p["P"], p["g"]
    out = {}
    out["M_d"] = np.stack([np.stack([k * c, k / (2 * l) * c**2], -1),
                           np.stack([k / (2 * l) * c**2, k / (3 * l**2) * c**3], -1)], -2)
    out["z"] = x - 3 * l * np.log(1 / c + np.tan(th))
    out["V_d"] = 3 * g * l / k * (1 / c**2 - 1) + P / 2 * out["z"] ** 2
    Minv = np.linalg.inv(out["M_d"])
    pv = np.stack([xd, thd], -1)
    G = np.stack([np.ones_like(c), c / l], -1)
    a = k**2 / (12 * l**2) * s * c**3
    scal = a * np.einsum("ni,nij,nj->n", pv, Minv, G)
    out["J2"] = scal[:, None, None] * np.array([[0.0, 1.0], [-1.0, 0.0]])
    out["a"], out["Minv"] = a, Minv
    return out


@pytest.mark.parametrize("i", range(2))
def test_derived_j2_equals_the_closed_form_of_table2_step5(design, i):
    params = param_sets(design)[i]
    pts = points(design, N, 11)
    ref = spec(pts, params)
    qp = ("x", "theta", "x_dot", "theta_dot")
    j2 = eval_expr(design, design.ex["J2"], qp, pts, params)
    scale = np.abs(ref["J2"]).max(axis=(1, 2))
    rel = np.abs(j2 - ref["J2"]).max(axis=(1, 2)) / np.maximum(scale, 1e-12)
    assert rel.max() < 1e-9, rel.max()
    # The solve kept a, dropped b (it vanishes identically), and a is the spec's a(θ).
    assert design.j2_kept == (True, False) and design.j2_solve.pivot == 0
    a = eval_expr(design, design.ex["j2_a"], ("x", "theta"), pts, params)[:, 0, 0]
    np.testing.assert_allclose(a, ref["a"], rtol=1e-9, atol=1e-12 * np.abs(ref["a"]).max())


@pytest.mark.parametrize("i", range(2))
def test_inertia_potential_and_z_equal_the_spec(design, i):
    params = param_sets(design)[i]
    pts = points(design, N, 12)
    ref = spec(pts, params)
    q = ("x", "theta")
    np.testing.assert_allclose(eval_expr(design, design.ex["M_d"], q, pts, params), ref["M_d"], rtol=1e-13)
    z = design.designed.z  # the engine's z of Table II step 4
    np.testing.assert_allclose(eval_expr(design, z, q, pts, params)[:, 0, 0], ref["z"], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(eval_expr(design, design.ex["V_d"], q, pts, params)[:, 0, 0], ref["V_d"],
                               rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(eval_expr(design, design.ex["M_d_inv"], q, pts, params), ref["Minv"], rtol=1e-9)


def test_plant_identity_and_the_plant_function(design):
    """f2 − (cos θ / l) f1 = (g/l) sin θ − (b2/(m l²)) θ̇; the core's plant is (9)."""
    params = param_sets(design)[0]
    pts = points(design, N, 14)
    qp = ("x", "theta", "x_dot", "theta_dot")
    f1, f2, g1, g2 = (eval_expr(design, e, qp, pts, params)[:, 0, 0]
                      for e in (dict(design.fn("f1").outputs)["f1"], dict(design.fn("f2").outputs)["f2"],
                                dict(design.fn("g1").outputs)["g1"], dict(design.fn("g2").outputs)["g2"]))
    g, l, m, b2 = (params[n] for n in ("g", "l", "m", "b2"))
    th = pts["theta"]
    np.testing.assert_allclose(f2 - np.cos(th) / l * f1, g / l * np.sin(th) - b2 / (m * l**2) * pts["theta_dot"],
                               rtol=1e-10, atol=1e-10)
    f, gv, gd = (eval_expr(design, e, qp, pts, params)[:, :, 0] for _, e in design.fn("plant").outputs)
    gdist = eval_expr(design, design.ex["g_d"], qp, pts, params)[:, 0, 0]
    np.testing.assert_allclose(f, np.stack([f1, f2], -1), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(gv, np.stack([g1, g2], -1), rtol=1e-12)
    np.testing.assert_allclose(gd, -np.stack([gdist, np.cos(th) / l * gdist], -1), rtol=1e-12)


def declared(change):
    """The cart-pole with its derived M_d and Ω_d declared, then changed by ``change(m, s)``."""
    system = uips.SYSTEM

    def model(s, **options):
        m = core.as_declared(system, s, system.model(s, **options))
        return change(m, s)

    return replace(system, model=model)


def wrong_inertia(m, s):
    """Table II's M_d with the off-diagonal k/(2l) changed to k/(2.2 l)."""
    c, k, l = ca.cos(s["theta"]), s["k"], s["l"]
    m12 = k / (2.2 * l) * c**2
    return replace(m, M_d=ca.blockcat([[k * c, m12], [m12, k / (3 * l**2) * c**3]]))


def wrong_potential(m, s):
    """Ω_d with 3 l in z replaced by 2 l: breaks the potential PDE (15)."""
    g, l, k, P, x, theta = (s[n] for n in ("g", "l", "k", "P", "x", "theta"))
    z = x - 2 * l * ca.log(1 / ca.cos(theta) + ca.tan(theta))
    return replace(m, V_d=3 * g * l / k * (1 / ca.cos(theta) ** 2 - 1) + P / 2 * z**2)


def test_wrong_inertia_fails_the_kinetic_pde_itself():
    """With the inertia ODE out of the list, (14) alone still refuses the wrong M_d."""
    design = core.build(declared(wrong_inertia))
    design.functions = [f for f in design.functions if f.name == "res_kinetic"]
    with pytest.raises(checks.DesignError, match=r"res_kinetic \(14\)"):
        checks.check_residuals(design, points=300)


def test_wrong_potential_is_refused_by_name():
    design = core.build(declared(wrong_potential))
    with pytest.raises(checks.DesignError, match=r"res_potential \(15\)"):
        checks.check_residuals(design, points=300)


def test_closed_form_gradient_is_checked_against_ad():
    """The core writes ∇_θ of the kinetic energy through the inertia ODE; with an M_d that does
    not satisfy it, check_gradient refuses (the gradient is not SX's AD gradient of H_d)."""
    checks.check_gradient(core.build(uips.SYSTEM), points=300)
    with pytest.raises(checks.DesignError, match=r"grad_H_d \(17\)"):
        checks.check_gradient(core.build(declared(wrong_inertia)), points=300)


def test_predictions_are_21_and_remark_6(design):
    params = param_sets(design)[0]
    out = dict(design.fn("predictions").outputs)
    pts = {"d": np.array([0.1])}
    g_d0 = 1 / (params["M"] + params["J"] / params["r"])
    x_ida = eval_expr(design, out["x_ida"], ("d",), pts, params)[0, :, 0]
    np.testing.assert_allclose(x_ida, [2 * g_d0 * 0.1 / (params["P"] * params["k"]), 0, 0, 0], rtol=1e-14)
    zeta = eval_expr(design, out["zeta_star"], ("d",), pts, params)[0, 0, 0]
    assert zeta == pytest.approx(0.1 / (params["c1"] * params["c3"]), rel=1e-14)
    v = eval_expr(design, out["v_star"], ("d",), pts, params)[0, 0, 0]
    assert v == pytest.approx(params["R"] / params["kt"] * 0.1, rel=1e-12)  # v* = d/(kt/R)
