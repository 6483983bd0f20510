"""Compare two versions of the compiled track loop on one problem, the two alternating.

Whole runs scatter by up to 2x on a shared machine; this times the track loop in the tree
(``vbi3d/solve/track_kernel.py``) and another revision's, in one process, run after run, and
prints the fastest CPU time of each, their ratio and how far the other's histories are from
the tree's:

    git show REV:vbi3d/solve/track_kernel.py > /tmp/track_kernel_rev.py
    taskset -c 1 python benchmarks/track_ab.py /tmp/track_kernel_rev.py --cars 5
    taskset -c 1 python benchmarks/track_ab.py /tmp/track_kernel_rev.py --cars 20 --steps 3000
    taskset -c 1 python benchmarks/track_ab.py /tmp/track_kernel_rev.py \\
        --scenario examples/double_track_viaduct.toml

The problem is perf_ref's on the Zhai track (``--cars``, ``--modes``) or a scenario file,
cut to its first ``--steps`` steps if given. The other file is imported under a private
module name and imports the rest of ``vbi3d.solve`` from the tree (the contact law, the
laws' tables, the track solver), so the two must agree on those interfaces. Each run is on
fresh copies of the vehicle units (a contact change condenses them again); the first of
each loop's runs, which compiles or loads its cache, is not timed.
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import sys
import time
import types
from pathlib import Path

import numpy as np

TRACK = "zhai-2004-ballasted"


def _other(path: Path):
    spec = importlib.util.spec_from_file_location("vbi3d.solve._track_kernel_other", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # (numba's cache pickles the module name)
    spec.loader.exec_module(mod)
    return mod


def _system(args):
    from vbi3d.scenario import Scenario
    from vbi3d.solve.system import build_system

    if args.scenario:
        sc = Scenario.from_file(args.scenario)
        system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    else:
        sys.path.insert(0, str(Path(__file__).parent))
        import perf_ref

        ns = types.SimpleNamespace(cars=args.cars, modes=args.modes, lateral_contact="creep",
                                   tolerance=None, contact_model="nonlinear")
        system = perf_ref.build(ns, TRACK)[1]
    if system.structure is None:
        raise SystemExit("track_ab: the problem has no track structure")
    if args.steps:
        n = args.steps
        system.time, system.x = system.time[:n], system.x[:n]
        system.irr = tuple(a[:n] for a in system.irr)
    return system


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="another revision's track_kernel.py")
    ap.add_argument("--scenario", help="a scenario file instead of perf_ref on the Zhai track")
    ap.add_argument("--cars", type=int, default=5)
    ap.add_argument("--modes", type=int, default=100)
    ap.add_argument("--steps", type=int, default=None, help="the first steps only")
    ap.add_argument("--repeat", type=int, default=4, help="timed runs of each loop")
    args = ap.parse_args()

    from vbi3d.solve import track_kernel
    from vbi3d.solve.engine import integrate

    system = _system(args)
    loops = {"tree": track_kernel.run_track_compiled,
             "other": _other(args.other).run_track_compiled}
    times = {name: [] for name in loops}
    out = {}
    try:
        for rep in range(args.repeat + 1):
            for name, loop in loops.items():
                track_kernel.run_track_compiled = loop  # (integrate_track calls it from there)
                run = copy.copy(system)
                run.units = copy.deepcopy(system.units)
                c0 = time.process_time()
                h = integrate(run, compiled=True)
                if rep:
                    times[name].append(time.process_time() - c0)
                if h.status != "finished":
                    raise SystemExit(f"track_ab: the {name} loop did not finish: {h.message}")
                out[name] = h
    finally:
        track_kernel.run_track_compiled = loops["tree"]
    steps = system.n_steps - 1
    best = {name: min(t) for name, t in times.items()}
    for name, t in times.items():
        h = out[name]
        print(f"{name}: CPU " + ", ".join(f"{x:.3f}" for x in t) + f" s; fastest {best[name]:.3f}"
              f" s ({1e3 * best[name] / steps:.3f} ms/step), law passes per step "
              f"{np.mean(h.iterations[1:h.steps_done]):.2f}")
    print(f"ratio tree / other (fastest): {best['tree'] / best['other']:.3f}")
    tree, other = out["tree"], out["other"]
    for field in ("q", "u", "P"):
        a, b = np.asarray(getattr(tree, field)), np.asarray(getattr(other, field))
        print(f"{field}: largest difference {np.abs(a - b).max() / np.abs(b).max():.1e} "
              "of the other's largest value")


if __name__ == "__main__":
    main()
