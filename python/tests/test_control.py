"""python-control interop: the law and the plant of a model file as NonlinearIOSystems, the loop
they make under `ct.interconnect` and `ct.input_output_response` against `idapbc.simulate`, and
`Law.linearize` against `ct.linearize`."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import idapbc
from conftest import ROOT

UIPS = ROOT / "controller" / "model" / "uips.json"
STATE = ["x", "theta", "x_dot", "theta_dot"]


def test_plant_is_the_plant_function():
    m = idapbc.open(UIPS)
    plant = m.plant()
    law = m.law()
    assert plant.state == STATE
    assert plant.params == {k: v for k, v in m.params.items() if k in plant.params}
    assert set(plant.params) == {"g", "r", "R", "B", "kt", "l", "b1", "b2", "J", "m", "M"}
    x = np.array([0.1, 0.2, -0.3, 0.4])
    f, g, gd = plant.terms(x)
    # The tape against codegen's interpreter: the same function of the same file.
    want = law.function("plant", x)
    assert np.array_equal(f, want["f"]) and np.array_equal(g, want["g"]) and np.array_equal(gd, want["g_dist"])
    dx = plant.derivative(x, 1.5, 0.1)
    assert dx.shape == (4,) and np.array_equal(dx[:2], x[2:])
    assert np.array_equal(dx[2:], f + g * 1.5 + gd * 0.1)
    X = np.vstack([x, 2 * x, -x])
    many = plant.derivative(X, np.array([1.5, 0.0, -1.0]), 0.1)
    assert many.shape == (3, 4) and np.array_equal(many[0], dx)
    # A physical parameter changes the plant; law.plant() is the plant at the law's parameters.
    assert not np.array_equal(m.plant(M=0.05).derivative(x, 1.5), plant.derivative(x, 1.5))
    assert m.law(M=0.05).plant().params["M"] == 0.05
    with pytest.raises(idapbc.FunctionError, match=r"v must be a number or of shape \(3,\)"):
        plant.derivative(X, np.zeros(2))
    with pytest.raises(idapbc.ParameterError, match="no parameter named"):
        m.plant(nosuch=1.0)


def test_iosys_signals():
    law = idapbc.open(UIPS).law()
    c = law.to_iosys()
    p = law.plant().to_iosys()
    assert isinstance(c, ct.NonlinearIOSystem) and isinstance(p, ct.NonlinearIOSystem)
    assert c.input_labels == STATE and c.output_labels == ["v", "u1"] and c.state_labels == ["zeta"]
    assert p.input_labels == ["v", "d"] and p.output_labels == STATE and p.state_labels == STATE
    assert idapbc.open(UIPS).plant_iosys().name == "plant"
    x, zeta = np.array([0.1, 0.2, -0.3, 0.4]), 0.7
    out = law(x, zeta=zeta)
    assert np.array_equal(c.output(0.0, [zeta], x), [out.v, out.u1])
    assert np.array_equal(c.dynamics(0.0, [zeta], x), [out.zeta_dot])
    assert np.array_equal(p.dynamics(0.0, x, [1.5, 0.1]), law.plant().derivative(x, 1.5, 0.1))


def closed_loop(law):
    """The controller on its plant, connected by signal name; input d, outputs the state, v, u1."""
    return ct.interconnect([law.plant().to_iosys(), law.to_iosys()], inplist=["d"],
                           outlist=STATE + ["v", "u1"], name="loop")


def test_input_output_response_against_simulate():
    """cs2 case 5 (iIDA-PBC, continuous control, the ideal actuator, d = 0.1 from t = 15 s): the
    shipped uips plant's `paper` preset is the model file's defaults, and its equations are the
    file's `plant` function, so both sides integrate the same ODE.

    Tolerance 1e-6: the scenario integrates with Dopri5 at rtol 1e-8, atol 1e-10; the reference
    here uses DOP853 at rtol 1e-11, atol 1e-13, so the difference is the scenario's own global
    error: measured 2.4e-8 at most (u1; ζ 1.8e-8, the state 7e-9), so 1e-6 leaves a margin of
    40, and a gain 0.4 % off (K_v_hat = 24.9) already moves ζ by 1e-2."""
    sim = idapbc.simulate("cs2", case=5)
    want = sim.trajectory
    case = sim.summary["cases"][0]
    law = idapbc.open(UIPS).law(**case["gains"])
    loop = closed_loop(law)
    assert loop.nstates == 5
    t = want["t"]
    t0 = 15.0
    assert want["d"][t < t0].max() == 0.0 and np.all(want["d"][t >= t0] == 0.1)
    # The step of d at t0 is a discontinuity: integrate up to it, then on from it, as the
    # scenario's integrator does (python-control interpolates U linearly between the points T).
    opts = dict(solve_ivp_method="DOP853", solve_ivp_kwargs=dict(rtol=1e-11, atol=1e-13))
    z0 = np.array([want[n][0] for n in STATE] + [want["zeta"][0]])
    first = t[t <= t0]
    r1 = ct.input_output_response(loop, first, U=0.0, X0=z0, **opts)
    second = t[t >= t0]
    r2 = ct.input_output_response(loop, second, U=0.1, X0=r1.states[:, -1], **opts)
    assert r1.time[-1] == r2.time[0] == t0
    states = np.hstack([r1.states, r2.states[:, 1:]])
    outputs = np.hstack([r1.outputs, r2.outputs[:, 1:]])
    assert states.shape == (5, t.size)
    worst = {}
    for j, name in enumerate(STATE + ["zeta"]):
        worst[name] = np.max(np.abs(states[j] - want[name]))
    for j, name in enumerate(STATE + ["v", "u1"]):
        if name in ("v", "u1"):
            worst[name] = np.max(np.abs(outputs[j] - want[name]))
        else:
            # The plant's outputs are its states.
            assert np.array_equal(outputs[j], states[j])
    print("max |python-control - simulate|:", {k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst.values()) <= 1e-6, worst
    # The loop settles where the model's predictions put it (Remark 6: zeta* = d/(c1 c3)).
    assert abs(states[4, -1] - case["predictions"]["zeta"]) < 1e-6


def test_linearize_against_python_control():
    law = idapbc.open(UIPS).law()
    for d in (0.0, 0.1):
        lin = law.linearize(d=d)
        assert lin.states == STATE + ["zeta"]
        assert lin.residual < 1e-12, lin.residual
        p = law.function("predictions", [d])
        assert np.array_equal(lin.z0[:4], p["x_iida"]) and lin.z0[4] == p["zeta_star"]
        assert abs(lin.v0 - p["v_star"]) < 1e-12
        # python-control's own linearisation of the interconnected loop: forward differences
        # with eps = 1e-6, whose error is eps |F''| / 2 per entry; measured 2e-11 of the largest
        # entry here (the loop is nearly linear that close to its equilibrium), so 1e-8.
        ss = ct.linearize(closed_loop(law), lin.z0, [d])
        scale = np.max(np.abs(lin.A))
        assert np.max(np.abs(ss.A - lin.A)) <= 1e-8 * scale, np.max(np.abs(ss.A - lin.A))
        assert np.max(np.abs(ss.B - lin.B)) <= 1e-8 * np.max(np.abs(lin.B))
        # Its outputs' linearisation: the state rows are the identity, v's row the law's gain.
        assert np.allclose(ss.C[:4], np.eye(4, 5), rtol=0, atol=1e-9) and np.all(ss.D[:4] == 0)
        assert np.max(np.abs(ss.C[4] - lin.K[0])) <= 1e-8 * np.max(np.abs(lin.K))
        # The plant alone, and the loop rebuilt from it and the gain.
        sp = ct.linearize(law.plant().to_iosys(), lin.z0[:4], [lin.v0, d])
        assert np.max(np.abs(sp.A - lin.plant_A)) <= 1e-8 * np.max(np.abs(lin.plant_A))
        assert np.max(np.abs(sp.B - lin.plant_B)) <= 1e-8 * np.max(np.abs(lin.plant_B))
        rebuilt = lin.plant_B[:, :1] @ lin.K
        rebuilt[:, :4] += lin.plant_A
        assert np.max(np.abs(rebuilt - lin.A[:4])) <= 1e-8 * scale
        # The equilibrium is asymptotically stable (the simulations converge to it).
        assert np.max(np.linalg.eigvals(lin.A).real) < 0
    # Plain IDA-PBC (no integral action): its equilibrium under d is x_ida, where it settles
    # off the set point (cs2 case 1).
    plain = idapbc.open(UIPS).law(c1=0.0, c2=0.0, c3=0.0)
    assert plain.dv_dzeta == 0.0
    lp = plain.linearize(d=0.1)
    assert np.array_equal(lp.z0, np.append(plain.function("predictions", [0.1])["x_ida"], 0.0))
    assert lp.z0[0] > 0.1 and lp.residual < 1e-12, (lp.z0, lp.residual)
    # ct.lqr on the plant's A, B (input v): a gain to compare with the law's K.
    K, _, _ = ct.lqr(lin.plant_A, lin.plant_B[:, :1], np.eye(4), np.eye(1))
    assert K.shape == (1, 4)
    assert np.max(np.linalg.eigvals(lin.plant_A - lin.plant_B[:, :1] @ K).real) < 0
