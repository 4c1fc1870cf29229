"""`idapbc.tune` against `idapbc tune`, and a robust search whose draws run on an executor
against the same search on this machine's threads."""

from __future__ import annotations

import tomllib
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import idapbc
from conftest import run
from test_api import message_once


def test_tune_equals_cli(cli, tmp_path):
    run(cli, "tune", "cs1", "--budget", "12", "--gains", "k,P", "--seed", "3", "--quiet", "--out", str(tmp_path))
    tuned = tomllib.loads((tmp_path / "tuned.toml").read_text())["cases"][0]
    r = idapbc.tune("cs1", gains=["k", "P"], budget=12, seed=3)
    assert r.best == {"k": tuned["k"], "P": tuned["P"]}
    # The case's whole gain table, as the tuned scenario's first case holds it.
    assert r.case == {k: v for k, v in tuned.items() if k not in ("number", "label")}
    assert r.evals <= 12 and r.robust is None
    assert r.cost == r.best_score["cost"] <= r.start_score["cost"]
    assert np.all(np.diff(r.history[:, 1]) <= 0)
    # Another seed searches differently.
    assert idapbc.tune("cs1", gains=["k", "P"], budget=12, seed=4).best != r.best


class Counting:
    """A thread pool that counts what it was given."""

    def __init__(self):
        self.pool = ThreadPoolExecutor(2)
        self.tasks = 0

    def submit(self, fn, *args):
        self.tasks += 1
        return self.pool.submit(fn, *args)


def test_robust_tune_on_an_executor_equals_the_serial_one():
    args = dict(gains=["k"], budget=12, seed=7, robust=0.2, draws=8)
    serial = idapbc.tune("cs1", **args)
    ex = Counting()
    spread = idapbc.tune("cs1", **args, executor=ex)
    ex.pool.shutdown()
    # One task per draw run: the search's, and the best's full score at the end.
    assert ex.tasks == serial.robust["sims"] + 8
    assert spread.best == serial.best and spread.cost == serial.cost
    assert spread.robust == serial.robust
    assert np.array_equal(spread.history, serial.history)
    # The robust cost is the mean of the best's draws (the default risk).
    draws = serial.robust["best"]["draws"]
    assert [d[0] for d in draws] == list(range(8))
    assert serial.cost == pytest.approx(np.mean([d[1] for d in draws]), rel=1e-15)


class Broken:
    def submit(self, fn, *args):
        raise RuntimeError("no workers left")


def test_tune_errors():
    cases = [
        (idapbc.TuneError, lambda: idapbc.tune("cs1", budget=1), "budget 1 is too small"),
        (idapbc.TuneError, lambda: idapbc.tune("cs1", criterion="nosuch"), "known criteria are itae"),
        (idapbc.TuneError, lambda: idapbc.tune("cs1", executor=Broken()), "an executor runs a robust search"),
        (idapbc.TuneError, lambda: idapbc.tune("cs1", gains=["nosuch"], budget=4), "nosuch"),
        (idapbc.ScenarioError, lambda: idapbc.tune("cs1", case=99), "has no case 99"),
        # An executor's own failure reaches the caller as itself, not as a search failure.
        (RuntimeError, lambda: idapbc.tune("cs1", budget=4, robust=0.2, draws=4, executor=Broken()),
         "no workers left"),
    ]
    for cls, call, match in cases:
        with pytest.raises(cls, match=match) as info:
            call()
        message_once(info.value)
