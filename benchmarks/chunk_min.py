"""Compare two versions of the compiled kernel by "chunk-min", on a machine whose speed drifts.

Whole runs scatter by up to 2x on a shared machine; this compares the kernel in the tree with
another version on the same coupled system.  The other version is either

* a ``vbi3d/solve`` folder of another revision, whose ``compiled/`` package holds the loop
  (``git archive REV vbi3d/solve | tar -x -C /tmp/rev``, then ``/tmp/rev/vbi3d/solve``): its
  modules are copied and imported under a private package name, beside the tree's; or
* a single kernel.py that holds the whole loop, as the versions before the loop's package
  did (``git show REV:vbi3d/solve/kernel.py > /tmp/kernel_rev.py``).

A folder's loop runs with the folder's ``contact_law.py`` (compiled into it); either imports
the other solve/ modules from the tree, so the two must agree on their interfaces
(``wheels``; a single kernel.py also on ``contact_law``'s).

* each kernel runs the problem once, and every call of its time loop (one chunk of steps) is
  recorded with its arguments;
* each chunk is then replayed ``--repeats`` times per kernel, the two kernels alternating; a
  replay recomputes the same steps from the same history rows (the velocity ring is restored
  first), so it does the same work;
* the fastest replay of each chunk is summed per kernel: the kernel's cost in the quiet
  moments.  Repeats of the whole comparison agree to about 1 % on a quiet core; where other
  work shares it, compare the version with itself too (a loop against itself has read from
  0.99 to 1.12 on 20 cars there).

    taskset -c 1 python benchmarks/chunk_min.py /tmp/rev/vbi3d/solve            # perf_ref
    taskset -c 1 python benchmarks/chunk_min.py /tmp/rev/vbi3d/solve --cars 1 --modes 6
    taskset -c 1 python benchmarks/chunk_min.py /tmp/kernel_rev.py --scenario S.toml

Only runs without a change of contact state can be replayed (perf_ref has none); a chunk
that ends on a contact change is refused.
"""

from __future__ import annotations

import argparse
import atexit
import importlib
import importlib.util
import shutil
import sys
import tempfile
import time
import types
from pathlib import Path

import numpy as np

_OTHER = "_chunk_min_other"  # the package name the other revision's loop is imported under


def _load(path: Path):
    """The other kernel, as a module with ``run_compiled`` and ``FINISHED``."""
    if path.is_dir():
        # its compiled/ package copied under another name (numba caches beside the copy)
        root = Path(tempfile.mkdtemp(prefix="chunk_min_"))
        atexit.register(shutil.rmtree, root, True)
        (root / _OTHER).mkdir()
        # with its contact law (the loop compiles the law into itself)
        law = path / "contact_law.py"
        for f in [*(path / "compiled").glob("*.py"), *([law] if law.is_file() else [])]:
            text = f.read_text(encoding="utf-8").replace("vbi3d.solve.compiled", _OTHER)
            if law.is_file():
                text = text.replace("vbi3d.solve.contact_law", f"{_OTHER}.contact_law")
            (root / _OTHER / f.name).write_text(text, encoding="utf-8")
        sys.path.insert(0, str(root))
        # the tree's structures where the other's are the same: numba's dispatcher caches an
        # argument's type by its layout, not by its class, so a second copy of the named
        # tuples would send every call of the other loop down numba's slow path (~1 ms)
        ours = Path(__file__).resolve().parents[1] / "vbi3d/solve/compiled/structs.py"
        theirs = path / "compiled/structs.py"
        if theirs.is_file() and theirs.read_bytes() == ours.read_bytes():
            from vbi3d.solve.compiled import structs

            sys.modules[f"{_OTHER}.structs"] = structs
            importlib.import_module(_OTHER).structs = structs
        else:
            print("chunk_min: the other version's structures differ from the tree's: its "
                  "calls take numba's slow dispatch (about 1 ms per chunk)", file=sys.stderr)
        driver = importlib.import_module(f"{_OTHER}.driver")
        loop = importlib.import_module(f"{_OTHER}.loop")
        return types.SimpleNamespace(run_compiled=driver.run_compiled, FINISHED=loop.FINISHED)
    spec = importlib.util.spec_from_file_location("vbi3d.solve._kernel_other", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # (numba's cache pickles the module name)
    spec.loader.exec_module(mod)
    if mod.run_compiled.__module__ != spec.name:  # (a kernel.py over the compiled/ package)
        raise SystemExit(f"chunk_min: {path} imports its loop from vbi3d/solve/compiled/, so "
                         "it is the tree's loop: pass that revision's vbi3d/solve folder")
    return mod


def _system(args):
    from vbi3d.scenario import Scenario
    from vbi3d.solve.system import build_system

    if args.scenario:
        sc = Scenario.from_file(args.scenario)
        return build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    sys.path.insert(0, str(Path(__file__).parent))
    import perf_ref

    from vbi3d.vehicle.train import Train

    sc = Scenario.from_dict(perf_ref.scenario(args.cars, args.modes, args.lateral_contact),
                            source="perf_ref")
    run = sc.runs[0]
    car = run.train.units[0]
    train = Train(f"{args.cars} x {car.name}", (car,) * args.cars)
    runs = [type(run)(**{**run.__dict__, "train": train})]
    return build_system(sc.bridge, list(sc.tracks), runs, sc.analysis)


def _ring(real, args):
    """The vehicles' velocity ring among a chunk's arguments: the argument ``UD`` of an older
    kernel, or the field ``UD`` of the history structure it is passed in now."""
    names = real.py_func.__code__.co_varnames[:real.py_func.__code__.co_argcount]
    if "UD" in names:
        return args[names.index("UD")]
    return next(a.UD for a in args if "UD" in getattr(a, "_fields", ()))


def _record(mod, system):
    """Run the problem with kernel module mod; return its chunk calls (args, velocity ring)."""
    from vbi3d.solve import engine

    # the module whose run_compiled calls the loop (the kernel file itself, or its driver)
    home = sys.modules[mod.run_compiled.__module__]
    real, calls = home._kernel, []

    def recording(*args):
        ring = _ring(real, args).copy()  # as the chunk found it
        out = real(*args)
        if out[0] != mod.FINISHED:
            raise SystemExit("chunk_min: a chunk ended on a contact change or a failure; "
                             "only runs without one can be replayed")
        calls.append((args, ring))
        return out

    home._kernel = recording
    history = engine._start(system)
    history.r = np.zeros_like(history.P)  # (older kernels also kept r)
    try:
        mod.run_compiled(system, history)
    finally:
        home._kernel = real
    return real, calls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="the other version to compare with: a vbi3d/solve "
                    "folder, or a kernel.py that holds the whole loop")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scenario", help="a scenario file instead of perf_ref")
    ap.add_argument("--cars", type=int, default=20)
    ap.add_argument("--modes", type=int, default=100)
    ap.add_argument("--lateral-contact", choices=("creep", "spring"), default="creep")
    args = ap.parse_args()

    from vbi3d.solve import kernel

    system = _system(args)
    kernels = {"tree": _record(kernel, system), str(args.other): _record(_load(args.other),
                                                                         system)}
    n = min(len(calls) for _, calls in kernels.values())
    total = dict.fromkeys(kernels, 0.0)
    for i in range(n):
        best = dict.fromkeys(kernels, float("inf"))
        for _ in range(args.repeats):
            for name, (real, calls) in kernels.items():
                chunk_args, ring = calls[i]
                _ring(real, chunk_args)[:] = ring
                t0 = time.perf_counter()
                real(*chunk_args)
                best[name] = min(best[name], time.perf_counter() - t0)
        for name in total:
            total[name] += best[name]
    a, b = total.values()
    print(f"chunk-min over {n} chunks: tree {a:.4f} s, {args.other} {b:.4f} s, "
          f"ratio tree / other {a / b:.3f}")


if __name__ == "__main__":
    main()
