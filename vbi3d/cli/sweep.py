"""``vbi3d sweep SCENARIO.toml --speeds 100:400:5 -o STUDY/``: a resumable speed sweep."""

from __future__ import annotations

import sys
import time
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a scenario over speeds (and irregularity seeds); resumable",
        description=(
            "Run SCENARIO.toml at every speed (and seed), in parallel, saving each case as it "
            "finishes in STUDY/cases/. Running the same command again resumes: only missing "
            "cases are computed. Writes STUDY/envelope.csv and .h5 (one row per case) and, "
            "with --seeds, STUDY/stats.csv and .h5 (mean and percentile per speed)."
        ),
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--speeds", required=True,
                   help="train speeds [km/h]: start:stop:step (stop included), or a comma list")
    p.add_argument("-o", "--output", help="study folder (default: <scenario>_sweep beside it); "
                                          "one sweep at a time per folder")
    p.add_argument("--seeds", help="irregularity seeds, e.g. 1:20 or 1,2,3 (overrides "
                                   "[irregularity].seed)")
    p.add_argument("--percentile", type=float, default=95.0,
                   help="percentile of the seed statistics [%%] (default 95)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", help="address of a dask.distributed scheduler "
                                       "(pip install 'vbi3d[dask]')")
    p.add_argument("--keep-histories", action="store_true",
                   help="also keep every case's time histories (STUDY/cases/<case>.h5)")
    p.add_argument("--force", action="store_true",
                   help="start again if STUDY holds a study of a different scenario (its cases "
                        "are moved to STUDY/superseded-<hash>/)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no table")
    p.set_defaults(func=_sweep)


def study_inputs(args, suffix: str):
    """(speeds, study folder, scenario) of a study command, every argument and the scenario
    checked before any case runs; the folder defaults to ``<scenario><suffix>`` beside it."""
    from vbi3d.config import InputError
    from vbi3d.post.sweep import parse_values
    from vbi3d.scenario import Scenario
    from vbi3d.solve.output import check_folder

    speeds = parse_values(args.speeds, what="--speeds")
    if args.workers is not None and args.workers < 1:
        raise InputError("", "--workers", f"expected a number >= 1, got {args.workers}")
    folder = Path(args.output) if args.output else Path(args.scenario).with_name(
        Path(args.scenario).stem + suffix)
    if Path(args.scenario).is_file():
        check_folder(folder, what="study folder")  # before any work
    return speeds, folder, Scenario.from_file(args.scenario)


def interrupted(exc: KeyboardInterrupt, cases: str) -> int:
    """Say where a stopped study's finished cases are; the exit status (143 SIGTERM, 130)."""
    from vbi3d.post.sweep import Terminated

    how = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
    print(f"vbi3d: {how}; finished cases are saved in {cases}: run the same command again "
          "to compute only the missing ones", file=sys.stderr)
    return 143 if isinstance(exc, Terminated) else 130


def _sweep(args) -> int:
    from vbi3d.config import InputError
    from vbi3d.post.sweep import SweepError, parse_values, sweep

    seeds = parse_values(args.seeds, integer=True, what="--seeds") if args.seeds else None
    if not 0.0 <= args.percentile <= 100.0:
        raise InputError("", "--percentile", f"expected 0-100, got {args.percentile}")
    speeds, folder, sc = study_inputs(args, "_sweep")
    t0 = time.perf_counter()
    try:
        env = sweep(sc, speeds, seeds, folder=folder, workers=args.workers,
                    scheduler=args.scheduler, percentile=args.percentile,
                    keep_histories=args.keep_histories, force=args.force,
                    progress=not args.quiet)
    except KeyboardInterrupt as exc:
        return interrupted(exc, f"{folder}/cases")
    except SweepError as exc:
        print(f"vbi3d: {exc}", file=sys.stderr)
        return 1
    except ImportError as exc:
        print(f"vbi3d: error: {exc}", file=sys.stderr)
        return 2
    if not args.quiet:
        print(format_envelope(env, time.perf_counter() - t0, folder))
    return 0


def format_envelope(env, wall: float, folder: Path) -> str:
    """The peak of each section's deflection and acceleration, and where the files are."""
    lines = [f"{len(env)} cases in {folder} ({wall:.1f} s wall)"]
    static = env.attrs.get("static", {})
    head = (f"{'section':<12} {'static uz [mm]':>14} {'max uz [mm]':>12} {'at [km/h]':>10} "
            f"{'DAF':>6} {'max az [m/s2]':>14} {'at [km/h]':>10}")
    lines += ["", head]
    for name, st in static.items():
        uz, az = f"{name}.max_down_uz_m", f"{name}.max_abs_az_m_s2"
        if uz not in env:
            continue
        pu, pa = env.peak(uz), env.peak(az)
        lines.append(f"{name:<12} {1e3 * st['uz_m']:14.3f} {1e3 * pu[uz]:12.3f} "
                     f"{pu['speed_kmh']:10.1f} {pu[f'{name}.daf_1']:6.3f} {pa[az]:14.3f} "
                     f"{pa['speed_kmh']:10.1f}")
    if "min_wheel_load_ratio_1" in env:
        import numpy as np

        r = env["min_wheel_load_ratio_1"]
        if np.isfinite(r).any():
            i = int(np.nanargmin(r))
            lines.append(f"\nminimum wheel-load ratio Q/Q0: {r[i]:.3f} at "
                         f"{env['speed_kmh'][i]:.1f} km/h")
    lines.append(f"\nenvelope: {folder / 'envelope.csv'} (and envelope.h5)")
    if env.stats is not None:
        lines.append(f"seed statistics: {folder / 'stats.csv'} (and stats.h5)")
    return "\n".join(lines)
