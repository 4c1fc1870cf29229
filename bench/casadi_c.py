"""CasADi's own generated C for `iida_step`, for the benchmarks (never committed).

    python bench/casadi_c.py --out DIR [--float]

Builds the design with ``idapbc_design.core.build`` of a registered system (``--system``, default
``uips``: the same SX expressions that ``controller/model/<system>.json`` is exported from), and
writes into DIR:

* ``iida_step_casadi.c``: CasADi's ``CodeGenerator`` output for
  - ``casadi_iida_step(x[5], p[18]) -> (v, zeta_dot, u1, H_d)``: the function as a CasADi
    user gets it. The parameters are symbols, so they are inputs, and every parameter-only
    subexpression is recomputed at every call;
  - ``casadi_iida_pre(p[18]) -> e[n]`` and ``casadi_iida_step_hoisted(x[5], p[18], e[n])``: the
    same with its parameter-only part taken out by CasADi's own ``extract_parametric``
    (``pre`` once, ``step_hoisted`` per step);
* ``stats.txt``: ``key=value`` lines (instruction and op counts), read by ``bench/build.rs``.

With ``--float``, ``casadi_real`` is ``float`` (CasADi's ``CodeGenerator`` option), for the
Cortex-M4F benchmark (``bench/m4/run.sh``); the C is otherwise as CasADi writes it.

The input order is the JSON's: x = (x, theta, x_dot, theta_dot, zeta), p in the order of
``Params::NAMES``. Both functions are built with ``cse`` on, as the JSON export is.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python-design"))

import casadi as ca  # noqa: E402

from idapbc_design import core  # noqa: E402
from idapbc_design.systems import REGISTRY  # noqa: E402


def design_iida_step(system: str = "uips"):
    """(x, p, outputs, output names) of the design's ``iida_step``: x the JSON inputs, p the
    parameters in ``Params::NAMES`` order."""
    design = core.build(REGISTRY[system])
    s = design.s
    fn = next(f for f in design.functions if f.name == "iida_step")
    x = ca.vertcat(*[s[n] for n in fn.inputs])
    p = ca.vertcat(*[s[q.name] for q in design.system.parameters])
    outs = [ca.densify(e) for _, e in fn.outputs]
    return x, p, outs, [n for n, _ in fn.outputs]

NON_OPS = ("OP_INPUT", "OP_OUTPUT", "OP_CONST", "OP_PARAMETER")


def op_histogram(f: ca.Function) -> dict[str, int]:
    names = {getattr(ca, a): a for a in dir(ca) if a.startswith("OP_")}
    hist: dict[str, int] = {}
    for k in range(f.n_instructions()):
        n = names.get(f.instruction_id(k), f"OP_{f.instruction_id(k)}")
        hist[n] = hist.get(n, 0) + 1
    return hist


def stats(prefix: str, f: ca.Function) -> list[str]:
    h = op_histogram(f)
    ops = sum(v for k, v in h.items() if k not in NON_OPS)
    div = h.get("OP_DIV", 0) + h.get("OP_INV", 0)
    calls = sum(h.get(k, 0) for k in ("OP_SIN", "OP_COS", "OP_TAN", "OP_LOG", "OP_EXP", "OP_SQRT", "OP_POW",
                                      "OP_CONSTPOW", "OP_ATAN2", "OP_ASIN", "OP_ACOS", "OP_ATAN"))
    return [
        f"{prefix}_n_instructions={f.n_instructions()}",
        f"{prefix}_ops={ops}",
        f"{prefix}_divisions={div}",
        f"{prefix}_calls={calls}",
        f"{prefix}_histogram=" + ",".join(f"{k[3:].lower()}:{v}" for k, v in sorted(h.items(), key=lambda kv: -kv[1])),
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--float", action="store_true", help="casadi_real = float")
    ap.add_argument("--system", default="uips", help="a registered system (default uips; bench/m4 uses every one)")
    args = ap.parse_args(argv)

    x, p, outs, out_names = design_iida_step(args.system)
    opts = {"cse": True}
    full = ca.Function("casadi_iida_step", [x, p], outs, ["x", "p"], out_names, opts)

    # The parameter-only part, extracted by CasADi itself.
    step_outs, e_syms, e_vals = ca.extract_parametric(outs, p)
    e = ca.vertcat(*e_syms)
    pre = ca.Function("casadi_iida_pre", [p], [ca.vertcat(*e_vals)], ["p"], ["e"], opts)
    hoisted = ca.Function("casadi_iida_step_hoisted", [x, p, e], step_outs, ["x", "p", "e"], out_names, opts)

    args.out.mkdir(parents=True, exist_ok=True)
    cg_opts = {"with_header": True}
    if args.float:
        cg_opts["casadi_real"] = "float"
    cg = ca.CodeGenerator("iida_step_casadi.c", cg_opts)
    for f in (full, pre, hoisted):
        cg.add(f)
    cg.generate(str(args.out) + "/")

    lines = [f"casadi={ca.__version__}", f"n_hoisted={e.numel()}"]
    lines += stats("full", full) + stats("pre", pre) + stats("hoisted", hoisted)
    (args.out / "stats.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
