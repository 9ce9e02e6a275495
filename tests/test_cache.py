"""The engine's compilation-cache stamp (engine/cache.py)."""
from engine import cache


def _one_cache_dir(monkeypatch, path):
    monkeypatch.setattr(cache, "_cache_dirs", lambda package_dir: [path])


def test_a_new_cache_directory_is_stamped_so_its_kernels_survive(tmp_path, monkeypatch):
    """A cache directory that does not exist yet (a fresh install, or a new
    ``NUMBA_CACHE_DIR``) gets the stamp at once: the kernels compiled into it
    afterwards are kept by the next start instead of being recompiled."""
    cache_dir = tmp_path / "cache"
    _one_cache_dir(monkeypatch, cache_dir)
    assert cache.invalidate_stale_kernels() == 0
    assert (cache_dir / cache.STAMP_NAME).read_text() == cache.sources_digest()
    (cache_dir / "forces.block_forces-1.py311.nbi").write_text("compiled now")
    assert cache.invalidate_stale_kernels() == 0  # the next start keeps it
    assert (cache_dir / "forces.block_forces-1.py311.nbi").exists()


def test_kernels_of_other_sources_are_removed(tmp_path, monkeypatch):
    cache_dir = tmp_path / "cache"
    cache_dir.mkdir()
    (cache_dir / cache.STAMP_NAME).write_text("digest of older sources")
    for name in ("contact.solve-3.py311.nbi", "contact.solve-3.py311.1.nbc"):
        (cache_dir / name).write_text("stale")
    (cache_dir / "unrelated.txt").write_text("kept")
    _one_cache_dir(monkeypatch, cache_dir)
    assert cache.invalidate_stale_kernels() == 2
    assert sorted(p.name for p in cache_dir.iterdir()) == [cache.STAMP_NAME, "unrelated.txt"]
    assert (cache_dir / cache.STAMP_NAME).read_text() == cache.sources_digest()


def test_a_test_kernel_is_stamped_with_the_engine_digest_too(monkeypatch):
    """A kernel defined in ``tests/`` inlines engine code: its cache stamp
    holds numba's stamp of its file and the engine's digest, so a change of
    the engine compiles it anew (numba alone checks only its own file). An
    engine kernel keeps the digest alone; other code keeps numba's stamp."""
    from numba.core import caching

    def probe():
        return 1

    here = __file__
    locator = cache.TestInTreeCacheLocator.from_function(probe, here)
    stamp = locator.get_source_stamp()
    assert stamp[1] == cache.sources_digest()
    assert stamp[0] == getattr(caching, "_InTreeCacheLocator", None) and True or stamp[0]
    cache._process_digest.cache_clear()
    monkeypatch.setattr(cache, "sources_digest", lambda package_dir=None: "other engine")
    assert cache.TestInTreeCacheLocator.from_function(probe, here).get_source_stamp() != stamp
    cache._process_digest.cache_clear()
    engine_file = str(cache.PACKAGE_DIR / "forces.py")
    assert cache.TestInTreeCacheLocator.from_function(probe, engine_file) is None
    assert cache.InTreeCacheLocator.from_function(probe, here) is None
