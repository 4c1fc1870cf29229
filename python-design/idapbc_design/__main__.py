"""``python -m idapbc_design --model NAME --out <file>``: build, check, then write the JSON.

``--list`` prints the registered systems. ``--check <file>`` regenerates in memory and
compares with ``<file>`` byte for byte (the drift test); it exits 1 with a summary of what
differs. A refused design exits 2, naming the check, its equation and the worst point.
"""

from __future__ import annotations

import argparse
import difflib
import json
import sys
import time
from pathlib import Path

from . import checks, core, export
from .systems import REGISTRY


def generate(model: str, options: dict[str, str], points: int) -> tuple[str, list[checks.Report]]:
    """Build, check (raising :class:`checks.DesignError`), and serialise."""
    design = core.build(REGISTRY[model], **options)
    reports = checks.run_all(design, points=points)
    return export.dumps(export.document(design)), reports


def drift_summary(committed: str, fresh: str) -> str:
    """Which functions changed, by node count, and the first differing lines."""
    lines = []
    try:
        old = {f["name"]: f for f in json.loads(committed)["functions"]}
        new = {f["name"]: f for f in json.loads(fresh)["functions"]}
        for name in sorted(set(old) | set(new)):
            a, b = old.get(name), new.get(name)
            if a != b:
                na = len(a["nodes"]) if a else "absent"
                nb = len(b["nodes"]) if b else "absent"
                lines.append(f"  function {name}: nodes {na} -> {nb}")
        oj, nj = json.loads(committed), json.loads(fresh)
        for key in ("generator", "inputs", "parameters", "options", "version"):
            if oj.get(key) != nj.get(key):
                lines.append(f"  top-level {key!r} differs")
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        lines.append(f"  the committed file is not a readable idapbc-graph ({e})")
    diff = list(difflib.unified_diff(committed.splitlines(), fresh.splitlines(), "committed", "regenerated",
                                     n=0, lineterm=""))
    lines.append(f"  {sum(1 for d in diff if d[:1] in '+-') - 2} changed lines; first ones:")
    lines.extend("    " + d[:160] for d in diff[2:12])
    return "\n".join(lines)


def parse_options(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise argparse.ArgumentTypeError(f"--option takes KEY=VALUE, got {item!r}")
        out[key] = value
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m idapbc_design", description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=sorted(REGISTRY), default="uips")
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                    help="a model option, e.g. convention=first-principles for uips (see --list)")
    ap.add_argument("--points", type=int, default=checks.DEFAULT_POINTS,
                    help="domain points per parameter set for the residual checks")
    out = ap.add_mutually_exclusive_group(required=True)
    out.add_argument("--list", action="store_true", help="print the registered systems and exit")
    out.add_argument("--out", type=Path, help="write the JSON here (only if its content changes)")
    out.add_argument("--check", type=Path, help="compare a regenerated file with this one (drift test)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)

    if args.list:
        for name, system in sorted(REGISTRY.items()):
            opts = "".join(f"; option {k}: {', '.join(v)}" for k, v in system.options.items())
            print(f"{name}: {system.title} ({system.spec}{opts})")
        return 0
    try:
        options = parse_options(args.option)
    except argparse.ArgumentTypeError as e:
        ap.error(str(e))
    t0 = time.perf_counter()
    try:
        text, reports = generate(args.model, options, args.points)
    except checks.DesignError as e:
        print(f"idapbc_design: refused: {e}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"idapbc_design: {e}", file=sys.stderr)
        return 2
    if not args.quiet:
        for r in reports:
            print(r.line(), file=sys.stderr)
    if args.check is not None:
        try:
            committed = args.check.read_text(encoding="utf-8")
        except OSError as e:
            print(f"idapbc_design: drift: cannot read {args.check}: {e}", file=sys.stderr)
            return 1
        if committed != text:
            print(f"idapbc_design: drift: {args.check} differs from a fresh generation.\n"
                  f"{drift_summary(committed, text)}\n"
                  f"Regenerate with: python -m idapbc_design --model {args.model} --out {args.check}",
                  file=sys.stderr)
            return 1
        print(f"idapbc_design: {args.check} is up to date ({time.perf_counter() - t0:.2f} s)", file=sys.stderr)
        return 0
    old = args.out.read_text(encoding="utf-8") if args.out.exists() else None
    if old != text:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")
        state = "written"
    else:
        state = "unchanged"
    if not args.quiet:
        print(f"idapbc_design: {args.out} {state} ({time.perf_counter() - t0:.2f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
