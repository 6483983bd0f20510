"""``vbi3d.run``: scenario in, result out."""

from __future__ import annotations

import warnings

from threadpoolctl import threadpool_limits

from vbi3d.solve.engine import StepFailure, integrate
from vbi3d.solve.result import Result, build_result
from vbi3d.solve.system import build_system

__all__ = ["run"]


def run(scenario, *, progress: bool = False) -> Result:
    """Run a scenario (a path, a dict or a :class:`~vbi3d.scenario.Scenario`).

    A run whose coupling iteration fails to converge does not raise: the result has
    ``status == "failed"``, a ``message`` naming the step, time and residual, and every step
    finished before it.
    """
    from vbi3d.scenario import Scenario

    sc = Scenario.load(scenario)
    # The run's linear algebra is on small matrices (vehicles of tens to hundreds of DOFs):
    # BLAS threads only contend, and on a busy machine a threaded 171 x 171 factorisation
    # took 0.25 s instead of 0.2 ms.
    with threadpool_limits(limits=1, user_api="blas"):
        return _run(sc, progress)


def _run(sc, progress: bool) -> Result:
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    for w in system.warnings:
        warnings.warn(w, stacklevel=3)
    bar = None
    callback = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=system.n_steps - 1, unit="step", mininterval=0.5, leave=False)
        callback = _every(bar, 200)
    try:
        raw = integrate(system, callback)
    except StepFailure as exc:
        raw = exc.history
        raw.status, raw.message = "failed", str(exc)
    finally:
        if bar is not None:
            bar.close()
    return build_result(system, raw, sc)


def _every(bar, k):
    def cb(step):
        if step % k == 0:
            bar.n = step
            bar.refresh()
    return cb
