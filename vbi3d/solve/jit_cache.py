"""Numba's on-disk cache of the compiled loops, kept in step with their sources.

Numba checks a cached function against the file that defines it only: the step loop
``compiled/loop.py`` compiles into itself the helpers of its sibling modules in
``compiled/`` and the contact law of ``contact_law.py``, so after an edit of one of those
files alone its cached copy would go on running the old code.  The loops' modules are
therefore stamped together: when the text of any of them differs from the stamp in a cache
directory, the cache entries of all of them there are removed before anything loads, and the
next run compiles afresh (as after an install or an upgrade).  Numba keeps one cache
directory per source folder (``solve/`` and ``solve/compiled/``): each has its own stamp.

A wheel built by ``pip install .`` carries the loops compiled, in the ``__pycache__`` folders
next to the modules (``_build/backend.py``).  Where those folders are read-only (a package
installed by another user), numba caches in the user's folder instead: the entries there are
then taken from the installed folder when its stamp is current, so the first run does not
compile.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

__all__ = ["drop_stale_entries", "MODULES"]

_HERE = Path(__file__).resolve().parent

MODULES = ("kernel", "track_kernel", "contact_law") + tuple(
    f"compiled/{p.stem}" for p in sorted((_HERE / "compiled").glob("*.py"))
    if p.stem != "__init__")
"""The modules (paths in vbi3d/solve/, no suffix) whose compiled functions call one another:
every module of ``compiled/`` is one."""

_NAMES = {m.rpartition("/")[2] for m in MODULES}  # numba names a cache entry by file stem

_STAMP = "vbi3d-loops.sha256"
_DONE: list[str] = []


def _sources_digest() -> str:
    h = hashlib.sha256()
    for name in MODULES:
        h.update(name.encode())
        h.update((_HERE / f"{name}.py").read_bytes())
    return h.hexdigest()


def _entries(folder: Path) -> list[Path]:
    return [f for f in folder.iterdir()
            if f.suffix in (".nbi", ".nbc") and f.name.split(".")[0] in _NAMES]


def _current(folder: Path, digest: str) -> bool:
    stamp = folder / _STAMP
    return stamp.is_file() and stamp.read_text().strip() == digest


def drop_stale_entries(cache_path: str, installed: str | None = None) -> bool:
    """Remove the loops' cache entries in ``cache_path`` (numba's cache directory of
    ``solve/`` or of ``solve/compiled/``) when their sources changed since they were cached;
    True when some were removed.  ``installed``: the ``__pycache__`` folder next to those
    sources; when it is not ``cache_path`` and its entries are current, they replace the
    stale ones.  Once per process; any failure (a read-only or vanished directory) leaves the
    cache as it is: numba then compiles or loads as it would have."""
    if cache_path in _DONE:
        return False
    _DONE.append(cache_path)
    try:
        folder = Path(cache_path)
        digest = _sources_digest()
        if _current(folder, digest):
            return False
        removed = False
        if folder.is_dir():
            for f in _entries(folder):
                f.unlink(missing_ok=True)
                removed = True
        folder.mkdir(parents=True, exist_ok=True)
        source = Path(installed) if installed else None
        if source is not None and source.resolve() != folder.resolve() and source.is_dir() \
                and _current(source, digest):
            for f in _entries(source):
                shutil.copy2(f, folder / f.name)
        (folder / _STAMP).write_text(digest + "\n")
        return removed
    except OSError:
        return False
