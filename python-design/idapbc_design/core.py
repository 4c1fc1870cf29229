"""The design core: from a :class:`~idapbc_design.system.System`, everything that is the
same for every 2-DOF, one-actuator system (docs/math/general.md).

It builds, in CasADi SX with every parameter a symbol: the PCH form (12), J_2 from the
kinetic PDE (14) (:mod:`idapbc_design.kinetic`), u_es (13), u_di (5), ξ of (16), the
iIDA-PBC (24)-(37), the predictions of Remark 6, the residuals of the general spec's
section 5, and the list of functions to export. The system module supplies only its model
and the designer's choices.

The momentum p is a symbol of its own while the law is built (so that ∇_q means "at fixed
p", as in (12)); the exported functions take the measured rates q̇ and substitute
p = M(q) q̇.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from . import constructive, domain, kinetic, sampling
from .errors import DomainError
from .system import (CONSTRAINTS, KINDS, PARAM_ROLES, ROLES, InertiaResidual, Input, Model, Parameter,
                     RankOneInertia, System)

# The gains of the law itself, the same for every system: (name, doc, constraint, role).
LAW_GAINS = (
    ("K_v", "damping injection gain of u_di (5), K_v ≥ 0", "nonnegative", None),
    ("K_v_hat", "model damping gain in ξ̂ of (25), K̂_v ≥ 0", "nonnegative", None),
    ("c1", "iIDA-PBC gain c1 of (24)-(25)", "nonnegative", "integral"),
    ("c2", "iIDA-PBC gain c2 of (24)-(26)", "nonnegative", "integral"),
    ("c3", "iIDA-PBC gain c3 of (24), (29)", "nonnegative", "integral"),
)

# The swing-up's gains (docs/math/swingup.md, (S3)): (name, doc, constraint). The units are
# the actuated coordinate q_a's: a is its commanded acceleration.
SWINGUP_GAINS = (
    ("k_E", "swing-up energy gain of (S3), per unit of q̇_u: a = a_max tanh(k_E ẽ q̇_u g_u/g_a) − …", "positive"),
    ("a_max", "swing-up's largest pumping acceleration of the actuated coordinate, (S3)", "positive"),
    ("k_a", "swing-up centring gain on the actuated coordinate, (S3), 1/s²", "nonnegative"),
    ("k_ad", "swing-up damping gain on the actuated rate, (S3), 1/s", "nonnegative"),
)


def swingup_gains(**defaults: float) -> tuple[Parameter, ...]:
    """The swing-up's gains with the system's defaults (all four needed); a module that lists
    them gets the exported `swingup` (docs/math/swingup.md)."""
    names = [g[0] for g in SWINGUP_GAINS]
    if sorted(defaults) != sorted(names):
        raise ValueError(f"swingup_gains needs defaults for exactly {names}, got {sorted(defaults)}")
    return tuple(Parameter(n, "1", doc, float(defaults[n]), "gain", c, "swingup") for n, doc, c in SWINGUP_GAINS)


# Tolerance for "this component of J_2 vanishes identically": relative to the terms that
# cancel in it, at every sampled point of every parameter set. res_kinetic then certifies
# the simplified J_2 over the whole domain.
VANISH_TOL = 1e-10


def law_gains(**defaults: float) -> tuple[Parameter, ...]:
    """The parameters of the law's own gains, with the system's defaults (all five needed)."""
    names = [g[0] for g in LAW_GAINS]
    if sorted(defaults) != sorted(names):
        raise ValueError(f"law_gains needs defaults for exactly {names}, got {sorted(defaults)}")
    return tuple(Parameter(n, "1", doc, float(defaults[n]), "gain", c, role) for n, doc, c, role in LAW_GAINS)


class Symbols:
    """One SX scalar per input and per parameter, looked up by name, and the inputs by role."""

    def __init__(self, system: System) -> None:
        self.system = system
        self.inputs = {i.name: ca.SX.sym(i.name) for i in system.inputs}
        self.params = {p.name: ca.SX.sym(p.name) for p in system.parameters}
        self.names = {role: tuple(i.name for i in system.inputs if i.role == role) for role in ROLES}
        self.q = ca.vertcat(*[self.inputs[n] for n in self.names["q"]])
        self.q_dot = ca.vertcat(*[self.inputs[n] for n in self.names["q_dot"]])
        self.zeta = self.inputs[self.names["zeta"][0]]
        self.d = self.inputs[self.names["d"][0]]
        self.p = ca.SX.sym("p", 2)  # the momentum while the law is built; never exported

    def __getitem__(self, name: str) -> ca.SX:
        if name in self.inputs:
            return self.inputs[name]
        return self.params[name]

    def param_list(self) -> list[ca.SX]:
        return [self.params[p.name] for p in self.system.parameters]


@dataclass
class Fn:
    """One function to export: its outputs are SX expressions of the named inputs."""

    name: str
    doc: str
    equation: str
    role: str
    inputs: tuple[str, ...]
    outputs: list[tuple[str, ca.SX]]
    # For a residual: the exported functions whose expressions its identity is composed of
    # (their graphs' hashes go into its proof record, docs/graph-format.md "Proof records").
    covers: tuple[str, ...] = ()


@dataclass
class Design:
    """The symbolic design: named expressions (in q, q̇, ζ, d), and the functions to export."""

    system: System
    options: dict[str, str]
    s: Symbols
    model: Model
    ex: dict[str, ca.SX] = field(default_factory=dict)
    functions: list[Fn] = field(default_factory=list)
    j2_solve: kinetic.KineticSolve | None = None
    j2_kept: tuple[bool, bool] = (True, True)  # whether a, b of J_2 are kept
    units: dict[str, str] = field(default_factory=dict)  # of the standard outputs, by name
    # The construction's results (None for a declared M_d and V_d), and the domain of s.
    designed: constructive.Designed | None = None
    interval: domain.Interval | None = None
    domain_source: str = "declared"  # "declared" (kept, inside the interval) or "computed"

    @property
    def frozen(self) -> tuple[str, ...]:
        """The parameters a series of the construction fixed at their defaults."""
        return self.designed.frozen if self.designed is not None else ()

    def fn(self, name: str) -> Fn:
        return next(f for f in self.functions if f.name == name)


def validate(system: System) -> None:
    """The declarations the core relies on; a mistake here is the module author's."""
    names = [i.name for i in system.inputs] + [p.name for p in system.parameters]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{system.name}: names used twice: {dup}")
    roles = [i.role for i in system.inputs]
    if any(r not in ROLES for r in roles):
        raise ValueError(f"{system.name}: input roles must be in {ROLES}, got {roles}")
    expected = ["q", "q", "q_dot", "q_dot", "zeta", "d"]
    if roles != expected:
        raise ValueError(f"{system.name}: inputs must be, in order, roles {expected}; got {roles}")
    q = [i.name for i in system.inputs if i.role == "q"]
    qd = [i.name for i in system.inputs if i.role == "q_dot"]
    if qd != [f"{n}_dot" for n in q]:
        raise ValueError(f"{system.name}: the rates must be named {[n + '_dot' for n in q]}, got {qd}")
    for i in system.inputs:
        if i.domain is None:
            if not (i.role == "q" and i.guarded):
                raise ValueError(f"{system.name}: only a guarded shape coordinate may leave its domain to the engine "
                                 f"({i.name} has none)")
            continue
        lo, hi = i.domain
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"{system.name}: input {i.name} has a bad domain {i.domain}")
    for p in system.parameters:
        if p.kind not in KINDS or p.constraint not in CONSTRAINTS or p.role not in PARAM_ROLES:
            raise ValueError(f"{system.name}: parameter {p.name}: bad kind, constraint or role")
    have = {p.name: p for p in system.parameters}
    for n, _, c, role in LAW_GAINS:
        if n not in have or have[n].constraint != c or have[n].role != role:
            raise ValueError(f"{system.name}: the law gain {n} must be declared through core.law_gains")
    swing = sorted(p.name for p in system.parameters if p.role == "swingup")
    if swing and swing != sorted(n for n, *_ in SWINGUP_GAINS):
        raise ValueError(f"{system.name}: the swing-up gains must be declared through core.swingup_gains, got {swing}")


def _inv2(A: ca.SX) -> ca.SX:
    """Inverse of a 2×2 matrix by its adjugate: short and branch-free."""
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return ca.blockcat([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]]) / det


def _pivot(system: System, s: Symbols, G: ca.SX, seed: int) -> tuple[int, float]:
    """The coordinate k on which G_k stays farthest from 0 over the domain, relative to its
    own size (min |G_k| / max |G_k|): J_2's a is solved with a coefficient ∝ G_k²."""
    pts = sampling.sample(system, 400, seed)
    names = s.names["q"]
    margin = np.full(2, np.inf)
    for params in sampling.parameter_sets(system, seed, count=1):
        (g,) = sampling.evaluate(system, s, names, [G], pts, params)
        g = np.abs(g[:, :, 0])
        margin = np.minimum(margin, g.min(axis=0) / np.maximum(g.max(axis=0), 1e-300))
    margin[~np.isfinite(margin)] = 0.0
    k = int(np.argmax(margin))
    return k, float(margin[k])


def _vanishes(system: System, s: Symbols, terms: tuple[ca.SX, ca.SX], seed: int,
              frozen: tuple[str, ...] = ()) -> bool:
    """Whether t₀ + t₁ ≡ 0 on the domain, relative to |t₀| + |t₁|, for every parameter set."""
    if all(kinetic.is_zero(t) for t in terms):
        return True
    names = s.names["q"]
    pts = sampling.sample(system, sampling.DEFAULT_POINTS, seed)
    for params in sampling.parameter_sets(system, seed, frozen=frozen):
        t0, t1 = (v[:, 0, 0] for v in sampling.evaluate(system, s, names, list(terms), pts, params))
        if not (np.all(np.isfinite(t0)) and np.all(np.isfinite(t1))):
            return False
        if np.any(np.abs(t0 + t1) > VANISH_TOL * (np.abs(t0) + np.abs(t1))):
            return False
    return True


def build(system: System, seed: int = sampling.DEFAULT_SEED, derive_j2: bool = True, numeric: bool = False,
          **options: str) -> Design:
    """Build the PCH form (12), the IDA-PBC (13)-(17), the iIDA-PBC (24)-(37), the
    predictions and the residuals of ``system``. With a construction, M_d, z and V_d are
    derived first (``constructive.derive``; ``numeric`` forces its series path) and the
    domain of the shape coordinate is computed (``domain``). ``derive_j2=False`` sets
    J_2 = 0 instead of deriving it (for tests: the checks must then refuse any system whose
    J_2 is not 0)."""
    validate(system)
    for key, value in options.items():
        if key not in system.options or value not in system.options[key]:
            raise ValueError(f"{system.name}: unknown option {key}={value}; allowed: {system.options}")
    s = Symbols(system)
    m = system.model(s, **options)
    if m.construction is None:
        if m.M_d is None or m.V_d is None:
            raise ValueError(f"{system.name}: declare a construction (constructive.md §6), or M_d and V_d")
        missing = [i.name for i in system.inputs if i.domain is None]
        if missing:
            raise ValueError(f"{system.name}: a declared design needs declared domains ({missing} have none)")
        return _assemble(system, s, m, options, seed, derive_j2, None)
    if m.M_d is not None or m.V_d is not None:
        raise ValueError(f"{system.name}: declare a construction or M_d and V_d, not both")
    return _constructed(system, s, m, options, seed, derive_j2, numeric)


def _with_domain(system: System, name: str, dom: tuple[float, float]) -> System:
    inputs = tuple(replace(i, domain=(float(dom[0]), float(dom[1]))) if i.name == name else i for i in system.inputs)
    return replace(system, inputs=inputs)


def _constructed(system: System, s: Symbols, m: Model, options, seed: int, derive_j2: bool, numeric: bool) -> Design:
    """Derive M_d, z, V_d (constructive.md), compute the domain of s (§5), build the rest."""
    c = m.construction
    shape = next((i for i in system.inputs if i.name == c.shape), None)
    if shape is None or shape.role != "q":
        raise ValueError(f"{system.name}: the shape coordinate {c.shape!r} is not a configuration input")
    qn = s.names["q"]
    q_star = ca.DM.zeros(2, 1) if m.q_star is None else ca.evalf(ca.SX(m.q_star))
    s_star = float(q_star[qn.index(c.shape)])
    declared = shape.domain
    # The scan looks for the interval's ends within ``search`` (wider than any declared domain,
    # so that a declared domain past an end is caught); the construction is fitted and
    # checked on the declared domain, or on the search range until the domain is computed.
    search = shape.search or (s_star - np.pi, s_star + np.pi)
    if declared:
        search = (min(search[0], declared[0]), max(search[1], declared[1]))

    def conditions(design: constructive.Designed, law: list[ca.SX]) -> list[domain.Condition]:
        fn = constructive.function_of_shape(system, s, c.shape)
        M_d = fn(design.M_d)

        def lam_min(x, M_d=M_d):
            v = M_d(x)
            a, b, d2 = v[..., 0, 0], v[..., 0, 1], v[..., 1, 1]
            return 0.5 * (a + d2) - np.sqrt(0.25 * (a - d2) ** 2 + b * b)

        gs = fn(design.gamma_s)
        sign = np.sign(gs(np.array([s_star]))[0, 0, 0]) or 1.0
        out = [domain.Condition("M_d > 0", lam_min),
               domain.Condition(f"γ_{c.shape} ≠ 0", lambda x, gs=gs, sign=sign: sign * gs(x)[..., 0, 0])]
        if design.frozen or not declared:
            # A series means nothing outside the interval it was fitted on; nor does a closed
            # form past the singularity of an ODE coefficient or an integrand.
            lo, hi = design.interval
            out.append(domain.Condition("the construction's interval (where it was solved: its ODE coefficients "
                                        "and integrands are finite there)", lambda x: np.minimum(x - lo, hi - x) + 0.0,
                                        margin=False))
        syms = [s[i.name] for i in system.inputs] + s.param_list()
        for kind, e in domain.guarded_arguments(law, syms):
            if ca.depends_on(e, s[c.shape]) and not any(ca.depends_on(e, s[i.name]) for i in system.inputs
                                                         if i.name != c.shape):
                g = fn(e)
                g0 = g(np.array([s_star]))[0, 0, 0]
                if not np.isfinite(g0) or g0 == 0:
                    raise ValueError(f"{system.name}: the law's {kind} {e} vanishes at the equilibrium")
                out.append(domain.Condition(f"the law's {kind} {e} ≠ 0",
                                            lambda x, g=g, sg=np.sign(g0): sg * g(x)[..., 0, 0]))
        return out

    designed = constructive.derive(system, s, m, declared or search, numeric)
    iv = domain.scan(conditions(designed, []), s_star, search)
    provisional = declared or (domain.rounded(iv.margin_lo, s_star), domain.rounded(iv.margin_hi, s_star))
    fitted = declared or search
    for _ in range(3):
        if provisional != tuple(fitted) and (numeric or designed.frozen):
            designed = constructive.derive(system, s, m, provisional, numeric)
            fitted = provisional
        m_des = replace(m, M_d=designed.M_d, V_d=designed.V_d, inertia=_inertia(designed, m))
        d = _assemble(_with_domain(system, c.shape, provisional), s, m_des, options, seed, derive_j2, designed)
        law = [d.ex[k] for k in ("v", "zeta_dot", "H_d")]
        iv = domain.scan(conditions(designed, law), s_star, search)
        if declared:
            lo, hi = iv.strict()
            if declared[0] < lo or declared[1] > hi:
                bound = iv.lo if declared[0] < lo else iv.hi
                raise DomainError(system.name, c.shape, declared, bound.condition or "the search range",
                                  bound.point, (lo, hi))
            final = declared
        else:
            final = (domain.rounded(iv.margin_lo, s_star), domain.rounded(iv.margin_hi, s_star))
        d.interval = iv
        d.domain_source = "declared" if declared else "computed"
        if final == provisional:
            return d
        provisional = final
    raise AssertionError(f"{system.name}: the computed domain of {c.shape} does not settle")


def z_gain(design: Design) -> ca.SX:
    """G⁺ M_d M⁻¹ ∇z at q*, for a construction with Φ = (P/2) z².

    Plain IDA-PBC under a constant d rests where M_d M⁻¹ ∇V_d = −G g_d d (general.md §4). At
    s = s* (where G⊥∇V and the first quadrature's slope vanish) ∇V_d = P z ∇z, whose G⊥ part
    γᵀ∇z is 0 by construction, so the G part gives z = −g_d d / (P · this): the offset of
    the other coordinate (the cart-pole's (21) is 2 g_d d/(P k), the Furuta's and the
    two-wheeled robot's −d/(P β))."""
    ex, s = design.ex, design.s
    # ∇z = e_o − (γ_o/γ_s) e_s: γᵀ∇z = 0 and ∂z/∂q_o = 1 (constructive.md §3), from γ alone, so
    # that a declared design (the shape coordinate is its guarded input) has it too.
    qn = s.names["q"]
    shape = design.designed.shape if design.designed is not None else next(
        i.name for i in design.system.inputs if i.role == "q" and i.guarded)
    si = qn.index(shape)
    gamma = ex["gamma"]
    grad_z = [None, None]
    grad_z[si], grad_z[1 - si] = -gamma[1 - si] / gamma[si], ca.SX(1)
    grad_z = ca.vertcat(*grad_z)
    G = ex["G"]
    e = ca.mtimes([ca.solve(ca.mtimes(G.T, G), G.T), ex["M_d"], ca.inv(ex["M"]), grad_z])
    q_star = design.model.q_star if design.model.q_star is not None else ca.DM.zeros(2, 1)
    return ca.substitute(e, s.q, q_star)


def as_declared(system: System, s: Symbols, m: Model, numeric: bool = False) -> Model:
    """The model with its construction replaced by what it derives, declared: M_d, V_d and the
    inertia ODE. For a test that doctors a derived design, or to compare a published one."""
    shape = next(i for i in system.inputs if i.name == m.construction.shape)
    interval = shape.domain or next(i.domain for i in build(system, numeric=numeric).system.inputs
                                    if i.name == shape.name)
    designed = constructive.derive(system, s, m, interval, numeric)
    return replace(m, construction=None, M_d=designed.M_d, V_d=designed.V_d, inertia=_inertia(designed, m))


def _inertia(designed: constructive.Designed, m: Model):
    if designed.inertia is not None:
        return designed.inertia
    r, sc = designed.kinetic_residual
    if kinetic.is_zero(r):
        return None
    return InertiaResidual(r, sc, "q", "(K), constructive.md §2",
                           "Kinetic condition (K): −G⊥_s γᵀ (dM/ds) γ + γ_s d/ds(G⊥ M γ), γ = M⁻¹ M_d G⊥ᵀ.")


def _swingup(system: System, s: Symbols, m: Model, q: ca.SX, qd: ca.SX, q_star: ca.SX, plant_f: ca.SX,
             plant_g: ca.SX) -> Fn:
    """The energy-pumping swing-up of docs/math/swingup.md, from the module's own M, V and plant.

    E_u = ½ M_uu q̇_u² + V(q) (S1) is the energy of the unactuated (guarded) coordinate u with
    the actuated one a held; E* = V(q*) and E_hang = V at q_u* + π (S2). At a state, the
    voltage moves q̈_a by g_a v and q̈_u by g_u v, so an acceleration a of q_a moves q̈_u by
    (g_u/g_a) a and E_u at the rate M_uu q̇_u (g_u/g_a) a: (S3) pumps with the sign of
    (E* − E_u) q̇_u g_u/g_a (Åström and Furuta's law, smoothed by tanh) and centres q_a; (S4)
    is the voltage that gives q̈_a = a on the plant's own model."""
    qs = [i for i in system.inputs if i.role == "q"]
    iu = next(k for k, i in enumerate(qs) if i.guarded)
    ia = 1 - iu
    M_uu = m.M[iu, iu]
    if ca.depends_on(M_uu, q) or ca.depends_on(ca.gradient(m.V, q)[ia], q):
        raise ValueError(f"{system.name}: the swing-up (docs/math/swingup.md) needs M_uu constant and V independent "
                         f"of the actuated coordinate {qs[ia].name}: E_u = ½ M_uu q̇_u² + V is then the unactuated "
                         "coordinate's own energy")
    if ca.depends_on(plant_g, qd):
        raise ValueError(f"{system.name}: the swing-up needs the plant's input gain g independent of q̇")
    k_E, a_max, k_a, k_ad = (s[n] for n, *_ in SWINGUP_GAINS)
    E_u = 0.5 * M_uu * qd[iu] ** 2 + m.V  # (S1)
    E_star = ca.substitute(m.V, q, q_star)  # (S2)
    hang = ca.SX(q_star)
    hang[iu] = hang[iu] + np.pi
    E_hang = ca.substitute(m.V, q, hang)
    g_a, g_u = plant_g[ia], plant_g[iu]
    pump = a_max * ca.tanh(k_E * (E_star - E_u) / (E_star - E_hang) * qd[iu] * g_u / g_a)
    a = pump - k_a * (q[ia] - q_star[ia]) - k_ad * qd[ia]  # (S3)
    v = (a - plant_f[ia]) / g_a  # (S4)
    return Fn("swingup", "Energy-pumping swing-up (docs/math/swingup.md): the voltage v (S4) for the actuated "
              "coordinate's acceleration a (S3), and the unactuated coordinate's energy E (S1) with its targets "
              "E_star (the upright) and E_hang (S2).", "(S1)-(S4)", "control", s.names["q"] + s.names["q_dot"],
              [("v", v), ("a", a), ("E", E_u), ("E_star", E_star), ("E_hang", E_hang)])


def _assemble(system: System, s: Symbols, m: Model, options, seed: int, derive_j2: bool,
              designed: constructive.Designed | None) -> Design:
    """Everything downstream of M_d and V_d, the same for a declared or a derived design."""
    d = Design(system, dict(options), s, m, designed=designed)
    ex = d.ex
    q, qd, P, zeta, dist = s.q, s.q_dot, s.p, s.zeta, s.d
    K_v, K_v_hat, c1, c2, c3 = (s[n] for n, *_ in LAW_GAINS)
    M, G, G_perp, D, g_d, M_d, V_d = m.M, m.G, m.G_perp, m.D, m.g_d, m.M_d, m.V_d
    q_star = m.q_star if m.q_star is not None else ca.SX.zeros(2, 1)

    # --- PCH form (12): H = ½ pᵀ M⁻¹ p + V, ṗ = −∇_q H − D M⁻¹ p + G (u − g_d d).
    M_inv = _inv2(M)
    G_plus = ca.mtimes(ca.inv(ca.mtimes(G.T, G)), G.T)
    H = 0.5 * ca.mtimes([P.T, M_inv, P]) + m.V
    grad_q_H = ca.gradient(H, q)

    # --- IDA-PBC: M_d and V_d are the designer's; J_2 is derived from (14).
    M_d_inv = _inv2(M_d)
    MdMinv = ca.mtimes(M_d, M_inv)
    kin_d = ca.mtimes([P.T, M_d_inv, P])
    H_d = 0.5 * kin_d + V_d  # (17)
    y = ca.mtimes(M_d_inv, P)  # = ∇_p H_d
    # ∇_q of ½ pᵀ M_d⁻¹ p. With a rank-one inertia ODE ∂M_d/∂q_i = −φ_i G Gᵀ (Table II step 2,
    # checked by res_inertia) it is ½ φ_i (Gᵀ M_d⁻¹ p)², by ∂(M_d⁻¹) = −M_d⁻¹ (∂M_d) M_d⁻¹;
    # otherwise −½ yᵀ (∂M_d/∂q_i) y through the Jacobian of M_d. checks.check_gradient
    # compares either with SX's own gradient of H_d.
    if isinstance(m.inertia, RankOneInertia):
        Gty = ca.mtimes(G.T, y)
        grad_kin_q = ca.vertcat(*[0.5 * m.inertia.phi[i] * Gty**2 for i in range(2)])
    else:
        dM_d = kinetic.jacobians(M_d, q)
        grad_kin_q = ca.vertcat(*[-0.5 * ca.mtimes([y.T, dM_d[i], y]) for i in range(2)])
    grad_H_d = ca.vertcat(ca.gradient(V_d, q) + grad_kin_q, y)
    grad_q_H_d = grad_H_d[0:2]
    grad_p_H_d = grad_H_d[2:4]

    pivot, margin = _pivot(system, s, G, seed)
    sol = kinetic.solve(q, M_inv, M_d, G, G_perp, pivot)
    keep_a = derive_j2 and not kinetic.is_zero(sol.a)
    keep_b = derive_j2 and not _vanishes(system, s, sol.b_terms, seed, d.frozen)
    J2 = kinetic.j2(sol.a if keep_a else None, sol.b if keep_b else None, M_d_inv, G, P, sol.other)
    d.j2_solve, d.j2_kept = sol, (keep_a, keep_b)

    u_es = ca.mtimes(G_plus, grad_q_H - ca.mtimes(MdMinv, grad_q_H_d) + ca.mtimes(J2, y))  # (13)
    u_di = -K_v * ca.mtimes(G.T, grad_p_H_d)  # (5)

    def xi(kv: ca.SX) -> ca.SX:
        """ξ of (16) with damping gain kv."""
        lower = J2 - kv * ca.mtimes(G, G.T) - ca.mtimes(D, ca.mtimes(M_inv, M_d))
        return ca.blockcat([[ca.SX.zeros(2, 2), ca.mtimes(M_inv, M_d)], [-MdMinv, lower]])

    def xi_times(kv: ca.SX, grad: ca.SX) -> ca.SX:
        """ξ(kv) ∇, block by block: the product mtimes(xi(kv), grad), without forming ξ."""
        g_q, g_p = grad[0:2], grad[2:4]
        upper = ca.mtimes(M_inv, ca.mtimes(M_d, g_p))
        lower = (-ca.mtimes(M_d, ca.mtimes(M_inv, g_q)) + ca.mtimes(J2, g_p) - G * (kv * ca.mtimes(G.T, g_p))
                 - ca.mtimes(D, upper))
        return ca.vertcat(upper, lower)

    # --- iIDA-PBC (24)-(37). G_c = (0, 0, G), so G_cᵀ x_p = Gᵀ p.
    xp = ca.vertcat(q, P)
    G_c = ca.vertcat(0, 0, G)
    Gc_xp = ca.mtimes(G_c.T, xp)
    Gc_dot_xp = ca.mtimes(ca.mtimes(ca.jacobian(G, q), qd).T, P)  # (dG/dt)ᵀ p, zero for a constant G
    u_c = -c1 * c3 * g_d * (c2 * Gc_xp - zeta)  # (24)
    # (25), distributed: G_cᵀ (c2 ξ̂ − c1 g_d I₄) ∇H_d = c2 G_cᵀ (ξ̂ ∇H_d) − c1 g_d G_cᵀ ∇H_d.
    zeta_dot = (c2 * ca.mtimes(G_c.T, xi_times(K_v_hat, grad_H_d)) - c1 * g_d * ca.mtimes(G_c.T, grad_H_d)
                + c2 * Gc_dot_xp)  # (25)
    eps = c2 * Gc_xp - zeta  # (26)
    u1 = u_es + u_di + u_c  # (37)
    v = m.voltage(u1)

    # --- The physical plant, from (12) and the actuator map: q̈ = M⁻¹ (ṗ − Ṁ q̇).
    v_sym = ca.SX.sym("v")
    p_dot = -grad_q_H - ca.mtimes(D, ca.mtimes(M_inv, P)) + G * (m.input_of(v_sym) - g_d * dist)
    M_dot_qd = sum((kinetic.jacobians(M, q)[i] * qd[i] for i in range(2)), ca.SX.zeros(2, 2))
    q_ddot = ca.mtimes(M_inv, p_dot - ca.mtimes(M_dot_qd, qd))

    # Everything exported takes q̇: p = M(q) q̇.
    p_of_qd = ca.mtimes(M, qd)
    at_state = lambda e: ca.substitute(e, P, p_of_qd)  # noqa: E731
    rest = ca.vertcat(q, qd)
    rest_value = ca.vertcat(q_star, ca.SX.zeros(2, 1))
    at_rest = lambda e: ca.substitute(at_state(e), rest, rest_value)  # noqa: E731

    q_ddot_pq = q_ddot
    plant_g_pq = ca.jacobian(q_ddot, v_sym)
    plant_f_pq = ca.substitute(q_ddot, ca.vertcat(v_sym, dist), ca.DM.zeros(2, 1))
    q_ddot = at_state(q_ddot)
    plant_g = ca.jacobian(q_ddot, v_sym)
    plant_gd = ca.jacobian(q_ddot, dist)
    plant_f = ca.substitute(q_ddot, ca.vertcat(v_sym, dist), ca.DM.zeros(2, 1))
    if ca.depends_on(ca.vertcat(plant_g, plant_gd), ca.vertcat(v_sym, dist)):
        raise ValueError(f"{system.name}: the plant is not affine in the voltage and in d")

    named = dict(
        gamma=ca.mtimes(M_inv, ca.mtimes(M_d, G_perp.T)), G=G, G_perp=G_perp, D=D, M=M, M_inv=M_inv, V=m.V, g_d=g_d, M_d=M_d, M_d_inv=M_d_inv, V_d=V_d,
        H_d=H_d, grad_H_d=grad_H_d, J2=J2, u_es=u_es, u_di=u_di, u_c=u_c, zeta_dot=zeta_dot, eps=eps,
        u1=u1, v=v,
    )
    ex.update({k: at_state(e) for k, e in named.items()})
    ex.update(plant_f=plant_f, plant_g=plant_g, plant_gd=plant_gd, grad_q_H=at_state(grad_q_H),
              j2_a=sol.a, j2_b=sol.b, j2_coefficient=sol.coefficient)
    # In (q, p), for the checks that differentiate at fixed p.
    ex.update(H_d_qp=H_d, grad_H_d_qp=grad_H_d)

    # --- Residuals. Each has `residual` (≡ 0) and `scale`, the sum of the magnitudes of the
    # terms that cancel, products bounded as |A||b|, so that |residual|/scale is a relative
    # error (docs/graph-format.md).
    A = ca.fabs
    # (14): the three coefficients (p₁², p₁p₂, p₂²) of each term's quadratic form in p.
    kin_terms = [
        ca.gradient(ca.mtimes([P.T, M_inv, P]), q),  # ∇_q(pᵀ M⁻¹ p)
        -ca.mtimes(MdMinv, ca.gradient(kin_d, q)),  # −M_d M⁻¹ ∇_q(pᵀ M_d⁻¹ p)
        2 * ca.mtimes(J2, y),
    ]

    def coefficients(e: ca.SX) -> ca.SX:
        h, _ = ca.hessian(e, P)
        return ca.vertcat(0.5 * h[0, 0], h[0, 1], 0.5 * h[1, 1])

    res_kin = sum((coefficients(ca.mtimes(G_perp, t)) for t in kin_terms), ca.SX.zeros(3, 1))
    res_kin_scale = sum((A(G_perp[0, i]) * A(coefficients(t[i])) for t in kin_terms for i in range(2)),
                        ca.SX.zeros(3, 1))
    if ca.depends_on(ca.vertcat(res_kin, res_kin_scale), P):
        raise AssertionError("kinetic PDE (14) is not a quadratic form in p")
    grad_V = ca.gradient(m.V, q)
    grad_V_d = ca.gradient(V_d, q)
    res_pot = ca.mtimes(G_perp, grad_V - ca.mtimes(MdMinv, grad_V_d))  # (15)
    res_pot_scale = ca.mtimes(A(G_perp), A(grad_V) + ca.mtimes(A(MdMinv), A(grad_V_d)))
    xi_kv = xi(K_v)
    u_ol = u_es + u_di
    q_dot_pch = ca.mtimes(M_inv, P)
    open_loop = ca.vertcat(q_dot_pch, -grad_q_H - ca.mtimes(D, q_dot_pch) + G * u_ol)  # (12), u_es + u_di, d = 0
    res_match = open_loop - ca.mtimes(xi_kv, grad_H_d)  # minus (16)
    res_match_scale = (
        ca.vertcat(A(q_dot_pch), A(grad_q_H) + ca.mtimes(A(D), A(q_dot_pch)) + A(G) * (A(u_es) + A(u_di)))
        + ca.mtimes(A(xi_kv), A(grad_H_d))
    )
    # The law that runs (iida_step's v with c1 = c2 = c3 = 0) in the plant's own q̈, against q̈
    # of (16): q̈ = M⁻¹ (ṗ − Ṁ q̇), ṗ the lower block of ξ ∇H_d (docs/math/certificate.md §6).
    v_plain = ca.substitute(v, ca.vertcat(c1, c2, c3, zeta), ca.DM.zeros(4, 1))
    qdd_law = ca.substitute(q_ddot_pq, ca.vertcat(v_sym, dist), ca.vertcat(v_plain, 0))
    p_dot_cl = ca.mtimes(xi_kv, grad_H_d)[2:4]
    qdd_cl = ca.mtimes(M_inv, p_dot_cl - ca.mtimes(M_dot_qd, qd))
    res_cl = qdd_law - qdd_cl
    res_cl_scale = (A(plant_f_pq) + A(plant_g_pq) * A(v_plain)
                    + ca.mtimes(A(M_inv), ca.mtimes(A(xi_kv[2:4, :]), A(grad_H_d)) + ca.mtimes(A(M_dot_qd), A(qd))))
    # The integral law that runs (iida_step's v and ζ̇ at the file's c1, c2, c3, any ζ): the plant
    # then follows (16) plus M⁻¹ G u of (24), and ζ̇ is (25) composed from the same graphs.
    qdd_law_i = ca.substitute(q_ddot_pq, ca.vertcat(v_sym, dist), ca.vertcat(v, 0))
    qdd_cl_i = qdd_cl + ca.mtimes(M_inv, G * u_c)
    p_dot_hat = ca.mtimes(xi(K_v_hat), grad_H_d)[2:4]
    zdot_cl = (c2 * ca.mtimes(G.T, p_dot_hat) - c1 * g_d * ca.mtimes(G.T, y)
               + c2 * ca.mtimes(ca.mtimes(ca.jacobian(G, q), qd).T, P))
    res_cli = ca.vertcat(qdd_law_i - qdd_cl_i, zeta_dot - zdot_cl)
    res_cli_scale = ca.vertcat(
        res_cl_scale + A(plant_g_pq) * A(v - v_plain) + ca.mtimes(A(M_inv), A(G) * A(u_c)),
        A(zeta_dot) + A(c2) * ca.mtimes(A(G.T), A(p_dot_hat)) + A(c1 * g_d) * ca.mtimes(A(G.T), A(y))
        + A(c2) * ca.mtimes(A(ca.mtimes(ca.jacobian(G, q), qd).T), A(P)))
    hess_V_d, grad_V_d_eq = ca.hessian(V_d, q)
    at_q_star = lambda e: ca.substitute(e, q, q_star)  # noqa: E731

    # --- Functions to export: the system's own closed forms first, then the standard set.
    names = s.names
    Q = names["q"]
    QP = names["q"] + names["q_dot"]
    QPZ = QP + names["zeta"]
    by_inputs = {"q": Q, "qp": QP, "qpz": QPZ}
    def F(fn: Fn) -> None:
        fn.equation = m.equations.get(fn.name, fn.equation)
        d.functions.append(fn)

    for e in m.extras:
        F(Fn(e.name, e.doc, e.equation, "model", by_inputs[e.inputs], e.outputs))
    F(Fn("plant", "The physical plant: q̈ = f + g v + g_dist d (from (12) and the actuator map).",
         "(12)", "model", QP, [("f", plant_f), ("g", plant_g), ("g_dist", plant_gd)]))
    F(Fn("g_d", "Matched disturbance gain g_d(q).", "(12)", "model", Q, [("g_d", g_d)]))
    F(Fn("M", "Inertia matrix M(q), p = M q̇.", "(12)", "model", Q, [("M", M)]))
    F(Fn("V", "Potential energy V(q) of the plant.", "(12)", "model", Q, [("V", m.V)]))
    F(Fn("G", "Input matrix G(q) of (12).", "(12)", "model", Q, [("G", G)]))
    F(Fn("G_perp", "Full-rank left annihilator G⊥(q) of G: G⊥ G = 0.", "(14), (15)", "model", Q, [("G_perp", G_perp)]))
    F(Fn("D", "Friction matrix D(q) of (12): the plant's dissipation −D M⁻¹ p.", "(12)", "model", Q, [("D", D)]))
    F(Fn("M_d", "Desired inertia matrix M_d(q).", "(13)", "model", Q, [("M_d", M_d)]))
    F(Fn("M_d_inv", "Inverse of the desired inertia M_d(q).", "(13)", "model", Q, [("M_d_inv", M_d_inv)]))
    F(Fn("V_d", "Desired potential energy V_d(q) (Ω_d in the paper).", "(15), (17)", "model", Q, [("V_d", V_d)]))
    F(Fn("H_d", "Desired total energy H_d = ½ pᵀ M_d⁻¹ p + V_d.", "(17)", "model", QP, [("H_d", ex["H_d"])]))
    F(Fn("grad_H_d", "Gradient of H_d in (q, p): (∇_q H_d, M_d⁻¹ p).", "(16), (17)", "model", QP,
         [("grad_H_d", ex["grad_H_d"])]))
    F(Fn("J2", "Skew interconnection J_2(q, p), derived from the kinetic PDE (14).", "(14)", "model", QP,
         [("J2", ex["J2"])]))
    F(Fn("u_es", "Energy-shaping input u_es.", "(13)", "control", QP, [("u_es", ex["u_es"])]))
    F(Fn("u_di", "Damping-injection input u_di = −K_v Gᵀ M_d⁻¹ p.", "(5), (13)", "control", QP,
         [("u_di", ex["u_di"])]))
    F(Fn("u_c", "iIDA-PBC compensation input u.", "(24)", "control", QPZ, [("u_c", ex["u_c"])]))
    F(Fn("zeta_dot", "iIDA-PBC integral state rate ζ̇.", "(25)", "control", QPZ, [("zeta_dot", ex["zeta_dot"])]))
    F(Fn("u1", "Total input u1 = u_es + u_di + u.", "(37)", "control", QPZ, [("u1", ex["u1"])]))
    F(Fn("voltage", "Physical input v of the actuator map, from u1.", "(10), (37)", "control", QPZ,
         [("v", ex["v"])]))
    F(Fn("iida_step", "One iIDA-PBC step, fused: v, ζ̇, u1 and H_d sharing subexpressions.",
         "(10), (17), (24), (25), (37)", "control", QPZ,
         [("v", ex["v"]), ("zeta_dot", ex["zeta_dot"]), ("u1", ex["u1"]), ("H_d", ex["H_d"])]))
    F(Fn("iida_diag", "Diagnostics of one iIDA-PBC step: u_es, u_di, u_c, H_d and ε.",
         "(13), (5), (24), (17), (26)", "control", QPZ,
         [("u_es", ex["u_es"]), ("u_di", ex["u_di"]), ("u_c", ex["u_c"]), ("H_d", ex["H_d"]), ("eps", ex["eps"])]))
    if any(p.role == "swingup" for p in system.parameters):
        F(_swingup(system, s, m, q, qd, q_star, plant_f, plant_g))
    # v is affine in ζ with a parameter-only slope (for the cart-pole c1 c3 g_d/g1, in which Δ
    # cancels); SX cannot always cancel it, so it is exported at rest and
    # checks.check_zeta_structure proves it state-free over the domain.
    ex["dv_dzeta_full"] = ca.jacobian(ex["v"], zeta)
    F(Fn("dv_dzeta", "∂v/∂ζ, state-free: v is affine in ζ, and ζ̇ does not depend on ζ.", "(10), (24), (25)",
         "control", (), [("dv_dzeta", at_rest(ca.jacobian(v, zeta)))]))
    u_star = at_rest(g_d) * dist
    v_star = ca.substitute(at_rest(m.voltage(u_star)), zeta, 0)
    zeros2 = ca.SX.zeros(2, 1)
    F(Fn("predictions",
         "Equilibria under a constant d: plain IDA-PBC's x_ida; iIDA-PBC's x_iida = (q*, 0) with ζ* (needs "
         "c1 c3 > 0); u1 → u* and v → v* in both.",
         "Remark 6", "check", (names["d"][0],),
         [("x_ida", ca.vertcat(m.q_ida(dist, d), zeros2)), ("x_iida", ca.vertcat(q_star, zeros2)),
          ("zeta_star", dist / (c1 * c3)), ("u_star", u_star), ("v_star", v_star)]))
    F(Fn("res_kinetic", "Kinetic matching PDE (14): its p₁², p₁p₂, p₂² coefficients.", "(14)", "residual", Q,
         [("residual", res_kin), ("scale", res_kin_scale)], covers=("M", "M_d", "J2", "G_perp")))
    F(Fn("res_potential", "Potential matching PDE residual G⊥[∇_q V − M_d M⁻¹ ∇_q V_d].", "(15)", "residual", Q,
         [("residual", res_pot), ("scale", res_pot_scale)], covers=("V", "M", "M_d", "V_d", "G_perp")))
    if isinstance(m.inertia, RankOneInertia):
        dM = kinetic.jacobians(M_d, q)
        ggT = ca.mtimes(G, G.T)
        blocks = [(dM[i] + m.inertia.phi[i] * ggT, A(dM[i]) + A(m.inertia.phi[i]) * ca.mtimes(A(G), A(G).T))
                  for i in range(2) if not (kinetic.is_zero(m.inertia.phi[i]) and kinetic.is_zero(dM[i]))]
        F(Fn("res_inertia", m.inertia.doc, m.inertia.equation, "residual", Q,
             [("residual", ca.vertcat(*[b[0] for b in blocks])), ("scale", ca.vertcat(*[b[1] for b in blocks]))],
             covers=("M_d", "G")))
    elif isinstance(m.inertia, InertiaResidual):
        F(Fn("res_inertia", m.inertia.doc, m.inertia.equation, "residual", by_inputs[m.inertia.inputs],
             [("residual", m.inertia.residual), ("scale", m.inertia.scale)], covers=("M", "M_d", "G_perp")))
    F(Fn("res_matching", "Open loop (12) under u_es + u_di minus the target ξ ∇H_d of (16).", "(12), (16)",
         "residual", QP, [("residual", at_state(res_match)), ("scale", at_state(res_match_scale))],
         covers=("M", "V", "D", "G", "u_es", "u_di", "M_d", "V_d", "J2")))
    F(Fn("res_closed_loop", "The law that runs in the plant: plant(q, q̇, v of iida_step at c1 = c2 = c3 = 0) "
         "minus q̈ of the closed loop (16) composed from M, M_d, V_d, J2, G, K_v and D.", "(12), (16)",
         "residual", QP, [("residual", at_state(res_cl)), ("scale", at_state(res_cl_scale))],
         covers=("plant", "iida_step", "M", "M_d", "V_d", "J2", "G", "D")))
    F(Fn("res_closed_loop_iida", "The integral law that runs in the plant: plant(q, q̇, v of iida_step) minus q̈ of "
         "(16) plus M⁻¹ G u of (24); and iida_step's ζ̇ minus (25), both composed from M, M_d, V_d, J2, G, K_v, "
         "K̂_v, D and g_d.", "(12), (16), (24), (25)",
         "residual", QPZ, [("residual", at_state(res_cli)), ("scale", at_state(res_cli_scale))],
         covers=("plant", "iida_step", "M", "M_d", "V_d", "J2", "G", "D", "g_d")))
    F(Fn("equilibrium_check", "∇V_d and ∇²V_d at q*: zero and positive definite.", "(17)", "check", (),
         [("grad", at_q_star(grad_V_d_eq)), ("hessian", at_q_star(hess_V_d))]))
    # Along (16), Ḣ_d = −yᵀ R_d y with y = M_d⁻¹ p and R_d = damping_gain G Gᵀ + friction
    # (docs/math/general.md §3); G⊥ D = 0 when the friction is matched. For `verify --certify`.
    DMM = ca.mtimes(D, ca.mtimes(M_inv, M_d))
    F(Fn("R_d", "Dissipation of (16): R_d = damping_gain G Gᵀ + friction, friction = sym(D M⁻¹ M_d); G⊥ D.",
         "(5), (16)", "check", Q, [("damping_gain", K_v), ("G", G), ("friction", 0.5 * (DMM + DMM.T)),
                                   ("G_perp_D", ca.mtimes(G_perp, D))]))
    ex["q_star"] = q_star
    z_unit = next(i.unit for i in system.inputs if i.role == "zeta")
    d.units = {**{n: m.input_unit for n in ("u1", "u_es", "u_di", "u_c", "u_star")},
               **{n: m.voltage_unit for n in ("v", "v_star")},
               "zeta_star": z_unit, "zeta_dot": f"({z_unit})/s" if "/" in z_unit else f"{z_unit}/s", "eps": z_unit}
    ex["pivot_margin"] = ca.SX(margin)
    return d
