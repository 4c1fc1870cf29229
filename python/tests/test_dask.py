"""`idapbc.montecarlo` and a robust `idapbc.tune` over a dask.distributed cluster: a
LocalCluster of two worker processes (spawned, as distributed starts them), the work submitted
through `client.get_executor()`, equals the serial run byte for byte."""

from __future__ import annotations

import os
import time

import pytest
from dask.distributed import Client, LocalCluster, get_task_stream

import idapbc


def test_montecarlo_dask_equals_serial():
    args = dict(case=5, runs=200, spread=0.3, seed=3)
    serial = idapbc.montecarlo("cs2", **args)
    start = time.perf_counter()
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        up = time.perf_counter()
        pids = set(client.run(os.getpid).values())
        # Two worker processes, neither of them this one.
        assert len(pids) == 2 and os.getpid() not in pids
        with get_task_stream(client) as ts, client.get_executor() as ex:
            mc = idapbc.montecarlo("cs2", **args, executor=ex)
        done = time.perf_counter()
        workers = {t["worker"] for t in ts.data}
        tune_args = dict(gains=["k"], budget=12, seed=7, robust=0.2, draws=8)
        with client.get_executor() as ex:
            tuned = idapbc.tune("cs1", **tune_args, executor=ex)
        tuned_at = time.perf_counter()
        # An error on a worker reaches the caller as the same class, with its message.
        with client.get_executor() as ex, pytest.raises(idapbc.ScenarioError, match="has no case 99"):
            idapbc.montecarlo("cs2", case=99, runs=4, executor=ex)
    print(f"dask: cluster up in {up - start:.2f} s, the Monte Carlo in {done - up:.2f} s, "
          f"{len(ts.data)} parts on {len(workers)} workers; the robust tune in {tuned_at - done:.2f} s")
    serial_tune = idapbc.tune("cs1", **tune_args)
    assert tuned.best == serial_tune.best and tuned.robust == serial_tune.robust
    assert (tuned.history == serial_tune.history).all()
    assert mc.runs_csv == serial.runs_csv
    assert mc.zeta_star == serial.zeta_star and mc.q_final == serial.q_final
    # 4 parts per worker thread (idapbc reads the cluster's threads), spread over both workers.
    assert len(ts.data) == 8
    assert len(workers) == 2

