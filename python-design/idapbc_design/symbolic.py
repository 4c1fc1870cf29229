"""CasADi SX ⇄ sympy, and an exact zero test (docs/math/constructive.md §4).

The system modules write their models in CasADi; the constructive engine solves the
matching ODE and quadratures with sympy and hands the results back as SX in the same
symbols. Both directions keep every input and parameter a symbol of the same name. Sympy
symbols carry the parameters' declared sign (``positive`` / ``nonnegative``), which is what
lets ``sqrt(A)**2`` become ``A`` and ``log`` of a product split.

The way back to SX is written for the floating-point result, not only for the value: a
product is one numerator over one denominator (``k/(2 l)``, not ``(1/2)·k·l⁻¹``), a rational
coefficient divides instead of multiplying by its rounded reciprocal, and integer powers use
the same ``**`` the modules use, so that CasADi's own simplifications (``x**2`` → ``sq``)
apply alike.
"""

from __future__ import annotations

from typing import Callable, Mapping

import casadi as ca
import sympy as sp

# CasADi op → sympy constructor, by the CasADi constant's name (no integer is hard-coded).
_UNARY: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    "NEG": lambda a: -a, "SQ": lambda a: a**2, "TWICE": lambda a: 2 * a, "INV": lambda a: 1 / a,
    "SQRT": sp.sqrt, "EXP": sp.exp, "LOG": sp.log, "SIN": sp.sin, "COS": sp.cos, "TAN": sp.tan,
    "ASIN": sp.asin, "ACOS": sp.acos, "ATAN": sp.atan, "SINH": sp.sinh, "COSH": sp.cosh, "TANH": sp.tanh,
    "FABS": sp.Abs, "SIGN": sp.sign, "ASINH": sp.asinh, "ACOSH": sp.acosh, "ATANH": sp.atanh,
    "LOG1P": lambda a: sp.log(1 + a), "EXPM1": lambda a: sp.exp(a) - 1, "ERF": sp.erf,
}
_BINARY: dict[str, Callable[[sp.Expr, sp.Expr], sp.Expr]] = {
    "ADD": lambda a, b: a + b, "SUB": lambda a, b: a - b, "MUL": lambda a, b: a * b,
    "DIV": lambda a, b: a / b, "POW": lambda a, b: a**b, "CONSTPOW": lambda a, b: a**b,
    "ATAN2": sp.atan2, "HYPOT": lambda a, b: sp.sqrt(a**2 + b**2),
}


_SX_OPS: dict[str, Callable] = {
    "NEG": lambda a: -a, "SQ": lambda a: a * a, "TWICE": lambda a: 2 * a, "INV": lambda a: 1 / a,
    "SQRT": ca.sqrt, "EXP": ca.exp, "LOG": ca.log, "SIN": ca.sin, "COS": ca.cos, "TAN": ca.tan,
    "ASIN": ca.asin, "ACOS": ca.acos, "ATAN": ca.atan, "SINH": ca.sinh, "COSH": ca.cosh, "TANH": ca.tanh,
    "FABS": ca.fabs, "SIGN": ca.sign, "ADD": lambda a, b: a + b, "SUB": lambda a, b: a - b,
    "MUL": lambda a, b: a * b, "DIV": lambda a, b: a / b, "POW": lambda a, b: a**b,
    "CONSTPOW": lambda a, b: a**b, "ATAN2": ca.atan2, "ASINH": ca.asinh, "ACOSH": ca.acosh,
    "ATANH": ca.atanh, "LOG1P": ca.log1p, "EXPM1": ca.expm1, "ERF": ca.erf, "HYPOT": ca.hypot,
}


class SymbolicError(Exception):
    """An expression the conversion cannot carry (an op with no sympy or SX counterpart)."""


def _op_table() -> dict[int, tuple[int, Callable]]:
    table: dict[int, tuple[int, Callable]] = {}
    for name, fn in _UNARY.items():
        table[getattr(ca, "OP_" + name)] = (1, fn)
    for name, fn in _BINARY.items():
        table[getattr(ca, "OP_" + name)] = (2, fn)
    return table


_OPS = _op_table()


def symbols_of(system) -> dict[str, sp.Symbol]:
    """One sympy symbol per input (real) and per parameter (with its declared sign)."""
    syms = {i.name: sp.Symbol(i.name, real=True) for i in system.inputs}
    for p in system.parameters:
        kw = {"positive": True} if p.constraint == "positive" else (
            {"nonnegative": True, "real": True} if p.constraint == "nonnegative" else {"real": True})
        syms[p.name] = sp.Symbol(p.name, **kw)
    return syms


def _number(value: float) -> sp.Expr:
    """A CasADi constant as sympy: exactly when it is a simple fraction, the square root of
    one (CasADi folds sqrt(2) to a double), or a simple multiple of π; a float otherwise."""
    r = sp.Rational(value).limit_denominator(1000)
    if float(r) == value:
        return r
    if value > 0:
        r2 = sp.Rational(value * value).limit_denominator(1000)
        if float(sp.sqrt(r2)) == value:
            return sp.sqrt(r2)
    rp = sp.Rational(value / float(sp.pi)).limit_denominator(100)
    if rp != 0 and float(rp * sp.pi) == value:
        return rp * sp.pi
    return sp.Float(value, 17)


def to_sympy(expr: ca.SX, symbols: Mapping[str, sp.Symbol],
             atom: Callable[[sp.Expr, ca.SX], sp.Expr] | None = None,
             state: frozenset[str] = frozenset()) -> sp.Matrix | sp.Expr:
    """An SX expression (any shape) as sympy, in the symbols of the same names.

    A scalar comes back as a sympy expression, anything else as a Matrix. With ``atom``,
    every compound parameter-only subexpression that a state-dependent one uses (or that
    is an output) is passed to ``atom(value, sx)``, whose return (a symbol, say) stands for
    it: the model's own derived constants (the Furuta's J0 = Mr Lr²/12 + Mp Lr²) stay whole."""
    expr = ca.SX(expr)
    free = ca.symvar(expr)
    names = [v.name() for v in free]
    missing = [n for n in names if n not in symbols]
    if missing:
        raise SymbolicError(f"no sympy symbol for {missing}")
    f = ca.Function("to_sympy", free, [ca.densify(expr)], {"cse": True, "live_variables": False})
    work: dict[int, sp.Expr] = {}
    work_sx: dict[int, ca.SX] = {}  # the same value as SX, for the atoms
    dep: dict[int, bool] = {}  # whether the slot depends on a state symbol
    compound: dict[int, bool] = {}
    out = [sp.Integer(0)] * expr.numel()
    op_input, op_const, op_output = ca.OP_INPUT, ca.OP_CONST, ca.OP_OUTPUT
    sx_ops = {getattr(ca, "OP_" + n): f for n, f in _SX_OPS.items()}

    def leaf(i: int) -> sp.Expr:
        """A slot as an argument: a compound parameter-only value becomes an atom."""
        if atom is not None and not dep[i] and compound[i]:
            return atom(work[i], work_sx[i])
        return work[i]

    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = list(f.instruction_input(k))
        res = list(f.instruction_output(k))
        if op == op_input:
            work[res[0]] = symbols[names[ins[0]]]
            work_sx[res[0]] = free[ins[0]]
            dep[res[0]] = names[ins[0]] in state
            compound[res[0]] = False
        elif op == op_const:
            value = float(f.instruction_constant(k))
            work[res[0]] = _number(value)
            work_sx[res[0]] = ca.SX(value)
            dep[res[0]] = compound[res[0]] = False
        elif op == op_output:
            out[res[1]] = leaf(ins[0])
        elif op in _OPS:
            _, fn = _OPS[op]
            d = any(dep[i] for i in ins)
            args = [leaf(i) if d else work[i] for i in ins]
            work[res[0]] = fn(*args)
            work_sx[res[0]] = sx_ops[op](*[work_sx[i] for i in ins])
            dep[res[0]] = d
            compound[res[0]] = True
        else:
            raise SymbolicError(f"casadi op id {op} has no sympy counterpart")
    rows, cols = expr.shape
    if rows == 1 and cols == 1:
        return out[0]
    return sp.Matrix(rows, cols, lambda r, c: out[c * rows + r])


def to_casadi(expr, symbols: Mapping[str, ca.SX], state: frozenset[str] = frozenset()) -> ca.SX:
    """A sympy expression (or Matrix) as SX in the symbols of the same names.

    ``state`` names the symbols that change at every step (the inputs); a product is written
    as its parameter-only factor (one value codegen hoists) times the rest. Each call builds
    its own nodes (CasADi's CSE merges equal ones at export), as separately written
    expressions would be."""
    if isinstance(expr, sp.MatrixBase):
        return ca.blockcat([[to_casadi(expr[r, c], symbols, state) for c in range(expr.cols)]
                            for r in range(expr.rows)])
    memo: dict[sp.Expr, ca.SX] = {}

    def go(e: sp.Expr) -> ca.SX:
        if e in memo:
            return memo[e]
        memo[e] = r = convert(e)
        return r

    def product(factors: list[ca.SX]) -> ca.SX | None:
        out = None
        for f in factors:
            out = f if out is None else out * f
        return out

    def quotient(num: list[ca.SX], den: list[ca.SX]) -> ca.SX | None:
        n, d = product(num), product(den)
        if d is None:
            return n
        return (ca.SX(1) if n is None else n) / d

    def is_state(e: sp.Expr) -> bool:
        return any(v.name in state for v in e.free_symbols)

    def convert(e: sp.Expr) -> ca.SX:
        if e.is_Symbol:
            if e.name not in symbols:
                raise SymbolicError(f"no SX symbol for {e.name}")
            return symbols[e.name]
        if e is sp.pi:
            return ca.SX(float(sp.pi))
        if e.is_Number:
            if e.is_Rational and e.q != 1:
                return ca.SX(int(e.p)) / int(e.q)
            if not e.is_finite:
                raise SymbolicError(f"non-finite constant {e}")
            return ca.SX(float(e))
        if e.is_Add:
            # The parameter-only terms first, so that their sum is one hoisted value and not a
            # chain of per-step additions; a positive constant leads (1 + sin θ), a negative
            # one trails as a subtraction (sec²θ − 1) unless other parameter terms absorb it:
            # the order in which the modules write such sums.
            terms = e.as_ordered_terms()
            consts = [t for t in terms if t.is_Number]
            params = [t for t in terms if not t.is_Number and not is_state(t)]
            rest = [t for t in terms if not t.is_Number and is_state(t)]
            if params:
                terms = consts + params + rest
            else:
                terms = [c for c in consts if c > 0] + rest + [c for c in consts if c < 0]
            out = None
            for t in terms:
                neg = t.could_extract_minus_sign()
                v = go(-t if neg else t)
                if out is None:
                    out = -v if neg else v
                else:
                    out = out - v if neg else out + v
            return out
        if e.is_Mul:
            c, rest = e.as_coeff_Mul()
            pn, pd, sn, sd = [], [], [], []
            if c.is_Rational:
                if abs(int(c.p)) != 1:
                    pn.append(ca.SX(abs(int(c.p))))
                if int(c.q) != 1:
                    pd.append(ca.SX(int(c.q)))
            elif abs(c) != 1:
                pn.append(ca.SX(float(abs(c))))
            for f in sp.Mul.make_args(rest):
                base, ex = f.as_base_exp()
                neg = ex.is_Number and ex < 0
                v = go(base**-ex) if neg else go(f)
                if is_state(f):
                    (sd if neg else sn).append(v)
                else:
                    (pd if neg else pn).append(v)
            coef, st = quotient(pn, pd), quotient(sn, sd)
            if c < 0 and coef is not None:
                coef, c = -coef, -c  # the sign goes into the hoisted coefficient
            v = coef if st is None else (st if coef is None else coef * st)
            v = ca.SX(1) if v is None else v
            return -v if c < 0 else v
        if e.is_Pow:
            base, ex = e.as_base_exp()
            if ex == sp.Rational(1, 2):
                return ca.sqrt(go(base))
            if ex == sp.Rational(-1, 2):
                return 1 / ca.sqrt(go(base))
            if ex.is_Integer and ex < 0:
                inv = 1 / go(base)  # the reciprocal, then the power: (1/c)² as (1/c)**2
                return inv if ex == -1 else inv ** int(-ex)
            if ex.is_Integer:
                return go(base) ** int(ex)
            return go(base) ** go(ex)
        fn = _FUNCTIONS.get(type(e))
        if fn is not None:
            return fn(*[go(a) for a in e.args])
        raise SymbolicError(f"no SX counterpart for {type(e).__name__}: {e}")

    return go(sp.sympify(expr))


_FUNCTIONS = {
    sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.log: ca.log, sp.exp: ca.exp, sp.atan: ca.atan,
    sp.asin: ca.asin, sp.acos: ca.acos, sp.Abs: ca.fabs, sp.sinh: ca.sinh, sp.cosh: ca.cosh, sp.tanh: ca.tanh,
    sp.atan2: ca.atan2, sp.asinh: ca.asinh, sp.acosh: ca.acosh, sp.atanh: ca.atanh, sp.erf: ca.erf,
    sp.sec: lambda a: 1 / ca.cos(a), sp.csc: lambda a: 1 / ca.sin(a),
    sp.cot: lambda a: 1 / ca.tan(a),
}


def weierstrass(e: sp.Expr, angles) -> sp.Expr:
    """Every sin, cos, tan of each angle in ``angles`` as a rational function of t = tan(angle/2)."""
    subs = {}
    for a in angles:
        t = sp.Symbol(f"_t_{a.name}", real=True)
        subs.update({sp.sin(a): 2 * t / (1 + t**2), sp.cos(a): (1 - t**2) / (1 + t**2),
                     sp.tan(a): 2 * t / (1 - t**2)})
    return e.subs(subs)


def is_identically_zero(e: sp.Expr, angles) -> bool:
    """Whether ``e`` is exactly 0: after the Weierstrass substitution for ``angles``, a
    rational function in the remaining symbols whose cancelled numerator expands to 0.

    Decides every rational expression in the angles' sines and cosines, the other inputs and
    the parameters (with sqrt of a parameter as a symbol). ``False`` means not proved, not
    refuted: an expression outside that field (an ``atan`` of an angle, say) is not decided."""
    r = weierstrass(sp.sympify(e), angles)
    if any(r.has(f) for f in (sp.sin, sp.cos, sp.tan)) and any(
            r.has(f(a)) for a in angles for f in (sp.sin, sp.cos, sp.tan)):
        return False
    num, _ = sp.fraction(sp.cancel(sp.together(r)))
    return sp.expand(num) == 0


# Beyond this many operations (sympy's count, before cancelling) a residual is not put to the
# exact zero test with its parameters symbolic: the cancellation would take minutes (the
# Furuta's kinetic residual, about 15 000 ops, took 250 s). It is then tested with every
# parameter at its default instead (seconds: the Furuta's two large residuals in 11 and 15 s),
# up to PROOF_MAX_OPS_AT_DEFAULTS (the robot's integral closed loop, 61 000 ops, in 21 s).
PROOF_MAX_OPS = 3000
PROOF_MAX_OPS_AT_DEFAULTS = 80000


def proof_of_zero(residual: ca.SX, symbols: Mapping[str, sp.Symbol], angles,
                  defaults: Mapping[str, float] | None = None) -> str | None:
    """How ``residual`` (every entry) is proved identically zero: "structural" when CasADi's
    own simplification already gives 0; "sympy" when :func:`is_identically_zero` decides it
    for every value of every input and parameter; "sympy_defaults" when it is too large for
    that and decides it for every input (and every parameter left out of ``defaults``) with
    each parameter of ``defaults`` at its value (the exact rational of the f64), tried also
    when the general route fails; None when neither proves it."""
    r = ca.SX(residual)
    if r.is_zero():
        return "structural"
    e = to_sympy(r, symbols)
    entries = list(e) if isinstance(e, sp.MatrixBase) else [e]
    ops = sum(sp.count_ops(x) for x in entries)
    if ops <= PROOF_MAX_OPS and all(is_identically_zero(x, angles) for x in entries):
        return "sympy"
    # Simplification over symbolic parameters can miss a zero that the exact rationals expose
    # (the integral closed loop of uips and nxt), so a failed general proof falls through.
    if defaults is None or ops > PROOF_MAX_OPS_AT_DEFAULTS:
        return None
    exact = {symbols[n]: sp.Rational(v) for n, v in defaults.items()}
    entries = [x.xreplace(exact) for x in entries]
    return "sympy_defaults" if all(is_identically_zero(x, angles) for x in entries) else None
