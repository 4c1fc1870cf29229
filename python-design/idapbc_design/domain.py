"""The domain of the shape coordinate is an output (docs/math/constructive.md §5).

Along s, from s* outward, at the default parameters, every condition the design rests on
must keep its sign: M_d > 0 (its smallest eigenvalue), γ_s ≠ 0, and every denominator (and
log or sqrt argument) of the law that depends on s. The largest interval around s* where all
of them hold is the design's; a declared domain must lie inside it (else ``DomainError``
names the condition and the point), and without a declaration the engine writes the part
where each condition keeps at least ``MARGIN`` of its value at s*, rounded inwards to two
significant digits, so that the law stays well conditioned (in f32 too: at 1 % the
two-wheeled robot's u_es loses three digits near the edge) and a certificate can prove
M_d > 0 on the closed box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

MARGIN = 0.05
STEPS = 4000


@dataclass
class Condition:
    name: str  # e.g. "M_d > 0", "γ_s ≠ 0", "denominator 2*cos(theta) ≠ 0"
    value: Callable[[np.ndarray], np.ndarray]  # > 0 where the condition holds (normalised by its value at s*)
    margin: bool = True  # False: a hard end (an interval's edge), not a measure of conditioning


@dataclass
class Bound:
    """Where the interval ends on one side: the first condition to fail, and the point."""

    point: float
    condition: str | None  # None: nothing failed within the search range


@dataclass
class Interval:
    lo: Bound
    hi: Bound
    margin_lo: float
    margin_hi: float

    def strict(self) -> tuple[float, float]:
        return self.lo.point, self.hi.point


def scan(conditions: list[Condition], s_star: float, search: tuple[float, float]) -> Interval:
    """The largest interval around s* inside ``search`` on which every condition is > 0."""
    at_star = np.array([s_star])
    norm = []
    for c in conditions:
        v0 = float(c.value(at_star)[0])
        if not (np.isfinite(v0) and v0 > 0):
            raise ValueError(f"{c.name} fails at the equilibrium itself (value {v0:.3e})")
        norm.append((c, v0))

    def side(end: float) -> tuple[Bound, float]:
        xs = np.linspace(s_star, end, STEPS + 1)[1:]
        first_bad, first_margin, which = len(xs), len(xs), None
        for c, v0 in norm:
            v = c.value(xs) / v0
            bad = np.flatnonzero(~(np.isfinite(v) & (v > 0)))
            low = np.flatnonzero(~(np.isfinite(v) & (v >= MARGIN)))
            if bad.size and bad[0] < first_bad:
                first_bad, which = int(bad[0]), c
            if c.margin and low.size:
                first_margin = min(first_margin, int(low[0]))
        margin_point = s_star if first_margin == 0 else (xs[first_margin - 1] if first_margin < len(xs) else end)
        if which is None:
            return Bound(end, None), margin_point
        # Bisect the failing condition between the last good and the first bad point.
        v0 = next(v for c, v in norm if c is which)
        good = s_star if first_bad == 0 else xs[first_bad - 1]
        bad_x = xs[first_bad]
        for _ in range(80):
            mid = 0.5 * (good + bad_x)
            v = which.value(np.array([mid]))[0] / v0
            if np.isfinite(v) and v > 0:
                good = mid
            else:
                bad_x = mid
        # The margin interval never reaches past the strict one (a hard end, such as the
        # interval a series was fitted on, bounds both).
        if abs(margin_point - s_star) > abs(bad_x - s_star):
            margin_point = bad_x
        return Bound(float(bad_x), which.name), float(margin_point)

    lo, mlo = side(search[0])
    hi, mhi = side(search[1])
    return Interval(lo, hi, mlo, mhi)


def rounded(x: float, s_star: float) -> float:
    """x rounded towards s* to two significant digits of its distance from s*, as the
    shortest decimal (0.99, not 0.9900000000000001)."""
    d = x - s_star
    if d == 0:
        return x
    digits = 1 - math.floor(math.log10(abs(d)))
    # (1e-9: 1.02 · 100 is 101.99999999999999 in floating point, and 1.02 must stay 1.02.)
    kept = math.floor(abs(d) * 10.0**digits + 1e-9)
    return s_star + math.copysign(float(f"{kept}e{-digits}"), d)


_SCALAR_ARGS = {"DIV": ("denominator", 1), "INV": ("denominator", 0), "LOG": ("log argument", 0),
                "SQRT": ("sqrt argument", 0)}


def guarded_arguments(exprs: list[ca.SX], syms: list[ca.SX]) -> list[tuple[str, ca.SX]]:
    """Every denominator, log and sqrt argument of ``exprs``, as (kind, SX), deduplicated.

    The expressions are replayed from CasADi's instruction list (after its CSE), so that each
    argument is an SX in ``syms`` that can be evaluated on its own."""
    f = ca.Function("guards", syms, [ca.densify(ca.vec(ca.SX(e))) for e in exprs],
                    {"cse": True, "live_variables": False})
    ops = {getattr(ca, "OP_" + n): n for n in dir_ops()}
    work: dict[int, ca.SX] = {}
    found: dict[str, tuple[str, ca.SX]] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, res = list(f.instruction_input(k)), list(f.instruction_output(k))
        name = ops.get(op)
        if op == ca.OP_INPUT:
            work[res[0]] = syms[ins[0]]
        elif op == ca.OP_CONST:
            work[res[0]] = ca.SX(float(f.instruction_constant(k)))
        elif op == ca.OP_OUTPUT:
            continue
        else:
            args = [work[i] for i in ins]
            work[res[0]] = _apply(name, args)
            if name in _SCALAR_ARGS:
                kind, i = _SCALAR_ARGS[name]
                e = args[i]
                if not e.is_constant():
                    found.setdefault(str(e), (kind, e))
    return list(found.values())


def dir_ops() -> list[str]:
    return [a[3:] for a in dir(ca) if a.startswith("OP_")]


def _apply(name: str, a: list[ca.SX]) -> ca.SX:
    unary = {"NEG": lambda x: -x, "SQ": lambda x: x * x, "TWICE": lambda x: 2 * x, "INV": lambda x: 1 / x,
             "SQRT": ca.sqrt, "EXP": ca.exp, "LOG": ca.log, "SIN": ca.sin, "COS": ca.cos, "TAN": ca.tan,
             "ASIN": ca.asin, "ACOS": ca.acos, "ATAN": ca.atan, "SINH": ca.sinh, "COSH": ca.cosh,
             "TANH": ca.tanh, "FABS": ca.fabs, "SIGN": ca.sign, "FLOOR": ca.floor, "CEIL": ca.ceil,
             "NOT": ca.logic_not, "ASSIGN": lambda x: x, "ASINH": ca.asinh, "ACOSH": ca.acosh,
             "ATANH": ca.atanh, "LOG1P": ca.log1p, "EXPM1": ca.expm1, "ERF": ca.erf}
    binary = {"ADD": lambda x, y: x + y, "SUB": lambda x, y: x - y, "MUL": lambda x, y: x * y,
              "DIV": lambda x, y: x / y, "POW": lambda x, y: x**y, "CONSTPOW": lambda x, y: x**y,
              "ATAN2": ca.atan2, "FMIN": ca.fmin, "FMAX": ca.fmax, "FMOD": ca.fmod, "COPYSIGN": ca.copysign,
              "LT": lambda x, y: x < y, "LE": lambda x, y: x <= y, "EQ": lambda x, y: x == y,
              "NE": lambda x, y: x != y, "AND": ca.logic_and, "OR": ca.logic_or,
              "IF_ELSE_ZERO": lambda x, y: ca.if_else(x, y, 0), "HYPOT": ca.hypot}
    if name in unary:
        return unary[name](a[0])
    return binary[name](a[0], a[1])
