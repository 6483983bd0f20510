"""The ``vbi3d`` command line: the one place that parses arguments, prints and sets exit codes.

Each sub-command is a module of this package that defines ``register(subparsers)``; it reads
its arguments, calls the domain packages' functions (``bridge``, ``vehicle``, ``track``,
``solve``, ``post``), which know no terminal, and prints what they return.  This file only
collects the commands and turns exceptions into exit codes.

Exit status: 0 done; 1 a run that stopped (no convergence, divergence); 2 bad input, printed as
one line naming the file, the table and key (or the argument) and what was expected; 3 a bug
inside vbi3d, one line saying so (the traceback with ``--debug``, anywhere on the line, or with
the environment variable ``VBI3D_DEBUG=1``); 130 interrupted.  Warnings about valid but absurd
input are one line each, ``vbi3d: warning: ...``.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
import warnings

from vbi3d.cli import (
    check,
    compare,
    compile,
    export,
    hslm,
    keys,
    models,
    modes,
    plot,
    report,
    run,
    sweep,
    track,
    tracks,
    view,
)
from vbi3d.config import InputError
from vbi3d.version import __version__

EXIT_STOPPED, EXIT_INPUT, EXIT_BUG, EXIT_INTERRUPTED = 1, 2, 3, 130
REPORT = ("this is a bug in vbi3d, not in the input: please report it on the vbi3d issue "
          "tracker with the command and the output of the same command with --debug")

# The commands, in the order --help lists them.
COMMANDS = (run, modes, models, track, tracks, sweep, hslm, check, plot, compare, report, view, export,
            keys, compile)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vbi3d",
        description="3D dynamics of railway trains crossing bridges (all units SI).",
    )
    parser.add_argument("--version", action="version", version=f"vbi3d {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an internal error (also after COMMAND)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in COMMANDS:
        command.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("VBI3D_DEBUG", "") not in ("", "0")
    argv = [a for a in argv if a != "--debug"]
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 1
    output = getattr(args, "output", None)
    if output is not None and not str(output).strip():  # `-o ""`: not "the default place"
        return _error("-o/--output is empty: give a file or folder name, or leave -o out for "
                      "the default", EXIT_INPUT)
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warning
        try:
            return int(args.func(args) or 0)
        except InputError as exc:
            return _error(str(exc), EXIT_INPUT)
        except KeyboardInterrupt:
            print("vbi3d: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # e.g. `vbi3d models | head`
            sys.stderr.close()
            return 0
        except MemoryError:
            return _error("not enough memory for this run; `vbi3d run` estimates the memory a "
                          "scenario needs before it starts: see docs/scenario.md, 'Size of a "
                          "run'", EXIT_INPUT, debug)
        except UnicodeError as exc:
            return _error(f"a file is not UTF-8 text ({exc.reason})", EXIT_INPUT, debug)
        except OSError as exc:
            if exc.filename is None:
                return _bug(exc, debug)
            return _error(f"{exc.filename}: {exc.strerror or exc}", EXIT_INPUT, debug)
        except Exception as exc:  # noqa: BLE001 - the one place that reports bugs
            return _bug(exc, debug)


def _error(message: str, status: int, debug: bool = False) -> int:
    if debug:
        traceback.print_exc()
    print(f"vbi3d: error: {message}", file=sys.stderr)
    return status


def _bug(exc: BaseException, debug: bool) -> int:
    if debug:
        traceback.print_exc()
    frames = traceback.extract_tb(exc.__traceback__)
    own = [f for f in frames if "/vbi3d/" in f.filename.replace(os.sep, "/")]
    where = own[-1] if own else (frames[-1] if frames else None)
    at = ""
    if where is not None:
        path = where.filename.replace(os.sep, "/")
        at = f" at {path[path.rfind('/vbi3d/') + 1:]}:{where.lineno}"
    first = str(exc).splitlines()[0] if str(exc) else ""
    print(f"vbi3d: internal error: {type(exc).__name__}{': ' + first if first else ''}{at}; "
          f"{REPORT}", file=sys.stderr)
    return EXIT_BUG


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    text = " ".join(str(message).split())
    print(f"vbi3d: warning: {text}", file=sys.stderr if file is None else file)

