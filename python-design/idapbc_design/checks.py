"""Numerical checks run before anything is written (docs/math/general.md, section 5).

Every residual function (role ``residual``) is evaluated at many points of the domain, for
the default parameters and for perturbed ones (a matching condition must hold for every
parameter value, not only the defaults). The pipeline refuses a design, naming the check,
its equation and the worst point, if any relative residual exceeds ``tol``. Nothing here
knows a system: points come from the declared domains, coordinates from their roles.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .core import Design, Fn
from .errors import DesignError, Report
from .sampling import DEFAULT_POINTS, DEFAULT_SEED, evaluate, parameter_sets, sample

DEFAULT_TOL = 1e-9
SCALE_FLOOR = 1e-6


def _eval(design: Design, inputs, outputs, pts, params) -> list[np.ndarray]:
    return evaluate(design.system, design.s, inputs, outputs, pts, params)


def _point(pts: dict[str, np.ndarray], names, i: int) -> dict[str, float]:
    return {n: float(pts[n][i]) for n in names}


def _relative(design: Design, name: str, equation: str, inputs, residual: ca.SX, scale: ca.SX,
              points: int, seed: int, tol: float, per_point_scale: bool = False) -> Report:
    """max |residual| / scale over the domain and the parameter sets; refuse above ``tol``.

    ``per_point_scale`` divides every entry by the largest scale entry at its point instead
    of its own (for a gradient, whose entries vanish separately)."""
    pts = sample(design.system, points, seed)
    rep = Report(name, equation, 0.0, 0.0, {}, True)
    for params in parameter_sets(design.system, seed, frozen=design.frozen):
        r, s = _eval(design, inputs, [residual, scale], pts, params)
        r, s = r.reshape(points, -1), s.reshape(points, -1)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(s))):
            bad = int(np.argmax(~(np.isfinite(r).all(axis=1) & np.isfinite(s).all(axis=1))))
            rep = Report(name, equation, float("nan"), float("inf"), _point(pts, inputs, bad), False)
            raise DesignError(rep, tol)
        if per_point_scale:
            rel = np.abs(r).max(axis=1) / np.maximum(s.max(axis=1), 1e-300)
        else:
            # Where every term of an entry vanishes (the Furuta's (K) at α = 0), its size is
            # floored at SCALE_FLOOR of the entry's largest size on the domain: a series'
            # rounding there is not a relative error of 1.
            floor = SCALE_FLOOR * s.max(axis=0, keepdims=True)
            rel = (np.abs(r) / np.maximum(np.maximum(s, floor), 1e-300)).max(axis=1)
        i = int(np.argmax(rel))
        if rel[i] >= rep.max_rel:
            rep.max_rel = float(rel[i])
            rep.worst = _point(pts, inputs, i)
        rep.max_abs = max(rep.max_abs, float(np.abs(r).max()))
    rep.passed = rep.max_rel <= tol
    if not rep.passed:
        raise DesignError(rep, tol)
    return rep


def check_residuals(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED,
                    tol: float = DEFAULT_TOL) -> list[Report]:
    """Check every exported residual; raise :class:`DesignError` on the first that fails."""
    reports = []
    for fn in design.functions:
        if fn.role != "residual":
            continue
        (_, r), (_, s) = fn.outputs
        reports.append(_relative(design, fn.name, fn.equation, fn.inputs, r, s, points, seed, tol))
    return reports


def check_equilibrium(design: Design, tol: float = DEFAULT_TOL) -> Report:
    """∇V_d(q*) = 0 and ∇²V_d(q*) > 0 at the default parameters.

    Unlike a matching condition, this is a property of the designer's gains for the nominal
    plant, not an identity: it is checked where the design is meant to be used (and
    ``idapbc verify --params`` checks it anywhere else)."""
    fn = design.fn("equilibrium_check")
    worst_grad, ok = 0.0, True
    for params in parameter_sets(design.system, DEFAULT_SEED, count=0):
        grad, hess = _eval(design, (), [e for _, e in fn.outputs], {"_": np.zeros(1)}, params)
        h = hess[0]
        scale = np.abs(h).max()
        worst_grad = max(worst_grad, float(np.abs(grad).max() / max(scale, 1e-300)))
        ok = ok and bool(np.all(np.linalg.eigvalsh(h) > 0))
    q = design.s.names["q"]
    (q_star,) = _eval(design, (), [design.ex["q_star"]], {"_": np.zeros(1)}, parameter_sets(design.system, 0, 0)[0])
    rep = Report("equilibrium_check", fn.equation, worst_grad, worst_grad,
                 {n: float(v) for n, v in zip(q, q_star[0, :, 0])}, ok and worst_grad <= tol)
    if not ok:
        raise DesignError(rep, tol, "is not a strict minimum of V_d: ∇²V_d(q*) is not positive definite")
    if not rep.passed:
        raise DesignError(rep, tol, f"is not a stationary point of V_d: |∇V_d(q*)| relative {worst_grad:.3e}")
    return rep


def check_inertia_pd(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED) -> Report:
    """M_d is positive definite at every sampled point of the domain, at the default parameters
    (like :func:`check_equilibrium`, a property of the design for its nominal plant)."""
    fn = design.fn("M_d")
    pts = sample(design.system, points, seed)
    worst_margin, worst = np.inf, {}
    for params in parameter_sets(design.system, seed, count=0):
        (m,) = _eval(design, fn.inputs, [fn.outputs[0][1]], pts, params)
        eig = np.linalg.eigvalsh(m)  # smallest eigenvalue of each symmetric 2×2, relative to the largest
        margin = eig[:, 0] / np.abs(eig).max(axis=1)
        i = int(np.argmin(margin))
        if margin[i] < worst_margin:
            worst_margin, worst = float(margin[i]), _point(pts, fn.inputs, i)
    rep = Report("M_d > 0", fn.equation, worst_margin, worst_margin, worst, worst_margin > 0)
    if not rep.passed:
        raise DesignError(rep, 0.0, f"is not positive definite: smallest eigenvalue / largest = {worst_margin:.3e}")
    return rep


def check_zeta_structure(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED,
                         tol: float = DEFAULT_TOL) -> Report:
    """ζ̇ (25) is free of ζ, v is affine in ζ, and the exported slope ``dv_dzeta`` holds everywhere.

    The discrete controller relies on all three: it integrates ζ by forward Euler with a ζ̇
    that the voltage of the same step does not change, and its anti-windup reads the sign of
    ∂v/∂ζ (controller crate)."""
    s, ex = design.s, design.ex
    name, eq = "dv_dzeta", "(10), (24), (25)"
    if ca.depends_on(ex["zeta_dot"], s.zeta) or ca.depends_on(ex["dv_dzeta_full"], s.zeta):
        raise DesignError(Report(name, eq, float("inf"), float("inf"), {}, False), tol)
    fn = design.fn(name)
    inputs = s.names["q"] + s.names["q_dot"]
    pts = sample(design.system, points, seed)
    rep = Report(name, eq, 0.0, 0.0, {}, True)
    for params in parameter_sets(design.system, seed, frozen=design.frozen):
        (at_rest,) = _eval(design, (), [fn.outputs[0][1]], {"_": np.zeros(1)}, params)
        (everywhere,) = _eval(design, inputs, [ex["dv_dzeta_full"]], pts, params)
        err = np.abs(everywhere[:, 0, 0] - at_rest[0, 0, 0]) / max(abs(at_rest[0, 0, 0]), 1e-300)
        i = int(np.argmax(err))
        if err[i] >= rep.max_rel:
            rep.max_rel = rep.max_abs = float(err[i])
            rep.worst = _point(pts, inputs, i)
    rep.passed = rep.max_rel <= tol
    if not rep.passed:
        raise DesignError(rep, tol)
    return rep


def check_gradient(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED,
                   tol: float = DEFAULT_TOL) -> Report:
    """The core's closed-form ∇H_d equals SX's own gradient of H_d (17) in (q, p), over the domain."""
    s, ex = design.s, design.ex
    qp = ca.vertcat(s.q, s.p)
    ad = ca.gradient(ex["H_d_qp"], qp)
    # Evaluated at p = M q̇ like everything exported.
    p_of_qd = ca.mtimes(design.model.M, s.q_dot)
    r = ca.substitute(ex["grad_H_d_qp"] - ad, s.p, p_of_qd)
    scale = ca.substitute(ca.fabs(ad), s.p, p_of_qd)
    inputs = s.names["q"] + s.names["q_dot"]
    return _relative(design, "grad_H_d", "(17)", inputs, r, scale, points, seed, tol, per_point_scale=True)


def check_j2_coefficient(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED) -> Report:
    """The coefficient J_2's a is solved with (the pivot equation of kinetic.py) stays away from 0.

    Margin: the smallest |coefficient| over the domain, relative to its largest there."""
    q = design.s.names["q"]
    pts = sample(design.system, points, seed)
    rep = Report("J2 coefficient", "(14)", np.inf, np.inf, {}, True)
    for params in parameter_sets(design.system, seed, frozen=design.frozen):
        (c,) = _eval(design, q, [design.ex["j2_coefficient"]], pts, params)
        c = np.abs(c[:, 0, 0])
        margin = c / max(c.max(), 1e-300)
        margin[~np.isfinite(margin)] = 0.0
        i = int(np.argmin(margin))
        if margin[i] < rep.max_rel:
            rep.max_rel = rep.max_abs = float(margin[i])
            rep.worst = _point(pts, q, i)
    rep.passed = rep.max_rel > 1e-6
    if not rep.passed:
        raise DesignError(rep, 1e-6, f"comes within {rep.max_rel:.3e} of 0 (relative): J_2 cannot be solved for")
    return rep


def check_actuator(design: Design, points: int = DEFAULT_POINTS, seed: int = DEFAULT_SEED,
                   tol: float = DEFAULT_TOL) -> Report:
    """The actuator map and its inverse agree: voltage(input_of(v)) = v at every state."""
    s, m = design.s, design.model
    v = ca.SX.sym("v_check")
    back = m.voltage(m.input_of(v))
    inputs = s.names["q"] + s.names["q_dot"] + s.names["zeta"]
    pts = sample(design.system, points, seed)
    pts["v_check"] = np.linspace(-24.0, 24.0, points)
    syms_inputs = list(inputs)
    rep = Report("actuator map", "(10)", 0.0, 0.0, {}, True)
    f_inputs = [s[n] for n in syms_inputs] + [v]
    for params in parameter_sets(design.system, seed, frozen=design.frozen):
        f = ca.Function("act", f_inputs + s.param_list(), [back - v, ca.fabs(v)]).map(points)
        args = [ca.DM(pts[n]).T for n in syms_inputs] + [ca.DM(pts["v_check"]).T]
        args += [ca.DM(np.full(points, params[p.name])).T for p in design.system.parameters]
        r, sc = (np.asarray(o.full()).ravel() for o in f(*args))
        rel = np.abs(r) / np.maximum(sc, 1.0)
        i = int(np.argmax(rel))
        if rel[i] >= rep.max_rel:
            rep.max_rel, rep.worst = float(rel[i]), {**_point(pts, syms_inputs, i), "v": float(pts["v_check"][i])}
        rep.max_abs = max(rep.max_abs, float(np.abs(r).max()))
    rep.passed = rep.max_rel <= tol
    if not rep.passed:
        raise DesignError(rep, tol)
    return rep


def check_predictions(design: Design, tol: float = DEFAULT_TOL) -> Report:
    """The predicted equilibria are equilibria of the closed loop (Remark 6, and the system's
    closed form for plain IDA-PBC, e.g. (21)).

    Under a constant d, at x_ida with c1 = c2 = c3 = 0, and at x_iida with ζ = ζ*: q̇ = 0 and
    ṗ = −∇_q H + G (u_es + u_di + u − g_d d) = 0, and for iIDA-PBC ζ̇ = 0. Relative, at each
    point, to the largest magnitude of −∇_q H and G g_d d."""
    s, ex, fn = design.s, design.ex, design.fn("predictions")
    outs = dict(fn.outputs)
    state = ca.vertcat(s.q, s.q_dot)
    p_dot = -ex["grad_q_H"] + ex["G"] * (ex["u1"] - ex["g_d"] * s.d)
    scale = ca.mmax(ca.vertcat(ca.fabs(ex["grad_q_H"]), ca.fabs(ex["G"]) * ca.fabs(ex["g_d"] * s.d)))
    integral = [s[p.name] for p in design.system.parameters if p.role == "integral"]
    ida = ca.substitute(ca.vertcat(p_dot, scale), ca.vertcat(state, s.zeta, *integral),
                        ca.vertcat(outs["x_ida"], 0, *[0] * len(integral)))
    iida = ca.substitute(ca.vertcat(p_dot, ex["zeta_dot"], scale), ca.vertcat(state, s.zeta),
                         ca.vertcat(outs["x_iida"], outs["zeta_star"]))
    d_name = s.names["d"][0]
    lo, hi = next(i.domain for i in design.system.inputs if i.name == d_name)
    pts = {d_name: np.array([lo, 0.5 * lo, 0.5 * hi, hi])}
    rep = Report("predictions", fn.equation, 0.0, 0.0, {}, True)
    for params in parameter_sets(design.system, DEFAULT_SEED, frozen=design.frozen):
        for e in _eval(design, (d_name,), [ida, iida], pts, params):
            r, sc = e[:, :-1, 0], e[:, -1, 0]
            if not np.all(np.isfinite(e)):
                raise DesignError(Report("predictions", fn.equation, np.nan, np.inf, {}, False), tol)
            rel = np.abs(r).max(axis=1) / np.maximum(sc, 1e-300)
            i = int(np.argmax(rel))
            if rel[i] >= rep.max_rel:
                rep.max_rel, rep.worst = float(rel[i]), {d_name: float(pts[d_name][i])}
            rep.max_abs = max(rep.max_abs, float(np.abs(r).max()))
    rep.passed = rep.max_rel <= tol
    if not rep.passed:
        raise DesignError(rep, tol)
    return rep


def run_all(design: Design, points: int = DEFAULT_POINTS) -> list[Report]:
    """Every check, in the order they are printed; raises on the first failure."""
    reports = [check_j2_coefficient(design, points=points)]
    reports += check_residuals(design, points=points)
    reports.append(check_gradient(design, points=points))
    reports.append(check_equilibrium(design))
    reports.append(check_inertia_pd(design, points=points))
    reports.append(check_zeta_structure(design, points=points))
    reports.append(check_actuator(design, points=points))
    reports.append(check_predictions(design))
    return reports
