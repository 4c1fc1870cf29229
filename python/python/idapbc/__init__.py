"""IDA-PBC and iIDA-PBC controllers for underactuated robots, from Python.

* :func:`open` a model file (``idapbc-graph`` JSON): its law on the runtime's register tapes
  (the same bits as the generated f64 code), :meth:`Law.function` for any function of the
  file, :meth:`Model.certify` for the certificate of ``idapbc verify --certify``.
* :func:`simulate` a scenario (a shipped name or a TOML path): the trajectories as numpy
  arrays and the summary of ``idapbc simulate``.
* :func:`montecarlo`: a case on drawn plants, the runs split over any executor.
* :func:`design` a system module (``idapbc design rig.py``): the design engine
  (``idapbc_design``, shipped in this package).
* python-control: :meth:`Law.to_iosys` and :meth:`Model.plant_iosys` (``NonlinearIOSystem``
  objects for ``ct.interconnect`` and ``ct.input_output_response``), :meth:`Law.linearize`
  (the closed loop's A, B at its equilibrium).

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
)
from ._iosys import Linearization

__all__ = [
    "open", "simulate", "montecarlo", "MonteCarlo", "design", "shipped_scenarios", "Model", "Law", "LawOutput",
    "Plant", "Linearization", "Simulation", "Design", "IdapbcError", "ModelError", "ParameterError", "FunctionError",
    "ScenarioError", "SimulationError", "MonteCarloError", "CertifyError", "DesignError",
    "DesignInputError",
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
class Design:
    """A design by the engine: the model file's text (``json``), its design report
    (``report``, the ``.design.md``), and the lines of its checks (``checks``)."""

    name: str
    json: str
    report: str
    checks: list[str]
    path: Path | None = None

    def save(self, path: PathLike) -> Path:
        """Writes the JSON to ``path`` and the report beside it (``<stem>.design.md``)."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(self.json, encoding="utf-8")
        p.with_name(p.stem + ".design.md").write_text(self.report, encoding="utf-8")
        self.path = p
        return p

    def open(self) -> Model:
        """The saved model file, loaded (:meth:`save` first)."""
        if self.path is None:
            raise IdapbcError(f"design {self.name}: not saved yet; call save(path) first")
        return open(self.path)

    def law(self, **params: float) -> Law:
        """``self.open().law(**params)``: the saved file's law (its ``to_iosys()`` and
        ``linearize()`` are the python-control side)."""
        return self.open().law(**params)


def design(module: PathLike | str, out: PathLike | None = None, *, options: Mapping[str, str] | None = None,
           numeric: bool = False, points: int | None = None) -> Design:
    """Derives, checks and serialises a design, as ``idapbc design MODULE --out OUT``.

    ``module`` is a system module's path (``rig.py``, which imports ``idapbc_design`` and binds
    ``SYSTEM``) or a shipped system's name (``uips``). With ``out``, the JSON and its report
    are written there (the same bytes as the command's). Raises :class:`DesignError` for a
    refused design and :class:`DesignInputError` for an input the engine cannot use."""
    from idapbc_design import checks, loader
    from idapbc_design.__main__ import UsageError, generate, shipped
    from idapbc_design.errors import DesignError as EngineDesignError
    from idapbc_design.export import ExportError
    from idapbc_design.series import SeriesError
    from idapbc_design.symbolic import SymbolicError

    opts = {str(k): str(v) for k, v in (options or {}).items()}
    npoints = checks.DEFAULT_POINTS if points is None else points
    where = ""
    try:
        name = os.fspath(module)
        if name.endswith(".py") or os.sep in name or Path(name).is_file():
            path = Path(name)
            system = loader.load(path)
            where = f"{path}: "
            source, command = path, f"idapbc design {path.name}"
        else:
            system, source, command = shipped(name), None, None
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
