"""python-control interop: a model file's law and plant as ``control.NonlinearIOSystem``
objects, and the closed loop linearised at its equilibrium.

Reached through :meth:`Law.to_iosys`, :meth:`Plant.to_iosys`, :meth:`Model.plant_iosys` and
:meth:`Law.linearize` (python/src/lib.rs calls the functions here). python-control is needed
for the first three only; :meth:`Law.linearize` needs numpy alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._core import FunctionError, IdapbcError


def _control():
    try:
        import control
    except ImportError as e:
        raise ImportError(
            "idapbc's python-control interop needs the package `control` (pip install control)"
        ) from e
    return control


def law_iosys(law, name: str = "controller"):
    """The law as a ``NonlinearIOSystem``: inputs the state names (q, then q̇), one state
    ``zeta`` (the iIDA-PBC integral state, ζ̇ = ``zeta_dot`` of the law), outputs ``v`` and
    ``u1``. Continuous time; the law's values are those of ``law(x, zeta)`` (the runtime's
    tapes): a state outside the certified domain raises :class:`DomainError` there too."""
    ct = _control()

    def updfcn(t, x, u, params):
        return np.array([law(u, zeta=float(x[0])).zeta_dot])

    def outfcn(t, x, u, params):
        out = law(u, zeta=float(x[0]))
        return np.array([out.v, out.u1])

    return ct.nlsys(updfcn, outfcn, inputs=list(law.state), outputs=["v", "u1"], states=["zeta"],
                    name=name)


def plant_iosys(plant, name: str = "plant"):
    """The plant as a ``NonlinearIOSystem``: states and outputs the state names (q, then q̇),
    inputs ``v`` (the voltage at the motor terminals: the ideal actuator) and ``d`` (the matched
    disturbance); d/dt (q, q̇) = (q̇, f + g v + g_dist d) of the file's ``plant`` function."""
    ct = _control()
    state = list(plant.state)

    def updfcn(t, x, u, params):
        return plant.derivative(x, float(u[0]), float(u[1]))

    return ct.nlsys(updfcn, None, inputs=["v", "d"], outputs=state, states=state, name=name)


@dataclass(frozen=True)
class Linearization:
    """The closed loop (the law on its plant, the ideal actuator) linearised at its equilibrium
    under the constant disturbance ``d``: ``ż ≈ A (z − z0) + B (d' − d)`` with the state
    ``z = (q, q̇, ζ)`` (``states``) and the input d'. ``plant_A``, ``plant_B`` are the plant's
    alone at the same point (inputs ``v`` then ``d``, for ``ct.lqr(plant_A, plant_B[:, :1], …)``),
    and ``K`` the law's gain ``∂v/∂z`` (the loop's ``A = [plant_A + plant_B[:, :1] K_x, …]``).
    ``residual`` is ``max |ż|`` at ``z0`` (0 up to rounding at an equilibrium).

    The derivatives are central differences of the runtime's law and plant with the step
    ``ε^(1/3) max(1, |z_j|)``: about 1e-10 relative."""

    states: list[str]
    z0: np.ndarray
    d: float
    v0: float
    A: np.ndarray
    B: np.ndarray
    plant_A: np.ndarray
    plant_B: np.ndarray
    K: np.ndarray
    residual: float


def _jacobian(f, x0: np.ndarray) -> np.ndarray:
    h0 = np.finfo(float).eps ** (1.0 / 3.0)
    cols = []
    for j in range(x0.size):
        h = h0 * max(1.0, abs(x0[j]))
        up, down = x0.copy(), x0.copy()
        up[j] += h
        down[j] -= h
        cols.append((np.atleast_1d(f(up)) - np.atleast_1d(f(down))) / (up[j] - down[j]))
    return np.column_stack(cols)


def linearize(law, d: float = 0.0, x0=None, zeta0: float | None = None) -> Linearization:
    """See :class:`Linearization`. The equilibrium is the model's ``predictions`` at ``d``:
    iIDA-PBC's ``(x_iida, zeta_star)`` when ζ enters the law (``law.dv_dzeta != 0``), plain
    IDA-PBC's ``(x_ida, 0)`` otherwise; or ``x0`` (and ``zeta0``, default 0) when given."""
    n = len(law.state)
    plant = law.plant()
    d = float(d)
    if x0 is None:
        try:
            p = law.function("predictions", [d])
        except FunctionError as e:
            raise FunctionError(f"linearize: give x0 (the model has no `predictions`): {e}") from None
        integral = law.dv_dzeta != 0.0
        x = np.asarray(p["x_iida"] if integral else p["x_ida"], dtype=float)
        z = float(p["zeta_star"]) if integral else 0.0
    else:
        x = np.asarray(x0, dtype=float).reshape(n)
        z = 0.0
    if zeta0 is not None:
        z = float(zeta0)
    z0 = np.append(x, z)
    if not np.all(np.isfinite(z0)):
        raise IdapbcError(f"linearize: the equilibrium at d = {d} is not finite: {z0.tolist()}")

    def loop(zz: np.ndarray, dd: float = d) -> np.ndarray:
        out = law(zz[:n], zeta=float(zz[n]))
        return np.append(plant.derivative(zz[:n], float(out.v), dd), out.zeta_dot)

    def voltage(zz: np.ndarray) -> float:
        return law(zz[:n], zeta=float(zz[n])).v

    v0 = float(voltage(z0))
    A = _jacobian(loop, z0)
    B = _jacobian(lambda dd: loop(z0, float(dd[0])), np.array([d]))
    plant_A = _jacobian(lambda xx: plant.derivative(xx, v0, d), x)
    plant_B = _jacobian(lambda u: plant.derivative(x, float(u[0]), float(u[1])), np.array([v0, d]))
    K = _jacobian(voltage, z0)
    return Linearization(states=list(law.state) + ["zeta"], z0=z0, d=d, v0=v0, A=A, B=B,
                         plant_A=plant_A, plant_B=plant_B, K=K,
                         residual=float(np.max(np.abs(loop(z0)))))
