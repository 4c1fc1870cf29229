"""CasADi SX functions to ``idapbc-graph`` JSON (docs/graph-format.md).

The node list is read from CasADi's instruction API (``cse`` on,
``live_variables`` off). Op ids are mapped to names through CasADi's own
``OP_*`` constants, by name, at export time: no integer is hard-coded here.
"""

from __future__ import annotations

import hashlib
import struct
import inspect
import json
import math
from pathlib import Path

import casadi as ca

from . import __version__, symbolic
from .core import Design, Fn

FORMAT = "idapbc-graph"
VERSION = 2

# The format's vocabulary: op name -> arity (docs/graph-format.md, "Nodes").
UNARY = (
    "neg sq twice inv sqrt exp log sin cos tan asin acos atan sinh cosh tanh fabs sign floor ceil not"
    " asinh acosh atanh log1p expm1 erf"
).split()
BINARY = (
    "add sub mul div pow constpow atan2 fmin fmax fmod copysign lt le eq ne and or if_else_zero hypot"
).split()
ARITY = {**{o: 1 for o in UNARY}, **{o: 2 for o in BINARY}}


class ExportError(Exception):
    """The expression uses something the format cannot carry."""


def casadi_op_names() -> dict[int, str]:
    """CasADi op id -> lower-case name, from the ``casadi.OP_*`` constants."""
    names: dict[int, str] = {}
    for attr in sorted(dir(ca)):
        if attr.startswith("OP_"):
            op_id = getattr(ca, attr)
            if op_id in names:
                raise ExportError(f"casadi op id {op_id} has two names: {names[op_id]}, {attr}")
            names[op_id] = attr[3:].lower()
    return names


def script_sha256(system_file: Path) -> str:
    """SHA-256 of the sources a model file comes from: the design core (every module outside
    ``systems/``) and the system's own module, each as name NUL bytes NUL, sorted by name. A
    file of the package is named by its path relative to the package (``core.py``,
    ``systems/uips.py``); a module outside it (``idapbc design PATH/module.py``) by
    ``module/<its file name>``, so that the hash does not depend on where the folder is. Other
    systems and the registry are left out, so adding a system changes no other system's file;
    files a module imports from beside it are not covered."""
    root = Path(__file__).resolve().parent
    system_file = system_file.resolve()

    def key(p: Path) -> str:
        return p.relative_to(root).as_posix() if p.is_relative_to(root) else f"module/{p.name}"

    files = [p for p in root.rglob("*.py") if "systems" not in p.relative_to(root).parts]
    if system_file not in files:
        files.append(system_file)
    h = hashlib.sha256()
    for path in sorted(files, key=key):
        h.update(key(path).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def function_graph(fn: Fn, design: Design, ops: dict[int, str]) -> dict:
    """Export one function as a flat, topologically ordered, deduplicated node list."""
    s = design.s
    sym_names = list(fn.inputs) + [p.name for p in design.system.parameters]
    in_syms = [s[n] for n in sym_names]
    outs = [ca.densify(e) for _, e in fn.outputs]
    f = ca.Function(fn.name, in_syms, outs, {"cse": True, "live_variables": False})

    nodes: list[dict] = []
    index: dict[str, int] = {}  # canonical key -> node index (hash-consing)
    slot: dict[int, int] = {}  # CasADi work slot -> node index
    out_nodes = [[None] * e.numel() for e in outs]

    def add(node: dict) -> int:
        key = json.dumps(node, sort_keys=True)
        if key not in index:
            index[key] = len(nodes)
            nodes.append(node)
        return index[key]

    for k in range(f.n_instructions()):
        op = ops.get(f.instruction_id(k))
        ins = list(f.instruction_input(k))
        res = list(f.instruction_output(k))
        if op == "input":
            name = sym_names[ins[0]]
            kind = "input" if ins[0] < len(fn.inputs) else "param"
            slot[res[0]] = add({"op": kind, "name": name})
        elif op == "const":
            value = float(f.instruction_constant(k))
            if not math.isfinite(value):
                raise ExportError(f"{fn.name}: non-finite constant {value}")
            slot[res[0]] = add({"op": "const", "value": value})
        elif op == "output":
            out_nodes[res[0]][res[1]] = slot[ins[0]]
        elif op in ARITY:
            if len(ins) != ARITY[op]:
                raise ExportError(f"{fn.name}: op {op} has {len(ins)} arguments, expected {ARITY[op]}")
            slot[res[0]] = add({"op": op, "args": [slot[i] for i in ins]})
        else:
            raise ExportError(f"{fn.name}: casadi op {op!r} is not in the idapbc-graph vocabulary")

    outputs = []
    for (name, _), e, col_major in zip(fn.outputs, outs, out_nodes):
        rows, cols = e.shape
        if any(n is None for n in col_major):
            raise ExportError(f"{fn.name}.{name}: an output entry was never written")
        row_major = [col_major[c * rows + r] for r in range(rows) for c in range(cols)]
        out = {"name": name, "shape": [rows, cols], "nodes": row_major}
        if name in design.units:
            out["unit"] = design.units[name]
        outputs.append(out)
    out = {
        "name": fn.name,
        "doc": fn.doc,
        "equation": fn.equation,
        "role": fn.role,
        "inputs": list(fn.inputs),
        "outputs": outputs,
        "nodes": nodes,
    }
    out["sha256"] = graph_sha256(out)
    if fn.role == "residual" and not design.frozen:  # a series' float coefficients cannot cancel exactly
        syms = symbolic.symbols_of(design.system)
        # At the defaults, the damping's parameters (those of D) kept symbolic: a certificate
        # with the friction set to 0 (`verify --certify --damping none`) is still covered.
        damping = {v.name() for v in ca.symvar(ca.SX(design.model.D))}
        defaults = {p.name: p.default for p in design.system.parameters if p.name not in damping}
        proof = symbolic.proof_of_zero(dict(fn.outputs)["residual"], syms, [syms[n] for n in design.s.names["q"]],
                                       defaults)
        if proof is not None:
            out["identically_zero"] = proof
    return out


def _input(i) -> dict:
    d = {"name": i.name, "symbol": i.symbol, "unit": i.unit, "doc": i.doc,
         "domain": [float(i.domain[0]), float(i.domain[1])], "role": i.role}
    if i.guarded:
        d["guarded"] = True
    return d


def _parameter(p) -> dict:
    d = {"name": p.name, "unit": p.unit, "doc": p.doc, "default": float(p.default), "kind": p.kind,
         "constraint": p.constraint}
    if p.role is not None:
        d["role"] = p.role
    return d


def _rig(system) -> dict | None:
    """The module's rig in the JSON's layout: one entry per configuration coordinate, in the
    state's order (docs/graph-format.md, "Rig"). Refused (``ExportError``) when it names a
    coordinate the system does not have, misses one, or leaves ``per_rev`` out for a
    coordinate that is not an angle."""
    rig = system.rig
    if rig is None:
        return None
    q = [i for i in system.inputs if i.role == "q"]
    names = [i.name for i in q]

    def per_coordinate(what: str, given: dict, default=None) -> list:
        unknown = sorted(set(given) - set(names))
        if unknown:
            raise ExportError(f"rig: {what} names {', '.join(unknown)}, not a configuration coordinate "
                              f"({', '.join(names)})")
        out = []
        for i in q:
            if i.name in given:
                out.append(given[i.name])
            elif default is not None and default(i) is not None:
                out.append(default(i))
            else:
                raise ExportError(f"rig: {what} gives nothing for {i.name}"
                                  + (" (not an angle: what does one revolution measure?)" if what == "per_rev" else ""))
        return out

    def positive(what: str, values: list) -> list:
        for name, v in zip(names, values):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ExportError(f"rig: {what} of {name} must be finite and > 0, got {v!r}")
        return values

    d = {
        "what": rig.what,
        "supply": positive("supply", [float(rig.supply)] * len(q))[0],
        "rate_hz": positive("rate_hz", [float(rig.rate_hz)] * len(q))[0],
        "counts_per_rev": positive("encoders", [int(v) for v in per_coordinate("encoders", rig.encoders)]),
        "per_rev": positive("per_rev", [float(v) for v in per_coordinate(
            "per_rev", rig.per_rev, lambda i: 2 * math.pi if i.unit == "rad" else None)]),
        "max_rate": positive("max_rate", [float(v) for v in per_coordinate("max_rate", rig.max_rate)]),
    }
    if rig.dead_zone is not None:
        if not (math.isfinite(rig.dead_zone) and 0 <= rig.dead_zone < rig.supply):
            raise ExportError(f"rig: dead_zone must be in [0, supply), got {rig.dead_zone!r}")
        d["dead_zone"] = float(rig.dead_zone)
    return d


def document(design: Design, source: Path | None = None) -> dict:
    """The JSON document; ``source`` is the system's module file (default: the file that
    defines its ``model``)."""
    ops = casadi_op_names()
    system = design.system
    source = source if source is not None else Path(inspect.getsourcefile(system.model))
    return {
        "format": FORMAT,
        "version": VERSION,
        "model": system.name,
        "options": dict(sorted(design.options.items())),
        "spec": system.spec,
        "generator": {
            "name": "idapbc_design",
            "version": __version__,
            "casadi": ca.__version__,
            "script_sha256": script_sha256(source),
        },
        "inputs": [_input(i) for i in system.inputs],
        "parameters": [_parameter(p) for p in system.parameters],
        **({"rig": rig} if (rig := _rig(system)) is not None else {}),
        "functions": _with_covers([function_graph(fn, design, ops) for fn in design.functions], design),
    }


def graph_sha256(fn: dict) -> str:
    """The content hash of one exported graph (docs/graph-format.md, "Content hashes"): its
    name, inputs, nodes (a constant by its IEEE bits) and outputs, one line each. The
    verifier recomputes it (codegen's `Function::content_sha256`), so that a proof is taken
    only for the exact graph the design proved."""
    lines = [f"function {fn['name']}", "inputs " + " ".join(fn["inputs"])]
    for n in fn["nodes"]:
        op = n["op"]
        if op in ("input", "param"):
            lines.append(f"{op} {n['name']}")
        elif op == "const":
            lines.append("const " + struct.pack(">d", n["value"]).hex())
        else:
            lines.append(op + "".join(f" {a}" for a in n["args"]))
    for o in fn["outputs"]:
        rows, cols = o["shape"]
        lines.append(f"output {o['name']} {rows} {cols}" + "".join(f" {i}" for i in o["nodes"]))
    return hashlib.sha256(("\n".join(lines) + "\n").encode()).hexdigest()


def _with_covers(functions: list[dict], design: Design) -> list[dict]:
    """A proved residual names the graphs its identity is composed of, with their hashes."""
    by_name = {f["name"]: f for f in functions}
    for fn, out in zip(design.functions, functions):
        if "identically_zero" in out:
            missing = [c for c in fn.covers if c not in by_name]
            if missing:
                raise ExportError(f"{fn.name}: covers {missing}, which are not exported")
            out["covers"] = {c: by_name[c]["sha256"] for c in (fn.name, *fn.covers)}
    return functions


def dumps(doc: dict) -> str:
    """The fixed layout: two-space indent, one node per line, keys in schema order."""

    def one(v) -> str:
        return json.dumps(v, ensure_ascii=False, allow_nan=False)

    def obj_lines(items: list[str], indent: str) -> str:
        inner = indent + "  "
        return "{\n" + ",\n".join(inner + it for it in items) + "\n" + indent + "}"

    def list_lines(values: list[str], indent: str) -> str:
        if not values:
            return "[]"
        inner = indent + "  "
        return "[\n" + ",\n".join(inner + v for v in values) + "\n" + indent + "]"

    def function(fn: dict, indent: str) -> str:
        ind = indent + "  "
        items = [f"{one(k)}: {one(fn[k])}" for k in ("name", "doc", "equation", "role", "inputs")]
        if "identically_zero" in fn:
            items.append(f'"identically_zero": {one(fn["identically_zero"])}')
            items.append(f'"covers": {one(fn["covers"])}')
        items.append(f'"sha256": {one(fn["sha256"])}')
        items.append('"outputs": ' + list_lines([one(o) for o in fn["outputs"]], ind))
        items.append('"nodes": ' + list_lines([one(n) for n in fn["nodes"]], ind))
        return obj_lines(items, indent)

    top = [f"{one(k)}: {one(doc[k])}" for k in ("format", "version", "model", "options", "spec")]
    top.append('"generator": ' + one(doc["generator"]))
    top.append('"inputs": ' + list_lines([one(i) for i in doc["inputs"]], "  "))
    top.append('"parameters": ' + list_lines([one(p) for p in doc["parameters"]], "  "))
    if "rig" in doc:
        top.append('"rig": ' + one(doc["rig"]))
    top.append('"functions": ' + list_lines([function(f, "    ") for f in doc["functions"]], "  "))
    return obj_lines(top, "") + "\n"
