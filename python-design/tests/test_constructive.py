"""The constructive engine (docs/math/constructive.md): a model outside the class is refused by
the condition it breaks, the domain is computed (and a declared one past it refused), the
series path agrees with the closed form, and the residuals the engine proved are recorded."""

import json
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from conftest import REGISTRY, SYSTEMS, committed, eval_expr, points
from idapbc_design import checks, core, errors, export, sampling
from idapbc_design.system import K1, K2, Construction


def variant(name, change_model=None, **input_domains):
    """A registered system with its model changed by ``change_model(m, s)`` and some inputs'
    domains replaced (None: computed by the engine)."""
    system = REGISTRY[name]
    inputs = tuple(replace(i, domain=input_domains[i.name]) if i.name in input_domains else i
                   for i in system.inputs)
    if change_model is None:
        return replace(system, inputs=inputs)

    def model(s, **options):
        return change_model(system.model(s, **options), s)

    return replace(system, inputs=inputs, model=model)


# --- §1: each condition of the class, refused by name.

def test_m_that_depends_on_the_other_coordinate_is_refused():
    def change(m, s):
        return replace(m, M=m.M + 0.001 * ca.diag(ca.vertcat(ca.cos(s["phi"]), 0)))
    with pytest.raises(errors.MDependsOnOtherError, match=r"M = M\(s\).*M depends on phi"):
        core.build(variant("iwp", change))


def test_g_that_depends_on_the_other_coordinate_is_refused():
    def change(m, s):
        w = 1 + 0.1 * ca.sin(s["phi"])
        return replace(m, G=ca.vertcat(-1, w), G_perp=ca.horzcat(w, 1))
    with pytest.raises(errors.GDependsOnOtherError, match="G depends on phi"):
        core.build(variant("iwp", change))


def test_a_potential_force_that_depends_on_the_other_coordinate_is_refused():
    def change(m, s):
        return replace(m, V=m.V + 0.1 * ca.cos(s["phi"]))
    with pytest.raises(errors.PotentialDependsOnOtherError, match="G⊥∇V depends on phi"):
        core.build(variant("iwp", change))


def test_a_varying_g_with_a_varying_m_is_refused():
    def change(m, s):
        w = 0.1 * ca.sin(s["alpha"])
        return replace(m, G=ca.vertcat(1, w), G_perp=ca.horzcat(-w, 1))
    with pytest.raises(errors.GAndMVaryError, match="G and M both depend on alpha"):
        core.build(variant("furuta", change))


def test_k2_on_a_varying_m_and_k1_on_a_varying_g_are_refused():
    def k2(m, s):
        return replace(m, construction=Construction("alpha", K2(phi=ca.sin(s["alpha"]), s0=0.0,
                                                                M_d0=ca.SX.eye(2))))
    with pytest.raises(errors.ConstructionMismatchError, match="K2 needs a constant M"):
        core.build(variant("furuta", k2))

    def k1(m, s):
        return replace(m, construction=Construction("theta", K1(gamma_s=ca.SX(-1), gamma_o0=ca.SX(1),
                                                                free=ca.SX(1))))
    with pytest.raises(errors.ConstructionMismatchError, match="K1 needs a constant G"):
        core.build(variant("uips", k1))


def test_a_zero_gamma_s_is_a_construction_error():
    def change(m, s):
        return replace(m, construction=Construction("alpha", K1(gamma_s=ca.SX(0), gamma_o0=-1 / s["A"],
                                                                free=s["a"])))
    with pytest.raises(errors.ConstructionError, match="γ_s ≡ 0"):
        core.build(variant("furuta", change))


def test_a_shape_coordinate_that_is_not_a_configuration_input_is_refused():
    def change(m, s):
        return replace(m, construction=replace(m.construction, shape="alpha_dot"))
    with pytest.raises(ValueError, match="not a configuration input"):
        core.build(variant("furuta", change))


# --- §5: the domain is an output.

def test_the_furuta_domain_is_bounded_by_md_positive():
    d = core.build(REGISTRY["furuta"])
    lo, hi = d.interval.strict()
    assert d.interval.lo.condition == d.interval.hi.condition == "M_d > 0"
    assert 0.4936 < hi < 0.4938 and lo == pytest.approx(-hi, rel=1e-12)
    assert d.domain_source == "declared"  # the module restricts it to 0.45
    alpha = next(i for i in d.system.inputs if i.name == "alpha")
    assert alpha.domain == (-0.45, 0.45)


def test_a_declared_domain_past_the_interval_is_refused_with_the_condition_and_the_point():
    with pytest.raises(errors.DomainError) as e:
        core.build(variant("furuta", alpha=(-0.55, 0.55)))
    assert e.value.condition == "M_d > 0" and 0.4936 < abs(e.value.point) < 0.4938
    assert "M_d > 0 fails at alpha = " in str(e.value)


def test_without_a_declared_domain_the_engine_writes_the_margin_interval():
    d = core.build(variant("furuta", alpha=None))
    alpha = next(i for i in d.system.inputs if i.name == "alpha")
    assert d.domain_source == "computed"
    lo, hi = alpha.domain
    # Every condition keeps ≥ 5 % of its value at α = 0 up to 0.4775; rounded inwards: 0.47.
    assert 0.477 < d.interval.margin_hi < 0.478
    assert (lo, hi) == (-0.47, 0.47)
    checks.check_inertia_pd(d, points=300)
    checks.check_residuals(d, points=300)


# --- §4: closed form and series agree.

@pytest.mark.parametrize("name", SYSTEMS)
def test_the_series_path_agrees_with_the_closed_form(designs, name):
    closed = designs[name]
    numeric = core.build(REGISTRY[name], numeric=True)
    assert numeric.designed.frozen, "a series fixes the parameters it was computed for"
    assert any(i.series is not None for i in numeric.designed.items)
    qpz = closed.s.names["q"] + closed.s.names["q_dot"] + closed.s.names["zeta"]
    pts = points(closed, 2000, 21)
    params = sampling.defaults(closed.system)
    for key in ("v", "zeta_dot", "u1", "H_d", "M_d", "V_d"):
        a = eval_expr(closed, closed.ex[key], qpz, pts, params)
        b = eval_expr(numeric, numeric.ex[key], qpz, pts, params)
        scale = np.abs(a).max()
        rel = np.abs(a - b).max() / scale
        assert rel < 1e-8, (key, rel)
    for it in numeric.designed.items:
        if it.series is not None:
            assert it.series.bound <= 1e-12 and "Chebyshev series of degree" in it.series.method()


def test_a_series_design_passes_every_check_at_its_frozen_parameters():
    d = core.build(REGISTRY["furuta"], numeric=True)
    reports = checks.run_all(d, points=300)
    assert all(r.passed for r in reports)
    # The perturbed parameter sets keep the frozen ones at their defaults.
    sets = sampling.parameter_sets(d.system, 1, frozen=d.frozen)
    assert all(ps[n] == sets[0][n] for ps in sets for n in d.frozen)


# --- What the engine proved is in the JSON.

@pytest.mark.parametrize("name", SYSTEMS)
def test_the_committed_json_records_the_proved_residuals(name):
    doc = json.loads(committed(name).read_text())
    proofs = {f["name"]: f.get("identically_zero") for f in doc["functions"] if f["role"] == "residual"}
    assert proofs["res_potential"] in ("structural", "sympy")
    # Every residual of the four systems is proved, the long ones at the default parameters
    # (symbolic.PROOF_MAX_OPS); none is left to the sampled checks alone.
    assert all(p in ("structural", "sympy", "sympy_defaults") for p in proofs.values()), proofs
    assert not any("identically_zero" in f for f in doc["functions"] if f["role"] != "residual")


def test_a_doctored_residual_is_not_proved():
    d = core.build(REGISTRY["uips"])
    fn = d.fn("res_potential")
    (_, r), (_, sc) = fn.outputs
    fn.outputs = [("residual", r + 1e-3 * ca.sin(d.s["theta"])), ("scale", sc)]
    graph = export.function_graph(fn, d, export.casadi_op_names())
    assert "identically_zero" not in graph
