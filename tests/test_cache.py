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
