import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from idapbc_design import checks, uips  # noqa: E402
from idapbc_design.symbols import PARAMETERS, default_params  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
COMMITTED = REPO / "controller" / "model" / "uips.json"


@pytest.fixture(scope="session")
def design():
    return uips.build()


def fn(design, name):
    return next(f for f in design.functions if f.name == name)


def random_points(n, seed):
    """Random points of the domain, θ strictly inside (−1.5, 1.5)."""
    return checks.sample(n, seed)


def param_sets():
    return checks.parameter_sets(7, count=2)


def eval_expr(design, expr, inputs, pts, params):
    """Evaluate an SX expression of the given inputs at every point: (n, rows, cols)."""
    f = uips.Fn("tmp", "", "", "model", tuple(inputs), [("e", expr)])
    return checks.evaluate(f, design, pts, params)[0]


__all__ = ["fn", "random_points", "param_sets", "eval_expr", "np", "PARAMETERS", "default_params", "COMMITTED",
           "REPO"]
