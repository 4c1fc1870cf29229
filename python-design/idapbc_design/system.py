"""What a system declares, as values handed to the design core (``core.build``).

A system module (``systems/<name>.py``) builds one :class:`System`: its inputs and
parameters with their units, meanings, defaults, constraints and domains, and a
``model`` function that, given the symbols, returns the :class:`Model` of
``docs/math/general.md`` section 1: M, V, G, G⊥, D, g_d, q*, the actuator map, and the
designer's choices: a :class:`Construction` from which the engine derives M_d, z and V_d
(docs/math/constructive.md), or, for a published design or one outside that class, M_d
and V_d themselves. Everything that is the same for every system (the construction, u_es,
u_di, ξ, J_2 from (14), the iIDA-PBC (24)-(37), the residuals, the predictions of Remark 6,
the export) is the core's, never the module's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca

# An input's role in the law: a configuration coordinate, its rate, the iIDA-PBC integral
# state ζ (25), or the constant matched disturbance d (only the predictions take it).
ROLES = ("q", "q_dot", "zeta", "d")
KINDS = ("physical", "gain")
CONSTRAINTS = ("positive", "nonnegative", "any")
# A parameter role the core gives meaning to: "integral" marks c1, c2, c3 of (24)-(25),
# all zero for plain IDA-PBC; "swingup" the gains of the energy-pumping swing-up
# (docs/math/swingup.md), whose presence makes the core export `swingup`.
PARAM_ROLES = (None, "integral", "swingup")


@dataclass(frozen=True)
class Input:
    """A state-like input: it changes at every control step.

    ``domain`` is the closed box the checks sample and the design is certified on. A
    ``guarded`` input is one where the law is only defined inside it (the cart-pole's θ:
    M_d is singular at ±π/2, Remark 3): the controllers refuse a state outside. The shape
    coordinate of a :class:`Construction` may leave its domain ``None``: the engine then
    computes it (docs/math/constructive.md §5), searching ``search`` (default ±π around s*).
    ``symbol`` is how a reader writes it (``θ``, ``θ̇``): the tools' tables and axes show it.
    """

    name: str
    unit: str
    doc: str
    domain: tuple[float, float] | None
    role: str
    guarded: bool = False
    search: tuple[float, float] | None = None
    symbol: str = field(kw_only=True)


@dataclass(frozen=True)
class Parameter:
    """A parameter: a symbol in every graph, set once, hoisted out of the per-step path.

    ``constraint`` is the admissible range the tools enforce (``verify``, the controllers).
    """

    name: str
    unit: str
    doc: str
    default: float
    kind: str
    constraint: str
    role: str | None = None


@dataclass(frozen=True)
class RankOneInertia:
    """The inertia ODE of Table II step 2: ∂M_d/∂q_i = −φ_i(q) G Gᵀ, for i = 1, 2.

    The core checks it (``res_inertia``) and uses it for ∇_q of ½ pᵀ M_d⁻¹ p, which then
    is ½ φ_i (Gᵀ M_d⁻¹ p)²: much shorter than the derivative through an adjugate.
    """

    phi: tuple[ca.SX, ca.SX]
    equation: str
    doc: str


@dataclass(frozen=True)
class InertiaResidual:
    """Any other inertia ODE of a system, as a residual that must vanish and its scale
    (the sum of the magnitudes of the terms that cancel). The core only checks it."""

    residual: ca.SX
    scale: ca.SX
    inputs: str  # "q" or "qp": what the residual depends on
    equation: str
    doc: str


@dataclass(frozen=True)
class K1:
    """The γ-construction (constructive.md §2, K1), for a constant G.

    γ = M⁻¹ M_d G⊥ᵀ; the designer prescribes its shape component ``gamma_s`` (a constant,
    or an expression of s, never 0 on the domain) and the other component's value at s*,
    ``gamma_o0``; the engine solves (K) for γ_o. ``free`` is Gᵀ M_d G, the one entry of M_d
    that (K) leaves free (a constant or an expression of s), chosen for M_d > 0."""

    gamma_s: ca.SX
    gamma_o0: ca.SX
    free: ca.SX


@dataclass(frozen=True)
class K2:
    """The rank-one construction (constructive.md §2, K2), for a constant M:
    dM_d/ds = −φ(s) G Gᵀ with M_d(s₀) = ``M_d0`` (the cart-pole's Table II step 2)."""

    phi: ca.SX
    s0: float
    M_d0: ca.SX


@dataclass(frozen=True)
class Construction:
    """What the designer declares instead of M_d and V_d (constructive.md §6): the shape
    coordinate s (an input name), K1 or K2, and Φ of V_d = ∫ G⊥∇V/γ_s + Φ(z) (§3); ``Phi``
    None means (P/2) z² with the gain ``P``."""

    shape: str
    kinetic: K1 | K2
    Phi: Callable[[ca.SX], ca.SX] | None = None


@dataclass
class Extra:
    """A closed form the system wants exported beside the standard functions, e.g. (9)."""

    name: str
    doc: str
    equation: str
    inputs: str  # "q", "qp" or "qpz"
    outputs: list[tuple[str, ca.SX]]


@dataclass
class Model:
    """The symbolic model of one system, in the general spec's terms.

    Expressions are in the configuration ``q``, the momentum ``p`` (a symbol of the core:
    do not use q̇ for it), the parameters and, for the actuator map, the rates q̇.
    """

    M: ca.SX  # 2×2, p = M q̇
    V: ca.SX  # potential
    G: ca.SX  # 2×1
    G_perp: ca.SX  # 1×2, G⊥ G = 0
    D: ca.SX  # 2×2 damping, ṗ = … − D M⁻¹ p
    g_d: ca.SX  # disturbance gain, > 0
    # The actuator map: the physical input (a voltage) from the generalised input u, and
    # back; both may use q and q̇ (a motor's back-EMF). ``voltage(u)`` is what the
    # controller applies, ``input_of(v)`` what the plant sees.
    voltage: Callable[[ca.SX], ca.SX]
    input_of: Callable[[ca.SX], ca.SX]
    # The equilibrium of plain IDA-PBC under a constant d, the system's closed form
    # (for the cart-pole (21)); the core checks that it is one. It is called with d and the
    # core's Design, whose ``ex`` holds the derived M_d, M and γ = M⁻¹ M_d G⊥ᵀ.
    q_ida: Callable[[ca.SX, object], ca.SX]
    q_star: ca.SX | None = None  # the design's equilibrium; the origin if None
    # The designer's choice: a construction (M_d, z, V_d derived), or M_d and V_d declared.
    construction: Construction | None = None
    M_d: ca.SX | None = None  # desired inertia, symmetric, > 0 on the domain
    V_d: ca.SX | None = None  # desired potential, strict minimum at q*
    inertia: RankOneInertia | InertiaResidual | None = None
    extras: list[Extra] = field(default_factory=list)
    # Where the system's source numbers a standard function's construction, by function name
    # (the cart-pole's M_d is Table II step 2); the core's general reference otherwise.
    equations: dict[str, str] = field(default_factory=dict)
    # Units of the generalised input u (u1 of (37)) and of the physical input.
    input_unit: str = "1"
    voltage_unit: str = "V"


@dataclass(frozen=True)
class Rig:
    """The hardware a system's firmware runs on, declared next to its parameters; the JSON
    carries it (``rig``), and the simulation's supply actuator, the catch test, the software
    and processor in the loop read it from there.

    ``encoders`` gives each configuration coordinate's counts per revolution; ``per_rev`` what
    one revolution measures on a coordinate that is not an angle (the cart's pulley
    circumference, m; an angle's is 2π); ``max_rate`` the largest plausible rate of each
    coordinate (a count change beyond it is a glitch); ``rate_hz`` the control rate;
    ``dead_zone`` the motor's dead zone (V), if it has one.
    """

    what: str
    supply: float
    encoders: dict[str, int]
    max_rate: dict[str, float]
    rate_hz: float
    per_rev: dict[str, float] = field(default_factory=dict)
    dead_zone: float | None = None


@dataclass(frozen=True)
class System:
    """One system: its declarations and its model. ``options`` are the keyword arguments
    ``model`` accepts (their allowed values), e.g. the cart-pole's convention. ``rig``: the
    hardware, if the module declares it."""

    name: str
    title: str
    spec: str
    inputs: tuple[Input, ...]
    parameters: tuple[Parameter, ...]
    model: Callable[..., Model]
    options: dict[str, tuple[str, ...]] = field(default_factory=dict)
    rig: Rig | None = None
