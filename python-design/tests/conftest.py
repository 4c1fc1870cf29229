import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from idapbc_design import core, sampling  # noqa: E402
from idapbc_design.systems import REGISTRY  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
MODELS = REPO / "controller" / "model"
SYSTEMS = sorted(REGISTRY)


@pytest.fixture(scope="session")
def designs():
    """One default build per registered system, shared by the tests."""
    return {name: core.build(REGISTRY[name]) for name in SYSTEMS}


def committed(name: str) -> Path:
    return MODELS / f"{name}.json"


def eval_expr(design, expr, inputs, pts, params):
    """Evaluate an SX expression of the named inputs at every point: (n, rows, cols)."""
    return sampling.evaluate(design.system, design.s, inputs, [expr], pts, params)[0]


def points(design, n, seed):
    return sampling.sample(design.system, n, seed)


def param_sets(design, seed=7, count=2):
    return sampling.parameter_sets(design.system, seed, count=count)


__all__ = ["SYSTEMS", "REGISTRY", "committed", "eval_expr", "points", "param_sets", "np", "REPO"]
