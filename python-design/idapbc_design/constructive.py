"""The constructive engine: M_d, z and V_d derived from the model and a few declared choices
(docs/math/constructive.md), never typed in.

From a :class:`~idapbc_design.system.Construction` (the shape coordinate s, K1 or K2, Φ) it

1. checks that the model is in the class of §1, and refuses it by the condition that fails
   (``errors.ClassError`` and its subclasses);
2. forms the kinetic condition (K) of §2 and solves it: K1 as an ODE for γ_o (linear,
   Bernoulli, or a quadrature), K2 by integrating dM_d/ds = −φ G Gᵀ;
3. builds M_d (K1: from M_d G⊥ᵀ = M γ and the free entry Gᵀ M_d G), then z and V_d by the
   quadratures of §3;
4. solves each ODE and quadrature in closed form first (sympy), substitutes the result back
   and checks it (exactly where ``symbolic.is_identically_zero`` decides, otherwise on the
   domain to 1e-12 relative), and otherwise, or with ``numeric``, by a Chebyshev series
   (``series.py``, §4.2);
5. chooses, among the equivalent closed forms sympy offers, the one with the fewest
   per-step operations (the cart-pole's z = x − 3 l ln((1 + sin θ)/cos θ), say).

Everything it returns is CasADi SX in the core's symbols; the core then derives J_2, the law
and the checks exactly as for a declared design. The domain of s (§5) is computed by the
core after the law is built (``domain.py``), since the law's denominators bound it too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np
import sympy as sp

from . import series, symbolic
from .errors import (ConstructionError, ConstructionMismatchError, GAndMVaryError, GDependsOnOtherError,
                     MDependsOnOtherError, PotentialDependsOnOtherError)
from .system import K1, K2, Construction, Model, RankOneInertia, System

# A closed form is accepted when it equals a Gauss–Legendre quadrature (or an ODE residual
# vanishes) to this relative error at every checked point (constructive.md §4).
CLOSED_TOL = 1e-12
# Op weights of the per-step cost that picks among equivalent forms: a call to a
# transcendental function costs about as much as a handful of arithmetic ops.
CALL_WEIGHT = 8


@dataclass
class Item:
    """One derived function, as the design report prints it."""

    name: str  # e.g. "γ_o", "M_d", "z", "V_d"
    equation: str  # what it solves
    method: str  # closed form (and how it was checked), or the series with degree and bound
    result: str  # readable
    series: series.Series | None = None  # when a series solved it


@dataclass
class Designed:
    """The construction's results, in the core's SX symbols."""

    M_d: ca.SX
    V_d: ca.SX
    z: ca.SX
    gamma: ca.SX  # 2×1, γ = M⁻¹ M_d G⊥ᵀ, in the order of q
    gamma_s: ca.SX
    inertia: RankOneInertia | None  # K2's ODE, for the core's short ∇_q of the kinetic energy
    kinetic_residual: tuple[ca.SX, ca.SX] | None  # (K) and its scale, for res_inertia (K1 with M(s))
    items: list[Item] = field(default_factory=list)
    shape: str = ""
    other: str = ""
    frozen: tuple[str, ...] = ()  # parameters a series fixed at their defaults
    # Where the construction holds: the interval it was given, less where an ODE coefficient
    # or an integrand is not finite.
    interval: tuple[float, float] = (-np.inf, np.inf)
    legend: dict[str, str] = field(default_factory=dict)  # the atoms the results name, and their values


class _Context:
    """The sympy side of one construction: symbols, atoms, and where things are checked."""

    def __init__(self, system: System, s, construction: Construction, interval: tuple[float, float],
                 numeric: bool):
        self.system = system
        self.sx = s  # core.Symbols
        self.numeric = numeric
        self.interval = interval
        self.syms = symbolic.symbols_of(system)
        self.legend: dict[str, str] = {}  # atom name → its value, for the report
        self.defaults = {p.name: float(p.default) for p in system.parameters}
        # Declared parameter-only expressions (γ_s = (a1 + a2)/I1, say) are kept as atoms: a
        # result may then keep them whole, which is how the designer wrote them.
        self.atoms: dict[sp.Symbol, tuple[sp.Expr, ca.SX]] = {}
        qn = s.names["q"]
        self.s_name = construction.shape
        self.o_name = qn[1 - qn.index(construction.shape)]
        self.s = self.syms[self.s_name]
        self.si = qn.index(construction.shape)
        self.oi = 1 - self.si

    def sympy(self, e: ca.SX, atoms: bool = False):
        """e as sympy; with ``atoms``, its compound parameter-only parts become atoms."""
        if not atoms:
            return symbolic.to_sympy(e, self.syms)
        return symbolic.to_sympy(e, self.syms, self._model_atom, frozenset(i.name for i in self.system.inputs))

    def _model_atom(self, value: sp.Expr, e: ca.SX) -> sp.Expr:
        for a, (v, _) in self.atoms.items():
            if v == value:
                return a
        sign = {"positive": True} if value.is_positive else {"negative": True} if value.is_negative else {}
        a = sp.Dummy(f"c{len(self.atoms)}", real=True, **sign)
        self.atoms[a] = (value, e)
        return a

    def atom(self, name: str, e: ca.SX) -> sp.Expr:
        """A declared expression as sympy: a symbol of its own when it is a compound of
        parameters only, the expression itself otherwise."""
        value = self.sympy(e)
        free = {str(v) for v in getattr(value, "free_symbols", set())}
        if not free or any(n in free for n in (i.name for i in self.system.inputs)) or value.is_Symbol \
                or (-value).is_Symbol:
            return value
        # The atom keeps the sign sympy can prove for the expression (−1/A < 0 for A > 0).
        sign = {"positive": True} if value.is_positive else {"negative": True} if value.is_negative else {}
        a = sp.Dummy(name, real=True, **sign)
        self.atoms[a] = (value, ca.SX(e))
        return a

    def show(self, e) -> str:
        """e as text, its atoms by name (c0, γ_s, …): the report lists each atom's value."""
        e = sp.sympify(e) if not isinstance(e, sp.MatrixBase) else e
        used = [a for a in self.atoms if e.has(a)]
        for a in used:
            self.legend[str(a).lstrip("_")] = sp.sstr(self.atoms[a][0])
        shown = e.xreplace({a: sp.Symbol(str(a).lstrip("_")) for a in used})
        return sp.sstr(shown.tolist() if isinstance(shown, sp.MatrixBase) else shown)

    def expand_atoms(self, e):
        return e.subs({a: v for a, (v, _) in self.atoms.items()})

    def to_sx(self, e) -> ca.SX:
        table = {**{n: self.sx[n] for n in self.syms}, **{str(a): sx for a, (_, sx) in self.atoms.items()}}
        if self.atoms:
            renamed = {a: sp.Symbol(str(a), real=True) for a in self.atoms}
            e = e.xreplace(renamed)
        return symbolic.to_casadi(e, table, frozenset(i.name for i in self.system.inputs))

    def numeric_fn(self, e) -> Callable[[np.ndarray], np.ndarray]:
        """e as a numpy function of s at the default parameters (other inputs at 0)."""
        full = self.expand_atoms(sp.sympify(e))
        subs = {self.syms[n]: v for n, v in self.defaults.items()}
        subs.update({self.syms[i.name]: 0.0 for i in self.system.inputs if i.name != self.s_name})
        g = sp.lambdify(self.s, full.subs(subs), "numpy")

        def call(x):
            with np.errstate(all="ignore"):  # a pole on the grid is a non-finite value, seen by the callers
                return np.broadcast_to(np.asarray(g(x), dtype=complex), np.shape(x))

        return call

    def points(self, n: int = 41, span: tuple[float, float] | None = None) -> np.ndarray:
        lo, hi = span or self.interval
        k = np.arange(n)
        return 0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * (k + 0.5) / n)

    def restrict(self, e: ca.SX, s_star: float) -> None:
        """Shrink the interval to where every denominator, log and sqrt argument of e (an ODE
        coefficient, an integrand) keeps its sign at s*: a computed domain's search range may
        reach a singularity (the Furuta's tan α at ±π/2)."""
        from . import domain

        syms = [self.sx[i.name] for i in self.system.inputs] + self.sx.param_list()
        S = self.sx[self.s_name]
        conditions = []
        for kind, arg in domain.guarded_arguments([e], syms):
            if not ca.depends_on(arg, S):
                continue
            g = _sx_fn(self, arg)
            g0 = float(g(np.array([s_star]))[0])
            if not np.isfinite(g0) or g0 == 0:
                continue  # singular at s* itself: the checks refuse it later, by name
            conditions.append(domain.Condition(f"{kind} {arg}", lambda x, g=g, sg=np.sign(g0): sg * g(x)))
        if conditions:
            iv = domain.scan(conditions, s_star, self.interval)
            lo, hi = iv.strict()
            if self.numeric:
                # A series cannot follow a pole at the end of its interval: stay at 90 % of
                # the distance to it (the domain scan then bounds the design inside anyway).
                if iv.lo.condition is not None:
                    lo = s_star + 0.9 * (lo - s_star)
                if iv.hi.condition is not None:
                    hi = s_star + 0.9 * (hi - s_star)
            self.interval = (lo, hi)

    def finite_span(self, f: Callable[[np.ndarray], np.ndarray], s_star: float) -> tuple[float, float]:
        """The part of the interval around s* where f is finite (shrunk by 5 %): a closed form
        is checked there, not across a singularity of a computed domain's search range."""
        lo, hi = self.interval
        out = []
        for end in (lo, hi):
            xs = np.linspace(s_star, end, 2001)
            v = f(xs)
            bad = np.flatnonzero(~np.isfinite(v))
            edge = end if bad.size == 0 else xs[max(bad[0] - 1, 0)]
            out.append(s_star + 0.95 * (edge - s_star))
        return out[0], out[1]


def _fail(system: System, step: str, detail: str) -> ConstructionError:
    return ConstructionError(system.name, step, detail)


# ---------------------------------------------------------------------------------------------
# §1: the class.

def check_class(system: System, s, model: Model, c: Construction) -> None:
    """Refuse a model outside the class of constructive.md §1, naming the condition."""
    qn = s.names["q"]
    if c.shape not in qn:
        raise ConstructionMismatchError(system.name, f"the shape coordinate {c.shape!r} is not one of {qn}")
    o = qn[1 - qn.index(c.shape)]
    S, O = s[c.shape], s[o]
    rates = [s[n] for n in s.names["q_dot"] + s.names["zeta"] + s.names["d"]]

    def on(e, sym) -> bool:
        return bool(ca.depends_on(ca.vec(ca.SX(e)), sym))

    def on_any(e) -> str | None:
        for sym in [O] + rates:
            if on(e, sym):
                return sym.name()
        return None

    if (n := on_any(model.M)) is not None:
        raise MDependsOnOtherError(system.name, f"M depends on {n}, and may depend on q only through the shape "
                                                f"coordinate {c.shape}")
    for label, e in (("G", model.G), ("G⊥", model.G_perp)):
        if (n := on_any(e)) is not None:
            raise GDependsOnOtherError(system.name, f"{label} depends on {n}, and may depend on q only through "
                                                    f"the shape coordinate {c.shape}")
    gpv = ca.mtimes(model.G_perp, ca.gradient(model.V, s.q))
    if (n := on_any(gpv)) is not None:
        raise PotentialDependsOnOtherError(system.name, f"G⊥∇V depends on {n}: the potential force the actuator "
                                                        f"cannot reach must depend on {c.shape} only")
    g_varies = on(model.G, S) or on(model.G_perp, S)
    m_varies = on(model.M, S)
    if g_varies and m_varies:
        raise GAndMVaryError(system.name, f"G and M both depend on {c.shape}: K1 needs a constant G, K2 a constant M")
    if isinstance(c.kinetic, K1) and g_varies:
        raise ConstructionMismatchError(system.name, f"K1 needs a constant G (and G⊥), and G depends on {c.shape}; "
                                                     "M is constant, so declare K2")
    if isinstance(c.kinetic, K2) and m_varies:
        raise ConstructionMismatchError(system.name, f"K2 needs a constant M, and M depends on {c.shape}; "
                                                     "G is constant, so declare K1")


# ---------------------------------------------------------------------------------------------
# Closed forms: quadratures with sign-fixed logs, and the cheapest equivalent form.

def _fix_logs(F: sp.Expr, ctx: _Context) -> sp.Expr:
    """log(g) of a g that is negative on the whole interval becomes log(−g): the two differ by
    the constant iπ, which a definite integral cancels."""
    xs = ctx.points(21)
    reps = {}
    for lg in F.atoms(sp.log):
        vals = ctx.numeric_fn(lg.args[0])(xs)
        if np.all(np.abs(vals.imag) <= 1e-12 * np.maximum(1.0, np.abs(vals.real))) and np.all(vals.real < 0):
            reps[lg] = sp.log(-lg.args[0])
    return F.xreplace(reps) if reps else F


def _gauss(f: Callable, a: float, b: np.ndarray, n: int = 64) -> np.ndarray:
    """∫_a^b f for each b, by an n-point Gauss–Legendre rule on each [a, b]."""
    x, w = np.polynomial.legendre.leggauss(n)
    b = np.asarray(b, dtype=float)
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    pts = mid[:, None] + half[:, None] * x[None, :]
    return (f(pts) * w[None, :]).sum(axis=1) * half


def _real_close(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    scale = np.maximum(np.abs(b), np.abs(b).max() * 1e-3 + 1e-300)
    return bool(np.all(np.isfinite(a)) and np.all(np.abs(a.imag) <= tol * scale)
                and np.all(np.abs(a.real - b.real) <= tol * scale))


def _antiderivatives(f: sp.Expr, x: sp.Symbol) -> list[sp.Expr]:
    """Antiderivatives of f that sympy finds: its Risch-style integrate and its textbook
    ``manualintegrate`` (which gives ln(sec + tan) where integrate gives two logs)."""
    from sympy.integrals.manualintegrate import manualintegrate

    out = []
    for fn in (lambda: manualintegrate(f, x), lambda: sp.integrate(f, x)):
        try:
            F = fn()
        except Exception:  # noqa: BLE001 - sympy raises many kinds; a failure only means "no closed form"
            continue
        if F is not None and not F.has(sp.Integral) and F not in out:
            out.append(F)
    return out


def _rewrites(e: sp.Expr, state: frozenset[str]) -> list[sp.Expr]:
    """Equivalent forms of e that sympy offers; each is checked numerically before use."""
    forms = [e]

    def add(fn):
        try:
            r = fn(e)
        except Exception:  # noqa: BLE001 - a rewrite that fails is just not offered
            return
        if r not in forms:
            forms.append(r)

    def sincos(x):
        """tan, sec, csc, cot in sin and cos, each log argument over one denominator."""
        r = x.replace(sp.tan, lambda a: sp.sin(a) / sp.cos(a)).replace(sp.sec, lambda a: 1 / sp.cos(a)) \
            .replace(sp.csc, lambda a: 1 / sp.sin(a)).replace(sp.cot, lambda a: sp.cos(a) / sp.sin(a))
        return r.replace(sp.log, lambda a: sp.log(sp.together(a)))

    add(sincos)

    def collected(x):
        """Expanded and collected over the functions of the state (ψ, sin ψ, cos ψ, …): each
        coefficient is parameter-only, one hoisted value, even when it spans several atoms
        (the two-wheeled robot's E11 − 2 n² J_m)."""
        syms = [v for v in x.free_symbols if v.name in state]
        if not syms:
            return x
        gens = sorted({f for f in sp.expand(x).atoms(sp.Function, sp.Pow) if f.free_symbols & set(syms)}
                      | set(syms), key=sp.default_sort_key)
        return sp.collect(sp.expand(x), gens)

    add(collected)
    add(sp.trigsimp)
    add(sp.factor_terms)
    add(lambda x: sp.factor_terms(sp.trigsimp(x)))
    add(sp.cancel)
    add(lambda x: sp.logcombine(x, force=True))
    add(lambda x: sp.factor_terms(sp.logcombine(x, force=True)))

    return forms


def weighted_ops(outputs: list[ca.SX], inputs: list[ca.SX], params: list[ca.SX]) -> tuple[int, int]:
    """(per-step, total) weighted op counts of ``outputs`` after CasADi's CSE: per-step counts
    the ops that depend on an input (parameter-only ones are hoisted by codegen)."""
    if not outputs:
        return 0, 0
    f = ca.Function("cost", inputs + params, [ca.densify(ca.vec(ca.SX(o))) for o in outputs],
                    {"cse": True, "live_variables": False})
    dep: dict[int, bool] = {}
    calls = {getattr(ca, "OP_" + n) for n in ("SIN", "COS", "TAN", "LOG", "EXP", "ATAN", "ASIN", "ACOS", "SQRT",
                                              "POW", "SINH", "COSH", "TANH", "ATAN2")}
    per, total = 0, 0
    n_in = len(inputs)
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, res = list(f.instruction_input(k)), list(f.instruction_output(k))
        if op == ca.OP_INPUT:
            dep[res[0]] = ins[0] < n_in
            continue
        if op == ca.OP_CONST:
            dep[res[0]] = False
            continue
        if op == ca.OP_OUTPUT:
            continue
        d = any(dep.get(i, False) for i in ins)
        dep[res[0]] = d
        w = CALL_WEIGHT if op in calls else 1
        total += w
        if d:
            per += w
    return per, total


class _Forms:
    """Chooses the cheapest of equivalent closed forms, in the context of the model's own
    expressions (a cos θ the model computes anyway costs nothing more)."""

    def __init__(self, ctx: _Context, context: list[ca.SX]):
        self.ctx = ctx
        s = ctx.sx
        self.inputs = [s[n] for n in s.names["q"]]
        self.params = s.param_list()
        self.context = context
        self.base = weighted_ops(context, self.inputs, self.params)

    def cost(self, sx: ca.SX, with_gradient: bool) -> tuple[int, int]:
        outs = [sx] + ([ca.jacobian(ca.vec(sx), self.ctx.sx[self.ctx.s_name])] if with_gradient else [])
        per, total = weighted_ops(self.context + outs, self.inputs, self.params)
        return per - self.base[0], total - self.base[1]

    def best(self, e: sp.Expr | list[sp.Expr], reference: Callable[[np.ndarray], np.ndarray],
             with_gradient: bool = False) -> tuple[sp.Expr, ca.SX]:
        """The cheapest form of e (one expression, or equivalent ones) that equals ``reference``
        on the interval (a numpy function of s), or raise if none does.

        Every candidate is first put in the canonical shape "parameter-only coefficient × a
        function of the state" (``factor_terms``), which codegen hoists as one value; among
        those the fewest per-step operations win (then the fewest in all, then the text)."""
        ctx = self.ctx
        xs = ctx.points()
        ref = reference(xs)
        keep = np.isfinite(ref)
        xs, ref = xs[keep], ref[keep]
        candidates = []
        exprs = e if isinstance(e, list) else [e]
        bases = [b for x in exprs for b in ((x, ctx.expand_atoms(x)) if ctx.atoms else (x,))]
        forms_all = []
        for base in bases:
            for form in _rewrites(base, frozenset(i.name for i in ctx.system.inputs)):
                form = sp.factor_terms(form)
                if form not in forms_all:
                    forms_all.append(form)
        for form in forms_all:
            try:
                value = ctx.numeric_fn(form)(xs)
                sx = ctx.to_sx(form)
            except (symbolic.SymbolicError, TypeError, ValueError, ZeroDivisionError):
                continue
            if _real_close(value, ref, CLOSED_TOL):
                candidates.append((form, sx))
        if not candidates:
            raise ValueError("no closed form equals the reference")
        scored = [(self.cost(sx, with_gradient), sp.count_ops(form), str(form), form, sx) for form, sx in candidates]
        scored.sort(key=lambda t: t[:3])
        return scored[0][3], scored[0][4]


def _quadrature(ctx: _Context, f: sp.Expr, lower: sp.Expr, step: str) -> tuple[list[sp.Expr] | None, str]:
    """∫_lower^s f(σ) dσ in closed form: every antiderivative sympy finds that agrees with
    Gauss–Legendre at the defaults (they differ in form, not in value); or (None, why)."""
    x = ctx.s
    fnum = ctx.numeric_fn(f)
    lo = float(lower)
    xs = ctx.points(17, ctx.finite_span(lambda t: fnum(t).real, lo)) if ctx.interval[0] <= lo <= ctx.interval[1] \
        else ctx.points(17)
    ref = _gauss(lambda t: fnum(t).real, lo, xs)
    why = "sympy found no antiderivative"
    variants = [f]
    sec = f.replace(lambda e: e.is_Pow and isinstance(e.base, sp.cos) and e.exp.is_negative,
                    lambda e: sp.sec(e.base.args[0]) ** (-e.exp))
    if sec != f:
        variants.append(sec)  # manualintegrate knows ∫ sec = ln(sec + tan), not ∫ 1/cos
    found = []
    for v in variants:
        found += [F for F in _antiderivatives(v, x) if F not in found]
    good = []
    for F in found:
        F = _fix_logs(F, ctx)
        at_lower = F.subs(x, lower)
        if at_lower.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            try:
                at_lower = sp.limit(F, x, lower)
            except Exception:  # noqa: BLE001 - no limit: this antiderivative is not usable
                continue
        value = F - at_lower
        got = ctx.numeric_fn(value)(xs)
        if _real_close(got, ref, 1e-10):
            good.append(value)
        else:
            why = "the antiderivative sympy found does not match the quadrature on the domain (a branch cut?)"
    if good:
        return good, "closed form (sympy)"
    return None, why


def _verified(ctx: _Context, residual: sp.Expr, scale: sp.Expr) -> str:
    """How a closed form was checked: exactly, or numerically to CLOSED_TOL; raise if neither."""
    full = ctx.expand_atoms(residual)
    if symbolic.is_identically_zero(full, [ctx.s]):
        return "substituted back: zero exactly (sympy)"
    xs = ctx.points(201)
    r = np.abs(ctx.numeric_fn(full)(xs))
    sc = np.abs(ctx.numeric_fn(ctx.expand_atoms(scale))(xs)) + 1e-300
    rel = float((r / sc).max())
    if rel <= CLOSED_TOL:
        return f"substituted back: relative residual {rel:.1e} on the domain"
    raise ValueError(f"relative residual {rel:.3e} on the domain")


# ---------------------------------------------------------------------------------------------
# The construction, piece by piece. A piece is one scalar function of s: its closed form (a
# sympy expression, or None when a series solved it) and its SX.

@dataclass
class Piece:
    sym: sp.Expr | None
    sx: ca.SX


def _sx_fn(ctx: _Context, e: ca.SX) -> Callable[[np.ndarray], np.ndarray]:
    """An SX expression as a numpy function of s at the default parameters (other inputs 0)."""
    s = ctx.sx
    S = s[ctx.s_name]
    others = [s[i.name] for i in ctx.system.inputs if i.name != ctx.s_name]
    e = ca.substitute(ca.SX(e), ca.vertcat(*others), ca.DM.zeros(len(others), 1))
    e = ca.substitute(e, ca.vertcat(*s.param_list()), ca.DM([ctx.defaults[p.name] for p in ctx.system.parameters]))
    f = ca.Function("num", [S], [e])

    def call(x):
        x = np.asarray(x, dtype=float)
        out = np.asarray(f.map(x.size)(ca.DM(x.ravel()).T).full()).ravel()
        return out.reshape(x.shape)

    return call


def function_of_shape(system: System, s, shape: str) -> Callable[[ca.SX], Callable[[np.ndarray], np.ndarray]]:
    """fn(e): the SX e (any shape) as a numpy function of the shape coordinate, (n, rows, cols),
    at the default parameters, every other input at 0."""
    S = s[shape]
    others = [s[i.name] for i in system.inputs if i.name != shape]
    params = ca.DM([float(p.default) for p in system.parameters])

    def fn(e: ca.SX):
        e = ca.densify(ca.SX(e))
        rows, cols = e.shape
        e = ca.substitute(e, ca.vertcat(*others), ca.DM.zeros(len(others), 1))
        e = ca.substitute(e, ca.vertcat(*s.param_list()), params)
        f = ca.Function("of_shape", [S], [e])

        def call(x):
            x = np.atleast_1d(np.asarray(x, dtype=float))
            out = np.asarray(f.map(x.size)(ca.DM(x).T).full())
            return out.reshape(rows, x.size, cols).transpose(1, 0, 2)

        return call

    return fn


def _params_in(ctx: _Context, e: ca.SX) -> tuple[str, ...]:
    return tuple(sorted(p.name for p in ctx.system.parameters if ca.depends_on(ca.SX(e), ctx.sx[p.name])))


class _Builder:
    """One construction's steps, with the forms chooser and the report items."""

    def __init__(self, ctx: _Context, forms: _Forms, model_entries: list[tuple[sp.Expr, ca.SX]]):
        self.ctx = ctx
        self.forms = forms
        self.items: list[Item] = []
        self.frozen: set[str] = set()
        # The model's own state-dependent expressions (the entries of M, say), as sympy and as
        # the module's SX: a derived piece proportional to one of them reuses its node.
        self.model_entries = model_entries

    def closed(self, e: sp.Expr | list[sp.Expr], with_gradient: bool = False) -> Piece:
        first = e[0] if isinstance(e, list) else e
        best, sx = self.forms.best(e, self.ctx.numeric_fn(first), with_gradient)
        # A piece that is a parameter-only multiple of a model expression (the two-wheeled
        # robot's γ_φ = C M12) is written as that multiple of the model's own node, when that
        # costs less per step (the node is computed anyway).
        ctx, cost = self.ctx, self.forms.cost(sx, with_gradient)
        state = {ctx.syms[i.name] for i in ctx.system.inputs}
        for entry, entry_sx in self.model_entries:
            ratio = sp.cancel(ctx.expand_atoms(first) / ctx.expand_atoms(entry))
            if ratio.free_symbols & state or ratio == 0:
                continue
            factor, _ = self.forms.best(ratio, ctx.numeric_fn(ratio))
            candidate = ctx.to_sx(factor) * entry_sx
            c = self.forms.cost(candidate, with_gradient)
            if c < cost:
                cost, sx, best = c, candidate, factor * entry
        return Piece(best, sx)

    def quadrature(self, name: str, equation: str, integrand: Piece, lower: float,
                   with_gradient: bool = False, record: bool = True) -> Piece:
        """∫_lower^s integrand: closed form first (unless --numeric), else a series."""
        ctx = self.ctx
        if ctx.interval[0] <= lower <= ctx.interval[1]:
            ctx.restrict(integrand.sx, lower)
        why = "--numeric" if ctx.numeric else "the integrand is itself a series"
        if integrand.sym is not None and not ctx.numeric:
            lo = sp.nsimplify(lower, [sp.pi], tolerance=0, rational=False)
            F, why = _quadrature(ctx, integrand.sym, lo, name)
            if F is not None:
                piece = self.closed(F, with_gradient)
                check = _verified(ctx, sp.diff(piece.sym, ctx.s) - integrand.sym,
                                  sp.Abs(integrand.sym) + sp.Abs(sp.diff(piece.sym, ctx.s)) + 1e-300)
                if record:
                    self.items.append(Item(name, equation, f"closed form (sympy), {check}",
                                           ctx.show(piece.sym)))
                return piece
        ser = series.quadrature(name, _sx_fn(ctx, integrand.sx), lower, ctx.interval,
                                _params_in(ctx, integrand.sx), why)
        self.frozen |= set(ser.frozen)
        if record:
            self.items.append(Item(name, equation, ser.method(), ser.describe(), ser))
        return Piece(None, ser.sx(ctx.sx[ctx.s_name]))


# ---------------------------------------------------------------------------------------------
# The derivation: the class (§1), the kinetic step (K1, §2.2, or K2, §2.3), then the potential
# step (§3). Each step computes; the report's text for it is written apart, further below.

# The upper triangle of a symmetric 2×2 matrix, in the order the entries are derived.
_UPPER = ((0, 0), (0, 1), (1, 1))


@dataclass
class _Shared:
    """What every step reads: the model in sympy (compound parameters kept as atoms) beside
    the model itself (SX), the shape component of q*, and the builder that chooses among
    equivalent forms and collects the report's items."""

    ctx: _Context
    build: _Builder
    model: Model
    M: sp.Matrix
    G: sp.Matrix
    G_perp: sp.Matrix
    s_star: float

    @property
    def shape_sx(self) -> ca.SX:
        return self.ctx.sx[self.ctx.s_name]


@dataclass
class _Kinetic:
    """What the kinetic step hands the potential step, and the core."""

    M_d: ca.SX
    gamma: ca.SX  # 2×1, γ = M⁻¹ M_d G⊥ᵀ, in the order of q
    gamma_s: Piece  # γ's shape component
    ratio: Piece  # γ_o/γ_s, the slope of the characteristics of (15)
    inertia: RankOneInertia | None = None  # K2's ODE, for the core's short ∇_q of the kinetic energy
    kinetic_residual: tuple[ca.SX, ca.SX] | None = None  # K1's (K) and its scale, for res_inertia


@dataclass
class _Riccati:
    """γ_o' = A γ_o² + B γ_o + C solved: its kind, and a closed form or a series."""

    kind: str  # constant, a quadrature, linear, Bernoulli, Riccati
    A: sp.Expr
    B: sp.Expr
    C: sp.Expr
    closed: sp.Expr | None
    series: series.Series | None
    method: str


def derive(system: System, s, model: Model, interval: tuple[float, float], numeric: bool = False) -> Designed:
    """M_d, z and V_d of ``model.construction`` on ``interval`` of the shape coordinate: the
    class is checked (constructive.md §1), then the kinetic step (K1, §2.2, or K2, §2.3) gives
    M_d and γ, and the potential step (§3) z and V_d."""
    construction = model.construction
    check_class(system, s, model, construction)
    ctx = _Context(system, s, construction, interval, numeric)
    shape_sx = s[ctx.s_name]
    M, G, G_perp, V = (ctx.sympy(e, atoms=True) for e in (model.M, model.G, model.G_perp, model.V))
    q_star = [0.0, 0.0] if model.q_star is None else [float(v) for v in ca.evalf(ca.SX(model.q_star)).full().ravel()]
    s_star, o_star = q_star[ctx.si], q_star[ctx.oi]
    # G⊥∇V: the potential force the actuator cannot reach, which V_d must reproduce (15).
    q_syms = [ctx.syms[n] for n in s.names["q"]]
    unactuated = sp.cancel((G_perp * sp.Matrix([sp.diff(V, v) for v in q_syms]))[0, 0])
    unactuated_sx = ca.mtimes(model.G_perp, ca.gradient(model.V, s.q))
    model_entries = [(M[i, j], model.M[i, j]) for i, j in _UPPER if ca.depends_on(model.M[i, j], shape_sx)]
    build = _Builder(ctx, _Forms(ctx, [model.M, model.G, model.G_perp, ca.gradient(model.V, s.q)]), model_entries)
    _check_equilibrium(ctx, unactuated_sx, s_star)

    shared = _Shared(ctx, build, model, M, G, G_perp, s_star)
    if isinstance(construction.kinetic, K1):
        kinetic = _kinetic_k1(shared, construction.kinetic)
    else:
        kinetic = _kinetic_k2(shared, construction.kinetic)
    z, V_d = _potential(shared, construction, kinetic, unactuated, unactuated_sx, o_star)
    return Designed(M_d=kinetic.M_d, V_d=V_d, z=z, gamma=kinetic.gamma, gamma_s=kinetic.gamma_s.sx,
                    inertia=kinetic.inertia, kinetic_residual=kinetic.kinetic_residual, items=build.items,
                    shape=ctx.s_name, other=ctx.o_name, frozen=tuple(sorted(build.frozen)), interval=ctx.interval,
                    legend=dict(sorted(ctx.legend.items())))


def _check_equilibrium(ctx: _Context, unactuated_sx: ca.SX, s_star: float) -> None:
    """∇V_d(q*) = 0 needs (G⊥∇V)(s*) = 0 (constructive.md §3): otherwise no V_d can have its
    minimum at q*, and the construction is refused before anything is solved."""
    force = _sx_fn(ctx, unactuated_sx)
    scale = float(np.abs(force(ctx.points())).max())
    if abs(float(force(np.array([s_star]))[0])) > 1e-12 * (1.0 + scale):
        raise _fail(ctx.system, "the equilibrium (constructive.md §3)",
                    f"G⊥∇V ≠ 0 at {ctx.s_name} = {s_star:g}: q* is not an equilibrium any V_d can have")


def _symmetric(entries: dict[tuple[int, int], Piece]) -> ca.SX:
    """The symmetric 2×2 SX matrix of its upper-triangle pieces."""
    return ca.blockcat([[entries[0, 0].sx, entries[0, 1].sx], [entries[0, 1].sx, entries[1, 1].sx]])


# --- K1 (constructive.md §2.2), for a constant G.

def _kinetic_k1(st: _Shared, kin: K1) -> _Kinetic:
    """K1: with γ_s and γ_o(s*) prescribed, (K1) −G⊥_s γᵀ (dM/ds) γ + γ_s d/ds (G⊥ M γ) = 0
    is a Riccati equation for γ_o (constructive.md §2.2); M_d then follows from
    M_d G⊥ᵀ = M γ and the free entry f = Gᵀ M_d G."""
    ctx, build = st.ctx, st.build
    gamma_s = ctx.atom("γ_s", kin.gamma_s)
    gamma_o0 = ctx.atom("γ_o0", kin.gamma_o0)
    free = ctx.atom("f", kin.free)
    if symbolic.is_identically_zero(ctx.expand_atoms(gamma_s), [ctx.s]):
        raise _fail(ctx.system, "K1", "γ_s ≡ 0: the potential PDE (15) cannot be solved along s")
    A, B, C = _riccati_coefficients(st, gamma_s)
    for coefficient in (A, B, C):
        ctx.restrict(ctx.to_sx(coefficient), st.s_star)
    kind, closed, solved_series, method = _solve_riccati(ctx, A, B, C, gamma_o0, st.s_star)
    riccati = _Riccati(kind, A, B, C, closed, solved_series, method)
    if riccati.series is not None:
        build.frozen |= set(riccati.series.frozen)
        gamma_o = Piece(None, riccati.series.sx(st.shape_sx))
    else:
        gamma_o = build.closed(riccati.closed)
    gamma_s_piece = Piece(gamma_s, ctx.to_sx(gamma_s))
    gamma = _vec2(ctx.si, gamma_s_piece.sx, gamma_o.sx)
    M_d, M_d_shown, M_d_form = _md_k1(st, gamma_s, gamma_o, gamma, free)
    _report_k1(st, gamma_s, gamma_o0, free, riccati, gamma_o, M_d_shown, M_d_form)
    ratio = Piece(None if gamma_o.sym is None else gamma_o.sym / gamma_s, gamma_o.sx / gamma_s_piece.sx)
    return _Kinetic(M_d, gamma, gamma_s_piece, ratio, kinetic_residual=_k1_residual(st, gamma, gamma_s_piece.sx))


def _riccati_coefficients(st: _Shared, gamma_s: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(K1) solved for γ_o' (constructive.md §2.2): with n = G⊥ M and ' = d/ds,

        A = G⊥_s M'_oo / (γ_s n_o),  B = (2 G⊥_s M'_so − n_o') / n_o,
        C = (G⊥_s M'_ss γ_s − n_s' γ_s − n_s γ_s') / n_o.

    Refused where n_o ≡ 0: (K1) then does not determine γ_o."""
    ctx = st.ctx
    s, si, oi = ctx.s, ctx.si, ctx.oi  # s: the shape coordinate, as sympy
    n = st.G_perp * st.M
    dM = st.M.diff(s)
    g_perp_s = st.G_perp[0, si]
    n_s, n_o = n[0, si], n[0, oi]
    if symbolic.is_identically_zero(n_o, [s]):
        raise _fail(ctx.system, "K1, (K)", f"(G⊥ M)_{ctx.o_name} ≡ 0: (K) does not determine γ_{ctx.o_name}")
    A = sp.cancel(g_perp_s * dM[oi, oi] / (gamma_s * n_o))
    B = sp.cancel((2 * g_perp_s * dM[si, oi] - sp.diff(n_o, s)) / n_o)
    C = sp.cancel((g_perp_s * dM[si, si] * gamma_s - sp.diff(n_s, s) * gamma_s - n_s * sp.diff(gamma_s, s)) / n_o)
    return A, B, C


def _md_k1(st: _Shared, gamma_s: sp.Expr, gamma_o: Piece, gamma: ca.SX, free: sp.Expr):
    """M_d from M_d G⊥ᵀ = M γ and Gᵀ M_d G = f, in the basis {G, G⊥ᵀ} (constructive.md §2.2):
    M_d = f u uᵀ + (Gᵀm)(u wᵀ + w uᵀ) + (vᵀm) w wᵀ. With a closed-form γ_o, whichever costs less
    per step (with ∂M_d/∂s): the entries simplified one by one, or that algebra on the γ just
    chosen (M γ shares γ_o between two entries, as the Furuta's hand design did); with a
    series γ_o, the algebra.

    Returns (M_d, its closed form or None, which of the two forms was chosen)."""
    ctx, build, model = st.ctx, st.build, st.model
    if gamma_o.sym is None:
        return _md_from_gamma_sx(model.M, model.G, model.G_perp, gamma, ctx.to_sx(free)), None, None
    closed = _md_from_gamma(st.M, st.G, st.G_perp, sp.Matrix(_vec2(ctx.si, gamma_s, gamma_o.sym, sympy=True)), free)
    entries = {ij: build.closed(closed[ij]) for ij in _UPPER}
    simplified = _symmetric(entries)
    algebra = _md_from_gamma_sx(model.M, model.G, model.G_perp, gamma, ctx.to_sx(free))
    costs = [build.forms.cost(e, True) for e in (simplified, algebra)]
    chose_simplified = costs[0] <= costs[1]
    M_d = simplified if chose_simplified else algebra
    shown = sp.Matrix(2, 2, lambda i, j: entries[min(i, j), max(i, j)].sym)
    return M_d, shown, "the entries simplified" if chose_simplified else "M γ on the chosen γ"


def _k1_residual(st: _Shared, gamma: ca.SX, gamma_s_sx: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(K1) itself, −G⊥_s γᵀ (dM/ds) γ + γ_s d/ds (G⊥ M γ), and its scale (the sum of the
    terms' sizes): exported as res_inertia, it vanishes identically when M is constant."""
    model, shape_sx = st.model, st.shape_sx
    dM = ca.jacobian(ca.vec(model.M), shape_sx).reshape((2, 2))
    inertia_term = -model.G_perp[0, st.ctx.si] * ca.mtimes([gamma.T, dM, gamma])
    transport_term = gamma_s_sx * ca.jacobian(ca.mtimes(model.G_perp, ca.mtimes(model.M, gamma)), shape_sx)
    return inertia_term + transport_term, ca.fabs(inertia_term) + ca.fabs(transport_term)


# --- K2 (constructive.md §2.3), for a constant M.

def _kinetic_k2(st: _Shared, kin: K2) -> _Kinetic:
    """K2: dM_d/ds = −φ G Gᵀ from a given M_d(s₀) makes (K) hold identically, whatever φ
    (constructive.md §2.3), so M_d(s) = M_d(s₀) − ∫_{s₀}^s φ G Gᵀ (three quadratures), and
    γ = M⁻¹ M_d G⊥ᵀ."""
    ctx, build, model = st.ctx, st.build, st.model
    si, oi = ctx.si, ctx.oi
    phi = ctx.sympy(kin.phi)
    s0 = float(kin.s0)
    M_d0 = ctx.sympy(kin.M_d0)
    GGt = st.G * st.G.T
    entries = {}
    for ij in _UPPER:
        # M_d(s) = M_d(s₀) + ∫_s^{s₀} φ G Gᵀ = M_d(s₀) − ∫_{s₀}^s φ G Gᵀ.
        integral = build.quadrature(f"M_d[{ij[0]}][{ij[1]}]", "K2", Piece(phi * GGt[ij], kin.phi * ca.mtimes(
            model.G, model.G.T)[ij]), s0, record=False)
        if integral.sym is not None:
            entries[ij] = build.closed(M_d0[ij] - integral.sym)
        else:
            entries[ij] = Piece(None, ctx.to_sx(M_d0[ij]) - integral.sx)
    M_d = _symmetric(entries)
    M_d_closed = check = None
    if all(p.sym is not None for p in entries.values()):
        M_d_closed = sp.Matrix(2, 2, lambda i, j: entries[min(i, j), max(i, j)].sym)
        residual = M_d_closed.diff(ctx.s) + phi * GGt
        check = _verified(ctx, sum(sp.Abs(r) for r in residual), sum(sp.Abs(e) for e in (phi * GGt)) + 1e-300) \
            if not all(symbolic.is_identically_zero(r, [ctx.s]) for r in residual) \
            else "substituted back: zero exactly (sympy)"
    phi_pair = _vec2(si, kin.phi, ca.SX(0))
    inertia = RankOneInertia((phi_pair[0], phi_pair[1]), "constructive.md §2 (K2)",
                             f"Inertia ODE residual dM_d/d{ctx.s_name} + φ G Gᵀ.")
    gamma = ca.mtimes(ca.solve(model.M, M_d), model.G_perp.T)
    gamma_closed = None
    if M_d_closed is not None:
        gamma_closed = (st.M.inv() * M_d_closed * st.G_perp.T).applyfunc(sp.cancel)
        gamma_s = build.closed(gamma_closed[si])
        ratio = Piece(sp.cancel(gamma_closed[oi] / gamma_closed[si]), gamma[oi] / gamma[si])
    else:
        gamma_s = Piece(None, gamma[si])
        ratio = Piece(None, gamma[oi] / gamma[si])
    _report_k2(st, phi, s0, M_d0, M_d_closed, check, gamma_closed)
    return _Kinetic(M_d, gamma, gamma_s, ratio, inertia=inertia)


# --- The potential (constructive.md §3).

def _potential(st: _Shared, construction: Construction, kinetic: _Kinetic, unactuated: sp.Expr,
               unactuated_sx: ca.SX, o_star: float) -> tuple[ca.SX, ca.SX]:
    """V_d by characteristics (constructive.md §3): (15) γᵀ∇V_d = G⊥∇V is solved by

        V_d = ∫_{s*}^s G⊥∇V/γ_s + Φ(z),  z = q_o − q_o* − ∫_{s*}^s γ_o/γ_s,

    since γᵀ∇z = 0; Φ is the declared one, else (P/2) z². Returns (z, V_d)."""
    ctx, build = st.ctx, st.build
    gamma_s = kinetic.gamma_s
    integrand = Piece(None if gamma_s.sym is None else unactuated / gamma_s.sym, unactuated_sx / gamma_s.sx)
    (potential_name, potential_equation), (z_name, z_equation) = _potential_labels(ctx)
    matched = build.quadrature(potential_name, potential_equation, integrand, st.s_star, with_gradient=True)
    along = build.quadrature(z_name, z_equation, kinetic.ratio, st.s_star, with_gradient=True)
    other = ctx.sx[ctx.o_name]
    z = other - o_star - along.sx if o_star != 0 else other - along.sx
    if construction.Phi is None:
        if "P" not in {p.name for p in ctx.system.parameters}:
            raise _fail(ctx.system, "Φ (constructive.md §3)", "the default Φ = (P/2) z² needs a gain named P")
        Phi = ctx.sx["P"] / 2 * z**2
    else:
        Phi = construction.Phi(z)
    V_d = matched.sx + Phi
    _report_potential(st, default_phi=construction.Phi is None)
    return z, V_d


# ---------------------------------------------------------------------------------------------
# The report's text for each step: what each derived function solves, and how it was solved.

def _report_k1(st: _Shared, gamma_s: sp.Expr, gamma_o0: sp.Expr, free: sp.Expr, riccati: _Riccati,
               gamma_o: Piece, M_d_shown: sp.Matrix | None, M_d_form: str | None) -> None:
    """The items of K1: γ_o (its ODE, classified) and M_d."""
    ctx, items = st.ctx, st.build.items
    o = ctx.o_name
    equation = (f"(K) with γ_{ctx.s_name} = {ctx.show(gamma_s)} and γ_{o}({st.s_star:g}) = "
                f"{ctx.show(gamma_o0)}: γ_{o}' = A γ_{o}² + B γ_{o} + C, "
                f"{riccati.kind} (A = {ctx.show(riccati.A)}, B = {ctx.show(riccati.B)}, "
                f"C = {ctx.show(riccati.C)})")
    if riccati.series is not None:
        ser = riccati.series
        items.append(Item(f"γ_{o}", equation, ser.method(), ser.describe(), ser))
    else:
        items.append(Item(f"γ_{o}", equation, riccati.method, ctx.show(gamma_o.sym)))
    md_equation = f"M_d G⊥ᵀ = M γ, Gᵀ M_d G = {ctx.show(free)}"
    if M_d_shown is not None:
        items.append(Item("M_d", md_equation, f"algebra on γ (closed form; {M_d_form}, the cheaper per step)",
                          ctx.show(M_d_shown)))
    else:
        items.append(Item("M_d", md_equation, "algebra on the series γ", "the same algebra on the series"))


def _report_k2(st: _Shared, phi: sp.Expr, s0: float, M_d0: sp.Matrix, M_d_closed: sp.Matrix | None,
               check: str | None, gamma_closed: sp.Matrix | None) -> None:
    """The items of K2: M_d (its ODE, and how its solution was checked) and, when closed, γ."""
    ctx, build = st.ctx, st.build
    equation = (f"dM_d/d{ctx.s_name} = −φ G Gᵀ, φ = {sp.sstr(phi)}, M_d({sp.sstr(sp.nsimplify(s0, [sp.pi]))}) = "
                f"{sp.sstr(M_d0.tolist())} (constructive.md §2, K2)")
    if M_d_closed is not None:
        build.items.append(Item("M_d", equation, f"closed form (sympy integrate), {check}",
                                sp.sstr(M_d_closed.tolist())))
    else:
        build.items.append(Item("M_d", equation, series_method(build), "Chebyshev series, see below"))
    if gamma_closed is not None:
        build.items.append(Item("γ", "γ = M⁻¹ M_d G⊥ᵀ", "algebra (closed form)",
                                sp.sstr([sp.factor_terms(sp.trigsimp(g)) for g in gamma_closed])))


def _potential_labels(ctx: _Context) -> tuple[tuple[str, str], tuple[str, str]]:
    """(name, equation) of the two quadratures of §3, as the report lists them."""
    s, o = ctx.s_name, ctx.o_name
    return ((f"∫ G⊥∇V/γ_{s}", "(15) along the characteristics (constructive.md §3)"),
            (f"∫ γ_{o}/γ_{s}", f"γᵀ∇z = 0 (constructive.md §3): z = {o} − {o}* − ∫ γ_{o}/γ_{s}"))


def _report_potential(st: _Shared, default_phi: bool) -> None:
    """The item of V_d, the sum of §3 (its two quadratures record their own items)."""
    st.build.items.append(Item("V_d", "(15): V_d = ∫ G⊥∇V/γ_s + Φ(z)", "the sum of the two",
                               f"∫ G⊥∇V/γ_{st.ctx.s_name} + " + ("(P/2) z²" if default_phi else "Φ(z)")))


def series_method(b: _Builder) -> str:
    used = [i for i in b.items if i.series is not None]
    return "; ".join(i.method for i in used) if used else "Chebyshev series"


def _vec2(si: int, first, second, sympy: bool = False):
    """(first, second) placed at (s, o) of q's order."""
    out = [None, None]
    out[si], out[1 - si] = first, second
    return out if sympy else ca.vertcat(*out)


def _md_from_gamma(M, G, Gp, gam, free) -> sp.Matrix:
    """M_d with M_d v = M γ (v = G⊥ᵀ) and Gᵀ M_d G = f: M_d = f u uᵀ + (Gᵀm)(u wᵀ + w uᵀ)
    + (vᵀm) w wᵀ, u = G/|G|², w = v/|v|², m = M γ (G ⊥ v)."""
    v = Gp.T
    m = M * gam
    u = G / (G.T * G)[0, 0]
    w = v / (v.T * v)[0, 0]
    gm = (G.T * m)[0, 0]
    vm = (v.T * m)[0, 0]
    return (free * u * u.T + gm * (u * w.T + w * u.T) + vm * w * w.T).applyfunc(sp.cancel)


def _md_from_gamma_sx(M, G, Gp, gamma, free) -> ca.SX:
    v = Gp.T
    m = ca.mtimes(M, gamma)
    u = G / ca.mtimes(G.T, G)
    w = v / ca.mtimes(v.T, v)
    gm = ca.mtimes(G.T, m)
    vm = ca.mtimes(v.T, m)
    return free * ca.mtimes(u, u.T) + gm * (ca.mtimes(u, w.T) + ca.mtimes(w, u.T)) + vm * ca.mtimes(w, w.T)


def _solve_riccati(ctx: _Context, A, B, C, y0, s_star: float):
    """γ_o' = A γ_o² + B γ_o + C, γ_o(s*) = y0: in closed form when it is a constant, a
    quadrature, linear or Bernoulli; else (or with --numeric) a Chebyshev series.

    Returns (kind, closed form or None, series or None, method)."""
    x = ctx.s
    zero = lambda e: symbolic.is_identically_zero(ctx.expand_atoms(e), [x])  # noqa: E731
    a0, b0, c0 = zero(A), zero(B), zero(C)
    kind = ("constant" if a0 and b0 and c0 else "a quadrature" if a0 and b0 else "linear" if a0
            else "Bernoulli" if c0 else "Riccati")
    lower = sp.nsimplify(s_star, [sp.pi], tolerance=0, rational=False)
    y, why = None, "--numeric"
    if not ctx.numeric:
        if kind == "constant":
            y = y0
        elif kind == "a quadrature":
            F, why = _quadrature(ctx, C, lower, "γ")
            y = None if F is None else y0 + F[0]
        elif kind == "linear":
            y, why = _linear(ctx, B, C, y0, lower)
        elif kind == "Bernoulli":
            w, why = _linear(ctx, -B, -A, 1 / y0, lower)  # w = 1/γ_o: w' = −A − B w
            y = None if w is None else 1 / w
        else:
            why = "a Riccati equation has no closed form in general"
    if y is not None:
        res = sp.diff(y, x) - (A * y**2 + B * y + C)
        scale = sp.Abs(sp.diff(y, x)) + sp.Abs(A * y**2) + sp.Abs(B * y) + sp.Abs(C) + 1e-300
        try:
            return kind, y, None, "closed form (sympy), " + _verified(ctx, res, scale)
        except ValueError as e:
            why = f"the closed form does not check: {e}"
    num = [_sx_fn(ctx, ctx.to_sx(e)) for e in (A, B, C)]
    params = tuple(sorted({str(v) for e in (A, B, C, y0) for v in ctx.expand_atoms(e).free_symbols}
                          & {p.name for p in ctx.system.parameters}))
    y0_value = complex(ctx.numeric_fn(y0)(np.array([s_star]))[0]).real
    ser = series.riccati(f"γ_{ctx.o_name}", *num, y0_value, s_star, ctx.interval, params, why)
    return kind, None, ser, ser.method()


def _linear(ctx: _Context, B, C, y0, lower):
    """y' = B y + C, y(lower) = y0: y = μ (y0 + ∫ C/μ), μ = exp ∫ B."""
    x = ctx.s
    if symbolic.is_identically_zero(ctx.expand_atoms(B), [x]):
        mu = sp.Integer(1)
    else:
        Q, why = _quadrature(ctx, B, lower, "μ")
        if Q is None:
            return None, why
        mu = sp.simplify(sp.exp(Q[0]))
    if symbolic.is_identically_zero(ctx.expand_atoms(C), [x]):
        return sp.simplify(mu * y0), "closed form"
    F, why = _quadrature(ctx, sp.simplify(C / mu), lower, "γ")
    if F is None:
        return None, why
    return sp.simplify(mu * (y0 + F[0])), "closed form"
