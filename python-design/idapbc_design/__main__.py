"""``python -m idapbc_design --model NAME | --module PATH --out <file>``: derive, check, then
write the JSON and its design report (``<name>.design.md`` beside it).

``--model NAME`` designs a shipped system (``--list`` prints them); ``--module PATH`` a system
module anywhere on disk that imports ``idapbc_design`` (``loader.py``). ``--check <file>``
regenerates in memory and compares with ``<file>`` and its design report byte for byte (the
drift test); it exits 1 with a summary of what differs. ``--numeric`` solves every ODE and
quadrature of the construction by its Chebyshev series instead of a closed form.

Exit status: 0 on success; 2 with one line on standard error for a refused design
(``idapbc_design: refused: …``, naming the check or the condition, its equation and the
point) and for an input it cannot use (``idapbc_design: error: …``: an unknown system, a
module that does not import or has no ``SYSTEM``, a bad ``--option``, an output it cannot
write); 1 on drift.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import sys
import time
from pathlib import Path

from . import checks, core, export, loader, report
from .errors import DesignError
from .export import ExportError
from .series import SeriesError
from .symbolic import SymbolicError
from .system import System
from .systems import REGISTRY


class UsageError(Exception):
    """An argument the design script cannot use: one line, exit 2."""


def report_path(json_path: Path) -> Path:
    """``controller/model/uips.json`` → ``controller/model/uips.design.md``."""
    return json_path.with_name(json_path.stem + ".design.md")


def shipped(model: str) -> System:
    """The shipped system ``model``, or an :class:`UsageError` listing them."""
    if model not in REGISTRY:
        raise UsageError(f"no shipped system named {model!r}; the shipped systems are "
                         f"{', '.join(sorted(REGISTRY))} (or give a system module's path)")
    return REGISTRY[model]


def generate(model: str | System, options: dict[str, str], points: int, numeric: bool = False,
             json_name: str | None = None, source: Path | None = None,
             command: str | None = None) -> tuple[str, str, list[checks.Report]]:
    """Build, check (raising :class:`DesignError`), and serialise: (JSON, report, checks).
    ``model`` is a shipped system's name or a :class:`System` (from ``source``, its module)."""
    system = shipped(model) if isinstance(model, str) else model
    design = core.build(system, numeric=numeric, **options)
    reports = checks.run_all(design, points=points)
    doc = export.document(design, source)
    proofs = {f["name"]: f["identically_zero"] for f in doc["functions"] if "identically_zero" in f}
    md = report.markdown(design, json_name or f"{system.name}.json", proofs, command)
    return export.dumps(doc), md, reports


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


def report_drift(committed: str, fresh: str) -> str:
    diff = list(difflib.unified_diff(committed.splitlines(), fresh.splitlines(), "committed", "regenerated",
                                     n=0, lineterm=""))
    return "\n".join("    " + d[:160] for d in diff[2:14])


def parse_options(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise UsageError(f"--option takes KEY=VALUE, got {item!r}")
        out[key] = value
    return out


def writable(path: Path) -> None:
    """An :class:`UsageError` now, before the design runs, if ``path`` cannot be written: it is
    a directory, or its nearest existing parent is not a writable directory."""
    if path.is_dir():
        raise UsageError(f"cannot write {path}: it is a directory")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"cannot write {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"cannot write {path}: {parent} is not writable")


def write(path: Path, text: str) -> str:
    """Writes ``text`` to ``path`` unless it holds it already: ``written`` or ``unchanged``."""
    try:
        old = path.read_text(encoding="utf-8") if path.is_file() else None
        if old == text:
            return f"{path} unchanged"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except OSError as e:
        raise UsageError(f"cannot write {path}: {e.strerror or e}") from None
    return f"{path} written"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m idapbc_design", description=__doc__.splitlines()[0])
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--model", default=None,
                       help=f"a shipped system: {', '.join(sorted(REGISTRY))} (default uips)")
    which.add_argument("--module", type=Path, default=None,
                       help="a system module anywhere on disk that imports idapbc_design and binds SYSTEM")
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                    help="a model option, e.g. convention=first-principles for uips (see --list)")
    ap.add_argument("--points", type=int, default=checks.DEFAULT_POINTS,
                    help="domain points per parameter set for the residual checks")
    ap.add_argument("--numeric", action="store_true",
                    help="solve every ODE and quadrature of the construction by its Chebyshev series "
                         "(constructive.md §4.2) instead of a closed form")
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
    t0 = time.perf_counter()
    target = args.out if args.out is not None else args.check
    source = where = None
    try:
        options = parse_options(args.option)
        if args.out is not None:
            writable(args.out)
            writable(report_path(args.out))
        if args.module is not None:
            system = loader.load(args.module)
            source, where = args.module, f"{args.module}: "
            command = f"idapbc design {args.module.name}"
        else:
            system = shipped(args.model or "uips")
            command = None
        text, md, reports = generate(system, options, args.points, args.numeric, target.name, source, command)
    except (UsageError, loader.ModuleError) as e:
        print(f"idapbc_design: error: {e}", file=sys.stderr)
        return 2
    except DesignError as e:
        print(f"idapbc_design: refused: {where or ''}{e}", file=sys.stderr)
        return 2
    except (ValueError, SeriesError, SymbolicError, ExportError) as e:
        print(f"idapbc_design: {where or ''}{loader.one_line(str(e))}", file=sys.stderr)
        return 2
    if not args.quiet and args.check is not None:
        print(md, file=sys.stderr)
        for r in reports:
            print(r.line(), file=sys.stderr)
    if args.check is not None:
        how = f"--module {args.module}" if args.module is not None else f"--model {system.name}"
        regenerate = f"Regenerate with: python -m idapbc_design {how} --out {args.check}"
        for path, fresh in ((args.check, text), (report_path(args.check), md)):
            try:
                committed = path.read_text(encoding="utf-8")
            except OSError as e:
                print(f"idapbc_design: drift: cannot read {path}: {e}\n{regenerate}", file=sys.stderr)
                return 1
            if committed != fresh:
                summary = drift_summary(committed, fresh) if path == args.check else report_drift(committed, fresh)
                print(f"idapbc_design: drift: {path} differs from a fresh generation.\n{summary}\n{regenerate}",
                      file=sys.stderr)
                return 1
        print(f"idapbc_design: {args.check} and {report_path(args.check).name} are up to date "
              f"({time.perf_counter() - t0:.2f} s)", file=sys.stderr)
        return 0
    try:
        states = [write(path, fresh) for path, fresh in ((args.out, text), (report_path(args.out), md))]
    except UsageError as e:
        print(f"idapbc_design: error: {e}", file=sys.stderr)
        return 2
    if not args.quiet:
        print(md, file=sys.stderr)
        for r in reports:
            print(r.line(), file=sys.stderr)
        print(f"idapbc_design: {'; '.join(states)} ({time.perf_counter() - t0:.2f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
