"""A wrong design is refused, by the name and equation of the residual that catches it."""

import casadi as ca
import pytest

from idapbc_design import checks, uips


def wrong_inertia(theta, k, l):
    """Table II's M_d with the off-diagonal k/(2l) changed to k/(2.2 l)."""
    c = ca.cos(theta)
    m12 = k / (2.2 * l) * c**2
    return ca.blockcat([[k * c, m12], [m12, k / (3 * l**2) * c**3]])


def wrong_potential(x, theta, s):
    """Ω_d with 3 l in z replaced by 2 l: breaks the potential PDE (15)."""
    g, l, k, P = s["g"], s["l"], s["k"], s["P"]
    z = x - 2 * l * ca.log(1 / ca.cos(theta) + ca.tan(theta))
    return 3 * g * l / k * (1 / ca.cos(theta) ** 2 - 1) + P / 2 * z**2


def test_wrong_inertia_is_refused_by_name():
    design = uips.build(inertia=wrong_inertia)
    with pytest.raises(checks.DesignError) as e:
        checks.check_residuals(design, points=300)
    assert e.value.report.name in ("res_kinetic", "res_potential", "res_inertia")
    msg = str(e.value)
    assert e.value.report.name in msg and e.value.report.equation in msg and "theta=" in msg


def test_wrong_inertia_fails_the_kinetic_pde_itself():
    """With the inertia ODE skipped, (14) alone still refuses the wrong M_d."""
    design = uips.build(inertia=wrong_inertia)
    design.functions = [f for f in design.functions if f.name == "res_kinetic"]
    with pytest.raises(checks.DesignError, match=r"res_kinetic \(14\)"):
        checks.check_residuals(design, points=300)


def test_wrong_potential_is_refused_by_name():
    design = uips.build(potential=wrong_potential)
    with pytest.raises(checks.DesignError, match=r"res_potential \(15\)"):
        checks.check_residuals(design, points=300)


def test_correct_design_passes_with_margin(design):
    reports = checks.check_residuals(design, points=500)
    assert {r.name for r in reports} == {"res_kinetic", "res_potential", "res_inertia", "res_matching"}
    assert all(r.max_rel < 1e-11 for r in reports), [r.line() for r in reports]


def test_closed_form_gradient_is_checked_against_ad():
    """uips.py writes ∇_θ of the kinetic energy through the inertia ODE; with an M_d that does
    not satisfy it, check_gradient refuses (the gradient is not SX's AD gradient of H_d)."""
    checks.check_gradient(uips.build(), points=300)
    with pytest.raises(checks.DesignError, match=r"grad_H_d \(17\)"):
        checks.check_gradient(uips.build(inertia=wrong_inertia), points=300)
