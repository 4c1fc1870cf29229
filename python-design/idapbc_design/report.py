"""The design report, ``<model>.design.md`` beside the JSON: for each derived function the
equation it solves, the method (closed form and how it was checked, or a series with its
degree and bound), the result in readable form, and the computed domain
(docs/math/constructive.md §4-§6). It is written with the JSON and drift-checked with it.
"""

from __future__ import annotations

import casadi as ca
import sympy as sp

from . import __version__
from .core import Design
from .domain import MARGIN


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown(design: Design, json_name: str, identically_zero: dict[str, str],
             command: str | None = None) -> str:
    """The report; ``command`` is how it was written (default ``idapbc design --model NAME``)."""
    system, d = design.system, design.designed
    command = command or f"idapbc design --model {system.name}"
    lines = [f"# `{system.name}`: the design, as the engine derived it", "",
             f"Written by `{command}` beside `{json_name}` (idapbc_design "
             f"{__version__}, casadi {ca.__version__}, sympy {sp.__version__}); the drift check keeps it equal "
             "to a fresh generation. The method: `docs/math/constructive.md`; the system: "
             f"`{system.spec}`.", ""]
    if d is None:
        lines += ["M_d and V_d are declared by the system module (a published design, or one outside the class "
                  "of constructive.md §1): the engine checks them, it does not derive them.", ""]
    else:
        c = design.model.construction
        kind = "K1 (the γ-construction)" if type(c.kinetic).__name__ == "K1" else "K2 (the rank-one construction)"
        lines += [f"Shape coordinate `{d.shape}` (the other: `{d.other}`); construction {kind}; "
                  f"Φ = {'(P/2) z²' if c.Phi is None else 'declared'}.", "",
                  "| function | solves | method | result |", "|---|---|---|---|"]
        for it in d.items:
            lines.append(f"| {_cell(it.name)} | {_cell(it.equation)} | {_cell(it.method)} | `{_cell(it.result)}` |")
        lines.append("")
        if d.legend:
            lines += ["where the model's own parameter-only expressions (kept whole) are "
                      + "; ".join(f"`{k} = {v}`" for k, v in d.legend.items()) + ".", ""]
        if d.frozen:
            lines += [f"**Series at the default parameters.** The series above fix {', '.join(d.frozen)} at their "
                      "defaults: the design holds for those values only, and the residual checks run at them.", ""]
    shape = next((i for i in system.inputs if i.guarded), None)
    if design.interval is not None and shape is not None:
        iv = design.interval

        def end(b) -> str:
            return (f"{b.point:.10g} ({b.condition} fails there)" if b.condition
                    else f"{b.point:.10g} (the end of the search range: nothing fails before it)")

        lines += [f"## The domain of `{shape.name}` (constructive.md §5)", "",
                  f"Scanned from {shape.name}* outwards at the default parameters: M_d > 0, γ_s ≠ 0, and every "
                  "denominator, log and sqrt argument of the law that depends on it.", "",
                  f"- the design holds from {end(iv.lo)} to {end(iv.hi)};",
                  f"- every condition keeps at least {MARGIN:.0%} of its value at {shape.name}* on "
                  f"[{iv.margin_lo:.6g}, {iv.margin_hi:.6g}];"]
        lo, hi = shape.domain
        if design.domain_source == "declared":
            lines.append(f"- the module declares [{lo:g}, {hi:g}], inside: kept (the designer may restrict it).")
        else:
            lines.append(f"- written to the JSON: [{lo:g}, {hi:g}] (the margin interval, rounded inwards).")
        lines.append("")
    lines += ["## J_2", "",
              "Derived from the kinetic PDE (14) (docs/math/general.md §2.3): pivot "
              f"`{design.s.names['q'][design.j2_solve.pivot]}`, components kept (a, b) = {design.j2_kept}.", ""]
    lines += ["## Residuals proved identically zero", ""]
    for fn in design.functions:
        if fn.role == "residual":
            how = identically_zero.get(fn.name)
            verdict = {"structural": "zero structurally (CasADi)", "sympy": "zero exactly (sympy)",
                       "sympy_defaults": "zero exactly (sympy) for any friction (D's parameters symbolic) "
                                         "with every other parameter at its default (too large to simplify "
                                         "with all of them symbolic)"}.get(
                how, "not proved symbolically: checked on the sampled domain (and by `idapbc verify --certify`)")
            lines.append(f"- `{fn.name}` {fn.equation}: {verdict}")
    return "\n".join(lines) + "\n"
