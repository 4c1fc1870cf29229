"""The JSON of every system: deterministic, by-name op mapping, schema vocabulary, drift detection."""

import json
import subprocess
import sys

import pytest

from conftest import REPO, SYSTEMS, committed
from idapbc_design import export

CWD = REPO / "python-design"


def cmd(name):
    return [sys.executable, "-m", "idapbc_design", "--model", name, "--quiet"]


# Two of the systems: the drift check (scripts/test.sh) compares a fresh generation of every
# system with its committed file, which covers the others; the Furuta's and the robot's runs
# take half a minute each (their proofs at the defaults).
@pytest.mark.parametrize("name", ["iwp", "uips"])
def test_two_runs_are_byte_identical(tmp_path, name):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        subprocess.run(cmd(name) + ["--out", str(out)], cwd=CWD, check=True)
    assert a.read_bytes() == b.read_bytes()


def test_op_names_come_from_casadi_and_match_the_schema():
    names = export.casadi_op_names()
    for op in export.ARITY:
        assert op in names.values(), f"{op} is not a casadi op name"
    schema = json.loads((REPO / "docs" / "graph-format.schema.json").read_text())
    node_kinds = schema["$defs"]["node"]["oneOf"]
    unary = set(node_kinds[2]["properties"]["op"]["enum"])
    binary = set(node_kinds[3]["properties"]["op"]["enum"])
    assert unary == set(export.UNARY) and binary == set(export.BINARY)


@pytest.mark.parametrize("name", SYSTEMS)
def test_graphs_are_topological_and_deduplicated(name):
    doc = json.loads(committed(name).read_text())
    assert doc["format"] == "idapbc-graph" and doc["version"] == export.VERSION and doc["model"] == name
    for f in doc["functions"]:
        seen = set()
        for i, node in enumerate(f["nodes"]):
            assert all(a < i for a in node.get("args", [])), (f["name"], i)
            assert node["op"] in export.ARITY or node["op"] in ("const", "input", "param")
            key = json.dumps(node, sort_keys=True)
            assert key not in seen, (f["name"], i, node)
            seen.add(key)
        for out in f["outputs"]:
            rows, cols = out["shape"]
            assert len(out["nodes"]) == rows * cols


def test_drift_check_reports_what_differs(tmp_path):
    doctored = json.loads(committed("uips").read_text())
    md = next(f for f in doctored["functions"] if f["name"] == "M_d")
    md["nodes"].append({"op": "const", "value": 1.5})
    copy = tmp_path / "uips.json"
    copy.write_text(json.dumps(doctored))
    run = subprocess.run(cmd("uips") + ["--check", str(copy)], cwd=CWD, capture_output=True, text=True)
    assert run.returncode == 1
    assert "function M_d" in run.stderr and "Regenerate with" in run.stderr


def test_list_prints_every_registered_system():
    run = subprocess.run([sys.executable, "-m", "idapbc_design", "--list"], cwd=CWD, capture_output=True,
                         text=True, check=True)
    listed = [line.split(":")[0] for line in run.stdout.splitlines()]
    assert listed == SYSTEMS
    assert "convention: paper, first-principles" in run.stdout


def test_unknown_option_is_refused_by_name():
    run = subprocess.run(cmd("uips") + ["--option", "convention=sideways", "--out", "/dev/null"], cwd=CWD,
                         capture_output=True, text=True)
    assert run.returncode == 2 and "unknown option convention=sideways" in run.stderr


def test_a_potential_with_the_extended_vocabulary_exports_and_evaluates_the_same():
    """A V_d-like expression in asinh (and acosh, atanh, log1p, expm1, erf, hypot) exports to
    nodes of those names, and the exported graph, evaluated node by node with Python's math,
    equals CasADi's own evaluation."""
    from types import SimpleNamespace

    import casadi as ca

    from idapbc_design.core import Fn

    q, k = ca.SX.sym("q"), ca.SX.sym("k")
    v_d = (k * ca.asinh(q * k) ** 2 + ca.acosh(1 + q * q) + ca.atanh(q / 2) + ca.log1p(q * q)
           + ca.expm1(-q) * ca.erf(q) + ca.hypot(q, k))
    design = SimpleNamespace(s={"q": q, "k": k}, system=SimpleNamespace(parameters=[SimpleNamespace(name="k")]),
                             units={}, frozen=False)
    fn = Fn(name="V_d", doc="a potential", equation="(none)", role="model", inputs=("q",),
            outputs=[("V_d", v_d)])
    g = export.function_graph(fn, design, export.casadi_op_names())
    ops = {n["op"] for n in g["nodes"]}
    assert {"asinh", "acosh", "atanh", "log1p", "expm1", "erf", "hypot"} <= ops
    assert ops <= set(export.ARITY) | {"input", "param", "const"}
    import math

    py = {"asinh": math.asinh, "acosh": math.acosh, "atanh": math.atanh, "log1p": math.log1p,
          "expm1": math.expm1, "erf": math.erf, "hypot": math.hypot, "sq": lambda a: a * a,
          "add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
          "div": lambda a, b: a / b, "neg": lambda a: -a, "twice": lambda a: 2 * a}
    for qv, kv in [(0.3, 1.5), (-0.7, 0.2), (1.1, 2.0)]:
        vals = []
        for n in g["nodes"]:
            if n["op"] == "input":
                vals.append(qv)
            elif n["op"] == "param":
                vals.append(kv)
            elif n["op"] == "const":
                vals.append(n["value"])
            else:
                vals.append(py[n["op"]](*[vals[a] for a in n["args"]]))
        want = float(ca.Function("f", [q, k], [v_d])(qv, kv))
        assert math.isclose(vals[g["outputs"][0]["nodes"][0]], want, rel_tol=1e-13), (qv, kv)


def test_the_extended_vocabulary_goes_to_sympy_and_back():
    """The symbolic engine reads the new ops (so a residual in them can be proved zero) and
    writes them back as SX of the same value."""
    import math

    import casadi as ca
    import sympy as sp

    from idapbc_design import symbolic

    q = ca.SX.sym("q")
    e = ca.asinh(q) + ca.acosh(1 + q * q) + ca.atanh(q / 2) + ca.log1p(q) + ca.expm1(q) * ca.erf(q) + ca.hypot(q, 2)
    qs = sp.Symbol("q", real=True)
    s = symbolic.to_sympy(e, {"q": qs})
    back = symbolic.to_casadi(s, {"q": q})
    f, g = ca.Function("f", [q], [e]), ca.Function("g", [q], [back])
    for v in (0.3, -0.4, 1.2):
        assert math.isclose(float(f(v)), float(g(v)), rel_tol=1e-13)
        assert math.isclose(float(s.subs(qs, v)), float(f(v)), rel_tol=1e-12)
    # An identity in them is exact zero for the engine.
    z = symbolic.to_sympy(ca.expm1(q) - (ca.exp(q) - 1), {"q": qs})
    assert sp.simplify(z) == 0
