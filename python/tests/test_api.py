"""The package against the command line: the law against `idapbc eval`, `simulate` against the
CSV and summary of `idapbc simulate`, the certificate against `idapbc verify --certify`, the
design against the committed model file, and the exception classes."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

import idapbc
from conftest import ROOT, run

MODELS = sorted((ROOT / "controller" / "model").glob("*.json"))


def states(model: idapbc.Model, n: int, seed: int) -> np.ndarray:
    """n states inside the guard (each unguarded coordinate within ±1), and ζ in ±1."""
    rng = np.random.default_rng(seed)
    cols = []
    for lo, hi in model.guard:
        lo, hi = (max(lo, -1.0), min(hi, 1.0))
        cols.append(rng.uniform(0.9 * lo, 0.9 * hi, n))
    cols.append(rng.uniform(-1.0, 1.0, n))
    return np.column_stack(cols)


def cli_eval(cli, model_path: Path, function: str, header: list[str], rows: np.ndarray, tmp_path: Path):
    p = tmp_path / "states.csv"
    p.write_text(",".join(header) + "\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    out = run(cli, "eval", "--model", str(model_path), "--function", function, "--inputs", str(p)).stdout
    table = list(csv.reader(io.StringIO(out)))
    return table[0], np.array([[float(v) for v in r] for r in table[1:]])


def test_round_trip_open_law(root):
    m = idapbc.open(root / "controller/model/uips.json")
    assert m.name == "uips"
    assert m.state == ["x", "theta", "x_dot", "theta_dot"]
    assert "iida_step" in m.functions and m.inputs("M_d") == ["x", "theta"]
    law = m.law(k=6.0)
    assert law.params["k"] == 6.0 and m.params["k"] != 6.0
    x = np.array([0.1, 0.2, -0.3, 0.4])
    one = law(x, zeta=0.5)
    many = law(np.vstack([x, x]), zeta=np.array([0.5, 0.5]))
    v, zeta_dot, u1, h_d = one
    assert isinstance(v, float)
    assert many.v.shape == (2,) and many.v[1] == v and many.H_d[0] == h_d
    assert one.as_dict() == {"v": v, "zeta_dot": zeta_dot, "u1": u1, "H_d": h_d}
    # A different gain gives a different law; the defaults' law is not changed by it.
    assert m.law()(x, 0.5).v != v
    # Lists and ints are converted.
    assert law([0, 0, 0, 0]).v == law(np.zeros(4)).v


@pytest.mark.parametrize("model_path", MODELS, ids=lambda p: p.stem)
def test_law_against_cli_eval(cli, model_path, tmp_path):
    m = idapbc.open(model_path)
    law = m.law()
    X = states(m, 1000, seed=7)
    header, want = cli_eval(cli, model_path, "iida_step", m.inputs("iida_step"), X, tmp_path)
    assert header == ["v", "zeta_dot", "u1", "H_d"]
    got = law(X[:, :-1], zeta=X[:, -1])
    for j, name in enumerate(header):
        g = getattr(got, name)
        err = np.max(np.abs(g - want[:, j]) / np.maximum(1.0, np.abs(want[:, j])))
        assert err <= 1e-14, f"{model_path.stem} {name}: relative error {err}"
    # And a matrix-valued function through the interpreter.
    header, want = cli_eval(cli, model_path, "M_d", m.inputs("M_d"), X[:, :2], tmp_path)
    got = law.function("M_d", X[:, :2])
    assert got.shape == (1000, 2, 2)
    assert np.array_equal(got.reshape(1000, 4), want)


def test_function_shapes(root):
    law = idapbc.open(root / "controller/model/uips.json").law()
    q = np.array([0.1, 0.2])
    assert law.function("M_d", q).shape == (2, 2)
    assert isinstance(law.function("V_d", q), float)
    assert law.function("V_d", np.vstack([q, q])).shape == (2,)
    assert isinstance(law.function("dv_dzeta"), float)
    p = law.function("predictions", [0.1])
    assert set(p) == {"x_ida", "x_iida", "zeta_star", "u_star", "v_star"}
    assert p["x_ida"].shape == (4,)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as f:
        rows = list(csv.reader(f))
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return {name: data[:, j] for j, name in enumerate(rows[0])}


def strip(d, keys=("csv", "seconds")):
    """`d` without the fields that name files or wall times."""
    if isinstance(d, dict):
        return {k: strip(v, keys) for k, v in d.items() if k not in keys}
    if isinstance(d, list):
        return [strip(v, keys) for v in d]
    return d


@pytest.mark.parametrize("scenario,case", [("cs2", 5), ("furuta-cs2", 4)])
def test_simulate_against_cli_csv(cli, scenario, case, tmp_path):
    r = run(cli, "simulate", scenario, "--case", str(case), "--out", str(tmp_path), "--format", "json")
    want_summary = json.loads(r.stdout)
    want = read_csv(tmp_path / f"{scenario}-case{case}.csv")
    sim = idapbc.simulate(scenario, case=case)
    got = sim.trajectory
    assert list(want) == [c for c in got if c != "v_motor"]
    for name, col in want.items():
        assert got[name].dtype == np.float64
        # The CSV prints the shortest decimal that reads back to the same f64: bit for bit.
        assert np.array_equal(got[name], col), f"{scenario} case {case}: column {name} differs"
    assert strip(sim.summary) == strip(want_summary)


def test_simulate_all_cases(root):
    sim = idapbc.simulate(root / "scenarios/uips/cs1.toml")
    assert len(sim.trajectories) >= 2
    with pytest.raises(idapbc.IdapbcError, match="use trajectories"):
        sim.trajectory


def test_certify_against_cli(cli, tmp_path, root):
    model = root / "controller/model/iwp.json"
    out = tmp_path / "cert.json"
    run(cli, "verify", "--model", str(model), "--certify", "--max-boxes", "2000",
        "--residual-boxes", "2000", "--out", str(out))
    want = json.loads(out.read_text())
    got = idapbc.open(model).certify(law="ida", damping="model", max_boxes=2000, residual_boxes=2000)
    assert set(got) == set(want)
    assert strip(got) == strip(want)


def test_design_equals_committed(root, tmp_path):
    out = tmp_path / "iwp.json"
    d = idapbc.design("iwp", out=out)
    assert d.json == (root / "controller/model/iwp.json").read_text()
    assert out.read_text() == d.json
    assert (tmp_path / "iwp.design.md").read_text() == d.report
    law = d.open().law()
    assert math.isfinite(law([0.1, 0.0, 0.0, 0.0]).v)
    assert d.law(c1=1.0).params["c1"] == 1.0 and law.params["c1"] != 1.0


def test_system_design_in_memory(cli, root, tmp_path):
    sys_ = idapbc.shipped("iwp")
    assert sys_.name == "iwp" and "c1" in sys_.gains and "I1" not in sys_.gains
    d = sys_.design(c1=0.5)
    # Nothing written: the model is loaded from the text, with the changed default.
    assert d.path is None and d.model.params["c1"] == 0.5
    assert sys_.parameters["c1"] != 0.5 and d.law().params["c1"] == 0.5
    assert json.loads(d.json)["parameters"] == json.loads(sys_.design(c1=0.5).json)["parameters"]
    # The generated code is the command's, of the same file.
    saved = d.save(tmp_path / "iwp.json")
    want = run(cli, "codegen", "--model", str(saved), "--float", "f32").stdout
    assert d.codegen("f32") == want
    assert d.codegen().startswith("// @generated") and "f64" in d.codegen()
    # python-control and the linearisation from the design, and the plant from the system.
    lin = d.linearize()
    assert lin.A.shape == (5, 5) and np.all(np.linalg.eigvals(lin.A).real < 0)
    assert d.to_iosys().ninputs == 4
    assert sys_.plant_iosys().nstates == 4
    # A module on disk goes the same way: the worked example's, as its command designs it.
    module = root / "examples/linear-cart/linear_cart.py"
    rig = idapbc.load(module)
    assert rig.source == module and rig.name == "linear_cart"
    run(cli, "design", str(module), "--out", str(tmp_path / "linear_cart.json"))
    assert rig.design().json == (tmp_path / "linear_cart.json").read_text()


def test_the_law_refuses_states_outside_its_domain(root):
    law = idapbc.open(root / "controller/model/uips.json").law()
    lo, hi = law.guard[1]
    inside = np.array([0.0, 0.5 * hi, 0.0, 0.0])
    outside = np.array([0.0, 1.01 * hi, 0.0, 0.0])
    with pytest.raises(idapbc.DomainError, match=r"law\(x\): theta = .* is outside the law's certified domain"):
        law(outside)
    with pytest.raises(idapbc.DomainError, match=r"\(row 1\): theta"):
        law(np.vstack([inside, outside]))
    with pytest.raises(idapbc.DomainError, match="non-finite input x_dot"):
        law(np.array([0.0, 0.0, np.nan, 0.0]))
    # check=False evaluates anyway (the caller's choice), and inside the domain both agree.
    assert math.isfinite(law(outside, check=False).v)
    assert law(inside).v == law(inside, check=False).v


def message_once(e: BaseException) -> str:
    s = str(e)
    head = s[:40]
    assert s.count(head) == 1, f"message repeated: {s!r}"
    return s


def test_exceptions(root, tmp_path):
    m = idapbc.open(root / "controller/model/uips.json")
    law = m.law()
    cases = [
        (idapbc.ModelError, lambda: idapbc.open(tmp_path / "nosuch.json"), "cannot read"),
        (idapbc.ModelError, lambda: (tmp_path / "bad.json").write_text("{") and idapbc.open(tmp_path / "bad.json"),
         "bad.json"),
        (idapbc.ParameterError, lambda: m.law(nosuch=1.0), "no parameter named"),
        (idapbc.ParameterError, lambda: m.law(k=-1.0), "must be"),
        (idapbc.ParameterError, lambda: m.law(k="five"), "must be a number"),
        (idapbc.FunctionError, lambda: law.function("nosuch", [0.0, 0.0]), "no function `nosuch`"),
        (idapbc.FunctionError, lambda: law(np.zeros(3)), r"shape \(4,\) or \(N, 4\), not \(3,\)"),
        (idapbc.FunctionError, lambda: law(np.zeros((2, 4)), zeta=np.zeros(3)), "zeta must be"),
        (idapbc.ScenarioError, lambda: idapbc.simulate("nosuch"), "no scenario named `nosuch`"),
        (idapbc.ScenarioError, lambda: idapbc.simulate("cs2", case=99), "has no case 99"),
        (idapbc.ScenarioError, lambda: idapbc.simulate(tmp_path / "none.toml"), "does not exist"),
        (idapbc.CertifyError, lambda: m.certify(law="pid"), "law must be"),
        (idapbc.DesignInputError, lambda: idapbc.design(tmp_path / "nosuch.py"), "nosuch.py"),
        (idapbc.DesignInputError, lambda: idapbc.design("nosuch"), "no shipped system"),
        (idapbc.DesignInputError, lambda: idapbc.load(tmp_path / "nosuch.py"), "nosuch.py"),
        (idapbc.DesignInputError, lambda: idapbc.shipped("nosuch"), "no shipped system"),
        (idapbc.ParameterError, lambda: idapbc.shipped("iwp").design(nosuch=1.0), "no parameter 'nosuch'"),
        (idapbc.DomainError, lambda: law([0.0, 3.0, 0.0, 0.0]), "outside the law's certified domain"),
        (idapbc.ModelError, lambda: idapbc.Design("x", "{", "", []).model, "design x"),
    ]
    for cls, call, match in cases:
        with pytest.raises(cls, match=match) as info:
            call()
        assert isinstance(info.value, idapbc.IdapbcError)
        message_once(info.value)
    # A run that fails: a matched disturbance far beyond what the law can hold drives the
    # pendulum out of its certified domain.
    toml = (root / "scenarios/uips/cs2.toml").read_text()
    toml = 'system = "uips"\n' + toml.replace("duration = 30.0", "duration = 3.0").replace(
        "t0 = 15.0", "t0 = 0.5").replace("\nd = 0.1 ", "\nd = 1000.0 ")
    (tmp_path / "fall.toml").write_text(toml)
    with pytest.raises(idapbc.SimulationError, match="outside the law's certified domain") as info:
        idapbc.simulate(tmp_path / "fall.toml", case=1)
    message_once(info.value)
    for cls in (idapbc.ModelError, idapbc.ParameterError, idapbc.FunctionError, idapbc.ScenarioError,
                idapbc.SimulationError, idapbc.MonteCarloError, idapbc.CertifyError, idapbc.DesignError,
                idapbc.DesignInputError, idapbc.DomainError, idapbc.TuneError):
        assert issubclass(cls, idapbc.IdapbcError)


def test_montecarlo_serial_executors_and_cli(cli, tmp_path):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

    args = ("cs2", "--case", "5", "--runs", "24", "--spread", "0.3", "--seed", "3")
    run(cli, "montecarlo", *args, "--quiet", "--out", str(tmp_path))
    want = (tmp_path / "runs.csv").read_text()
    serial = idapbc.montecarlo("cs2", case=5, runs=24, spread=0.3, seed=3)
    assert serial.runs_csv == want
    assert serial.runs["run"].tolist() == list(range(24))
    assert serial.runs["in_domain"].dtype == bool
    with ThreadPoolExecutor(2) as ex:
        threads = idapbc.montecarlo("cs2", case=5, runs=24, spread=0.3, seed=3, executor=ex, chunks=5)
    assert threads.runs_csv == want
    # Spawned, not forked: a child forked from a process whose rayon pool runs has no threads.
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        procs = idapbc.montecarlo("cs2", case=5, runs=24, spread=0.3, seed=3, executor=ex)
    assert procs.runs_csv == want
    # Another seed draws other plants.
    assert idapbc.montecarlo("cs2", case=5, runs=24, spread=0.3, seed=4).runs_csv != want
    with pytest.raises(idapbc.MonteCarloError, match="spread") as info:
        idapbc.montecarlo("cs2", case=5, runs=4, spread=-1.0)
    message_once(info.value)
