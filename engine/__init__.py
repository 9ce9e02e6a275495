"""Numba engine for sheared bidisperse spheroids with Perram–Wertheim contacts.

Public API: ``Scene`` (what to simulate) and ``System`` (the state and the
time stepping); ``python -m engine --help`` for the command line.
"""
from .scene import Scene, SceneError
from .system import System

__all__ = ["Scene", "SceneError", "System"]
