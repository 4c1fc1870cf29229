"""The design core, on every registered system: every check of the general spec's section 5
passes, the law equals its expanded form, and a wrong design is refused by name."""

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from conftest import REGISTRY, SYSTEMS, eval_expr, param_sets, points
from idapbc_design import checks, core
from idapbc_design.system import Model

N = 1000


@pytest.mark.parametrize("name", SYSTEMS)
def test_every_check_passes_with_margin(designs, name):
    reports = checks.run_all(designs[name], points=500)
    residuals = [r for r in reports if r.name.startswith("res_")]
    assert {r.name for r in residuals} >= {"res_kinetic", "res_potential", "res_matching"}
    assert all(r.max_rel < 1e-11 for r in residuals), [r.line() for r in residuals]


@pytest.mark.parametrize("name", SYSTEMS)
def test_zeta_dot_and_u_es_equal_the_expanded_general_form(designs, name):
    """(13) and (25) of docs/math/general.md, written out with numpy from M, M_d, J_2, G, D."""
    d = designs[name]
    s, ex = d.s, d.ex
    qp = s.names["q"] + s.names["q_dot"]
    qpz = qp + s.names["zeta"]
    for params in param_sets(d):
        pts = points(d, N, 13)
        e = {k: eval_expr(d, ex[k], qpz, pts, params)
             for k in ("M", "M_d", "M_d_inv", "J2", "G", "D", "g_d", "grad_H_d", "grad_q_H", "u_es", "zeta_dot")}
        qd = np.stack([pts[n] for n in s.names["q_dot"]], -1)
        p = np.einsum("nij,nj->ni", e["M"], qd)
        Minv = np.linalg.inv(e["M"])
        y = np.einsum("nij,nj->ni", e["M_d_inv"], p)
        G = e["G"][:, :, 0]
        gq = e["grad_H_d"][:, 0:2, 0]
        MdMinv = e["M_d"] @ Minv
        inner_es = e["grad_q_H"][:, :, 0] - np.einsum("nij,nj->ni", MdMinv, gq) + np.einsum("nij,nj->ni", e["J2"], y)
        u_es = np.einsum("ni,ni->n", G, inner_es) / np.einsum("ni,ni->n", G, G)
        np.testing.assert_allclose(e["u_es"][:, 0, 0], u_es, rtol=1e-9, atol=1e-9 * np.abs(u_es).max())
        # (dG/dt)ᵀ p by a central difference of G along q̇.
        q = np.stack([pts[n] for n in s.names["q"]], -1)
        h = 1e-6
        shifted = [{**pts, **{n: q[:, i] + sgn * h * qd[:, i] for i, n in enumerate(s.names["q"])}}
                   for sgn in (1, -1)]
        Gp, Gm = (eval_expr(d, ex["G"], qpz, sp, params)[:, :, 0] for sp in shifted)
        Gdot_p = np.einsum("ni,ni->n", (Gp - Gm) / (2 * h), p)
        kvh, c1, c2 = params["K_v_hat"], params["c1"], params["c2"]
        D = e["D"]
        lower = (-np.einsum("nij,nj->ni", MdMinv, gq)
                 + np.einsum("nij,nj->ni", e["J2"] - kvh * np.einsum("ni,nj->nij", G, G) - D @ Minv @ e["M_d"], y))
        expanded = (c2 * np.einsum("ni,ni->n", G, lower) - c1 * e["g_d"][:, 0, 0] * np.einsum("ni,ni->n", G, y)
                    + c2 * Gdot_p)
        got = e["zeta_dot"][:, 0, 0]
        np.testing.assert_allclose(got, expanded, rtol=1e-6, atol=1e-7 * np.abs(expanded).max())


def doctored(system, factor=1.1):
    """The same system with the off-diagonal of its derived M_d scaled and declared: a design
    that cannot match."""
    def model(s, **options) -> Model:
        m = core.as_declared(system, s, system.model(s, **options))
        return replace(m, M_d=m.M_d * ca.DM([[1, factor], [factor, 1]]))
    # A declared design declares its domains: the engine's, where it computed one.
    return replace(core.build(system).system, model=model)


@pytest.mark.parametrize("name", SYSTEMS)
def test_a_wrong_inertia_is_refused_by_the_name_of_a_residual(name):
    design = core.build(doctored(REGISTRY[name]))
    with pytest.raises(checks.DesignError) as e:
        checks.check_residuals(design, points=300)
    rep = e.value.report
    assert rep.name in ("res_kinetic", "res_potential", "res_inertia", "res_matching")
    msg = str(e.value)
    assert rep.name in msg and rep.equation in msg and "=" in msg


def test_j2_set_to_zero_is_refused_unless_zero_is_the_solution(designs):
    """J_2 = 0 fails (14) wherever the derivation gives a J_2 that is not identically zero
    (the cart-pole, the rotary pendulum, the robot), and passes where it is zero (the
    inertia-wheel pendulum, whose M and M_d are constant). Which is which is read from each
    system's derived J_2, not listed here."""
    zero_somewhere = False
    for name in SYSTEMS:
        derived = designs[name].ex["J2"]
        is_zero = all(ca.is_equal(derived[i, j], 0) or derived[i, j].is_zero()
                      for i in range(derived.shape[0]) for j in range(derived.shape[1]))
        zero_somewhere |= is_zero
        design = core.build(REGISTRY[name], derive_j2=False)
        if is_zero:
            checks.check_residuals(design, points=300)
            continue
        with pytest.raises(checks.DesignError, match=r"res_kinetic \(14\)"):
            checks.check_residuals(design, points=300)
    # Not vacuous: a shipped system has J_2 = 0 as its solution.
    assert zero_somewhere


@pytest.mark.parametrize("name", SYSTEMS)
def test_the_derived_j2_is_skew_and_linear_in_p(designs, name):
    d = designs[name]
    qp = d.s.names["q"] + d.s.names["q_dot"]
    pts = points(d, 200, 3)
    params = param_sets(d)[0]
    j = eval_expr(d, d.ex["J2"], qp, pts, params)
    np.testing.assert_allclose(j, -np.transpose(j, (0, 2, 1)), atol=1e-15)
    twice = {**pts, **{n: 2 * pts[n] for n in d.s.names["q_dot"]}}
    np.testing.assert_allclose(eval_expr(d, d.ex["J2"], qp, twice, params), 2 * j, rtol=1e-12, atol=1e-300)
