"""Numerical checks run before anything is written.

Every residual function (role ``residual``) is evaluated at many points of
the domain, for the default parameters and for perturbed ones (a matching
condition must hold for every parameter value, not only the paper's). The
pipeline refuses a design, naming the residual, its equation and the worst
point, if any relative residual exceeds ``tol``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .symbols import INPUTS, PARAMETERS, default_params
from .uips import Design, Fn

DEFAULT_TOL = 1e-9
DEFAULT_POINTS = 2000
DEFAULT_SEED = 20250612


@dataclass
class Report:
    name: str
    equation: str
    max_abs: float
    max_rel: float
    worst: dict[str, float]
    passed: bool

    def line(self) -> str:
        where = ", ".join(f"{k}={v:.6g}" for k, v in self.worst.items())
        verdict = "ok" if self.passed else "FAIL"
        return (f"{self.name:<18} {self.equation:<18} max|r|={self.max_abs:.3e} "
                f"max rel={self.max_rel:.3e}  worst at ({where})  {verdict}")


class DesignError(Exception):
    """A design check failed: the message names the check, its equation and the worst point."""

    def __init__(self, report: Report, tol: float):
        self.report = report
        where = ", ".join(f"{k}={v:.17g}" for k, v in report.worst.items())
        super().__init__(
            f"{report.name} {report.equation} does not vanish: relative residual "
            f"{report.max_rel:.3e} > {tol:.0e} (|r| = {report.max_abs:.3e}) at {where}"
        )


def sample(n: int, seed: int) -> dict[str, np.ndarray]:
    """Deterministic points of the domain of every input, including the θ edges."""
    rng = np.random.default_rng(seed)
    pts = {i.name: rng.uniform(i.domain[0], i.domain[1], n) for i in INPUTS}
    edges = [INPUTS[1].domain[0], INPUTS[1].domain[1], 0.0]
    pts["theta"][: len(edges)] = edges
    return pts


def parameter_sets(seed: int, count: int = 3) -> list[dict[str, float]]:
    """The defaults, then ``count`` sets with every parameter scaled by U(0.5, 2)."""
    rng = np.random.default_rng(seed + 1)
    base = default_params()
    sets = [base]
    for _ in range(count):
        sets.append({k: v * float(rng.uniform(0.5, 2.0)) for k, v in base.items()})
    return sets


def evaluate(fn: Fn, design: Design, pts: dict[str, np.ndarray], params: dict[str, float]) -> list[np.ndarray]:
    """Evaluate ``fn`` at every point; each output comes back as (n, rows, cols)."""
    s = design.s
    n = len(next(iter(pts.values())))
    syms = [s[i] for i in fn.inputs] + s.param_list()
    f = ca.Function(fn.name, syms, [ca.densify(e) for _, e in fn.outputs]).map(n)
    args = [ca.DM(pts[i]).T for i in fn.inputs] + [ca.DM(np.full(n, params[p.name])).T for p in PARAMETERS]
    outs = f(*args)
    outs = outs if isinstance(outs, (list, tuple)) else [outs]
    result = []
    for (_, e), o in zip(fn.outputs, outs):
        rows, cols = e.shape
        a = np.asarray(o.full()).reshape(rows, n, cols).transpose(1, 0, 2)
        result.append(a)
    return result


def check_residuals(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED,
                    tol: float = DEFAULT_TOL) -> list[Report]:
    """Check every residual; raise :class:`DesignError` on the first that fails."""
    pts = sample(points, seed)
    reports = []
    for fn in design.functions:
        if fn.role != "residual":
            continue
        worst = Report(fn.name, fn.equation, 0.0, 0.0, {}, True)
        for params in parameter_sets(seed):
            r, scale = evaluate(fn, design, pts, params)
            if not (np.all(np.isfinite(r)) and np.all(np.isfinite(scale))):
                bad = int(np.argmax(~np.isfinite(r).reshape(points, -1).all(axis=1)))
                worst = Report(fn.name, fn.equation, float("nan"), float("inf"),
                               {i: float(pts[i][bad]) for i in fn.inputs}, False)
                raise DesignError(worst, tol)
            rel = np.abs(r) / np.maximum(scale, 1e-300)
            per_point = rel.reshape(points, -1).max(axis=1)
            i = int(np.argmax(per_point))
            if per_point[i] >= worst.max_rel:
                worst.max_rel = float(per_point[i])
                worst.worst = {name: float(pts[name][i]) for name in fn.inputs}
            worst.max_abs = max(worst.max_abs, float(np.abs(r).max()))
        worst.passed = worst.max_rel <= tol
        reports.append(worst)
        if not worst.passed:
            raise DesignError(worst, tol)
    return reports


def check_equilibrium(design: Design, tol: float = DEFAULT_TOL) -> Report:
    """∇Ω_d(0) = 0 and ∇²Ω_d(0) > 0, for every parameter set (spec section 3)."""
    fn = next(f for f in design.functions if f.name == "equilibrium_check")
    worst_grad, ok = 0.0, True
    for params in parameter_sets(DEFAULT_SEED):
        grad, hess = evaluate(fn, design, {"_": np.zeros(1)}, params)
        h = hess[0]
        scale = np.abs(h).max()
        worst_grad = max(worst_grad, float(np.abs(grad).max() / max(scale, 1e-300)))
        ok = ok and h[0, 0] > 0 and np.linalg.det(h) > 0
    rep = Report("equilibrium_check", fn.equation, worst_grad, worst_grad, {"x": 0.0, "theta": 0.0},
                 ok and worst_grad <= tol)
    if not rep.passed:
        raise DesignError(rep, tol)
    return rep


def check_inertia_pd(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED) -> Report:
    """M_d is positive definite at every sampled point (Table II step 2, Remark 3)."""
    fn = next(f for f in design.functions if f.name == "M_d")
    pts = sample(points, seed)
    worst_margin, worst = np.inf, {}
    for params in parameter_sets(seed):
        (m,) = evaluate(fn, design, pts, params)
        # Smallest eigenvalue of each symmetric 2×2, relative to the largest.
        eig = np.linalg.eigvalsh(m)
        margin = eig[:, 0] / np.abs(eig).max(axis=1)
        i = int(np.argmin(margin))
        if margin[i] < worst_margin:
            worst_margin, worst = float(margin[i]), {n: float(pts[n][i]) for n in fn.inputs}
    rep = Report("M_d > 0", fn.equation, worst_margin, worst_margin, worst, worst_margin > 0)
    if not rep.passed:
        raise DesignError(rep, 0.0)
    return rep


def check_zeta_structure(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED,
                         tol: float = DEFAULT_TOL) -> Report:
    """ζ̇ (25) is free of ζ, v (10) is affine in ζ, and the exported slope ``dv_dzeta`` holds everywhere.

    The discrete controller relies on all three to integrate ζ by the trapezoidal rule
    and correct v exactly (controller crate).
    """
    s, ex = design.s, design.ex
    zeta = s["zeta"]
    name, eq = "dv_dzeta", "(10), (24), (25)"
    if ca.depends_on(ex["zeta_dot"], zeta) or ca.depends_on(ex["dv_dzeta_full"], zeta):
        rep = Report(name, eq, float("inf"), float("inf"), {}, False)
        raise DesignError(rep, tol)
    fn = next(f for f in design.functions if f.name == name)
    full = Fn("dv_dzeta_full", "", "", "check", ("x", "theta", "x_dot", "theta_dot"),
              [("s", ex["dv_dzeta_full"])])
    pts = sample(points, seed)
    rep = Report(name, eq, 0.0, 0.0, {}, True)
    for params in parameter_sets(seed):
        (at_rest,) = evaluate(fn, design, {"_": np.zeros(1)}, params)
        (everywhere,) = evaluate(full, design, pts, params)
        err = np.abs(everywhere[:, 0, 0] - at_rest[0, 0, 0]) / max(abs(at_rest[0, 0, 0]), 1e-300)
        i = int(np.argmax(err))
        if err[i] >= rep.max_rel:
            rep.max_rel = rep.max_abs = float(err[i])
            rep.worst = {n: float(pts[n][i]) for n in full.inputs}
    rep.passed = rep.max_rel <= tol
    if not rep.passed:
        raise DesignError(rep, tol)
    return rep


def check_gradient(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED,
                   tol: float = DEFAULT_TOL) -> Report:
    """The closed-form ∇H_d of uips.py equals SX's own gradient of H_d (17) over the domain."""
    s, ex = design.s, design.ex
    xp = ca.vertcat(*[s[n] for n in ("x", "theta", "x_dot", "theta_dot")])
    ad = ca.gradient(ex["H_d"], xp)
    inputs = ("x", "theta", "x_dot", "theta_dot")
    fn = Fn("grad_check", "", "(17)", "check", inputs, [("residual", ex["grad_H_d"] - ad), ("scale", ca.fabs(ad))])
    pts = sample(points, seed)
    rep = Report("grad_H_d", "(17)", 0.0, 0.0, {}, True)
    for params in parameter_sets(seed):
        r, scale = evaluate(fn, design, pts, params)
        # Relative to the largest entry of the gradient at that point.
        rel = np.abs(r).reshape(points, -1).max(axis=1) / np.maximum(scale.reshape(points, -1).max(axis=1), 1e-300)
        i = int(np.argmax(rel))
        if rel[i] >= rep.max_rel:
            rep.max_rel = float(rel[i])
            rep.worst = {n: float(pts[n][i]) for n in inputs}
        rep.max_abs = max(rep.max_abs, float(np.abs(r).max()))
    rep.passed = rep.max_rel <= tol
    if not rep.passed:
        raise DesignError(rep, tol)
    return rep


def check_j2_coefficient(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED) -> Report:
    """The equation J_2 is solved from (derive.py, the y₁² one) has a coefficient bounded away from 0.

    Margin: the smallest |e₁[0]| over the domain, relative to the largest |e₁| entry there.
    """
    fn = Fn("j2_coefficient", "", "(14)", "check", ("x", "theta"), [("e1", design.ex["e1_j2"])])
    pts = sample(points, seed)
    rep = Report("J2 coefficient", "(14)", np.inf, np.inf, {}, True)
    for params in parameter_sets(seed):
        (e1,) = evaluate(fn, design, pts, params)
        margin = np.abs(e1[:, 0, 0]) / np.abs(e1).reshape(points, -1).max(axis=1)
        margin[~np.isfinite(margin)] = 0.0
        i = int(np.argmin(margin))
        if margin[i] < rep.max_rel:
            rep.max_rel = rep.max_abs = float(margin[i])
            rep.worst = {n: float(pts[n][i]) for n in fn.inputs}
    rep.passed = rep.max_rel > 1e-6
    if not rep.passed:
        raise DesignError(rep, 1e-6)
    return rep
