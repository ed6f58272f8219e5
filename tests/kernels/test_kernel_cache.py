"""Automatic invalidation of numba's cache when a kernel source changes."""

from vertexflow import _kernels


def test_stale_cache_files_are_deleted_when_the_kernel_sources_change(tmp_path, monkeypatch):
    monkeypatch.setattr(_kernels, "_cache_dirs", lambda: [tmp_path])
    assert _kernels.invalidate_stale_cache() is True  # a new folder: reset (it has no stamp)
    assert _kernels.invalidate_stale_cache() is False
    (tmp_path / "geometry.geometry_kernel-1.py311.nbi").write_bytes(b"index")
    (tmp_path / "geometry.geometry_kernel-1.py311.1.nbc").write_bytes(b"code")
    (tmp_path / "unrelated.txt").write_text("kept")
    (tmp_path / _kernels._STAMP).write_text("the hash of an older version of the kernels")
    assert _kernels.invalidate_stale_cache() is True
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([_kernels._STAMP, "unrelated.txt"])
    assert (tmp_path / _kernels._STAMP).read_text() == _kernels.source_hash()
    # unchanged sources: the cache is kept
    (tmp_path / "geometry.geometry_kernel-1.py311.nbi").write_bytes(b"index")
    assert _kernels.invalidate_stale_cache() is False
    assert (tmp_path / "geometry.geometry_kernel-1.py311.nbi").exists()


def test_the_hash_covers_every_kernel_file(tmp_path, monkeypatch):
    before = _kernels.source_hash()
    for source in sorted(_kernels._HERE.glob("*.py")):
        (tmp_path / source.name).write_bytes(source.read_bytes())
    monkeypatch.setattr(_kernels, "_HERE", tmp_path)
    assert _kernels.source_hash() == before
    (tmp_path / "forces.py").write_text((tmp_path / "forces.py").read_text() + "\n# edited\n")
    assert _kernels.source_hash() != before



def test_the_cache_folders_are_where_numba_puts_the_kernels(tmp_path, monkeypatch):
    from numba.core import caching, config

    from vertexflow._kernels import geometry

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    locator = caching.UserProvidedCacheLocator(geometry.geometry_kernel.py_func,
                                               geometry.__file__)
    assert [str(d) for d in _kernels._cache_dirs()] == [str(_kernels._HERE / "__pycache__"),
                                                        locator.get_cache_path()]
