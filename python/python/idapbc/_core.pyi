"""Type stubs of the Rust extension module ``idapbc._core`` (python/src/lib.rs)."""

from typing import Any, Iterator, overload

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]

class IdapbcError(Exception):
    """The base of every error the idapbc package raises."""

class ModelError(IdapbcError):
    """A model file that cannot be read or loaded (codegen's parser, the runtime's checks)."""

class ParameterError(IdapbcError):
    """A parameter name the model does not have, or a value outside its constraint."""

class FunctionError(IdapbcError):
    """A function the model does not have, or inputs of the wrong shape for it."""

class ScenarioError(IdapbcError):
    """A scenario that does not load: an unknown name, a missing or invalid file, an unknown case."""

class SimulationError(IdapbcError):
    """A closed-loop run that failed (it left the domain, the integrator failed, a plant refused)."""

class MonteCarloError(IdapbcError):
    """A Monte Carlo's settings refused (the spread, the kept parameters, the number of runs)."""

class DomainError(IdapbcError):
    """A state the law is not defined at: a guarded coordinate outside the certified domain, or a non-finite input."""

class TuneError(IdapbcError):
    """A tune's settings refused (the gains, their bounds, the budget, the objective), or its search failed."""

class CertifyError(IdapbcError):
    """A certificate that cannot be computed for this model, or limits it cannot use."""

class LawOutput:
    """The outputs of ``iida_step``, in its order: floats for one state, arrays of shape (N,)
    for N states. Unpacks as ``v, zeta_dot, u1, H_d = law(x)``."""

    @property
    def v(self) -> float | FloatArray:
        """The commanded voltage."""
    @property
    def zeta_dot(self) -> float | FloatArray:
        """ζ̇, (25)."""
    @property
    def u1(self) -> float | FloatArray:
        """u1, (37)."""
    @property
    def H_d(self) -> float | FloatArray:
        """The closed-loop energy H_d."""
    def __len__(self) -> int: ...
    def __getitem__(self, i: int) -> float | FloatArray: ...
    def __iter__(self) -> Iterator[float | FloatArray]: ...
    def as_dict(self) -> dict[str, float | FloatArray]:
        """``{"v": …, "zeta_dot": …, "u1": …, "H_d": …}``."""

class Law:
    """The law of a model at one parameter set, on the runtime's tapes as native code (the
    bits of the generated f64 code). Built by :meth:`Model.law`."""

    @property
    def state(self) -> list[str]:
        """The state inputs, in order (q, then q̇)."""
    @property
    def guard(self) -> list[tuple[float, float]]:
        """The certified interval of each state input (±inf for an unguarded one)."""
    @property
    def params(self) -> dict[str, float]:
        """The parameter values it was built from."""
    @property
    def dv_dzeta(self) -> float:
        """∂v/∂ζ (parameter-only)."""
    def plant(self) -> Plant:
        """The plant at the law's parameters (its physical ones)."""
    def to_iosys(self, name: str = "controller") -> Any:
        """A python-control ``NonlinearIOSystem`` of the law: inputs the state names, state
        ``zeta`` (ζ̇ from the law), outputs ``v`` and ``u1`` (needs the package ``control``)."""
    def linearize(
        self, d: float = 0.0, x0: ArrayLike | None = None, zeta0: float | None = None
    ) -> Any:
        """The closed loop on :meth:`plant` linearised at its equilibrium under the constant
        ``d`` (the model's ``predictions``, or ``x0``): an :class:`idapbc.Linearization`."""
    def __call__(self, x: ArrayLike, zeta: float | ArrayLike | None = None, *, check: bool = True) -> LawOutput:
        """``iida_step`` at the state ``x``, of shape (n,) or (N, n), and ζ (a number, or an
        array of shape (N,); default 0). The batched loop runs in Rust with the GIL released.
        With ``check`` (the default), a state outside the certified domain (:attr:`guard`) or
        not finite raises :class:`DomainError` naming the coordinate (and the row), as the
        controller's step refuses it; ``check=False`` evaluates anyway (a value there may be
        NaN)."""
    def function(self, name: str, q: ArrayLike | None = None) -> Any:
        """Any function of the model at these parameters (codegen's interpreter): ``q`` of shape
        (k,) or (N, k), k the function's inputs (:meth:`Model.inputs`). A scalar output is a
        float (or shape (N,)), a vector (r,) (or (N, r)), a matrix (r, c) (or (N, r, c)). A
        function of one output returns that output; of several, ``{name: value}``. Raises
        :class:`FunctionError` for an unknown function or a wrong shape."""

class Plant:
    """A model file's plant at one parameter set: q̈ = f + g v + g_dist d of its ``plant``
    function, on the runtime's tape (the plant a simulation of the file runs). Built by
    :meth:`Model.plant` or :meth:`Law.plant`."""

    @property
    def state(self) -> list[str]:
        """The state, in order (q, then q̇)."""
    @property
    def params(self) -> dict[str, float]:
        """The physical parameters it was built from."""
    def derivative(
        self, x: ArrayLike, v: float | ArrayLike | None = None, d: float | ArrayLike | None = None
    ) -> FloatArray:
        """d/dt (q, q̇) at ``x`` (shape (4,) or (N, 4)) for the voltage ``v`` and the matched
        disturbance ``d`` (numbers, default 0, or arrays of shape (N,)): shape (4,) or (N, 4)."""
    def terms(self, x: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(f, g, g_dist)`` at one state, each of shape (2,)."""
    def to_iosys(self, name: str = "plant") -> Any:
        """A python-control ``NonlinearIOSystem``: states and outputs the state names, inputs
        ``v`` and ``d`` (needs the package ``control``)."""

class Model:
    """A loaded model file (``idapbc-graph`` JSON): every check of the file is done when it
    loads. Built by :func:`idapbc.open`."""

    def __init__(self, path: str) -> None: ...
    @staticmethod
    def from_json(text: str, name: str = "<text>") -> Model:
        """A model file's text, loaded with the checks of a file; ``name`` is its name in
        messages."""
    @property
    def path(self) -> str:
        """The path it was loaded from."""
    @property
    def name(self) -> str:
        """The model's name."""
    @property
    def state(self) -> list[str]:
        """The state inputs, in order."""
    @property
    def guard(self) -> list[tuple[float, float]]:
        """The certified interval of each state input."""
    @property
    def params(self) -> dict[str, float]:
        """The parameters and their defaults, in the file's order."""
    @property
    def functions(self) -> list[str]:
        """The function names, in the file's order."""
    def inputs(self, name: str) -> list[str]:
        """The input names of function ``name``, in its order."""
    def outputs(self, name: str) -> list[tuple[str, int, int]]:
        """The outputs of function ``name``: ``(name, rows, cols)``."""
    def law(self, **params: float) -> Law:
        """The law at the file's defaults, ``params`` overriding them by name. Raises
        :class:`ParameterError` for an unknown name or a value outside its constraint."""
    def plant(self, **params: float) -> Plant:
        """The plant at the file's defaults, ``params`` overriding them by name (validated)."""
    def plant_iosys(self, **params: float) -> Any:
        """``self.plant(**params).to_iosys()``: a python-control ``NonlinearIOSystem`` named
        ``plant``."""
    def certify(
        self,
        law: str = "ida",
        damping: str = "model",
        max_boxes: int = 1_000_000,
        residual_boxes: int = 20_000,
        time: float = 600.0,
        params: dict[str, float] | None = None,
    ) -> dict[str, Any]:
        """The certificate of ``idapbc verify --certify`` (``law`` ``"ida"`` or ``"iida"``,
        ``damping`` ``"model"`` or ``"none"``, the box and time limits), as the dict of its
        JSON (the fields of the CLI's ``--out`` file). Runs with the GIL released."""

def simulate(
    scenario: str, case: int | None = None, actuator: str | None = None
) -> tuple[str, dict[int, dict[str, FloatArray]]]:
    """The summary's JSON text and the trajectories (use :func:`idapbc.simulate`)."""

def shipped_scenarios() -> list[str]:
    """The shipped scenarios' names."""

def montecarlo_part(
    scenario: str,
    case: int,
    spread: float,
    runs: int,
    seed: int,
    start: int,
    stop: int,
    keep: list[str] = ...,
    output_dt: float | None = None,
    actuator: str | None = None,
    catchable: bool = False,
) -> tuple[str, float | None, tuple[float, float]]:
    """The runs ``start..stop`` of a Monte Carlo: their ``runs.csv`` lines (header first), the
    nominal ζ* and the predicted final configuration (use :func:`idapbc.montecarlo`)."""

def codegen(text: str, name: str, float: str = "f64", math: str | None = None) -> str:
    """The generated Rust of a model file's text (``idapbc codegen``); ``math`` defaults to
    ``kernels`` for f32 and ``libm`` for f64 (kernels in f64 is a :class:`ModelError`)."""

def tune(scenario: str, spec: dict[str, Any], actuator: str | None = None,
         score_batch: Any | None = None) -> dict[str, Any]:
    """The search of ``spec`` (the settings of :func:`idapbc.tune`) as a dict;
    ``score_batch(gains, start, stop)`` runs a robust search's draws."""

def robust_draws(scenario: str, spec: dict[str, Any], gains: dict[str, float], start: int, stop: int,
                 actuator: str | None = None) -> list[tuple[int, float, bool, str | None]]:
    """The draws ``start..stop`` of the candidate with the gain table ``gains``:
    ``(index, cost, stable, failure)``, as the search would compute them (an executor's task)."""
