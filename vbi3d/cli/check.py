"""``vbi3d check RESULTS.h5``: the verdict first, then one row per check.

Prints PASS / FAIL, then value, limit, utilisation, result and where for every check, the
checks that cannot be evaluated from the file with the reason, and each row's source (standard
and clause) and notes.  Display units mm, kN, mrad; ``--json`` gives SI.  Exit status 0 when
every evaluated check passes, 1 when one fails (or the run did not finish), 2 on bad input.
"""

from __future__ import annotations

import json

import numpy as np

from vbi3d.cli.inputs import load_result


def register(sub) -> None:
    from vbi3d.post.checks import COMFORT_LEVELS, DECK_ACCELERATION_LIMITS

    p = sub.add_parser(
        "check",
        help="check a result against the deck, comfort and running-safety limits",
        description="Check RESULTS.h5 against EN 1990 Annex A2 (deck acceleration, twist, "
                    "deflection, lateral frequency; passenger comfort), Sperling and EN 12299, "
                    "and running safety (Nadal Y/Q, Prud'homme sum Y, dQ/Q0, wheel lift); see "
                    "docs/checks.md.  A check the file cannot evaluate is listed as not "
                    "evaluated with the reason.  Exit status: 0 every evaluated check passes, "
                    "1 a check fails, 2 bad input.",
    )
    p.add_argument("results", help="results file written by 'vbi3d run' (HDF5)")
    p.add_argument("--json", action="store_true", help="print the checks as JSON (SI units)")
    p.add_argument("--track-type", choices=tuple(DECK_ACCELERATION_LIMITS), default="ballasted",
                   help="deck acceleration limit: ballasted 3.5 m/s2, direct 5 m/s2 (default "
                        "ballasted)")
    p.add_argument("--acceleration-method", choices=("modes", "lowpass"), default="modes",
                   help="frequencies above f_max = max(30 Hz, 1.5 f0, f3) of each member: "
                        "'modes' keeps the modes up to f_max at full amplitude (default), "
                        "'lowpass' low-passes every mode at f_max")
    p.add_argument("--comfort-level", choices=tuple(COMFORT_LEVELS), default="very good",
                   help="EN 1990 A2 Table A2.9 level for the car-body acceleration")
    p.add_argument("--speed-kmh", type=float, default=None,
                   help="line speed for the twist and horizontal-deformation limits [km/h] "
                        "(default: the run's train speed)")
    p.add_argument("--window-m", type=float, default=None,
                   help="sliding mean over this length of track for Y/Q, dQ/Q0 and sum Y "
                        "[m]; default: the 2 m means of EN 14363 / UIC 518 for Y/Q and "
                        "Prud'homme's (sum Y)_2m, the instantaneous peak of dQ/Q0")
    p.add_argument("--flange-angle-deg", type=float, default=70.0,
                   help="flange contact angle for Nadal's Y/Q limit [deg] (default 70)")
    p.add_argument("--friction", type=float, default=0.36,
                   help="wheel-rail friction coefficient for Nadal's Y/Q limit (default 0.36)")
    p.add_argument("--members-m", type=str, default=None,
                   help="member edges along the deck [m], comma-separated (default: the "
                        "scenario's simply supported spans, or one continuous member)")
    p.add_argument("--alpha", type=float, default=1.0,
                   help="classified vertical load factor alpha for LM71 x Phi x alpha "
                        "(EN 1991-2 6.3.2; default 1)")
    p.add_argument("--maintenance", choices=("standard", "careful"), default="standard",
                   help="track maintenance for Phi (EN 1991-2 6.4.5.2): standard Phi_3 "
                        "(default), careful Phi_2")
    p.add_argument("--l-over-delta", type=float, default=None,
                   help="L/delta read from EN 1990 Figure A2.3 for the span and speed: "
                        "evaluates the deflection criterion of passenger comfort")
    p.add_argument("--end-rotation-limit", type=float, default=None,
                   help="deck end rotation limit [rad] (EN 1991-2 6.5.4): evaluates the "
                        "end rotation under LM71 x Phi")
    p.add_argument("--lateral-load", type=float, default=None, metavar="N_PER_M",
                   help="uniform horizontal load along the deck [N/m] (wind on deck and train, "
                        "centrifugal force) added to the nosing force of EN 1991-2 6.5.2 for "
                        "the horizontal deformation (EN 1990 A2.4.4.2.4); default: nosing only")
    p.add_argument("--horizontal-decks", choices=("single", "multi"), default="single",
                   help="radius limit of EN 1990 Table A2.8 for a single deck (default) or a "
                        "multi-deck bridge")
    p.set_defaults(func=_check)


def _positive(name, value):
    from vbi3d.config import InputError

    if value is not None and not 0 < value < float("inf"):
        raise InputError(name, "", f"expected a positive finite number, got {value}")


def _check(args) -> int:
    from vbi3d.config import InputError
    from vbi3d.post.checks import check_result

    result = load_result(args.results)
    for name in ("speed_kmh", "window_m", "alpha", "l_over_delta", "end_rotation_limit",
                 "friction"):
        _positive("--" + name.replace("_", "-"), getattr(args, name))
    if not 0 < args.flange_angle_deg < 90:
        raise InputError("--flange-angle-deg", "", "expected an angle between 0 and 90 deg, "
                         f"got {args.flange_angle_deg}")
    if args.lateral_load is not None and not 0 <= args.lateral_load < float("inf"):
        raise InputError("--lateral-load", "", "expected a line load >= 0 [N/m], got "
                         f"{args.lateral_load}")
    members = None
    if args.members_m:
        try:
            members = [float(v) for v in args.members_m.split(",")]
        except ValueError:
            members = []
        if len(members) < 2 or any(np.diff(members) <= 0):
            raise InputError("--members-m", "", "expected two or more increasing positions "
                             f"[m], comma-separated, got {args.members_m!r}")
    table = check_result(result, track_type=args.track_type, comfort_level=args.comfort_level,
                         speed_kmh=args.speed_kmh, window_m=args.window_m,
                         flange_angle_deg=args.flange_angle_deg, friction=args.friction,
                         acceleration_method=args.acceleration_method, members_m=members,
                         alpha=args.alpha, maintenance=args.maintenance,
                         l_over_delta=args.l_over_delta,
                         end_rotation_limit=args.end_rotation_limit,
                         lateral_load_N_per_m=args.lateral_load,
                         horizontal_decks=args.horizontal_decks)
    if args.json:
        print(json.dumps(table.to_dict(), indent=1))
    else:
        print(f"checks of {args.results}")
        print(table.format())
    return 0 if table.passed else 1
