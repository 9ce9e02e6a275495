"""Numba engine for sheared bidisperse spheroids with Perram–Wertheim contacts.

Public API: ``Scene`` (what to simulate) and ``System`` (the state and the
time stepping); ``python -m engine --help`` for the command line.
"""
from . import cache

cache.install()
cache.invalidate_stale_kernels()

from .scene import Scene, SceneError  # noqa: E402 - after the cache check
from .system import System  # noqa: E402

__all__ = ["Scene", "SceneError", "System"]
