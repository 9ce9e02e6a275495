"""Calling kernels that are specialised on literal flags, from Python.

The kernels take the engine's data as records (``engine.records``) and
mark the scene's flags (``spheroid``, ``capped``, ``heun``, the measured
groups: ``records.Variant``) with ``numba.literally``, so numba compiles
one variant per combination with the other branches removed. A plain call
from Python passes an ordinary ``bool``, and numba would retype the whole
kernel on every call before it found the literal variant (milliseconds a
call). ``call`` instead
asks numba once for the variant with the flags as literal types (compiled, or
loaded from the on-disk cache) and afterwards calls its entry point directly.
"""
import numba
import numpy as np
from numba.core import types

_entry_points = {}


def _key(args):
    # Cheap stand-in for the numba signature: flags by value, arrays by
    # dtype, rank and layout, records (named tuples) by their class and the
    # keys of their fields, everything else by Python type.
    return tuple(
        arg if isinstance(arg, bool)
        else (arg.dtype.char, arg.ndim, arg.flags.c_contiguous)
        if isinstance(arg, np.ndarray)
        else (type(arg), _key(arg)) if isinstance(arg, tuple)
        else type(arg)
        for arg in args)


def entry_point(kernel, *args):
    """The entry point of the variant of ``kernel`` for these arguments (the
    flags as literal types), compiled or loaded once; a caller that calls it
    many times with arguments of the same types may keep it and skip the
    look-up (``engine.breakdown`` times kernels that way)."""
    key = (kernel, _key(args))
    entry = _entry_points.get(key)
    if entry is None:
        signature = tuple(types.literal(arg) if isinstance(arg, bool) else numba.typeof(arg)
                          for arg in args)
        entry = kernel.compile(signature)
        _entry_points[key] = entry
    return entry


def call(kernel, *args):
    """``kernel(*args)`` through the variant compiled for these flags."""
    return entry_point(kernel, *args)(*args)
