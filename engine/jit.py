"""How every engine kernel is compiled: ``kernel`` is ``numba.njit`` with
the engine's options.

* ``cache=True``: machine code is kept on disk, so only the first run of a
  fresh install compiles (see ``engine.cache``).
* ``fastmath={"contract"}``: a multiply followed by an add may be done as one
  fused multiply-add (FMA), rounded once instead of twice, so no result is
  less accurate. It made a sphere step about 20 % faster and an ``alpha = 2``
  step about 3 % (``python -m engine bench``, numba 0.68, this project's
  2-core Xeon). Runs stay reproducible bit for bit on a given machine; on a
  CPU without FMA instructions they differ in the last bits. The other
  fast-math freedoms (reassociation, approximate division, no NaN or Inf) are
  not taken: reassociation would make the force sum depend on how the
  compiler vectorises it, and the stability guard relies on NaN propagating.

Use it as ``@kernel``, or with numba options, ``@kernel(parallel=True)`` or
``@kernel(inline="always")``.
"""
import numba as nb

#: The floating-point freedoms numba may take (see the module docstring).
FASTMATH = frozenset({"contract"})


def kernel(function=None, **options):
    """``numba.njit(function, cache=True, fastmath=FASTMATH, **options)``."""
    options = {"cache": True, "fastmath": set(FASTMATH), **options}
    if function is None:
        return nb.njit(**options)
    return nb.njit(function, **options)
