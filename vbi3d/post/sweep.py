"""Speed sweeps (and seed studies) of a scenario, resumable, on local cores or a Dask cluster.

A study is a folder::

    STUDY/study.json            scenario hash, the scenario, the static response (for the DAF)
    STUDY/cases/v250.0_s1.json  one finished case: its envelope row and its full summary
    STUDY/cases/v250.0_s1.h5    its time histories (only with keep_histories=True)
    STUDY/envelope.csv, .h5     one row per finished case
    STUDY/stats.csv, .h5        mean and percentile over the seeds of each speed (seeds only)
    STUDY/failed/v250.0.txt     the traceback of a case that raised (removed once it succeeds)
    STUDY/sweep.lock            held while a sweep runs: its PID, host, start time and command

Every case is written as soon as it finishes, atomically (temporary file + ``os.replace``), by
the process that drives the sweep; its JSON file is the proof that it is done and is written
last.  One sweep at a time works in a folder: a second one is refused, naming the holder (the
lock is an ``flock`` on ``sweep.lock``, released by the kernel when its holder dies however it
dies, so a lock left by a killed sweep is taken over by the next).  The folder is checked to be
writable before anything is computed; a write that fails later (disk full, quota) stops the
sweep with :class:`~vbi3d.solve.output.OutputError` and keeps the finished cases.

Local workers are forked (spawned outside Linux) with one BLAS/OpenMP thread each, whatever the
environment says (the workers are the parallelism: a second BLAS thread per worker, waiting for
work by spinning, takes the cores from the workers), and end with the sweep however it ends:
Ctrl-C, SIGTERM, or SIGKILL of the sweeping process (a worker exits as soon as its parent is
gone).  Running the same sweep again computes only the cases without a JSON file, so an
interrupted study (Ctrl-C, a killed process, a lost worker) loses nothing finished and counts
nothing twice.  The study remembers a hash of the scenario; a changed scenario is refused unless
``force=True`` (the old cases are then moved to ``STUDY/superseded-<hash>/``).

>>> env = sweep("bridge.toml", [200.0, 250.0, 300.0], folder="study")   # doctest: +SKIP
>>> env.peak("x16m.max_down_uz_m")["speed_kmh"]                          # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import json
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vbi3d.config import InputError
from vbi3d.post.envelope import Envelope, _atomic, envelope_row, seed_statistics, static_response
from vbi3d.schema_files import required
from vbi3d.solve.output import OutputError, cause, check_folder, pid_alive, stale_part

__all__ = ["Case", "StudyInUse", "SweepError", "Terminated", "parse_values", "scenario_hash",
           "sweep"]

FORMAT = "vbi3d-sweep/1"
# what the thread pools of BLAS, OpenMP, numexpr and numba read when they load
_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS",
               "NUMBA_NUM_THREADS")
_PARENT_POLL_S = 0.5  # how often a worker without PR_SET_PDEATHSIG looks for its parent
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class SweepError(RuntimeError):
    """Some cases raised; the others are saved (a second run computes only the missing ones)."""


class StudyInUse(InputError):
    """Another sweep holds the study folder (its PID, host and command are in the message)."""


class Terminated(KeyboardInterrupt):
    """The sweeping process got SIGTERM: handled as Ctrl-C (workers stopped, cases kept)."""


@dataclass(frozen=True)
class Case:
    """One run of a study: a speed [km/h] and, in seed studies, an irregularity seed."""

    speed_kmh: float
    seed: int | None = None

    @property
    def key(self) -> str:
        """File stem: ``v250.0`` or ``v250.0_s1``."""
        v = f"{self.speed_kmh:.6f}".rstrip("0")
        v += "0" if v.endswith(".") else ""
        return f"v{v}" if self.seed is None else f"v{v}_s{self.seed}"


# -- inputs ----------------------------------------------------------------------------------
MAX_VALUES = 10_000
"""Most speeds (or seeds) one range of a sweep may give."""


def parse_values(text: str, *, integer: bool = False, what: str = "--speeds") -> list:
    """``"100:400:5"`` (start:stop:step, stop included), ``"1:20"`` (step 1), ``"100,150,200"``,
    or a mix of these separated by commas."""
    out: list = []
    for item in str(text).split(","):
        item = item.strip()
        if not item:
            continue
        parts = item.split(":")
        try:
            nums = [float(p) for p in parts]
        except ValueError:
            raise InputError("", what, f"expected numbers like 100:400:5 or 100,150, got {item!r}") from None
        if len(nums) == 1:
            values = nums
        elif len(nums) in (2, 3):
            start, stop = nums[0], nums[1]
            step = nums[2] if len(nums) == 3 else 1.0
            if not step > 0 or stop < start:
                raise InputError("", what, f"{item!r}: expected start:stop:step with stop >= start "
                                           "and step > 0")
            n = (stop - start) / step + 1
            if not np.isfinite(n) or n > MAX_VALUES:  # (bounded before the list is built)
                raise InputError("", what, f"{item!r} gives {n:.3g} values; at most "
                                           f"{MAX_VALUES} in a sweep")
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            values = [start + i * step for i in range(n)]
        else:
            raise InputError("", what, f"{item!r}: expected start:stop[:step]")
        for v in values:
            if integer:
                if v != round(v) or v < 0:
                    raise InputError("", what, f"seeds are integers >= 0, got {v:g}")
                v = int(round(v))
            else:
                if not v > 0:
                    raise InputError("", what, f"speeds are > 0 km/h, got {v:g}")
                v = round(v, 6)
            if v not in out:
                out.append(v)
    if not out:
        raise InputError("", what, "no value given")
    return out


def _irregularity_tables(data: dict) -> list[dict]:
    """The scenario's irregularity tables: the shared one first, then each track's own."""
    tables = []
    if isinstance(data.get("irregularity"), dict):
        tables.append(data["irregularity"])
    for t in data.get("track", []) or []:
        if isinstance(t, dict) and isinstance(t.get("irregularity"), dict):
            tables.append(t["irregularity"])
    return tables


def with_seed(data: dict, seed: int, source: str = "<dict>") -> dict:
    """A copy of scenario ``data`` whose irregularities use ``seed``.

    With several tables (the shared ``[irregularity]`` first, then each track's own, in file
    order) table k gets ``seed + k``, so that tracks with their own tables stay independent.
    """
    data = copy.deepcopy(data)
    tables = _irregularity_tables(data)
    random = [t for t in tables if t.get("kind", "none") != "none"]
    if not random:
        raise InputError(source, "irregularity",
                         "--seeds needs a random irregularity: the scenario has no "
                         "[irregularity] table (or only kind = \"none\")")
    for k, t in enumerate(tables):
        t["seed"] = int(seed) + k
    return data


def scenario_hash(scenario, *, seeds: bool = False) -> str:
    """SHA-256 of what decides a case's result, apart from its speed (and seed).

    Covers the scenario's content (every table, with the trains' ``speed_kmh`` removed, and the
    irregularity seeds removed when ``seeds`` is True) and the bridge's frequencies and damping
    (9 significant digits), so that a changed mode file is caught too.
    """
    data = copy.deepcopy(scenario.data)
    for t in data.get("train", []) or []:
        if isinstance(t, dict):
            t.pop("speed_kmh", None)
    if seeds:
        for t in _irregularity_tables(data):
            t.pop("seed", None)
    content = {
        "scenario": data if scenario.data else repr(_speedless(scenario)),
        "frequencies_hz": [float(f"{f:.9g}") for f in np.asarray(scenario.bridge.frequencies)],
        "damping": [float(f"{z:.9g}") for z in np.asarray(scenario.bridge.damping)],
    }
    text = json.dumps(content, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _speedless(sc):
    return (sc.analysis, sc.output, [(r.train.name, r.track, r.direction) for r in sc.runs])


# -- the worker side ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Base:
    """What a worker needs to build any case: the scenario dict and the solved bridge."""

    data: dict
    source: str
    bridge: object
    scenario: object = None  # a Scenario made without a dict (no seeds then)


_WORKER: dict = {}


def _init_worker(base: _Base, parent: int | None = None) -> None:
    """Set up a worker: the study's base and, in a pool's worker process (``parent`` is the
    sweeping process's PID), one BLAS thread, no SIGINT, and an end with the parent."""
    if parent is not None:
        _follow_parent(parent)
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a forked copy of the parent's handler
        if hasattr(signal, "pthread_sigmask"):  # blocked by the parent while it forked
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
        _one_thread()
    if _WORKER.get("base") is not base:  # a forked worker keeps what its parent built
        _WORKER["base"] = base
        _WORKER["scenarios"] = {}


def _follow_parent(parent: int) -> None:
    """End this process when ``parent`` ends, however it ends (SIGKILL included).

    On Linux the kernel sends SIGKILL when the parent dies (``PR_SET_PDEATHSIG``); elsewhere a
    daemon thread polls ``os.getppid()``.  A parent that died before this ran (a kill while the
    pool was starting) is seen at once: the worker was re-parented."""
    watched = False
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            watched = libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) == 0  # 1: PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            watched = False
    if os.getppid() != parent:
        os._exit(1)
    if not watched:
        def watch():
            while os.getppid() == parent:
                time.sleep(_PARENT_POLL_S)
            os._exit(1)

        threading.Thread(target=watch, name="vbi3d-parent-watch", daemon=True).start()


def _one_thread() -> None:
    """One thread in every BLAS and OpenMP pool of this process, whatever the environment,
    and in the results writer's compression (the workers share the cores already)."""
    for k in _THREAD_ENV:
        os.environ[k] = "1"  # for libraries loaded later, and processes started from here
    from threadpoolctl import threadpool_info, threadpool_limits

    from vbi3d.solve import result

    result.COMPRESS_THREADS = 1

    if any(lib.get("num_threads", 1) != 1 for lib in threadpool_info()):
        threadpool_limits(limits=1)  # kept: not a context


def _thread_counts() -> dict:
    """This process's PID, its BLAS/OpenMP threads (threadpoolctl's largest num_threads) and,
    on Linux, its OS threads: the evidence that a worker ran single-threaded."""
    from threadpoolctl import threadpool_info

    info = threadpool_info()
    out = {"pid": os.getpid(), "blas_threads": max((lib.get("num_threads", 1) for lib in info),
                                                   default=1)}
    with contextlib.suppress(OSError):
        out["os_threads"] = len(os.listdir("/proc/self/task"))
    return out


def _case_scenario(base: _Base, seed):
    from vbi3d.scenario import Scenario

    cache = _WORKER.setdefault("scenarios", {})
    hit = cache.get((id(base), seed))
    if hit is not None and hit[0] is base:
        return hit[1]
    if base.scenario is not None:
        sc = base.scenario
    else:
        data = base.data if seed is None else with_seed(base.data, seed, base.source)
        sc = Scenario.from_dict(data, base.source, bridge=base.bridge)
    if len(cache) > 8:
        cache.clear()
    cache[(id(base), seed)] = (base, sc)
    return sc


def _run_case(base: _Base | None, speed_kmh: float, seed, keep: bool):
    """Run one case; returns (summary, dt, result or None, wall time [s], thread counts).

    ``base`` is given on a Dask worker (whose threads are its parallelism: one BLAS thread
    each), None in a local worker or in this process (set up by :func:`_init_worker`)."""
    from vbi3d.solve.run import run

    limits = contextlib.nullcontext()
    if base is not None:
        from threadpoolctl import threadpool_limits

        limits = threadpool_limits(limits=1)
    base = base if base is not None else _WORKER["base"]
    t0, c0 = time.perf_counter(), time.process_time()
    with limits:
        sc = _case_scenario(base, seed).with_speed(speed_kmh)
        result = run(sc)
        summary = result.summary()
        summary["checks"] = _check_values(result)
        threads = _thread_counts()
    threads["cpu_s"] = time.process_time() - c0  # of the whole process: its threads' too
    dt = float(result.attrs["dt_s"])
    return summary, dt, (result if keep else None), time.perf_counter() - t0, threads


def _check_values(result) -> dict:
    """Governing values of the deck, comfort and running-safety checks (name -> value, unit)."""
    from vbi3d.post.checks import check_result

    return {row.name: [float(row.value), row.unit] for row in check_result(result).rows}


@contextlib.contextmanager
def _one_thread_children():
    """Processes started inside begin with one BLAS/OpenMP thread: a spawned one reads the
    environment before numpy loads; a forked one inherits this process's pools limited to one
    thread here (OpenBLAS stops its threads before a fork, and a child whose limit is 1 gives
    no work to any it makes later).  This process's environment and limits are restored on
    exit."""
    from threadpoolctl import threadpool_limits

    old = {k: os.environ.get(k) for k in _THREAD_ENV}
    for k in _THREAD_ENV:
        os.environ[k] = "1"
    # Ctrl-C and SIGTERM wait until the workers exist (they are then stopped with the pool)
    # and a worker takes them only once it has its own handlers (no traceback of a worker
    # hit while it starts)
    mask = None
    if hasattr(signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread():
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    try:
        with threadpool_limits(limits=1):
            yield
    finally:
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# -- the study folder ------------------------------------------------------------------------
class _Lock:
    """``STUDY/sweep.lock``: one sweep per study folder.

    An exclusive ``flock`` on the file, which holds the holder's PID, host, start time and
    command.  The kernel releases it when the holder ends, however it ends, so a lock whose
    holder was killed is simply taken over (its old content is kept in :attr:`previous`).
    Without ``fcntl`` (Windows), or on a file system without locks, the file itself is the
    lock, created exclusively, and a lock of this host whose PID no longer runs (or an empty
    one) is stale and taken over.
    """

    NAME = "sweep.lock"

    def __init__(self, folder: Path):
        self.path = Path(folder) / self.NAME
        self.fd: int | None = None
        self.previous: dict = {}
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows
            self._acquire_exclusive()
        else:
            self._acquire_flock(fcntl)
        self._write_holder()

    def _acquire_flock(self, fcntl) -> None:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise self._busy(holder) from None
            except OSError:  # no locks on this file system (NFS mounted with nolock)
                os.close(fd)
                self._acquire_exclusive()
                return
            try:  # the file we locked may have been removed and made again by its holder
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                self.fd, self.previous = fd, _read_holder(fd)
                return
            os.close(fd)

    def _acquire_exclusive(self) -> None:  # pragma: no cover - Windows, NFS without locks
        for _ in range(3):
            try:
                self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
                return
            except FileExistsError:
                try:
                    fd = os.open(self.path, os.O_RDONLY)
                except FileNotFoundError:
                    continue
                holder = _read_holder(fd)
                os.close(fd)
                if holder and (holder.get("host") != socket.gethostname()
                               or pid_alive(int(holder.get("pid", 0)))):
                    raise self._busy(holder) from None
                self.previous = holder
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(self.path)
        raise self._busy({})

    def _busy(self, holder: dict) -> StudyInUse:
        who = (f"PID {holder.get('pid', '?')} on host {holder.get('host', '?')}, since "
               f"{holder.get('started_utc', '?')}: {holder.get('command', '?')}"
               if holder else "a process that is starting")
        return StudyInUse(str(self.path.parent), "",
                          f"in use by another sweep ({who}); wait for it to end or stop it, or "
                          "give another folder (one sweep at a time per study folder)")

    def _write_holder(self) -> None:
        text = json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                           "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                           "command": " ".join(sys.argv) or "python"})
        os.ftruncate(self.fd, 0)
        os.lseek(self.fd, 0, os.SEEK_SET)
        os.write(self.fd, text.encode())

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)  # while still held: a waiting opener then sees another file
        os.close(self.fd)
        self.fd = None


def _read_holder(fd: int) -> dict:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        text = os.read(fd, 65536).decode(errors="replace")
        return json.loads(text) if text.strip() else {}
    except (OSError, ValueError):
        return {}


class _Study:
    def __init__(self, folder: Path, sc, digest: str, seeds: bool, force: bool):
        self.folder = Path(folder)
        self.cases_dir = self.folder / "cases"
        self.digest = digest
        self.meta_path = self.folder / "study.json"
        check_folder(self.folder, what="study folder")  # before any work
        self.lock = _Lock(self.folder)
        try:
            check_folder(self.cases_dir, what="study's cases folder")
            self._open(sc, seeds, force)
        except BaseException:
            self.lock.release()
            raise

    def close(self) -> None:
        self.lock.release()

    def _open(self, sc, seeds: bool, force: bool) -> None:
        # the lock is ours: the temporary files here are killed writers' (unless their tag
        # names a process still running: never delete a file another process is writing)
        for folder in (self.folder, self.cases_dir):
            for tmp in folder.glob("*.part"):
                if stale_part(tmp, untagged_age_s=0.0):
                    tmp.unlink(missing_ok=True)
        digest = self.digest
        meta = None
        if self.meta_path.is_file():
            meta = _read_json(self.meta_path, "study file")
            if meta.get("scenario_hash") != digest:  # (refused without one too)
                if not force:
                    raise InputError(
                        str(self.meta_path), "scenario_hash",
                        f"this study was run with a different scenario (hash "
                        f"{meta.get('scenario_hash', '?')[:12]}, now {digest[:12]}; source "
                        f"{meta.get('scenario_source')!r}); its {len(self.done())} finished "
                        "cases do not belong to the new one. Use another output folder, or "
                        "--force (force=True) to start again (old cases are moved to "
                        f"{self.folder / 'superseded-<hash>'})")
                old = self.folder / f"superseded-{meta.get('scenario_hash', 'unknown')[:12]}"
                old.mkdir(exist_ok=True)
                for p in self.cases_dir.iterdir():
                    os.replace(p, old / p.name)
                meta = None
        if meta is None:
            meta = {
                "format": FORMAT,
                "scenario_hash": digest,
                "scenario_source": sc.source,
                "seeds": seeds,
                "scenario": sc.data,
            }
        self.meta = meta

    def save_meta(self) -> None:
        text = json.dumps(self.meta, indent=1, default=str)
        _write_text(self.meta_path, text)

    def done(self) -> dict:
        """key -> case record, for every finished case of this scenario."""
        out = {}
        for p in sorted(self.cases_dir.glob("*.json")):
            try:
                rec = json.loads(p.read_text())
            except (OSError, ValueError):
                continue  # unreadable: computed again
            if not isinstance(rec, dict) or rec.get("scenario_hash") != self.digest:
                continue  # not a case of this study: computed again (the file replaced)
            for key in _CASE_KEYS:  # a record of this study that lacks what _collect reads
                if key not in rec:
                    raise InputError(str(p), key, "missing: not a case record written by "
                                                  "'vbi3d sweep' (remove the file to compute "
                                                  "the case again)")
            out[p.stem] = rec
        return out

    def save_case(self, case: Case, row: dict, summary: dict, wall: float, result=None,
                  worker: dict | None = None) -> None:
        if result is not None:
            result.to_hdf5(self.cases_dir / f"{case.key}.h5")  # atomic too; before the JSON
        rec = {"speed_kmh": case.speed_kmh, "seed": case.seed, "scenario_hash": self.digest,
               "row": row, "summary": summary, "wall_s": wall, "worker": worker or {}}
        text = json.dumps(rec, indent=1, allow_nan=True)
        _write_text(self.cases_dir / f"{case.key}.json", text)


# what a case record must hold (the study's schema, vbi3d.schema_files.CASE)
_CASE_KEYS = required("study.case")


def _read_json(path: Path, what: str) -> dict:
    """A JSON object from ``path``; anything else is an :class:`InputError` naming the file."""
    from vbi3d.config import read_text

    try:
        data = json.loads(read_text(path, what))
    except json.JSONDecodeError:
        data = None
    if not isinstance(data, dict):
        raise InputError(str(path), "", f"not a {what} written by 'vbi3d sweep' (expected a "
                                        "JSON object)")
    return data


def _write_text(path: Path, text: str) -> None:
    """Write a text file atomically; a failed write is an :class:`OutputError` (no file)."""
    try:
        _atomic(path, lambda f: f.write(text), "w")
    except OSError as exc:
        raise OutputError(path, f"cannot write the file: {cause(exc)} (nothing written)") from None


def _case_row(case: Case, summary: dict, dt: float, static: dict, seeds: bool) -> dict:
    row = {"speed_kmh": case.speed_kmh}
    if seeds:
        row["seed"] = case.seed
    row.update(envelope_row(summary, static, dt=dt))
    return row


# -- the sweep -------------------------------------------------------------------------------
def sweep(
    scenario,
    speeds_kmh: Iterable[float],
    seeds: Iterable[int] | None = None,
    *,
    folder: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    percentile: float = 95.0,
    keep_histories: bool = False,
    force: bool = False,
    progress: bool = False,
    retries: int = 2,
    on_case: Callable[[Case, dict], None] | None = None,
) -> Envelope:
    """Run a scenario at every speed (and seed), save each case as it finishes, and tabulate.

    Parameters
    ----------
    scenario : str, Path, dict or Scenario
        The study's scenario; its trains' speeds are replaced by each case's.
    speeds_kmh : iterable of float
        Train speeds [km/h].
    seeds : iterable of int, optional
        Irregularity seeds: every speed is run with each (overrides ``[irregularity].seed``).
    folder : str or Path
        The study folder (created; reused to resume).
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``); 1 runs the cases in this process.
    scheduler : str, optional
        Address of a running dask.distributed scheduler (needs ``pip install 'vbi3d[dask]'``);
        the cases then run on its workers, and this process still writes the study folder.
    percentile : float
        Percentile of the seed statistics [%].
    keep_histories : bool
        Also keep every case's time histories (``cases/<case>.h5``).
    force : bool
        Start again if the folder holds a study of a different scenario.
    progress : bool
        Show a progress bar over the cases (tqdm).
    retries : int
        How often the local pool is restarted after a lost worker process.
    on_case : callable, optional
        ``on_case(case, row)``, called after each case is saved (in this process).

    Returns
    -------
    Envelope
        One row per finished case in the folder, sorted by speed and seed; ``attrs`` has the
        scenario hash and the static response.

    Raises
    ------
    SweepError
        If some cases raised (the others are saved; the message names the failed ones).
    """
    from vbi3d.scenario import Scenario

    sc = Scenario.load(scenario)
    speeds = [round(float(v), 6) for v in speeds_kmh]
    seed_list = None if seeds is None else [int(s) for s in seeds]
    use_seeds = seed_list is not None
    if use_seeds:
        if not sc.data:
            raise InputError(sc.source, "irregularity", "seed studies need a scenario read from "
                                                        "a file or a dict")
        with_seed(sc.data, seed_list[0], sc.source)  # refuses a scenario without irregularity
    cases = [Case(v, s) for v in speeds for s in (seed_list if use_seeds else [None])]

    digest = scenario_hash(sc, seeds=use_seeds)
    with _sigterm_as_interrupt():
        study = _Study(Path(folder), sc, digest, use_seeds, force)  # checked, locked
        try:
            return _sweep_study(study, sc, cases, speeds, use_seeds, workers, scheduler,
                                percentile, keep_histories, progress, retries, on_case)
        finally:
            study.close()


def _sweep_study(study, sc, cases, speeds, use_seeds, workers, scheduler, percentile,
                 keep_histories, progress, retries, on_case) -> Envelope:
    """The sweep inside its locked study folder."""
    digest = study.digest
    if "static" not in study.meta:
        study.meta["static"] = static_response(sc.with_speed(speeds[0]))
    study.save_meta()
    static = study.meta["static"]

    done = study.done()
    todo = [c for c in cases if c.key not in done]
    base = _Base(sc.data, sc.source, sc.bridge, None if sc.data else sc)
    _init_worker(base)
    _WORKER["scenarios"][(id(base), None)] = (base, sc)  # what a local case would build again
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), initial=len(cases) - len(todo), unit="case",
                   desc="sweep", dynamic_ncols=True)
    errors: dict[str, str] = {}

    def failed(case: Case, exc: BaseException) -> None:
        """Record a case that raised: one line for the message, the traceback in a file."""
        import traceback

        first = (str(exc).strip().splitlines() or [""])[0][:200]
        errors[case.key] = f"{type(exc).__name__}: {first}"
        text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        with contextlib.suppress(OSError):
            _atomic(study.folder / "failed" / f"{case.key}.txt", lambda f: f.write(text), "w")

    def finished(case: Case, out) -> None:
        summary, dt, result, wall, *more = out
        row = _case_row(case, summary, dt, static, use_seeds)
        study.save_case(case, row, summary, wall, result, more[0] if more else None)
        (study.folder / "failed" / f"{case.key}.txt").unlink(missing_ok=True)
        if bar is not None:
            bar.update(1)
        if on_case is not None:
            on_case(case, row)

    try:
        if not todo:
            pass
        elif scheduler is not None:
            _run_dask(scheduler, base, todo, keep_histories, finished, failed, digest)
        elif (workers or os.cpu_count() or 1) <= 1 or len(todo) == 1:
            for case in todo:
                try:
                    out = _run_case(None, case.speed_kmh, case.seed, keep_histories)
                except Exception as exc:  # a case that raises does not stop the others
                    failed(case, exc)
                    continue
                finished(case, out)
        else:
            _run_local(base, todo, workers or os.cpu_count() or 1, keep_histories, finished,
                       failed, errors, retries)
    except BaseException:  # interrupted, or a write failed: tabulate what is saved, if we can
        if bar is not None:
            bar.close()
        with contextlib.suppress(OSError, InputError):  # a full disk: the first error counts
            _collect(study, percentile, use_seeds)
        raise
    if bar is not None:
        bar.close()
    env = _collect(study, percentile, use_seeds)
    if errors:
        listed = "; ".join(f"{k}: {v}" for k, v in list(errors.items())[:5])
        raise SweepError(f"{len(errors)} of {len(cases)} cases failed ({listed}"
                         f"{'; ...' if len(errors) > 5 else ''}); tracebacks in {study.folder / 'failed'}; "
                         f"the other cases are saved in {study.folder}: fix the cause and run "
                         "again to compute only these")
    return env


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises :class:`Terminated` (a KeyboardInterrupt) while a sweep runs in the main
    thread, so that it ends as after Ctrl-C: workers stopped, finished cases tabulated, lock
    released.  (SIGKILL cannot be caught: the workers then end on their own.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated("SIGTERM")

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _run_local(base, todo, workers, keep, finished, failed, errors, retries) -> None:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    # fork where the platform has it (Linux): workers start at once and a script needs no
    # ``if __name__ == "__main__":`` guard; spawn elsewhere (macOS, Windows)
    ctx = multiprocessing.get_context(_start_method())
    if ctx.get_start_method() == "fork":
        _preload()
    pending = list(todo)
    restarts = 0
    while pending:
        broken = False
        pool = None
        before = set(multiprocessing.active_children())
        try:
            with _one_thread_children():  # all workers start in here (at the first submit)
                pool = ProcessPoolExecutor(max_workers=min(workers, len(pending)),
                                           mp_context=ctx, initializer=_init_worker,
                                           initargs=(base, os.getpid()))
                futures = {pool.submit(_run_case, None, c.speed_kmh, c.seed, keep): c
                           for c in pending}
            remaining = set(futures)
            while remaining:
                ready, remaining = wait(remaining, return_when=FIRST_COMPLETED)
                for fut in ready:
                    case = futures[fut]
                    try:
                        out = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    except Exception as exc:
                        failed(case, exc)
                        pending.remove(case)
                        continue
                    finished(case, out)
                    pending.remove(case)
        except BaseException:  # Ctrl-C, SIGTERM, a failed write: stop the workers now
            _terminate(pool, set(multiprocessing.active_children()) - before)
            raise
        pool.shutdown(wait=True, cancel_futures=True)
        if broken:
            restarts += 1
            if restarts > retries:
                for c in pending:
                    errors[c.key] = ("a worker process died (killed, out of memory, or, with "
                                     "spawned workers, a script without an "
                                     "'if __name__ == \"__main__\":' guard)")
                return


def _preload() -> None:
    """Import here what every case imports, so that forked workers share it instead of each
    importing it again (scipy.signal, for the comfort filters of the checks, takes 1-4 s).
    They share the study's scenario too (:func:`_sweep_study` puts it in their cache)."""
    import vbi3d.post.checks  # noqa: F401
    import vbi3d.solve.run  # noqa: F401

    with contextlib.suppress(ImportError):
        import scipy.signal  # noqa: F401


def _start_method() -> str:
    import multiprocessing

    linux = sys.platform.startswith("linux")
    return "fork" if linux and "fork" in multiprocessing.get_all_start_methods() else "spawn"


def _terminate(pool, started=(), grace_s: float = 5.0) -> None:
    """Stop a pool's workers at once and wait for them to be gone (a worker inside a compiled
    kernel would otherwise finish its case, and then the next one queued).  ``started``: the
    processes started with the pool, so that one the pool had not yet registered when a
    signal came is stopped too."""
    procs = set(started)
    if pool is not None:
        procs |= set((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    if pool is not None:
        with contextlib.suppress(Exception):
            pool.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + grace_s
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(1.0)


def _run_dask(address, base, todo, keep, finished, failed, digest) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise ImportError("--scheduler needs dask.distributed: pip install 'vbi3d[dask]' "
                          "(or pip install 'dask[distributed]')") from None
    client = Client(address)
    try:
        shared = client.scatter(base, broadcast=True)
        futures = {}
        for c in todo:
            fut = client.submit(_run_case, shared, c.speed_kmh, c.seed, keep, pure=False,
                                key=f"vbi3d-{digest[:12]}-{c.key}-{time.time_ns()}")
            futures[fut] = c
        try:
            for fut in as_completed(list(futures)):
                case = futures[fut]
                try:
                    out = fut.result()
                except Exception as exc:
                    failed(case, exc)
                    continue
                finished(case, out)
                fut.release()
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        client.close()


def _collect(study: _Study, percentile: float, seeds: bool) -> Envelope:
    """Write envelope.csv/.h5 (and stats.csv/.h5) from every finished case of the folder."""
    records = sorted(study.done().values(),
                     key=lambda r: (r["speed_kmh"], -1 if r.get("seed") is None else r["seed"]))
    attrs = {"scenario_hash": study.digest, "scenario_source": study.meta.get("scenario_source"),
             "static": study.meta.get("static", {})}
    env = Envelope.from_rows([r["row"] for r in records], attrs=attrs)
    if not len(env):
        return env
    env.to_csv(study.folder / "envelope.csv")
    env.to_hdf5(study.folder / "envelope.h5")
    if seeds:
        stats = seed_statistics(env, percentile)
        stats.attrs.update(attrs)
        stats.to_csv(study.folder / "stats.csv")
        stats.to_hdf5(study.folder / "stats.h5")
        env.stats = stats
    return env
