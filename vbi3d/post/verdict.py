"""Rows and tables of checks: a value against a limit, or the reason it could not be evaluated.

A :class:`CheckRow` is one evaluated check (``value <= limit``, or ``value >= limit`` for a
lower bound such as a minimum frequency); a check the results file cannot evaluate raises
:class:`NotEvaluated` with the reason, and :class:`CheckTable` lists it as *not evaluated*,
never as passed.  Values and limits are SI (m, m/s^2, N, Hz, rad, -).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

__all__ = ["CheckRow", "CheckTable", "NotEvaluated", "make_row"]


class NotEvaluated(Exception):
    """A check that the results file cannot evaluate; the message says why."""


@dataclass(frozen=True)
class CheckRow:
    """One check.

    Attributes
    ----------
    name : str
    value : float
        Governing value [unit].
    limit : float
        [unit].
    unit : str
        SI unit of value, limit and margin ("1" for ratios).
    margin : float
        How far the value is from the limit [unit]: limit - value for an upper bound,
        value - limit for a lower bound; negative when the check fails.
    passed : bool
    where : str
        Governing track, position, member, vehicle, wheel or axle, and the time [s].
    source : str
        Standard and clause of the limit.
    note : str
        Assumptions or data limits that matter for reading the value.
    bound : str
        "upper" (value <= limit passes) or "lower" (value >= limit passes).
    """

    name: str
    value: float
    limit: float
    unit: str
    margin: float
    passed: bool
    where: str = ""
    source: str = ""
    note: str = ""
    bound: str = "upper"

    @property
    def utilisation(self) -> float:
        """value / limit (limit / value for a lower bound) [-]; above 1 fails."""
        num, den = (self.value, self.limit) if self.bound == "upper" else (self.limit, self.value)
        if den == 0:
            return 0.0 if num <= 0 else math.inf
        return num / den

    def to_dict(self) -> dict:
        """The row as plain numbers; a utilisation that is not finite (a value above a zero
        limit) is None, which JSON can hold."""
        use = self.utilisation
        return {**asdict(self), "utilisation": use if math.isfinite(use) else None}


def make_row(name, value, limit, unit, *, where="", source="", note="", bound="upper") -> CheckRow:
    """A row whose pass and margin follow from value, limit and the bound's direction."""
    value, limit = float(value) + 0.0, float(limit) + 0.0  # + 0.0: no "-0" in a table
    margin = limit - value if bound == "upper" else value - limit
    return CheckRow(name, value, limit, unit, margin, bool(margin >= 0), where, source, note,
                    bound)


_DISPLAY = {"m": (1e3, "mm"), "N": (1e-3, "kN"), "rad": (1e3, "mrad")}


def in_metres(unit: str, magnitude: float | None) -> bool:
    """Whether a length is shown in metres rather than mm: from 10 m (a radius of curvature)."""
    return (unit == "m" and magnitude is not None and math.isfinite(magnitude)
            and abs(magnitude) >= 10.0)


def display(unit: str, magnitude: float | None = None) -> tuple[float, str]:
    """Factor and unit shown in tables (mm, kN, mrad); SI stays in the data.  Lengths of
    ``magnitude`` 10 m and more stay in metres (:func:`in_metres`)."""
    return (1.0, "m") if in_metres(unit, magnitude) else _DISPLAY.get(unit, (1.0, unit))


def _pct(u: float) -> str:
    return "inf" if not math.isfinite(u) else f"{100 * u:.0f}%"


@dataclass
class CheckTable:
    """Evaluated rows, the checks not evaluated (name, reason), and notes.

    ``provenance``: what made the verdict (vbi3d version, time, platform, and the scenario
    hash of the run checked); ``results_provenance``: the same of the results file (see
    :func:`vbi3d.solve.result.provenance`), so a verdict names the run it was made of.
    """

    rows: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    run_finished: bool = True
    provenance: dict = field(default_factory=dict)
    results_provenance: dict = field(default_factory=dict)

    @property
    def not_evaluated(self) -> list:
        return self.skipped

    @property
    def passed(self) -> bool:
        """True when the run finished, at least one check was evaluated and every evaluated row
        passes (see :attr:`verdict`): a table of nothing evaluated passes nothing."""
        return self.run_finished and bool(self.rows) and all(r.passed for r in self.rows)

    @property
    def verdict(self) -> str:
        """FAIL, PASS, or PASS with the number of checks not evaluated; NOT EVALUATED when no
        check could be evaluated."""
        if not self.rows:
            return (f"NOT EVALUATED: none of the {len(self.skipped)} checks can be evaluated "
                    "from this results file (see the reasons); nothing is passed")
        n_ok = sum(r.passed for r in self.rows)
        head = "PASS" if self.passed else "FAIL"
        text = f"{head}: {n_ok} of {len(self.rows)} evaluated checks pass"
        if self.skipped:
            text += (f"; {len(self.skipped)} not evaluated (a check not evaluated is not "
                     "passed: see the reasons)")
        if not self.run_finished:
            text += "; the run did not finish"
        return text

    def to_dict(self) -> dict:
        return {"passed": self.passed, "verdict": self.verdict, "run_finished": self.run_finished,
                "checks": [r.to_dict() for r in self.rows],
                "not_evaluated": [{"name": n, "reason": w} for n, w in self.skipped],
                "notes": list(self.notes), "provenance": dict(self.provenance),
                "results_provenance": dict(self.results_provenance)}

    def format(self) -> str:
        """Plain-text table in display units (mm, kN, mrad); SI stays in :meth:`to_dict`."""
        head = (f"{'check':<40} {'value':>10} {'limit':>10} {'unit':<6} {'use':>6}  result  "
                "where")
        lines = [self.verdict, "", head, "-" * len(head)]
        for r in self.rows:
            k, unit = display(r.unit, r.limit)
            lim = ("≥ " if r.bound == "lower" else "") + f"{k * r.limit:.4g}"
            lines.append(f"{r.name:<40} {k * r.value:10.4g} {lim:>10} {unit:<6} "
                         f"{_pct(r.utilisation):>6}  {'pass' if r.passed else 'FAIL':<6}  "
                         f"{r.where}")
        for name, why in self.skipped:
            lines.append(f"{name:<40} {'–':>10} {'–':>10} {'':<6} {'':>6}  not evaluated: {why}")
        lines.append("")
        for r in self.rows:
            lines.append(f"  [{r.name}] {r.source}" + (f"; {r.note}" if r.note else ""))
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)
