"""Keep numba's on-disk compilation cache consistent with the code.

Two problems with numba's own bookkeeping, and what the engine does:

* numba checks a cached kernel only against the file that defines it, not
  against the functions it calls from other modules: after an edit of
  ``contact.py`` the cached ``integrate.advance`` would still run the old
  contact solver. So every engine kernel's cache is stamped with the digest
  of all the code a run depends on (``engine.sources.results_digest``).
* numba's stamp is the defining file's bytes, and its file names carry the
  kernel's first line number: a comment edit recompiles every kernel of the
  file (and one above a kernel, that kernel under a new name). The digest
  ignores comments and docstrings, and the engine's cache files are named
  without the line number (each name holds one kernel: ``module.qualname``),
  so such an edit keeps every compiled kernel.

``install`` puts the engine's cache locators in front of numba's (they
answer only for the engine's own files); ``invalidate_stale_kernels`` also
deletes cached kernels of other code, so stale files do not pile up. Both run
once, when ``engine`` is imported, before any kernel is defined.

The kernels of the project's tests and benchmarks (``tests/``) inline engine
functions too, and numba would keep them compiled against the engine of
their first run: a test could then pass on a warm cache and fail on a fresh
clone. Their locators (``TEST_LOCATORS``) stamp them with numba's stamp of
their own file and the engine's digest, so an edit of either compiles them
anew.

Tests: tests/test_cache.py (stamps and locators), tests/test_sources.py
(what the digest ignores), tests/test_cache_determinism.py (same bits
compiled or loaded).
"""
import functools
import os
from pathlib import Path

from numba.core import caching

from .sources import results_digest

PACKAGE_DIR = Path(__file__).resolve().parent
STAMP_NAME = "numba-sources.sha256"


def sources_digest(package_dir=PACKAGE_DIR):
    """The digest every engine kernel's cache carries: that of the code a
    run's numbers come from (``engine.sources``)."""
    return results_digest(Path(package_dir).parent)


class _ForFilesUnder:
    """A locator mixin that answers only for the files under ``directory``."""
    directory = None

    @classmethod
    def from_function(cls, py_func, py_file):
        if not Path(py_file).resolve().is_relative_to(cls.directory):
            return None
        return super().from_function(py_func, py_file)


class _DigestStamp(_ForFilesUnder):
    """A locator mixin for the engine's files: the stamp is the digest of the
    code (not the file's bytes), the name has no line number."""
    directory = PACKAGE_DIR

    def get_source_stamp(self):
        return _process_digest()

    def get_disambiguator(self):
        return "code"


def _numba(name):
    """A name of numba.core.caching (numba < 0.61 spells it with a leading
    underscore)."""
    return getattr(caching, name, None) or getattr(caching, "_" + name)


class UserProvidedCacheLocator(_DigestStamp, _numba("UserProvidedCacheLocator")):
    """``NUMBA_CACHE_DIR``, when set."""


class InTreeCacheLocator(_DigestStamp, _numba("InTreeCacheLocator")):
    """``engine/__pycache__``, when writable."""


class UserWideCacheLocator(_DigestStamp, _numba("UserWideCacheLocator")):
    """The user-wide cache (a read-only install)."""


LOCATORS = (UserProvidedCacheLocator, InTreeCacheLocator, UserWideCacheLocator)

#: The project's tests and benchmarks, whose kernels call the engine's.
TESTS_DIR = PACKAGE_DIR.parent / "tests"


class _TestStamp(_ForFilesUnder):
    """A locator mixin for the files of ``TESTS_DIR``: numba's stamp of the
    file together with the engine's digest."""
    directory = TESTS_DIR

    def get_source_stamp(self):
        return (super().get_source_stamp(), _process_digest())


class TestUserProvidedCacheLocator(_TestStamp, _numba("UserProvidedCacheLocator")):
    """``NUMBA_CACHE_DIR``, when set, for a test's kernel."""


class TestInTreeCacheLocator(_TestStamp, _numba("InTreeCacheLocator")):
    """``tests/__pycache__``, when writable, for a test's kernel."""


TEST_LOCATORS = (TestUserProvidedCacheLocator, TestInTreeCacheLocator)


@functools.lru_cache(maxsize=1)
def _process_digest():
    """The digest, once per process (the sources do not change under a
    running process, and numba asks for the stamp once per kernel)."""
    return sources_digest()


def install():
    """Put the engine's locators first in numba's list (idempotent)."""
    classes = _numba("CacheImpl")._locator_classes
    for locator in reversed(LOCATORS + TEST_LOCATORS):
        if locator not in classes:
            classes.insert(0, locator)


def _cache_dirs(package_dir):
    """Every place numba may keep this package's cache: beside the sources,
    under ``NUMBA_CACHE_DIR`` when set, and the user-wide cache (used when
    the sources are read-only), as numba's cache locators compute them."""
    from numba.core import config
    from numba.misc.appdirs import AppDirs

    subpath = _numba("CacheLocator").get_suitable_cache_subpath(
        str(package_dir / "__init__.py"))
    dirs = [package_dir / "__pycache__",
            Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / subpath]
    if config.CACHE_DIR:
        dirs.append(Path(config.CACHE_DIR) / subpath)
    return dirs


def invalidate_stale_kernels(package_dir=PACKAGE_DIR):
    """Delete cached kernels compiled from other code; returns how many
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
            # kernels this process compiles into it are of this code, and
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
