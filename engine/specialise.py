"""Calling kernels that are specialised on literal flags, from Python.

The kernels mark their scene flags (``spheroid``, ``capped``, ``heun``) with
``numba.literally``, so numba compiles one variant per combination with the
other branches removed. A plain call from Python, though, passes an ordinary
``bool``; numba then retypes the whole kernel before it finds the literal
variant, which costs milliseconds per call. ``call`` does that once per
combination of argument types and flags and afterwards calls the compiled
variant's entry point directly.
"""
import numba

_entry_points = {}


def _signature_key(args):
    return tuple(arg if isinstance(arg, bool) else numba.typeof(arg) for arg in args)


def call(kernel, *args):
    """``kernel(*args)`` through the variant compiled for these flags."""
    key = (kernel, _signature_key(args))
    entry_point = _entry_points.get(key)
    if entry_point is not None:
        return entry_point(*args)
    result = kernel(*args)
    for signature, compiled in kernel.overloads.items():
        if len(signature) == len(args) and all(
                _matches(declared, arg) for declared, arg in zip(signature, args)):
            _entry_points[key] = compiled.entry_point
            break
    return result


def _matches(declared, arg):
    if isinstance(arg, bool):
        return isinstance(declared, numba.types.Literal) and declared.literal_value is arg
    return declared == numba.typeof(arg)
