"""The certified series path (docs/math/constructive.md §4.2): a Chebyshev interpolant on the
domain of the shape coordinate, of the lowest degree whose a-posteriori residual is below the
bound, emitted as Clenshaw nodes of the graph (add and mul only: codegen needs no new op).

A series is computed at the parameters' default values: the parameters its integrand or ODE
depends on are *frozen* in it (``Series.frozen``), and the design report says so. The closed
form keeps every parameter a symbol, which is why it comes first.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np
from numpy.polynomial import chebyshev as C

# The a-posteriori relative residual a series must reach (constructive.md §4.2).
BOUND = 1e-12
DEGREES = (8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256)
CHECK_POINTS = 4001


class SeriesError(Exception):
    """No Chebyshev series of the allowed degrees reaches the residual bound on the interval."""


@dataclass
class Series:
    """p(s) = Σ c_k T_k(t), t = (2 s − lo − hi)/(hi − lo), on [lo, hi]."""

    name: str
    lo: float
    hi: float
    coef: np.ndarray
    bound: float  # the a-posteriori relative residual reached
    what: str  # "ODE residual" or "integrand interpolation error"
    frozen: tuple[str, ...]
    why: str  # why the series path was taken

    def chopped(self) -> "Series":
        """Without the trailing coefficients below BOUND·eps of the largest (rounding noise):
        a constant solution becomes a constant, not a polynomial of noise."""
        c = self.coef
        keep = np.flatnonzero(np.abs(c) > 1e-3 * BOUND * np.abs(c).max())
        n = int(keep[-1]) + 1 if keep.size else 1
        return Series(self.name, self.lo, self.hi, c[:n].copy(), self.bound, self.what, self.frozen, self.why)

    @property
    def degree(self) -> int:
        return len(self.coef) - 1

    def __call__(self, s: np.ndarray) -> np.ndarray:
        return C.chebval(self._t(s), self.coef)

    def _t(self, s):
        return (2.0 * s - (self.lo + self.hi)) / (self.hi - self.lo)

    def sx(self, s: ca.SX) -> ca.SX:
        """Clenshaw's recurrence in SX: b_k = c_k + 2 t b_{k+1} − b_{k+2}, p = c_0 + t b_1 − b_2."""
        t = (2.0 * s - (self.lo + self.hi)) / (self.hi - self.lo)
        b1, b2 = ca.SX(0), ca.SX(0)
        for c in self.coef[:0:-1]:
            b1, b2 = float(c) + 2 * t * b1 - b2, b1
        return float(self.coef[0]) + t * b1 - b2

    def method(self) -> str:
        frozen = f"; parameters fixed at their defaults: {', '.join(self.frozen)}" if self.frozen else ""
        return (f"Chebyshev series of degree {self.degree} on [{self.lo:.6g}, {self.hi:.6g}], a-posteriori "
                f"{self.what} {self.bound:.1e} ≤ {BOUND:.0e} ({self.why}){frozen}")

    def describe(self) -> str:
        head = ", ".join(f"{c:.6g}" for c in self.coef[:4])
        return f"Σ c_k T_k(t), c = ({head}, …), |c_n| = {abs(self.coef[-1]):.1e}"


def _grid(lo: float, hi: float, n: int = CHECK_POINTS) -> np.ndarray:
    return np.linspace(lo, hi, n)


def quadrature(name: str, f: Callable[[np.ndarray], np.ndarray], lower: float, interval: tuple[float, float],
               frozen: tuple[str, ...], why: str) -> Series:
    """F(s) = ∫_lower^s f: interpolate f until its error on a dense grid is ≤ BOUND relative to
    max |f|, then integrate the series exactly (the integral's error is then at most
    (hi − lo)·BOUND·max |f|). ``lower`` may lie outside the interval (K2's s₀): the part from
    ``lower`` to the interval is one more Gauss–Legendre integral of f."""
    lo, hi = interval
    xs = _grid(lo, hi)
    fx = f(xs)
    if not np.all(np.isfinite(fx)):
        raise SeriesError(f"{name}: the integrand is not finite on [{lo:.6g}, {hi:.6g}]")
    scale = max(float(np.abs(fx).max()), 1e-300)
    for n in DEGREES:
        p = C.Chebyshev.interpolate(lambda t: f(t), n, domain=[lo, hi])
        err = float(np.abs(p(xs) - fx).max()) / scale
        if err <= BOUND:
            anchor = min(max(lower, lo), hi)
            integ = p.integ(lbnd=anchor)
            offset = 0.0
            if anchor != lower:
                x, w = np.polynomial.legendre.leggauss(64)
                mid, half = 0.5 * (lower + anchor), 0.5 * (anchor - lower)
                offset = float((f(mid + half * x) * w).sum() * half)
            coef = integ.convert(kind=C.Chebyshev, domain=[lo, hi]).coef.copy()
            coef[0] += offset
            return Series(name, lo, hi, coef, err, "integrand interpolation error", frozen, why).chopped()
    raise SeriesError(f"{name}: no Chebyshev degree up to {DEGREES[-1]} interpolates the integrand to {BOUND:.0e}")


def riccati(name: str, A: Callable, B: Callable, Cc: Callable, y0: float, s_star: float,
            interval: tuple[float, float], frozen: tuple[str, ...], why: str) -> Series:
    """y' = A y² + B y + C, y(s*) = y0 on the interval, by Chebyshev collocation (Newton),
    degree raised until the ODE residual on a dense grid is ≤ BOUND relative to its terms."""
    lo, hi = interval
    xs = _grid(lo, hi)
    Ax, Bx, Cx = A(xs), B(xs), Cc(xs)
    guess = _rk4(A, B, Cc, y0, s_star, xs)
    if not np.all(np.isfinite(guess)):
        raise SeriesError(f"{name}: the ODE's solution does not exist on the whole of [{lo:.6g}, {hi:.6g}]")
    half = 0.5 * (hi - lo)
    for n in DEGREES:
        k = np.arange(n)
        tj = np.cos(np.pi * (k + 0.5) / n)  # n collocation points, plus the initial condition
        sj = lo + (tj + 1) * half
        coef = C.chebfit((2 * xs - lo - hi) / (hi - lo), guess, n)
        V = C.chebvander(tj, n)
        # d/ds T_k(t(s)) = T_k'(t) / half
        D = np.stack([C.chebval(tj, C.chebder(np.eye(n + 1)[i])) for i in range(n + 1)], axis=1) / half
        t_star = (2 * s_star - lo - hi) / (hi - lo)
        v_star = C.chebvander(np.array([t_star]), n)[0]
        a, b, c = A(sj), B(sj), Cc(sj)
        for _ in range(50):
            y = V @ coef
            r = np.concatenate([D @ coef - (a * y**2 + b * y + c), [v_star @ coef - y0]])
            J = np.vstack([D - (2 * a * y + b)[:, None] * V, v_star[None, :]])
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
            coef = coef + step
            if np.abs(step).max() <= 1e-16 * max(1.0, np.abs(coef).max()):
                break
        p = C.Chebyshev(coef, domain=[lo, hi])
        y, dy = p(xs), p.deriv()(xs)
        res = np.abs(dy - (Ax * y**2 + Bx * y + Cx))
        # Relative to the ODE's terms, and to |y|/(hi − lo), the size a derivative of y has on
        # this interval (a constant solution's terms are all 0).
        scale = np.abs(dy) + np.abs(Ax * y**2) + np.abs(Bx * y) + np.abs(Cx) + np.abs(y) / (hi - lo)
        err = float((res / np.maximum(scale, 1e-300 + scale.max() * 1e-3)).max())
        if err <= BOUND and np.all(np.isfinite(y)):
            return Series(name, lo, hi, coef, err, "ODE residual", frozen, why).chopped()
    raise SeriesError(f"{name}: no Chebyshev degree up to {DEGREES[-1]} solves the ODE to {BOUND:.0e}")


def _rk4(A, B, Cc, y0: float, s_star: float, xs: np.ndarray, steps: int = 4000) -> np.ndarray:
    """The ODE's solution at xs, by classical RK4 from s* both ways on a fine grid (the ODE's
    coefficients evaluated once, vectorised): the collocation's first guess, and the test
    that the solution exists on the interval (NaN where it has blown up)."""
    out = np.full_like(xs, np.nan)
    for end in (xs[0], xs[-1]):
        nodes = np.linspace(s_star, end, 2 * steps + 1)  # nodes and midpoints
        a, b, c = A(nodes), B(nodes), Cc(nodes)
        h = (end - s_star) / steps
        ys = np.empty(steps + 1)
        ys[0] = y = y0
        for i in range(steps):
            j = 2 * i
            f = lambda k, y: a[k] * y * y + b[k] * y + c[k]  # noqa: E731
            k1 = f(j, y)
            k2 = f(j + 1, y + h / 2 * k1)
            k3 = f(j + 1, y + h / 2 * k2)
            k4 = f(j + 2, y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not (np.isfinite(y) and abs(y) < 1e12 * (1 + abs(y0))):
                y = np.nan
            ys[i + 1] = y
        grid = nodes[::2]
        side = (xs - s_star) * (end - s_star) >= 0
        order = np.argsort(grid)
        out[side] = np.interp(xs[side], grid[order], ys[order])
    return out
