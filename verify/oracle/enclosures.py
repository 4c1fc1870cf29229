"""The soundness of idapbc_verify's interval arithmetic, against exact and mpmath oracles.

Generates intervals (points, narrow and wide intervals, box edges: 0, ±tiny, ±huge, the
multiples of π/2, the ends of a function's domain), asks the Rust enclosures
(`cargo run -p idapbc-verify --example enclosures`, or the binary given with --bin) for each
operation, and checks that the exact range of the operation over the interval lies inside:
+ − × ÷ and the squares and integer powers exactly, with rationals (`fractions`); the
elementary functions with mpmath at 200 bits, their extrema included (sin and cos at the
multiples of π/2 inside the interval, cosh at 0, hypot at the smallest magnitudes), and the
ends of their domains (acosh at 1, atanh at ±1, log1p at −1). Also checks that a point's enclosure is
tight (a few ulps), so that an enclosure cannot pass by being the whole line.

Run by scripts/test.sh. Prints `N passed, M failed` and exits 1 on a failure.

    .venv/bin/python verify/oracle/enclosures.py [--bin target/debug/examples/enclosures]
"""

from __future__ import annotations

import argparse
import math
import random
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import mpmath
from mpmath import mp, mpf

mp.prec = 200
REPO = Path(__file__).resolve().parents[2]
SEED = 20261218
TINY = 5e-324
MAXF = sys.float_info.max

UNARY = ["sq", "inv", "sqrt", "exp", "log", "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh",
         "tanh", "abs", "asinh", "acosh", "atanh", "log1p", "expm1", "erf"]
BINARY = ["add", "sub", "mul", "div", "pow", "hypot"]


def edges() -> list[float]:
    """Values where enclosures go wrong first."""
    e = [0.0, TINY, 2.2250738585072014e-308, 1e-300, 1e-20, 1e-8, 0.5, 1.0 - 2**-53, 1.0, 1.0 + 2**-52, 2.0,
         3.0, 5.9, 6.0, 10.0, 27.0, 700.0, 709.0, 710.0, 1e8, 1e15, 1e300, MAXF]
    for k in range(-6, 7):
        c = k * math.pi / 2
        e += [c, math.nextafter(c, math.inf), math.nextafter(c, -math.inf)]
    return sorted(set(e + [-v for v in e]))


def draw(rng: random.Random, n: int) -> list[tuple[float, float]]:
    """Intervals: points and intervals of every width around edge values and random ones."""
    pts = edges()
    out: list[tuple[float, float]] = []
    for v in pts:
        out.append((v, v))
    for _ in range(n):
        kind = rng.random()
        if kind < 0.3:
            x = rng.uniform(-10, 10)
        elif kind < 0.5:
            x = rng.choice([-1, 1]) * 10 ** rng.uniform(-300, 300)
        elif kind < 0.75:
            x = rng.choice(pts)
        else:
            x = rng.uniform(-1, 1)
        if rng.random() < 0.35:
            out.append((x, x))
            continue
        w = 10 ** rng.uniform(-16, 1.2) * (1 + abs(x) if rng.random() < 0.5 else 1)
        lo, hi = (x, x + w) if rng.random() < 0.5 else (x - w, x)
        if math.isfinite(lo) and math.isfinite(hi) and lo <= hi:
            out.append((lo, hi))
    return out


def exact(v: float):
    return mpf(v) if math.isfinite(v) else (mpmath.inf if v > 0 else -mpmath.inf)


def crit(lo: float, hi: float, offset: float, period: float):
    """The points (offset + period k) π inside [lo, hi], at 200 bits."""
    pi = mp.pi
    k0 = mpmath.ceil((exact(lo) / pi - offset) / period)
    k1 = mpmath.floor((exact(hi) / pi - offset) / period)
    if k1 - k0 > 4:
        return None  # the interval holds a whole period: range [−1, 1]
    return [(offset + period * k) * pi for k in range(int(k0), int(k1) + 1)]


def true_range(op: str, lo: float, hi: float, y=None):
    """The exact range as (min, max), `None` where the enclosure must be the whole line
    (outside the domain), or 'skip' where no finite comparison makes sense."""
    a, b = exact(lo), exact(hi)
    if op in ("add", "sub", "mul", "div"):
        ylo, yhi = y
        if not all(math.isfinite(v) for v in (lo, hi, ylo, yhi)):
            return "skip"
        xs = [Fraction(lo), Fraction(hi)]
        ys = [Fraction(ylo), Fraction(yhi)]
        if op == "div" and ys[0] <= 0 <= ys[1]:
            return None
        f = {"add": lambda p, q: p + q, "sub": lambda p, q: p - q, "mul": lambda p, q: p * q,
             "div": lambda p, q: p / q}[op]
        if op == "sub":
            vals = [xs[0] - ys[1], xs[1] - ys[0]]
        else:
            vals = [f(p, q) for p in xs for q in ys]
        return min(vals), max(vals)
    if op == "hypot":
        ylo, yhi = y
        mig = lambda p, q: mpf(0) if p <= 0 <= q else min(abs(exact(p)), abs(exact(q)))  # noqa: E731
        mag = lambda p, q: max(abs(exact(p)), abs(exact(q)))  # noqa: E731
        return mpmath.hypot(mig(lo, hi), mig(ylo, yhi)), mpmath.hypot(mag(lo, hi), mag(ylo, yhi))
    if op == "pow":
        ylo, yhi = y
        if lo <= 0:
            return "skip"
        vals = [mpmath.power(p, q) for p in (a, b) for q in (exact(ylo), exact(yhi))]
        return min(vals), max(vals)
    if op == "sq":
        xs = [Fraction(lo), Fraction(hi)]
        m = 0 if lo <= 0 <= hi else min(v * v for v in xs)
        return m, max(v * v for v in xs)
    if op == "inv":
        if lo <= 0 <= hi:
            return None
        return Fraction(1) / Fraction(hi), Fraction(1) / Fraction(lo)
    if op == "abs":
        xs = [abs(Fraction(lo)), abs(Fraction(hi))]
        return (0 if lo <= 0 <= hi else min(xs)), max(xs)
    if op == "sqrt":
        if hi < 0:
            return None
        return mpmath.sqrt(max(a, 0)), mpmath.sqrt(b)
    if op == "exp":
        return mpmath.exp(a), mpmath.exp(b)
    if op == "log":
        if hi <= 0:
            return None
        return (mpmath.log(a) if lo > 0 else -mpmath.inf), mpmath.log(b)
    if op in ("sin", "cos"):
        if abs(lo) > 1e9 or abs(hi) > 1e9:
            return "skip"
        f = mpmath.sin if op == "sin" else mpmath.cos
        cs = crit(lo, hi, 0.5 if op == "sin" else 0.0, 1.0)
        if cs is None:
            return mpf(-1), mpf(1)
        vals = [f(a), f(b)] + [f(c) for c in cs]
        return min(vals), max(vals)
    if op == "tan":
        if abs(lo) > 1e9 or abs(hi) > 1e9:
            return "skip"
        cs = crit(lo, hi, 0.5, 1.0)
        if cs is None or cs:
            return None
        return mpmath.tan(a), mpmath.tan(b)
    if op in ("asin", "acos"):
        if hi < -1 or lo > 1:
            return None
        a, b = max(a, -1), min(b, 1)
        if op == "asin":
            return mpmath.asin(a), mpmath.asin(b)
        return mpmath.acos(b), mpmath.acos(a)
    if op == "atan":
        return mpmath.atan(a), mpmath.atan(b)
    if op == "sinh":
        return mpmath.sinh(a), mpmath.sinh(b)
    if op == "tanh":
        return mpmath.tanh(a), mpmath.tanh(b)
    if op == "cosh":
        vals = [mpmath.cosh(a), mpmath.cosh(b)]
        return (mpf(1) if lo <= 0 <= hi else min(vals)), max(vals)
    if op == "asinh":
        return mpmath.asinh(a), mpmath.asinh(b)
    if op == "acosh":
        if hi < 1:
            return None
        return mpmath.acosh(max(a, 1)), mpmath.acosh(b)
    if op == "atanh":
        if hi < -1 or lo > 1:
            return None
        a, b = max(a, -1), min(b, 1)
        return (-mpmath.inf if a == -1 else mpmath.atanh(a)), (mpmath.inf if b == 1 else mpmath.atanh(b))
    if op == "log1p":
        if hi <= -1:
            return None
        return (mpmath.log1p(a) if lo > -1 else -mpmath.inf), mpmath.log1p(b)
    if op == "expm1":
        return mpmath.expm1(a), mpmath.expm1(b)
    if op == "erf":
        return mpmath.erf(a), mpmath.erf(b)
    raise ValueError(op)


def powi_range(lo: float, hi: float, n: int):
    xs = [Fraction(lo), Fraction(hi)]
    if n < 0 and lo <= 0 <= hi:
        return None
    vals = [x**n for x in xs]
    if n % 2 == 0 and lo <= 0 <= hi:
        return (0 if n > 0 else min(vals)), max(vals)
    return min(vals), max(vals)


def le(a, b) -> bool:
    """a ≤ b, exactly: floats with Fractions as Fractions, anything with an mpf as mpfs (an
    mpf of a float is exact, and mpmath compares exactly whatever the exponents)."""
    if isinstance(a, mpmath.mpf) or isinstance(b, mpmath.mpf):
        conv = lambda v: mpf(v.numerator) / mpf(v.denominator) if isinstance(v, Fraction) else exact(v) if isinstance(v, float) else v  # noqa: E731
        return conv(a) <= conv(b)
    if isinstance(a, float) and not math.isfinite(a):
        return a < 0
    if isinstance(b, float) and not math.isfinite(b):
        return b > 0
    return Fraction(a) <= Fraction(b)


def show(v) -> str:
    if isinstance(v, Fraction):
        v = mpf(v.numerator) / mpf(v.denominator)
    return mpmath.nstr(v, 20)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", help="the enclosures example binary (default: cargo run)")
    ap.add_argument("--cases", type=int, default=700, help="random intervals per operation")
    args = ap.parse_args()
    rng = random.Random(SEED)
    cases: list[tuple[str, tuple]] = []
    for op in UNARY:
        for lo, hi in draw(rng, args.cases):
            cases.append((op, (lo, hi)))
    for op in BINARY:
        xs = draw(rng, args.cases)
        ys = draw(rng, args.cases)
        rng.shuffle(ys)
        for (lo, hi), (ylo, yhi) in zip(xs, ys):
            if op == "pow":
                lo, hi = abs(lo) + 1e-3, abs(hi) + 1e-3
                lo, hi = min(lo, hi), max(lo, hi)
                ylo, yhi = max(-20.0, ylo) if abs(ylo) < 50 else -2.0, min(20.0, yhi) if abs(yhi) < 50 else 3.0
                if ylo > yhi:
                    ylo, yhi = yhi, ylo
            cases.append((op, (lo, hi, ylo, yhi)))
    for lo, hi in draw(rng, args.cases):
        for n in (3, 4, 5, -2, -3):
            if max(abs(lo), abs(hi)) < 1e60:
                cases.append(("powi", (lo, hi, n)))
    lines = "".join(f"{op} " + " ".join(repr(v) for v in a) + "\n" for op, a in cases)
    cmd = [args.bin] if args.bin else ["cargo", "run", "-q", "--locked", "-p", "idapbc-verify", "--example",
                                       "enclosures"]
    res = subprocess.run(cmd, input=lines, capture_output=True, text=True, cwd=REPO, check=True)
    got = [tuple(float(v) for v in ln.split()) for ln in res.stdout.splitlines()]
    assert len(got) == len(cases), (len(got), len(cases))
    passed = failed = 0
    for (op, a), (lo, hi) in zip(cases, got):
        if op == "powi":
            want = powi_range(a[0], a[1], a[2])
        elif op in BINARY:
            want = true_range(op, a[0], a[1], (a[2], a[3]))
        else:
            want = true_range(op, a[0], a[1])
        if want == "skip":
            continue
        ok = True
        why = ""
        if want is None:
            ok = lo == -math.inf and hi == math.inf
            why = "outside the domain: the whole line expected"
        else:
            tmin, tmax = want
            if not (le(lo, tmin) and le(tmax, hi)):
                ok, why = False, f"not enclosed: true range [{show(tmin)}, {show(tmax)}]"
            elif a[0] == a[1] and (len(a) != 4 or a[2] == a[3]) and math.isfinite(lo) and math.isfinite(hi):
                # A point's enclosure is a few ulps wide (the libm results are moved 4 ulps).
                ulp = max(math.ulp(lo), math.ulp(hi), TINY)
                if hi - lo > 20 * ulp:
                    ok, why = False, f"too wide for a point: {hi - lo} > 20 ulp"
        if ok:
            passed += 1
        else:
            failed += 1
            if failed <= 20:
                print(f"FAIL {op} {a}: enclosure [{lo!r}, {hi!r}]: {why}")
    print(f"interval enclosures against exact and mpmath oracles: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
