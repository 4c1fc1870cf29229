"""The JSON: deterministic, by-name op mapping, schema vocabulary, drift detection."""

import json
import subprocess
import sys

from conftest import COMMITTED, REPO
from idapbc_design import export

CMD = [sys.executable, "-m", "idapbc_design", "--model", "uips", "--quiet"]
CWD = REPO / "python-design"


def test_two_runs_are_byte_identical(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        subprocess.run(CMD + ["--out", str(out)], cwd=CWD, check=True)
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


def test_graphs_are_topological_and_deduplicated():
    doc = json.loads(COMMITTED.read_text())
    assert doc["format"] == "idapbc-graph" and doc["version"] == 1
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
    doctored = json.loads(COMMITTED.read_text())
    md = next(f for f in doctored["functions"] if f["name"] == "M_d")
    md["nodes"].append({"op": "const", "value": 1.5})
    copy = tmp_path / "uips.json"
    copy.write_text(json.dumps(doctored))
    run = subprocess.run(CMD + ["--check", str(copy)], cwd=CWD, capture_output=True, text=True)
    assert run.returncode == 1
    assert "function M_d" in run.stderr and "Regenerate with" in run.stderr
