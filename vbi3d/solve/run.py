"""A run: the model of a run (:mod:`vbi3d.model`) in, result out."""

from __future__ import annotations

import sys
import time
import warnings

from vbi3d.solve.engine import StepFailure, integrate
from vbi3d.solve.result import Result, build_result
from vbi3d.solve.system import build_system

__all__ = ["run"]

_BLAS = []  # one threadpoolctl controller, made on the first run (its library scan: ~0.4 ms)


def run(case, *, progress: bool = False) -> Result:
    """Run the model of a run: a :class:`~vbi3d.model.Case`, such as a
    :class:`~vbi3d.scenario.Scenario` (:func:`vbi3d.run` also takes a path or a dict).

    A run whose coupling iteration fails to converge does not raise: the result has
    ``status == "failed"``, a ``message`` naming the step, time and residual, and every step
    finished before it.  ``progress``: a progress bar on stderr, from the first step on; before
    it, a line saying so when the compiled time-step loop has to be compiled (once after an
    install or upgrade).
    """
    if not hasattr(case, "analysis"):
        raise TypeError(f"vbi3d.solve.run.run takes a scenario's model, not {type(case).__name__}"
                        ": give a path or a dict to vbi3d.run")
    # The run's linear algebra is on small matrices (vehicles of tens to hundreds of DOFs):
    # BLAS threads only contend, and on a busy machine a threaded 171 x 171 factorisation
    # took 0.25 s instead of 0.2 ms.
    if not _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController())
    with _BLAS[0].limit(limits=1, user_api="blas"):
        return _run(case, progress)


def _run(sc, progress: bool) -> Result:
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    for w in system.warnings:
        warnings.warn(w, stacklevel=3)
    bar = _Progress(system.n_steps - 1, track=system.structure is not None) if progress else None
    try:
        raw = integrate(system, bar)
    except StepFailure as exc:
        raw = exc.history
        raw.status, raw.message = "failed", str(exc)
    finally:
        if bar is not None:
            bar.close()
    return build_result(system, raw, sc)


class _Progress:
    """The run's progress: a tqdm bar that opens at the first step the loop reports, so that
    a one-off compilation of the loop is said as such, with its duration, not shown as a bar
    standing at 0 %."""

    def __init__(self, total: int, every: int = 200, track: bool = False):
        from vbi3d.solve import kernel

        if track:
            from vbi3d.solve import track_kernel  # noqa: F401  (lists the track loop's functions)
        self.total, self.every, self.bar = total, every, None
        self.t0 = time.perf_counter()
        self.compiling = kernel.AVAILABLE and not kernel.compiled_ready(track)
        if self.compiling:
            print("vbi3d: compiling the time-step loop (once per install and CPU, 25-50 s; "
                  f"cached in {kernel.cache_dir(track)}; `vbi3d compile` does it "
                  "beforehand)...", file=sys.stderr, flush=True)

    def __call__(self, step: int) -> None:
        if self.bar is None:
            from tqdm import tqdm

            if self.compiling:
                print(f"vbi3d: compiled in {time.perf_counter() - self.t0:.0f} s",
                      file=sys.stderr, flush=True)
            # (initial: the rate counts from here, not the steps done before the bar opened)
            self.bar = tqdm(total=self.total, initial=step, unit="step", mininterval=0.5,
                            leave=False)
        elif step - self.bar.n >= self.every or step >= self.total:
            self.bar.n = step
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
