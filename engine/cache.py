"""Keep numba's on-disk compilation cache consistent with the sources.

numba checks a cached kernel only against the file that defines it, not
against the functions it calls from other modules: after an edit of
``contact.py`` the cached ``integrate.advance`` would still run the old
contact solver. So the engine stamps its cache with a digest of all its
sources and empties it (numba then recompiles) whenever the digest
changes. Called once, when ``engine`` is imported, before any kernel loads.
"""
import hashlib
import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
STAMP_NAME = "numba-sources.sha256"


def sources_digest(package_dir=PACKAGE_DIR):
    """SHA-256 over the names and contents of the engine's ``*.py`` files."""
    digest = hashlib.sha256()
    for path in sorted(package_dir.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _cache_dirs(package_dir):
    """Every place numba may keep this package's cache: beside the sources,
    under ``NUMBA_CACHE_DIR`` when set, and the user-wide cache (used when
    the sources are read-only), as numba's cache locators compute them."""
    from numba.core import caching, config
    from numba.misc.appdirs import AppDirs

    subpath = caching._CacheLocator.get_suitable_cache_subpath(
        str(package_dir / "__init__.py"))
    dirs = [package_dir / "__pycache__",
            Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / subpath]
    if config.CACHE_DIR:
        dirs.append(Path(config.CACHE_DIR) / subpath)
    return dirs


def invalidate_stale_kernels(package_dir=PACKAGE_DIR):
    """Delete cached kernels compiled from other sources; returns how many
    files were removed. A read-only install is left alone (numba then keeps
    its cache elsewhere or not at all)."""
    digest = sources_digest(package_dir)
    removed = 0
    for cache_dir in _cache_dirs(package_dir):
        stamp = cache_dir / STAMP_NAME
        try:
            if stamp.read_text() == digest:
                continue
        except OSError:
            pass
        try:
            # A directory numba has not made yet gets its stamp now: the
            # kernels this process compiles into it are of these sources, and
            # without a stamp the next start would throw them away.
            cache_dir.mkdir(parents=True, exist_ok=True)
            for path in list(cache_dir.glob("*.nbi")) + list(cache_dir.glob("*.nbc")):
                path.unlink(missing_ok=True)
                removed += 1
            # Atomic, so a concurrent start never reads half a stamp.
            partial = cache_dir / f".{STAMP_NAME}.{os.getpid()}"
            partial.write_text(digest)
            partial.replace(stamp)
        except OSError:
            continue
    return removed
