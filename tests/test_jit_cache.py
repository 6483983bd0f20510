"""The compiled loops' cache entries are dropped together when any of their sources changes
(numba itself checks a cached function against its own file only)."""

from vbi3d.solve import jit_cache


def _entries(folder):
    names = ["kernel._kernel-464.py311.nbi", "kernel._kernel-464.py311.1.nbc",
             "contact_law.hertz-101.py311.nbi", "track_kernel._kernel-206.py311.nbi",
             "other_module.f-10.py311.nbi"]
    for n in names:
        (folder / n).write_bytes(b"x")
    return names


def test_stale_entries_go_fresh_ones_stay(tmp_path, monkeypatch):
    monkeypatch.setattr(jit_cache, "_DONE", [])
    _entries(tmp_path)
    assert jit_cache.drop_stale_entries(str(tmp_path))  # no stamp yet: stale
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "other_module.f-10.py311.nbi", "vbi3d-loops.sha256"]
    # cached again under the same sources: kept (in a new process)
    monkeypatch.setattr(jit_cache, "_DONE", [])
    _entries(tmp_path)
    assert not jit_cache.drop_stale_entries(str(tmp_path))
    assert len(list(tmp_path.glob("*.nb*"))) == 5
    # a source changes (here: the stamp of other sources): all the loops' entries go
    monkeypatch.setattr(jit_cache, "_DONE", [])
    monkeypatch.setattr(jit_cache, "_sources_digest", lambda: "0" * 64)
    assert jit_cache.drop_stale_entries(str(tmp_path))
    assert [p.name for p in tmp_path.glob("*.nb*")] == ["other_module.f-10.py311.nbi"]


def test_an_unwritable_cache_is_left_alone(tmp_path, monkeypatch):
    monkeypatch.setattr(jit_cache, "_DONE", [])
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert not jit_cache.drop_stale_entries(str(blocker / "cache"))


def test_the_loop_modules_are_stamped_together(tmp_path, monkeypatch):
    """Every module of solve/compiled/ (the step loop compiles its siblings' helpers into
    itself) is among the stamped sources, and a folder of their cache entries (numba keeps
    one per source folder) is cleared by its stamp as solve/'s is."""
    here = jit_cache._HERE
    compiled = sorted(p.stem for p in (here / "compiled").glob("*.py") if p.stem != "__init__")
    assert {"loop", "rows", "rails", "vehicles", "corrections"} <= set(compiled)
    assert {f"compiled/{m}" for m in compiled} <= set(jit_cache.MODULES)
    assert all((here / f"{m}.py").is_file() for m in jit_cache.MODULES)
    monkeypatch.setattr(jit_cache, "_DONE", [])
    names = ["loop._kernel-50.py311.nbi", "rows._shapes-20.py311.1.nbc",
             "vehicles._unit_histories-30.py311.nbi", "other_module.f-10.py311.nbi"]
    for n in names:
        (tmp_path / n).write_bytes(b"x")
    assert jit_cache.drop_stale_entries(str(tmp_path))
    assert [p.name for p in tmp_path.glob("*.nb*")] == ["other_module.f-10.py311.nbi"]


def test_a_read_only_install_seeds_the_users_cache(tmp_path, monkeypatch):
    """The entries a wheel carries beside the modules (compiled at build time) are copied
    into the user's cache folder, which numba uses where the package folder is read-only,
    when their stamp is current; entries of older sources are not."""
    installed, user = tmp_path / "site" / "__pycache__", tmp_path / "user"
    installed.mkdir(parents=True)
    names = _entries(installed)
    (installed / "vbi3d-loops.sha256").write_text(jit_cache._sources_digest() + "\n")
    monkeypatch.setattr(jit_cache, "_DONE", [])
    assert not jit_cache.drop_stale_entries(str(user), str(installed))  # nothing was there
    loops = sorted(n for n in names if not n.startswith("other_module"))
    assert sorted(p.name for p in user.glob("*.nb*")) == loops
    assert (user / "vbi3d-loops.sha256").read_text() == (
        installed / "vbi3d-loops.sha256").read_text()
    # the sources change (a new version over the user's old cache): nothing stale is copied
    other = tmp_path / "user2"
    monkeypatch.setattr(jit_cache, "_DONE", [])
    monkeypatch.setattr(jit_cache, "_sources_digest", lambda: "0" * 64)
    jit_cache.drop_stale_entries(str(other), str(installed))
    assert list(other.glob("*.nb*")) == []
    # the installed folder is numba's own cache folder: left as it is
    monkeypatch.setattr(jit_cache, "_DONE", [])
    monkeypatch.setattr(jit_cache, "_sources_digest", lambda: "1" * 64)
    jit_cache.drop_stale_entries(str(installed), str(installed))
    assert sorted(p.name for p in installed.glob("*.nb*")) == ["other_module.f-10.py311.nbi"]
