"""IDA-PBC and iIDA-PBC controllers for underactuated robots, from Python.

* :func:`load` a system module (``rig.py``, which imports ``idapbc_design``) or take a
  :func:`shipped` one; :meth:`System.design` runs the design engine (``idapbc_design``,
  shipped in this package) and returns a :class:`Design`: its law, certificate, generated code
  and python-control systems, with nothing written to disk unless you :meth:`Design.save` it.
* :func:`open` a model file (``idapbc-graph`` JSON): its law on the runtime's tapes, native
  code compiled when it loads (the same bits as the generated f64 code), :meth:`Law.function` for any function of the
  file, :meth:`Model.certify` for the certificate of ``idapbc verify --certify``.
* :func:`simulate` a scenario (a shipped name or a TOML path): the trajectories as numpy
  arrays and the summary of ``idapbc simulate``.
* :func:`montecarlo`: a case on drawn plants, the runs split over any executor.
* :func:`tune`: the gain search of ``idapbc tune``; a robust one's draws on any executor.
* python-control: :meth:`Design.to_iosys` (:meth:`Law.to_iosys`) and
  :meth:`System.plant_iosys` (``NonlinearIOSystem`` objects for ``ct.interconnect`` and
  ``ct.input_output_response``), :meth:`Design.linearize` (the closed loop's A, B at its
  equilibrium).

Every error is an :class:`IdapbcError`, of the subclass of its kind. docs/python.md has the
guide.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Union

import numpy as np

from . import _core
from ._core import (
    CertifyError,
    DomainError,
    FunctionError,
    IdapbcError,
    Law,
    LawOutput,
    Model,
    ModelError,
    MonteCarloError,
    ParameterError,
    Plant,
    ScenarioError,
    SimulationError,
    TuneError,
)
from ._iosys import Linearization

__all__ = [
    "load", "shipped", "System", "open", "simulate", "montecarlo", "MonteCarlo", "tune", "Tuning", "design",
    "shipped_scenarios", "Model", "Law", "LawOutput", "Plant", "Linearization", "Simulation", "Design",
    "IdapbcError", "ModelError", "ParameterError", "FunctionError", "DomainError", "ScenarioError",
    "SimulationError", "MonteCarloError", "TuneError", "CertifyError", "DesignError", "DesignInputError",
]

__version__ = "0.1.0"

PathLike = Union[str, "os.PathLike[str]"]


class DesignError(IdapbcError):
    """The design engine refused the design: a check or a condition of the class failed (the
    message names it, its equation and the worst point). ``cause`` is the engine's exception."""

    def __init__(self, message: str, cause: BaseException | None = None):
        super().__init__(message)
        self.cause = cause


class DesignInputError(IdapbcError):
    """The design engine cannot use its input: a module that does not import or binds no
    ``SYSTEM``, a bad option, an output it cannot write, a construction it cannot carry out.
    ``cause`` is the engine's exception."""

    def __init__(self, message: str, cause: BaseException | None = None):
        super().__init__(message)
        self.cause = cause


def open(path: PathLike) -> Model:  # noqa: A001 - the package's verb, as in the issue
    """Loads the model file at ``path`` (every check of the file is done here).

    Raises :class:`ModelError` for a file that cannot be read or loaded."""
    return Model(os.fspath(path))


def shipped_scenarios() -> list[str]:
    """The names of the shipped scenarios (``cs2``, ``iwp-cs2``, …)."""
    return _core.shipped_scenarios()


@dataclass
class Simulation:
    """The result of :func:`simulate`.

    ``trajectories[case]`` maps each column (``t``, the state names, ``zeta``, ``u1``, ``v``,
    ``d``, ``v_motor``) to a float64 array; ``summary`` is the JSON summary of
    ``idapbc simulate`` as a dict (its ``csv`` fields are ``None``: nothing is written)."""

    summary: dict
    trajectories: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    @property
    def trajectory(self) -> dict[str, np.ndarray]:
        """The trajectory of the one case run (an error when there are several)."""
        if len(self.trajectories) != 1:
            raise IdapbcError(
                f"this simulation has {len(self.trajectories)} cases "
                f"({', '.join(map(str, self.trajectories))}): use trajectories[case]")
        return next(iter(self.trajectories.values()))

    def to_pandas(self, case: int | None = None):
        """One case's trajectory as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd  # optional dependency

        t = self.trajectory if case is None else self.trajectories[case]
        return pd.DataFrame(t)


def simulate(scenario: PathLike, case: int | None = None, actuator: str | None = None) -> Simulation:
    """Runs a scenario, as ``idapbc simulate SCENARIO [--case N] [--actuator A]``.

    ``scenario`` is a shipped scenario's name or a TOML file path (which may name a model file,
    ``model = "rig.json"``). With ``case``, only that case is returned (its ``compare_to``
    partner is run for the metrics). Raises :class:`ScenarioError` for a scenario that does not
    load and :class:`SimulationError` for a run that fails."""
    import json

    text, trajectories = _core.simulate(os.fspath(scenario), case, actuator)
    return Simulation(summary=json.loads(text), trajectories=dict(trajectories))


@dataclass
class MonteCarlo:
    """The result of :func:`montecarlo`: ``runs_csv``, the text of the CLI's ``runs.csv`` (the
    same bytes), and ``runs``, its columns (``run``, each drawn parameter, ``in_domain``,
    ``settled_<q>``, the finals, ``zeta_final``, ``max_abs_v``, the amplitudes, ``badness``):
    numbers as float64 arrays (``run`` as int64), flags as bool arrays."""

    runs_csv: str
    runs: dict[str, np.ndarray]
    zeta_star: float | None
    q_final: tuple[float, float]

    def fraction(self, column: str = "in_domain") -> float:
        """The fraction of runs whose flag ``column`` is true."""
        return float(np.mean(self.runs[column]))


def _columns(csv_text: str) -> dict[str, np.ndarray]:
    lines = csv_text.splitlines()
    header = lines[0].split(",")
    cells = [line.split(",") for line in lines[1:]]
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        col = [r[j] for r in cells]
        if name == "run":
            out[name] = np.array([int(c) for c in col], dtype=np.int64)
        elif all(c in ("true", "false") for c in col):
            out[name] = np.array([c == "true" for c in col], dtype=bool)
        else:
            out[name] = np.array([float(c) if c else np.nan for c in col], dtype=np.float64)
    return out


def _workers(executor) -> int | None:
    """The workers an executor reports: a pool's ``_max_workers``, or the threads of the
    workers of a ``dask.distributed`` client's executor (``client.get_executor()``)."""
    n = getattr(executor, "_max_workers", None)
    if n:
        return int(n)
    client = getattr(executor, "_client", None)
    if client is not None and hasattr(client, "nthreads"):
        return int(sum(client.nthreads().values())) or None
    return None


def montecarlo(scenario: PathLike, case: int = 1, runs: int = 1000, spread: float = 0.2, seed: int = 1, *,
               keep: list[str] | None = None, output_dt: float | None = None, actuator: str | None = None,
               catchable: bool = False, executor=None, chunks: int | None = None) -> MonteCarlo:
    """The case on plants drawn around the nominal, the controller nominal, as
    ``idapbc montecarlo SCENARIO --case … --runs … --spread … --seed …``.

    Each run's draw depends only on ``seed`` and its index, so the result is the same however
    the runs are split. With an ``executor`` (any :class:`concurrent.futures.Executor`: a
    thread or process pool, or a ``dask.distributed`` client's ``get_executor()``; each worker
    needs this package installed; a process pool must spawn its workers, not fork them, once this
process has run a simulation: ``mp_context=multiprocessing.get_context("spawn")``) the runs are split into ``chunks`` parts (default: 4 per
    worker it reports, a dask cluster's worker threads included, else 8) submitted to it, and put together in index order: the result
    equals the serial one (and the CLI's ``runs.csv``) byte for byte. Without one, the runs go
    in parallel on this machine's threads. Raises :class:`MonteCarloError` for refused
    settings and :class:`ScenarioError` for a scenario that does not load."""
    name = os.fspath(scenario)
    if runs < 1:
        raise MonteCarloError("runs must be at least 1")
    args = dict(keep=list(keep or []), output_dt=output_dt, actuator=actuator, catchable=catchable)
    if executor is None:
        text, zeta_star, q_final = _core.montecarlo_part(name, case, spread, runs, seed, 0, runs, **args)
        return MonteCarlo(text, _columns(text), zeta_star, tuple(q_final))
    if chunks is None:
        workers = _workers(executor)
        chunks = 4 * workers if workers else 8
    chunks = max(1, min(int(chunks), runs))
    bounds = [runs * k // chunks for k in range(chunks + 1)]
    futures = [executor.submit(_core.montecarlo_part, name, case, spread, runs, seed, a, b, **args)
               for a, b in zip(bounds, bounds[1:])]
    parts = [f.result() for f in futures]
    header = parts[0][0].splitlines(keepends=True)[0]
    text = header + "".join(p[0][len(header):] for p in parts)
    return MonteCarlo(text, _columns(text), parts[0][1], tuple(parts[0][2]))


@dataclass
class Tuning:
    """The result of :func:`tune`, the fields of ``idapbc tune``'s report.

    ``best`` and ``start``: the tuned gains, found and at the start; ``case``: the case's whole
    gain table with the tuned ones (a ``[[cases]]`` entry); ``best_score`` and ``start_score``:
    their nominal scores (``cost``, ``criterion``, ``settling``, ``overshoot``, ``max_abs_v``,
    ``failure``); ``cost``: the search's best cost (the robust one for a robust search);
    ``history``: (candidates evaluated, best cost) rows; ``robust``: ``None``, or the robust
    scores of the best and the start (``cost``, ``stable_fraction``, ``abandoned``, ``draws``
    as ``(index, cost, stable, failure)``), the simulations run and the candidates abandoned."""

    best: dict[str, float]
    start: dict[str, float]
    case: dict[str, float]
    best_score: dict
    start_score: dict
    cost: float
    evals: int
    runs: int
    history: np.ndarray
    robust: dict | None


def _pairs(items: Mapping[str, Any] | None) -> dict:
    return {str(k): v for k, v in (items or {}).items()}


def tune(scenario: PathLike, case: int = 1, gains: list[str] | None = None, *, start: Mapping[str, float] | None = None,
         bounds: Mapping[str, tuple[float, float]] | None = None, ties: Mapping[str, str] | None = None,
         budget: int = 2000, seed: int = 1, population: int | None = None, max_steps: int | None = None,
         criterion: str | Mapping[str, float] = "itae", weights: Mapping[str, float] | None = None,
         v_limit: float | None = None, overshoot: Mapping[str, float] | None = None, settling: float = 0.0,
         robust: float | None = None, draws: int = 16, risk: str = "mean", keep: list[str] | None = None,
         actuator: str | None = None, executor=None) -> Tuning:
    """The gain search of ``idapbc tune SCENARIO --case … --gains … --budget … --seed …`` (CMA-ES
    with restarts; the same result as the command for the same settings).

    ``ties`` maps a follower gain to the tuned gain it equals; ``criterion`` is a name or
    ``{name: weight}``; ``v_limit`` defaults to the actuator's saturation (``float("inf")``:
    none). With ``robust`` (a spread, as ``--robust``), each candidate is scored on ``draws``
    plants by the ``risk`` measure. Its draws run on this machine's threads, or, with an
    ``executor`` (any :class:`concurrent.futures.Executor`, e.g. a ``dask.distributed``
    client's ``get_executor()``), one task per draw: a draw depends only on the seed, its
    index and the candidate, so the search is the same. Raises :class:`TuneError` for refused
    settings, :class:`ScenarioError` for a scenario that does not load."""
    crit = [(criterion, 1.0)] if isinstance(criterion, str) else [(str(k), float(w)) for k, w in criterion.items()]
    spec = dict(case=int(case), gains=list(gains or []), start=_pairs(start),
                bounds={k: (float(lo), float(hi)) for k, (lo, hi) in _pairs(bounds).items()},
                ties=[(str(f), str(l)) for f, l in _pairs(ties).items()], budget=int(budget), seed=int(seed),
                population=population, max_steps=max_steps, criterion=crit, weights=_pairs(weights),
                v_limit=v_limit, overshoot=_pairs(overshoot), settling=float(settling), robust=robust,
                draws=int(draws), risk=str(risk), keep=list(keep or []))
    name = os.fspath(scenario)
    batch = None
    if executor is not None:
        if robust is None:
            raise TuneError("tune: an executor runs a robust search's draws; give robust=SPREAD, or no executor")

        def batch(case_gains, a, b):
            futures = [executor.submit(_core.robust_draws, name, spec, case_gains, i, i + 1, actuator)
                       for i in range(a, b)]
            return [row for f in futures for row in f.result()]

    r = _core.tune(name, spec, actuator, batch)
    history = np.array(r["history"], dtype=np.float64).reshape(-1, 2)
    cost = r["robust"]["best"]["cost"] if r["robust"] else r["best_score"]["cost"]
    return Tuning(best=r["best"], start=r["start"], case=r["case"], best_score=r["best_score"],
                  start_score=r["start_score"], cost=cost, evals=r["evals"], runs=r["runs"], history=history,
                  robust=r["robust"])


@dataclass
class Design:
    """A design by the engine: the model file's text (``json``), its design report
    (``report``, the ``.design.md``), and the lines of its checks (``checks``). Everything
    below works from the text in memory; :meth:`save` writes it."""

    name: str
    json: str
    report: str
    checks: list[str]
    path: Path | None = None
    _model: Model | None = field(default=None, repr=False, compare=False)

    def save(self, path: PathLike) -> Path:
        """Writes the JSON to ``path`` and the report beside it (``<stem>.design.md``)."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(self.json, encoding="utf-8")
        p.with_name(p.stem + ".design.md").write_text(self.report, encoding="utf-8")
        self.path = p
        return p

    @property
    def model(self) -> Model:
        """The model file, loaded from the text (the same checks as :func:`open`)."""
        if self._model is None:
            where = str(self.path) if self.path is not None else f"design {self.name}"
            self._model = Model.from_json(self.json, where)
        return self._model

    def open(self) -> Model:
        """The saved model file, loaded from disk (:meth:`save` first); :attr:`model` needs no
        file."""
        if self.path is None:
            raise IdapbcError(f"design {self.name}: not saved yet; call save(path) first, or use design.model")
        return open(self.path)

    def law(self, **params: float) -> Law:
        """The law at these parameters (the others at the design's defaults): numpy in,
        numpy out; ``to_iosys()`` and ``linearize()`` are the python-control side."""
        return self.model.law(**params)

    def certify(self, law: str = "ida", **limits) -> dict:
        """The certificate of ``idapbc verify --certify`` as a dict, the fields of its
        CERT.json: ``law`` ``"ida"`` (plain IDA-PBC) or ``"iida"`` (Proposition 2);
        ``limits``: ``damping``, ``max_boxes``, ``residual_boxes``, ``time`` (s), ``params``."""
        return self.model.certify(law=law, **limits)

    def to_iosys(self, name: str = "controller", **params: float):
        """The controller at these parameters as a python-control ``NonlinearIOSystem``
        (inputs the state, state ζ, outputs v and u1)."""
        return self.law(**params).to_iosys(name)

    def plant_iosys(self, name: str = "plant", **params: float):
        """The model's plant as a python-control ``NonlinearIOSystem`` (states the state,
        inputs v and d)."""
        return self.model.plant(**params).to_iosys(name)

    def linearize(self, d: float = 0.0, **params: float) -> Linearization:
        """The closed loop (this law on the model's plant) linearised at its equilibrium under a
        constant ``d``: ``A``, ``B``, for comparison with ``ct.lqr``."""
        return self.law(**params).linearize(d)

    def codegen(self, float: str = "f64", math: str | None = None) -> str:  # noqa: A002 - the command's flag
        """The generated Rust (``idapbc codegen --float … --math …``): ``float`` ``"f64"`` or
        ``"f32"``, ``math`` ``"libm"``, ``"std"`` or ``"kernels"`` (f32; the f32 default)."""
        where = str(self.path) if self.path is not None else f"design {self.name}"
        return _core.codegen(self.json, where, float, math)


class System:
    """A system ready for the design engine: a module (:func:`load`) or a shipped system
    (:func:`shipped`). ``parameters`` maps each declared parameter to its default;
    :meth:`design` derives M_d, V_d, J₂ and the domain, with any of them changed."""

    def __init__(self, engine_system, source: Path | None):
        self._system = engine_system
        self.source = source
        self._designs: dict = {}

    @property
    def name(self) -> str:
        return self._system.name

    @property
    def title(self) -> str:
        return self._system.title

    @property
    def parameters(self) -> dict[str, float]:
        return {p.name: p.default for p in self._system.parameters}

    @property
    def gains(self) -> list[str]:
        """The parameters that are gains (of the law, the integral action or the swing-up)."""
        return [p.name for p in self._system.parameters if p.kind == "gain"]

    def __repr__(self) -> str:
        where = f" from {str(self.source)!r}" if self.source else " (shipped)"
        return f"<idapbc.System {self.name}{where}>"

    def design(self, out: PathLike | None = None, *, options: Mapping[str, str] | None = None, numeric: bool = False,
               points: int | None = None, **params: float) -> Design:
        """Derives, checks and serialises a design, as ``idapbc design MODULE --out OUT``,
        with the given parameters' defaults changed (``sys.design(k=2.0)``: a gain, or a
        physical parameter). With ``out``, the JSON and its report are written there (the same
        bytes as the command's). Raises :class:`ParameterError` for a name the system does not
        declare, :class:`DesignError` for a refused design and :class:`DesignInputError` for
        an input the engine cannot use."""
        from dataclasses import replace

        known = self.parameters
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise ParameterError(f"{self.name}: no parameter {', '.join(map(repr, unknown))}; "
                                 f"it declares {', '.join(known)}")
        system = self._system
        if params:
            try:
                values = {k: float(v) for k, v in params.items()}
            except (TypeError, ValueError) as e:
                raise ParameterError(f"{self.name}: parameters must be numbers ({e})") from None
            system = replace(system, parameters=tuple(
                replace(p, default=values[p.name]) if p.name in values else p for p in system.parameters))
        return _design(system, self.source, out, options, numeric, points)

    def plant_iosys(self, name: str = "plant", **params: float):
        """The plant (from the module's M, V, G, D and actuator map: the model file's
        ``plant`` function) as a python-control ``NonlinearIOSystem``. Designs once, at the
        defaults, if no design was made yet."""
        if "default" not in self._designs:
            self._designs["default"] = self.design()
        return self._designs["default"].plant_iosys(name, **params)


def load(path: PathLike) -> System:
    """The system module at ``path`` (it imports ``idapbc_design`` and binds ``SYSTEM``).
    Raises :class:`DesignInputError` for a module that does not import or binds no system."""
    from idapbc_design import loader

    p = Path(os.fspath(path))
    try:
        return System(loader.load(p), p)
    except loader.ModuleError as e:
        raise DesignInputError(str(e), e) from None


def shipped(name: str) -> System:
    """A shipped system (``uips``, ``iwp``, ``furuta``, ``nxt``). Raises
    :class:`DesignInputError` naming the shipped ones for another name."""
    from idapbc_design.__main__ import UsageError
    from idapbc_design.__main__ import shipped as registry

    try:
        return System(registry(name), None)
    except UsageError as e:
        raise DesignInputError(str(e), e) from None


def design(module: PathLike | str, out: PathLike | None = None, *, options: Mapping[str, str] | None = None,
           numeric: bool = False, points: int | None = None, **params: float) -> Design:
    """``load(module).design(…)`` for a module's path (``rig.py``), ``shipped(module).design(…)``
    for a shipped system's name (``uips``): see :meth:`System.design`."""
    name = os.fspath(module)
    is_path = name.endswith(".py") or os.sep in name or Path(name).is_file()
    system = load(name) if is_path else shipped(name)
    return system.design(out, options=options, numeric=numeric, points=points, **params)


def _design(system, source: Path | None, out: PathLike | None, options: Mapping[str, str] | None, numeric: bool,
            points: int | None) -> Design:
    from idapbc_design import checks, loader
    from idapbc_design.__main__ import UsageError, generate
    from idapbc_design.errors import DesignError as EngineDesignError
    from idapbc_design.export import ExportError
    from idapbc_design.series import SeriesError
    from idapbc_design.symbolic import SymbolicError

    opts = {str(k): str(v) for k, v in (options or {}).items()}
    npoints = checks.DEFAULT_POINTS if points is None else points
    where = f"{source}: " if source is not None else ""
    command = f"idapbc design {source.name}" if source is not None else None
    try:
        json_name = Path(out).name if out is not None else f"{system.name}.json"
        text, md, reports = generate(system, opts, npoints, numeric, json_name, source, command)
    except (UsageError, loader.ModuleError) as e:
        raise DesignInputError(str(e), e) from None
    except EngineDesignError as e:
        raise DesignError(f"{where}{e}", e) from None
    except (ValueError, SeriesError, SymbolicError, ExportError) as e:
        raise DesignInputError(f"{where}{loader.one_line(str(e))}", e) from None
    d = Design(name=system.name, json=text, report=md, checks=[r.line() for r in reports])
    if out is not None:
        d.save(out)
    return d
