"""The Python package's law against CasADi's own evaluation of the same law (BENCHMARKS.md,
"The Python package").

For each shipped model: the design engine rebuilds the model's `iida_step` in CasADi SX (the
expressions the model file was exported from), with every parameter substituted by the file's
default, so CasADi folds the parameter-only part as the runtime hoists it. Then, on the same
states and in the same run:

* batched: `law(X, zeta)` over N states (one call, the loop in Rust) against
  `F.map(N)(XZ)` (CasADi's serial map, one call, the loop in C++);
* one state: `law(x)` against `F(x)` (a numpy array in, CasADi's DM out).

The two agree to rounding (checked here); the times are the best of several repeats.
Run: .venv/bin/python bench/python_law.py [--n 100000] [--models uips,iwp]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import casadi as ca
import numpy as np

import idapbc
from idapbc_design import core
from idapbc_design.systems import REGISTRY

ROOT = Path(__file__).resolve().parents[1]


def casadi_law(name: str) -> tuple[ca.Function, list[str]]:
    system = REGISTRY[name]
    design = core.build(system)
    fn = design.fn("iida_step")
    s = design.s
    params = s.param_list()
    defaults = [p.default for p in system.parameters]
    outs = ca.substitute([e for _, e in fn.outputs], params, [ca.SX(v) for v in defaults])
    x = ca.vertcat(*[s[n] for n in fn.inputs])
    return ca.Function("iida_step", [x], [ca.vertcat(*outs)]), list(fn.inputs)


def best(f, repeat: int, number: int = 1) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            f()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--models", default="uips,iwp,furuta,nxt")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    print(f"casadi {ca.__version__}, numpy {np.__version__}, N = {args.n}")
    print("model   | batched law(X) | F.map(N) | ratio | one law(x) | one F(x) | ratio | max |diff|")
    for name in args.models.split(","):
        model = idapbc.open(ROOT / "controller" / "model" / f"{name}.json")
        law = model.law()
        F, inputs = casadi_law(name)
        assert inputs == model.inputs("iida_step")
        rng = np.random.default_rng(1)
        cols = [rng.uniform(max(lo, -1.0) * 0.9, min(hi, 1.0) * 0.9, args.n) for lo, hi in model.guard]
        cols.append(rng.uniform(-1, 1, args.n))
        XZ = np.column_stack(cols)
        X, Z = np.ascontiguousarray(XZ[:, :-1]), np.ascontiguousarray(XZ[:, -1])
        Fm = F.map(args.n)
        XZt = ca.DM(XZ.T)
        out = law(X, Z)
        ref = np.array(Fm(XZt))  # (4, N): v, zeta_dot, u1, H_d
        got = np.vstack([out.v, out.zeta_dot, out.u1, out.H_d])
        diff = np.max(np.abs(got - ref) / np.maximum(1.0, np.abs(ref)))
        assert diff < 1e-9, f"{name}: the two laws differ by {diff}"
        t_law = best(lambda: law(X, Z), args.repeat)
        t_map = best(lambda: Fm(XZt), args.repeat)
        x1, xz1 = X[0].copy(), XZ[0].copy()
        z1 = float(Z[0])
        t_one = best(lambda: law(x1, z1), args.repeat, 20_000)
        t_F = best(lambda: F(xz1), args.repeat, 20_000)
        print(f"{name:7} | {t_law * 1e3:10.2f} ms | {t_map * 1e3:6.2f} ms | {t_law / t_map:5.2f} | "
              f"{t_one * 1e6:7.2f} µs | {t_F * 1e6:5.2f} µs | {t_one / t_F:5.2f} | {diff:.1e}")


if __name__ == "__main__":
    main()
