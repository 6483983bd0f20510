"""The size of a run, estimated from the scenario before any array is built.

The time grid has n = ceil(t_end / dt) + 1 steps; every step keeps the bridge's modal state, the
vehicles' DOFs and the forces, motion and irregularity at every rail input.  A scenario whose
arrays would not fit in the memory available is refused with the figure and the keys that drive
it (``speed_kmh = 0.001``, ``dt_s = 1e-9``, ``free_vibration_s = 1e9`` would each ask for
thousands of GiB); one above a warning size runs, with a warning.

The work is bounded too: more than ``MAX_STEPS`` steps (hours of computing for any train) is
refused, more than ``WARN_STEPS`` warned.  The bounds can be set in the environment:
``VBI3D_MEMORY_LIMIT_GIB`` (default: 80 % of the memory the operating system reports as
available), ``VBI3D_MEMORY_WARN_GIB`` (default 4), ``VBI3D_MAX_STEPS`` (default 5e7) and
``VBI3D_WARN_STEPS`` (default 5e6).

>>> est = estimate(Scenario.from_file("examples/double_track_viaduct.toml"))  # doctest: +SKIP
>>> est.n_steps, est.bytes / 2**30                                             # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from types import SimpleNamespace

from vbi3d.config import InputError, warn
from vbi3d.model import default_time_step

__all__ = ["Estimate", "estimate", "check_budget", "available_memory"]

WARN_GIB = 4.0
"""Default size above which a run is accepted with a warning [GiB]."""
MAX_STEPS = 5e7
"""Default number of steps above which a run is refused (a sprung mass takes 1.4 us a step,
a 3D train tens: 5e7 steps is one to ten hours)."""
WARN_STEPS = 5e6
"""Default number of steps above which a run is accepted with a warning."""

_GIB = float(2**30)

# what sets the default time step (vbi3d.model.default_time_step) -> the keys that set it
_DT_KEYS = {
    "the highest bridge mode": "[bridge] n_modes / max_frequency_hz and [analysis] "
                               "steps_per_period",
    "the vehicles' suspension": "the vehicle models and [analysis] steps_per_period",
    "the wheelsets on their contact springs": "the vehicle models' contact stiffness and "
                                              "[analysis] steps_per_period",
    "the shortest irregularity wavelength at speed": "[irregularity] wavelength_min_m, "
                                                     "[[train]] speed_kmh and [analysis] "
                                                     "steps_per_period",
}


@dataclass(frozen=True)
class Estimate:
    """The size of a run.

    Attributes
    ----------
    n_steps : int
    dt : float
        Time step [s].
    duration : float
        Simulated time [s].
    bytes_per_step : float
        Memory kept per step [bytes].
    dt_keys : str
        The keys that set the time step.
    duration_keys : str
        The key that contributes most to the duration.
    """

    n_steps: int
    dt: float
    duration: float
    bytes_per_step: float
    dt_keys: str
    duration_keys: str

    @property
    def bytes(self) -> float:
        return self.n_steps * self.bytes_per_step


def estimate(sc, wavelengths: dict | None = None) -> Estimate:
    """The steps and memory of scenario ``sc`` (the time grid of
    :func:`~vbi3d.solve.system.build_system`, without building it).

    ``wavelengths``: track name -> shortest irregularity wavelength [m] (the default time step
    resolves it at speed)."""
    a = sc.analysis
    x0, x1 = sc.bridge.x_range
    length = x1 - x0
    duration, parts = 0.0, {}
    for run in sc.runs:
        axles = run.train.axle_positions
        v = run.speed
        run_parts = {"[[train]] entry_time_s": run.entry_time,
                     "[analysis] approach_m (with [[train]] speed_kmh)": a.approach / v,
                     "[[train]] speed_kmh (the crossing)":
                         (length + float(axles.max() - axles.min())) / v}
        t = sum(run_parts.values())
        if t >= duration:
            duration, parts = t, run_parts
    parts["[analysis] free_vibration_s"] = a.free_vibration
    duration += a.free_vibration
    if a.dt is not None:
        dt, dt_keys = a.dt, f"[analysis] dt_s = {a.dt:g}"
    else:
        units = [SimpleNamespace(model=m) for run in sc.runs for m in run.train.units]
        lam = wavelengths or {}
        tracks = [SimpleNamespace(name=t.name, shortest_wavelength=lam.get(t.name, math.inf),
                                  structure=getattr(t, "structure", None))
                  for t in sc.tracks]  # (a track structure's rail elements set the step too)
        dt, what = default_time_step(sc.bridge, units, a, tracks, sc.runs)
        key = next((v for k, v in _DT_KEYS.items() if what.startswith(k)), "[analysis] dt_s")
        dt_keys = f"the default time step {dt:.3g} s, for {what}: {key}"
    n_steps = math.ceil(duration / dt) + 1 if dt > 0 else math.inf
    m = sc.bridge.n_modes
    w = sum(len(u.rail_names) for run in sc.runs for u in run.train.units)
    d = sum(u.n_dofs for run in sc.runs for u in run.train.units)
    axles = sum(len(run.train.axle_positions) for run in sc.runs)
    sections = len(sc.output.sections)
    # 8-byte words a step: modal state (3 m); vehicle DOFs and accelerations (2 d); at each
    # input its position, irregularity (3), force, gap and their copies in the result (9 w);
    # the irregularity's values and slopes per axle path (8); time; section histories (6 a
    # section); plus the lift flags (2 bytes an input) and the iteration count
    words = 3 * m + 2 * d + 9 * w + 8 * axles + 1 + 6 * sections
    return Estimate(n_steps, dt, duration, 8.0 * words + 2 * w + 4,
                    dt_keys, max(parts, key=parts.get))


def available_memory() -> float | None:
    """The memory a run may use [bytes]: ``VBI3D_MEMORY_LIMIT_GIB``, else 80 % of what the
    operating system reports as available (None where it does not say)."""
    env = os.environ.get("VBI3D_MEMORY_LIMIT_GIB")
    if env:
        return float(env) * _GIB
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return 0.8 * float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return 0.8 * float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def check_budget(sc, wavelengths: dict | None = None) -> Estimate:
    """Refuse (:class:`~vbi3d.config.InputError`) a scenario whose arrays exceed the memory
    available; warn above ``VBI3D_MEMORY_WARN_GIB``."""
    est = estimate(sc, wavelengths)
    need = est.bytes
    limit = available_memory()
    what = (f"{_fmt_steps(est.n_steps)} steps of {est.dt:.3g} s over {est.duration:.4g} s, "
            f"{est.bytes_per_step / 1024:.3g} KiB a step")
    drivers = (f"the steps are set by {est.dt_keys}; the duration mostly by "
               f"{est.duration_keys}")
    if limit is not None and need > limit:
        raise InputError(sc.source, "analysis",
                         f"the run needs about {need / _GIB:.3g} GiB ({what}), more than the "
                         f"{limit / _GIB:.3g} GiB of memory it may use: {drivers}")
    max_steps = _env("VBI3D_MAX_STEPS", MAX_STEPS)
    if est.n_steps > max_steps:
        raise InputError(sc.source, "analysis",
                         f"the run needs {what}: more than {max_steps:.3g} steps "
                         f"(VBI3D_MAX_STEPS): {drivers}")
    if need > _env("VBI3D_MEMORY_WARN_GIB", WARN_GIB) * _GIB:
        warn(sc.source, "analysis", f"the run will hold about {need / _GIB:.3g} GiB in memory "
                                    f"({what}): {drivers}")
    elif est.n_steps > _env("VBI3D_WARN_STEPS", WARN_STEPS):
        warn(sc.source, "analysis", f"a long run: {what}: {drivers}")
    return est


def _env(name: str, default: float) -> float:
    value = os.environ.get(name)
    try:
        return float(value) if value else default
    except ValueError:
        raise InputError("", "", f"environment variable {name} = {value!r}: expected a "
                                 "number") from None


def _fmt_steps(n) -> str:
    return f"{n:,}" if n < 1e9 else f"{n:.3g}"
