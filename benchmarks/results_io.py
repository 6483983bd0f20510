"""Results files: write and read time and size with each HDF5 compression, and the CSV export.

Runs the quick-start scenario (``examples/double_track_viaduct.toml``: ICE 3, 3D, 64 wheels,
11,726 steps) once, then writes its result as :meth:`vbi3d.solve.result.Result.to_hdf5` does
(gzip level 4 and byte shuffle, which every HDF5 reader decodes; the chunks compressed on the
machine's cores, and on one thread), and through h5py's filter pipeline with gzip level 4,
gzip level 1, LZF (h5py only) and no compression, reads each back with :func:`vbi3d.load`,
and exports the result as CSV (:func:`vbi3d.post.export.export_csv`).  Each figure is the fastest of
``--repeat`` repetitions (wall time; on a shared machine the fastest is the cost without the
other jobs).

    python benchmarks/results_io.py [--repeat 3] [--scenario S.toml]

The last line is one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path
from unittest import mock

import h5py

import vbi3d
from vbi3d.post.export import export_csv
from vbi3d.solve import result as result_module

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = {"gzip4": {},  # (vbi3d's writer: its chunks compressed on the cores)
            "gzip4-1thread": {},  # (the same on one thread)
            "gzip4-h5py": dict(compression="gzip", compression_opts=4, shuffle=True),
            "gzip1": dict(compression="gzip", compression_opts=1, shuffle=True),
            "lzf": dict(compression="lzf", shuffle=True),
            "none": {}}


def _fastest(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default=str(ROOT / "examples" / "double_track_viaduct.toml"))
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    result = vbi3d.run(a.scenario)
    folder = Path(tempfile.mkdtemp(prefix="vbi3d_io_"))
    out: dict = {"steps": int(len(result.time))}
    create = h5py.Group.create_dataset

    def through_the_pipeline(ds, arr):  # the whole array, compressed by h5py's filters
        ds[...] = arr
        return []

    try:
        for name, options in VARIANTS.items():
            def patched(self, key, data=None, _o=options, **kw):
                if "compression" in kw:  # the histories: this variant's filters instead
                    for k in ("compression", "compression_opts", "shuffle"):
                        kw.pop(k, None)
                    kw.update(_o)
                return create(self, key, data=data, **kw)

            path = folder / f"{name}.h5"
            if name in ("gzip4", "gzip4-1thread"):  # vbi3d's writer as it is
                threads = 1 if name == "gzip4-1thread" else 0
                with mock.patch.object(result_module, "COMPRESS_THREADS", threads):
                    write = _fastest(lambda p=path: result.to_hdf5(p), a.repeat)
            else:
                with mock.patch.object(h5py.Group, "create_dataset", patched), \
                        mock.patch.object(result_module, "_chunks_of", through_the_pipeline):
                    write = _fastest(lambda p=path: result.to_hdf5(p), a.repeat)
            read = _fastest(lambda p=path: vbi3d.load(p), a.repeat)
            size = path.stat().st_size / 1e6
            out[name] = {"write_s": round(write, 3), "read_s": round(read, 3),
                         "size_MB": round(size, 1)}
            print(f"{name:13s} write {write:6.2f} s   read {read:6.2f} s   {size:6.1f} MB")
        csv = _fastest(lambda: export_csv(result, folder / "csv"), a.repeat)
        size = sum(f.stat().st_size for f in (folder / "csv").iterdir()) / 1e6
        files = len(list((folder / "csv").iterdir()))
        out["csv"] = {"export_s": round(csv, 3), "files": files, "size_MB": round(size, 1)}
        print(f"csv    export {csv:5.2f} s   {files} files, {size:.1f} MB")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
