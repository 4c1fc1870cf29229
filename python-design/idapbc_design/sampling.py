"""Deterministic points of a system's domain, parameter sets, and batched evaluation.

Shared by the checks and by the two decisions the core takes numerically (which
coordinate J_2 is solved on, and which of its components vanish identically).
"""

from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np

from .system import System

DEFAULT_POINTS = 2000
DEFAULT_SEED = 20250612


def sample(system: System, n: int, seed: int) -> dict[str, np.ndarray]:
    """``n`` uniform points of every input's domain; the first three put every guarded
    input at its two edges and at the middle, where the law is closest to singular."""
    rng = np.random.default_rng(seed)
    pts = {i.name: rng.uniform(i.domain[0], i.domain[1], n) for i in system.inputs}
    for i in system.inputs:
        if i.guarded:
            lo, hi = i.domain
            edges = [lo, hi, 0.5 * (lo + hi)]
            pts[i.name][: len(edges)] = edges[:n]
    return pts


def defaults(system: System) -> dict[str, float]:
    return {p.name: p.default for p in system.parameters}


def parameter_sets(system: System, seed: int, count: int = 3, frozen: tuple[str, ...] = ()) -> list[dict[str, float]]:
    """The defaults, then ``count`` sets with every parameter scaled by U(0.5, 2): a
    matching condition must hold for every parameter value, not only the defaults. The
    ``frozen`` parameters (those a Chebyshev series fixed, series.py) keep their defaults."""
    rng = np.random.default_rng(seed + 1)
    base = defaults(system)
    sets = [base]
    for _ in range(count):
        scaled = {k: v * float(rng.uniform(0.5, 2.0)) for k, v in base.items()}
        sets.append({k: (base[k] if k in frozen else v) for k, v in scaled.items()})
    return sets


def evaluate(system: System, symbols, inputs: Sequence[str], outputs: Sequence[ca.SX],
             pts: dict[str, np.ndarray], params: dict[str, float]) -> list[np.ndarray]:
    """Evaluate SX ``outputs`` of the named ``inputs`` at every point: each (n, rows, cols)."""
    n = len(next(iter(pts.values())))
    syms = [symbols[i] for i in inputs] + symbols.param_list()
    f = ca.Function("eval", syms, [ca.densify(e) for e in outputs]).map(n)
    args = [ca.DM(pts[i]).T for i in inputs]
    args += [ca.DM(np.full(n, params[p.name])).T for p in system.parameters]
    outs = f(*args)
    outs = outs if isinstance(outs, (list, tuple)) else [outs]
    result = []
    for e, o in zip(outputs, outs):
        rows, cols = e.shape
        result.append(np.asarray(o.full()).reshape(rows, n, cols).transpose(1, 0, 2))
    return result
