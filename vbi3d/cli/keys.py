"""``vbi3d keys [TABLE]``: the reference of every input key and file layout (``docs/schema.md``)
from the schema."""

from __future__ import annotations

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``keys`` sub-command to the ``vbi3d`` parser."""
    p = subparsers.add_parser(
        "keys", help="every input key with its type, unit, default and bounds",
        description="Print the reference of the input keys (Markdown), written from the schema "
                    "the readers check their tables against. TABLE keeps the tables whose "
                    "schema path starts with it, e.g. 'scenario:bridge', 'structure:', "
                    "'parameters.car15'; a path without a file kind is a scenario table "
                    "('analysis', 'train[]'). The layouts of the other files: 'results' (the "
                    "HDF5 of 'vbi3d run'), 'study' (a study folder: 'study.case', "
                    "'study.envelope'), 'modes' (mode files: 'modes.csv', 'modes.npz', "
                    "'modes.uff', 'modes.meshio').")
    p.add_argument("table", nargs="?", help="schema path (prefix) of the tables to print")
    p.set_defaults(func=_keys)


def _keys(args) -> int:
    import vbi3d.vehicle.templates  # noqa: F401 - registers the templates' parameter tables
    from vbi3d import schema
    from vbi3d.config import InputError, did_you_mean

    only = args.table
    if (only is not None and ":" not in only and not only.startswith("parameters.")
            and not schema.schema_files.file_kinds(only)):
        only = f"scenario:{only}"
    text = schema.markdown(only)
    if only is not None and "|" not in text:
        known = list(schema.tables()) + list(schema.schema_files.FILES)
        hint = (did_you_mean(args.table, list(schema.schema_files.FILES))
                or did_you_mean(only, [k for k in known if k.split(":")[0] == only.split(":")[0]]))
        raise InputError("", "", f"argument TABLE: no table {args.table!r} in the schema{hint} "
                                 f"(tables: {', '.join(known)})")
    print(text, end="")
    return 0
