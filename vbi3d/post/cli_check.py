"""``vbi3d check RESULTS.h5 [--json] [--track-type ballasted|direct]``.

Prints a pass/fail table with margins (display units mm and kN; ``--json`` gives SI).  Exit
status 0 when every check passes, 1 when one fails (or the run did not finish), 2 on bad input.
"""

from __future__ import annotations

import json


def register(sub) -> None:
    from vbi3d.post.checks import COMFORT_LEVELS, DECK_ACCELERATION_LIMITS

    p = sub.add_parser(
        "check",
        help="check a result against the deck, comfort and running-safety limits",
        description="Check RESULTS.h5 against EN 1990 A2 deck limits, passenger comfort "
                    "(EN 1990 A2, Sperling, EN 12299) and running safety (Nadal, dQ/Q0, "
                    "Prud'homme, wheel lift); see docs/checks.md.  Exit status: 0 all pass, "
                    "1 a check fails, 2 bad input.",
    )
    p.add_argument("results", help="results file written by 'vbi3d run' (HDF5)")
    p.add_argument("--json", action="store_true", help="print the checks as JSON (SI units)")
    p.add_argument("--track-type", choices=tuple(DECK_ACCELERATION_LIMITS), default="ballasted",
                   help="deck acceleration limit: ballasted 3.5 m/s2, direct 5 m/s2 (default "
                        "ballasted)")
    p.add_argument("--comfort-level", choices=tuple(COMFORT_LEVELS), default="very good",
                   help="EN 1990 A2 Table A2.9 level for the car-body acceleration")
    p.add_argument("--speed-kmh", type=float, default=None,
                   help="line speed for the twist limit [km/h] (default: the run's train speed)")
    p.add_argument("--window-m", type=float, default=None,
                   help="sliding mean over this length of track for Y/Q, dQ/Q0 and sum Y "
                        "[m] (UIC 518: 2); default: instantaneous peaks of Y/Q and dQ/Q0, "
                        "the 2 m mean that defines Prud'homme's (sum Y)_2m")
    p.set_defaults(func=_check)


def _check(args) -> int:
    from vbi3d.config import InputError
    from vbi3d.post.checks import check_result
    from vbi3d.solve.result import load

    try:
        result = load(args.results)
    except InputError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(args.results, "", f"not a vbi3d results file ({exc})") from None
    if "time" not in result.data or "bridge" not in result.data:
        raise InputError(args.results, "", "not a vbi3d results file (no 'time' or 'bridge' "
                                           "group); write one with 'vbi3d run'")
    if args.speed_kmh is not None and not args.speed_kmh > 0:
        raise InputError("--speed-kmh", "", f"expected a positive speed, got {args.speed_kmh}")
    if args.window_m is not None and not args.window_m > 0:
        raise InputError("--window-m", "", f"expected a positive length, got {args.window_m}")
    table = check_result(result, track_type=args.track_type, comfort_level=args.comfort_level,
                         speed_kmh=args.speed_kmh, window_m=args.window_m)
    if args.json:
        print(json.dumps(table.to_dict(), indent=1))
    else:
        print(f"checks of {args.results}")
        print(table.format())
    return 0 if table.passed else 1
