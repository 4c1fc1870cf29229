"""The swing-up (docs/math/swingup.md): exported where a module declares its gains, and its
pumping term moves the unactuated coordinate's energy towards E* along the model's own plant."""

import casadi as ca
import numpy as np
import pytest

from conftest import REGISTRY, SYSTEMS

from idapbc_design import core
from idapbc_design.system import Model

SWINGS = [n for n in SYSTEMS if any(p.role == "swingup" for p in REGISTRY[n].parameters)]


def test_the_pendulums_swing_up_and_the_robot_does_not():
    assert sorted(SWINGS) == ["furuta", "iwp", "uips"]


def _fn(design, name):
    fn = next(f for f in design.functions if f.name == name)
    ins = ca.vertcat(*[design.s[n] for n in fn.inputs])
    P = ca.vertcat(*design.s.param_list())
    return ca.Function(name, [ins, P], [ca.vertcat(*[ca.vec(e) for _, e in fn.outputs])])


@pytest.mark.parametrize("name", SWINGS)
def test_the_pumping_term_raises_the_energy_below_e_star_and_lowers_it_above(designs, name):
    d = designs[name]
    system = d.system
    defaults = {p.name: p.default for p in system.parameters}
    # Only the pumping term: no centring, so that Ė_u's voltage part is (S3)'s first term.
    params = np.array([0.0 if p.name in ("k_a", "k_ad") else defaults[p.name] for p in system.parameters])
    sw, plant = _fn(d, "swingup"), _fn(d, "plant")
    qs = [i for i in system.inputs if i.role == "q"]
    u = next(k for k, i in enumerate(qs) if i.guarded)
    M_uu = float(ca.evalf(ca.substitute(d.model.M[u, u], ca.vertcat(*d.s.param_list()), ca.DM(params))))
    rng = np.random.default_rng(3)
    signs = set()
    for _ in range(200):
        x = rng.uniform(-1, 1, 4) * np.array([0.3, 0.3, 2.0, 2.0])
        x[u] = rng.uniform(-np.pi, np.pi)
        v, _, E, E_star, _ = np.array(sw(x, params)).ravel()
        f = np.array(plant(x, params)).ravel()
        # Ė_u's part that the voltage moves: M_uu q̇_u times q̈_u's change between v and the
        # voltage that gives the actuated coordinate no acceleration (−f_a/g_a).
        a = 1 - u
        v0 = -f[a] / f[2 + a]
        dE = M_uu * x[2 + u] * f[2 + u] * (v - v0)
        assert np.sign(dE) * np.sign(E_star - E) >= 0, (x, dE, E, E_star)
        if abs(dE) > 1e-9:
            signs.add(np.sign(E_star - E))
    assert signs == {1.0, -1.0}, "states on both sides of E* were drawn"


def test_a_swing_up_needs_the_unactuated_inertia_constant():
    furuta = REGISTRY["furuta"]
    s = core.Symbols(furuta)
    m = furuta.model(s)
    q, qd = ca.vertcat(*[s[n] for n in s.names["q"]]), ca.vertcat(*[s[n] for n in s.names["q_dot"]])
    zeros = ca.SX.zeros(2, 1)
    # The model as it is builds; with M_uu depending on the pendulum angle, E_u is no longer
    # the pendulum's own energy and the engine says so.
    core._swingup(furuta, s, m, q, qd, zeros, zeros, ca.SX.ones(2, 1))
    M = ca.SX(m.M)
    M[1, 1] = M[1, 1] * (2 + ca.cos(s["alpha"]))
    with pytest.raises(ValueError, match="M_uu constant"):
        core._swingup(furuta, s, Model(**{**m.__dict__, "M": M}), q, qd, zeros, zeros, ca.SX.ones(2, 1))
