"""Why a design is refused: every refusal is a :class:`DesignError`, and nothing is written.

The checks (``checks.py``) raise it with a :class:`Report` of the worst point. The
constructive engine (``constructive.py``) raises the subclasses below, one per condition of
the class of docs/math/constructive.md §1 and per step that can fail, so that a message (and
docs/errors.md) says which condition failed and where.
"""

from __future__ import annotations

from dataclasses import dataclass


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

    def __init__(self, report: Report, tol: float, claim: str | None = None):
        self.report = report
        where = ", ".join(f"{k}={v:.17g}" for k, v in report.worst.items())
        claim = claim or (f"does not vanish: relative residual {report.max_rel:.3e} > {tol:.0e} "
                          f"(|r| = {report.max_abs:.3e})")
        super().__init__(f"{report.name} {report.equation} {claim} at {where}")


class ClassError(DesignError):
    """The model is outside the class the constructions solve (constructive.md §1)."""

    condition = "the class of constructive.md §1"

    def __init__(self, system: str, detail: str):
        self.report = None
        self.detail = detail
        Exception.__init__(self, f"{system}: outside the class ({self.condition}): {detail}")


class MDependsOnOtherError(ClassError):
    """M depends on the coordinate that is not the shape coordinate (or on a rate)."""

    condition = "M = M(s)"


class GDependsOnOtherError(ClassError):
    """G or G⊥ depends on the coordinate that is not the shape coordinate (or on a rate)."""

    condition = "G = G(s), G⊥ = G⊥(s)"


class PotentialDependsOnOtherError(ClassError):
    """The unactuated part G⊥∇V of the potential force depends on the other coordinate."""

    condition = "G⊥∇V = (G⊥∇V)(s)"


class GAndMVaryError(ClassError):
    """Both G and M vary: neither K1 (constant G) nor K2 (constant M) applies."""

    condition = "a constant G or a constant M"


class ConstructionMismatchError(ClassError):
    """The declared construction needs what the model lacks: K1 a constant G, K2 a constant M."""

    condition = "the construction's own condition"


class ConstructionError(DesignError):
    """A step of the construction failed: the message names the step, the equation and why."""

    def __init__(self, system: str, step: str, detail: str):
        self.report = None
        self.step = step
        Exception.__init__(self, f"{system}: {step}: {detail}")


class DomainError(DesignError):
    """A declared domain reaches past the interval where the design is defined (constructive.md §5)."""

    def __init__(self, system: str, name: str, declared: tuple[float, float], condition: str, point: float,
                 interval: tuple[float, float]):
        self.report = None
        self.condition = condition
        self.point = point
        Exception.__init__(
            self,
            f"{system}: the declared domain [{declared[0]:.6g}, {declared[1]:.6g}] of {name} reaches past "
            f"where {condition} fails at {name} = {point:.10g}; the design holds on "
            f"({interval[0]:.10g}, {interval[1]:.10g}): declare a domain inside it, or none")
