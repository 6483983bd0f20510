"""``vbi3d hslm SCENARIO.toml --speeds 150:420:10 -o STUDY/``: the HSLM-A envelope study.

Prints the verdict table of the envelope's checks first, then the governing train and speed of
each quantity.  Exit status 0 when every check passes, 1 when one fails or the study is
incomplete (a failed case, nothing evaluated), 2 on bad input, 130 / 143 when interrupted.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def register(sub) -> None:
    from vbi3d.post.deck import DECK_ACCELERATION_LIMITS
    from vbi3d.post.hslm import TRAINS

    p = sub.add_parser(
        "hslm",
        help="sweep the HSLM-A universal trains over speeds and check their envelope",
        description=(
            "Run the universal trains HSLM-A1..A10 of EN 1991-2 (6.4.6.1.1, Annex E) as moving "
            "loads over SCENARIO's bridge, on the track and in the direction of its first "
            "train, at every speed: one resumable sweep per train in STUDY/A1/ ... (running "
            "the same command again computes only the missing cases). Writes "
            "STUDY/hslm_envelope.csv (per speed the largest value over the trains and the "
            "train that gives it) and STUDY/hslm_summary.json, and checks the envelope: deck "
            "acceleration (EN 1990 A2.4.4.2.1) and the dynamic effect against Phi x LM71 "
            "(EN 1991-2 6.4.6.5 (3))."
        ),
    )
    p.add_argument("scenario", help="scenario file (TOML): bridge, tracks and analysis")
    p.add_argument("--speeds", required=True,
                   help="train speeds [km/h]: start:stop:step (stop included), or a comma list")
    p.add_argument("-o", "--output", help="study folder (default: <scenario>_hslm beside it)")
    p.add_argument("--trains", default=",".join(TRAINS),
                   help="universal trains, comma-separated (default all: A1,...,A10)")
    p.add_argument("--track-type", choices=tuple(DECK_ACCELERATION_LIMITS), default="ballasted",
                   help="deck acceleration limit: ballasted 3.5 m/s2, direct 5 m/s2 (default "
                        "ballasted)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes per train's sweep (default: the number of "
                        "cores)")
    p.add_argument("--scheduler", help="address of a dask.distributed scheduler "
                                       "(pip install 'vbi3d[dask]')")
    p.add_argument("--plot", metavar="FILE.png",
                   help="also draw the deck acceleration vs speed of every train, the envelope "
                        "and the limit")
    p.add_argument("--force", action="store_true",
                   help="start a train's sweep again if its folder holds a study of a "
                        "different scenario")
    p.add_argument("--json", action="store_true", help="print the summary as JSON (SI units)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_hslm)


def _hslm(args) -> int:
    from vbi3d.cli.sweep import interrupted, study_inputs
    from vbi3d.config import InputError
    from vbi3d.post.hslm import format_governing, hslm_study, hslm_trains, plot_hslm

    try:
        trains = hslm_trains(args.trains)
    except InputError as exc:
        raise InputError("", "--trains", str(exc).removeprefix("[trains] ")) from None
    if args.plot is not None and Path(args.plot).suffix.lower() != ".png":
        raise InputError("", "--plot", f"expected a .png file name, got {args.plot!r}")
    speeds, folder, sc = study_inputs(args, "_hslm")
    try:
        study = hslm_study(sc, speeds, folder, trains=trains, track_type=args.track_type,
                           workers=args.workers, scheduler=args.scheduler,
                           progress=not (args.quiet or args.json), force=args.force)
    except KeyboardInterrupt as exc:
        return interrupted(exc, f"{folder}/A*/cases")
    except ImportError as exc:
        print(f"vbi3d: error: {exc}", file=sys.stderr)
        return 2
    if args.plot:
        plot_hslm(study, args.plot)
    if args.json:
        print(json.dumps(study.summary, indent=1))
    else:
        print(study.table.format())
        print("\ngoverning train per quantity (the largest over trains and speeds)")
        print(format_governing(study))
        print(f"\nHSLM-A study of {args.scenario}: {len(trains)} trains, "
              f"{len(study.envelope)} speeds; envelope: {folder / 'hslm_envelope.csv'}; summary: "
              f"{folder / 'hslm_summary.json'}" + (f"; plot: {args.plot}" if args.plot else ""))
    for train, msg in study.errors.items():
        print(f"vbi3d: HSLM-{train}: {msg}", file=sys.stderr)
    return 0 if study.table.passed else 1
