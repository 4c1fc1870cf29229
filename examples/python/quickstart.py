"""The idapbc Python API in one pass: design a system (the inertia-wheel pendulum), open its
model file, evaluate the law on numpy arrays, simulate a scenario of that file, certify the law,
generate its f32 code.

    pip install ./python            # from the repository root (Rust and a C linker needed)
    python examples/python/quickstart.py [OUT_DIR]

Only idapbc and numpy are used; nothing is written outside OUT_DIR (default: a temporary
directory). scripts/test.sh runs it.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

import idapbc


SCENARIO = """\
description = "the designed inertia-wheel pendulum against a matched torque d = 0.1 N m"
model = "iwp.json"
duration = 30.0
output_dt = 0.01
initial_state = [0.3, 0.0, 0.0, 0.0]
zeta0 = 0.0

[disturbance]
kind = "step"
d = 0.1
t0 = 15.0

[actuator]
preset = "ideal"

[control]
mode = "continuous"

[integrator]
method = "dopri5"
rtol = 1e-10
atol = 1e-12

[metrics]
signals = ["theta", "phi"]
steady_state_window = 1.0
settling_band = 0.02

[[cases]]
number = 1
label = "IDA-PBC"
c1 = 0.0
c2 = 0.0
c3 = 0.0

[[cases]]
number = 2
label = "iIDA-PBC (c1, c2, c3) = (1, 0.5, 1)"
c1 = 1.0
c2 = 0.5
c3 = 1.0
"""


def main(out: Path) -> None:
    # 1. Design: the engine shipped in the package derives, checks and serialises the model
    #    file (`idapbc.load("rig.py")` takes a system module's path as `shipped` a name).
    system = idapbc.shipped("iwp")
    design = system.design()
    design.save(out / "iwp.json")
    print(f"design {design.name}: {len(design.checks)} checks, model file {design.path}")

    # 2. Open it and build the law at chosen gains (every parameter validated).
    model = design.open()
    law = design.law(c1=0.5)            # model.law(c1=0.5)
    guarded = {n: g for n, g in zip(model.state, model.guard) if np.all(np.isfinite(g))}
    print(f"state {model.state}, certified domain {guarded}")

    # 3. numpy in, numpy out: the law at 10,000 states inside the guard, in one call.
    rng = np.random.default_rng(0)
    lo = np.array([max(a, -0.5) for a, _ in model.guard])
    hi = np.array([min(b, 0.5) for _, b in model.guard])
    X = rng.uniform(lo, hi, size=(10_000, len(model.state)))
    out_ = law(X, zeta=np.zeros(len(X)))
    assert out_.v.shape == (10_000,) and np.all(np.isfinite(out_.v))
    print(f"law at {len(X)} states: |v| <= {np.max(np.abs(out_.v)):.3f} V, "
          f"H_d in [{out_.H_d.min():.4f}, {out_.H_d.max():.4f}]")
    q = X[:, [model.state.index(n) for n in model.inputs("M_d")]]
    M_d = law.function("M_d", q)
    assert M_d.shape == (10_000, 2, 2) and np.all(np.linalg.eigvalsh(M_d) > 0)
    print("M_d is positive definite at every one of them")

    # 4. Simulate the designed file: a scenario TOML naming it (`model = …`, relative to the
    #    TOML), d = 0.1 N m from t = 15 s, plain IDA-PBC (case 1) against iIDA-PBC (case 2).
    (out / "disturbance.toml").write_text(SCENARIO, encoding="utf-8")
    sim = idapbc.simulate(out / "disturbance.toml")
    for n, t in sim.trajectories.items():
        final = ", ".join(f"{k} = {t[k][-1]:.4g}" for k in model.state[:2] + ["zeta"])
        print(f"case {n}: {len(t['t'])} rows to t = {t['t'][-1]} s; {final}")
    # Plain IDA-PBC settles where the model's predictions put it, off the set point; the
    # integral action brings the wheel back.
    plain = model.law(c1=0.0, c2=0.0, c3=0.0).function("predictions", [0.1])["x_ida"]
    assert abs(sim.trajectories[1]["phi"][-1] - plain[1]) < 1e-3 * abs(plain[1])
    assert abs(sim.trajectories[2]["phi"][-1]) < 1e-3
    print(f"plain IDA-PBC: phi -> {plain[1]:.4f} rad as predicted; iIDA-PBC: phi -> 0")

    # 5. Certify the law of the designed file on its whole domain (small limits: a demo).
    cert = model.certify(law="ida", max_boxes=2000, residual_boxes=2000, time=60.0)
    for check in cert["checks"]:
        print(f"  {check['status']:>8}  {check['name']}")
    proved = sum(c["status"] == "proved" for c in cert["checks"])
    print(f"certificate: {proved} of {len(cert['checks'])} checks proved, {cert['boxes']} boxes")

    # 6. The firmware's f32 code of the same file (what `idapbc codegen --float f32` writes).
    src = design.codegen("f32")
    (out / "iwp_f32.rs").write_text(src, encoding="utf-8")
    print(f"codegen: {len(src.splitlines())} lines of no_std f32 Rust in {out / 'iwp_f32.rs'}")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as d:
            main(Path(d))
