"""A study of the reference problem: perf_ref over many speeds and irregularity seeds.

perf_ref (``perf_ref.py``: 20 cars x 27 DOFs, ten 32 m spans, 100 modes, FRA class 6
irregularities) as a ``vbi3d.post.sweep`` study:

* ``speeds``: 61 speeds, 200 to 350 km/h by 2.5 km/h, one irregularity seed;
* ``seeds``: 20 seeds at each of 5 speeds (100 cases);

each on ``--workers`` local worker processes and, if ``dask.distributed`` imports, on a
``LocalCluster`` of as many one-thread workers.  Printed: the wall time of each sweep (the
whole ``sweep()`` call: workers started, every case run, written and tabulated) and its cases
per second, and the mean CPU time of a case in its worker (``worker.cpu_s`` of its record: on
a machine shared with other jobs, workers / that is the rate on free cores); and where one
case's time goes (scenario for the speed, coupled system, stepping, result arrays,
post-processing: summary and checks, writing its JSON record and, for comparison, its HDF5
time histories), CPU time in this process on one thread per BLAS and OpenMP pool (as in a
worker), fastest of three.

    python benchmarks/study.py [--workers 2] [--only speeds seeds split] [--no-dask]
                               [--speeds 200:350:2.5] [--seeds 20] [--folder DIR]
                               [--contact-model nonlinear|linear]

The last line is one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import perf_ref  # noqa: E402  (the reference problem's scenario)

SEED_SPEEDS = [200.0, 250.0, 300.0, 325.0, 350.0]


def study_scenario(folder: Path, cars: int = 20, contact_model: str = "nonlinear") -> dict:
    """perf_ref's scenario with its train of ``cars`` identical cars as a train file, on the
    model's default (nonlinear) wheel-rail contact or the one linearised at the static load."""
    train = folder / "perf_ref_train.toml"
    unit = '\n[[units]]\nvehicle = "ktx-power-car"\n'
    if contact_model != "nonlinear":
        unit += f'[units.parameters]\ncontact_model = "{contact_model}"\n'
    train.write_text(f'name = "{cars} x ktx-power-car"\n' + unit * cars)
    data = perf_ref.scenario(cars, 100)
    data["train"][0].pop("parameters", None)  # creep: the model's default lateral contact
    data["train"][0]["model"] = str(train)
    return data


def _timed_sweep(data, speeds, seeds, folder, **kw) -> tuple[float, float]:
    """Wall time of the sweep [s] and the mean CPU time of a case in its worker [s]."""
    from vbi3d.post.sweep import sweep

    t0 = time.perf_counter()
    sweep(data, speeds, seeds, folder=folder, force=True, **kw)
    wall = time.perf_counter() - t0
    cpu = [json.loads(f.read_text())["worker"].get("cpu_s", np.nan)
           for f in Path(folder, "cases").glob("*.json")]
    return wall, float(np.nanmean(cpu))


def split(data, repeat: int = 3) -> dict:
    """Where one case's time goes [s], fastest of ``repeat``, in this process, with one thread
    in every BLAS and OpenMP pool as in a sweep's worker (the CPU time of more threads would
    count them all); the process stays so."""
    from vbi3d.post.sweep import _one_thread

    _one_thread()
    from vbi3d.post.checks import check_result
    from vbi3d.scenario import Scenario
    from vbi3d.solve.engine import integrate
    from vbi3d.solve.result import build_result
    from vbi3d.solve.system import build_system

    base = Scenario.from_dict(data, source="study")
    integrate(build_system(base.bridge, list(base.tracks), list(base.runs), base.analysis))
    best: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        clock = time.process_time
        for _ in range(repeat):
            t = [clock()]
            sc = base.with_speed(300.0)
            t.append(clock())
            system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
            t.append(clock())
            raw = integrate(system)
            t.append(clock())
            result = build_result(system, raw, sc)
            t.append(clock())
            summary = result.summary()
            summary["checks"] = {r.name: [float(r.value), r.unit]
                                 for r in check_result(result).rows}
            t.append(clock())
            Path(tmp, "case.json").write_text(json.dumps(summary, default=float))
            t.append(clock())
            result.to_hdf5(Path(tmp, "case.h5"))
            t.append(clock())
            names = ("scenario", "system", "stepping", "result", "post", "json", "hdf5")
            for name, a, b in zip(names, t[:-1], t[1:], strict=True):
                best[name] = min(best.get(name, np.inf), b - a)
    return {k: round(v, 4) for k, v in best.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--speeds", default="200:350:2.5", help="first:last:step [km/h]")
    ap.add_argument("--seeds", type=int, default=20, help="seeds per speed of the seed study")
    ap.add_argument("--only", nargs="+", choices=("speeds", "seeds", "split"),
                    default=["speeds", "seeds", "split"])
    ap.add_argument("--no-dask", action="store_true", help="local workers only")
    ap.add_argument("--contact-model", choices=("nonlinear", "linear"), default="nonlinear",
                    help="the wheels' contact (default nonlinear, the model default; linear: "
                         "linearised at the static load)")
    ap.add_argument("--folder", help="keep the study folders here (default: a temporary one)")
    args = ap.parse_args()

    from vbi3d.post.sweep import parse_values

    speeds = parse_values(args.speeds)
    cluster = None
    if not args.no_dask:
        try:
            from dask.distributed import LocalCluster
        except ImportError:
            print("dask.distributed does not import: local workers only "
                  "(pip install 'vbi3d[dask]')")
        else:
            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                   processes=True, dashboard_address=None)
    report: dict = {"workers": args.workers, "contact_model": args.contact_model}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(args.folder or tmp)
        root.mkdir(parents=True, exist_ok=True)
        data = study_scenario(root, contact_model=args.contact_model)
        studies = {"speeds": (speeds, None), "seeds": (SEED_SPEEDS, range(1, args.seeds + 1))}
        for name in ("speeds", "seeds"):
            if name not in args.only:
                continue
            v, s = studies[name]
            n = len(v) * (1 if s is None else len(s))
            where = {"local": {"workers": args.workers}}
            if cluster is not None:
                where["dask"] = {"scheduler": cluster.scheduler_address}
            for label, kw in where.items():
                wall, cpu = _timed_sweep(data, v, s, root / f"{name}-{label}", **kw)
                report[f"{name}_{label}"] = {"cases": n, "wall_s": round(wall, 2),
                                             "cases_per_s": round(n / wall, 3),
                                             "case_cpu_s": round(cpu, 3)}
                print(f"{name:6s} study, {n:3d} cases, {label:5s}: {wall:7.1f} s wall, "
                      f"{n / wall:5.2f} cases/s; a case {cpu:.2f} s of CPU in its worker "
                      f"({args.workers / cpu:.2f} cases/s on {args.workers} free cores)")
        if "split" in args.only:
            parts = split(data)
            total = sum(v for k, v in parts.items() if k != "hdf5")
            report["split_s"] = parts
            print("one case [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in parts.items())
                  + f"; total without hdf5 {total:.3f}, stepping "
                    f"{parts['stepping'] / total:.0%} of it")
    if cluster is not None:
        cluster.close()
    print(json.dumps(report))


if __name__ == "__main__":
    main()
