"""How every engine kernel is compiled: ``kernel`` is ``numba.njit`` with
the engine's options.

* ``cache=True``: machine code is kept on disk, so only the first run of a
  fresh install compiles (see ``engine.cache``).
* ``pipeline_class=EngineCompiler``: numba's pipeline plus
  ``engine.fusion.FuseMultiplyAdd``, which turns each float64 product whose
  only use is an addition or subtraction into one ``llvm.fma`` (rounded once,
  so no result is less accurate, and faster: docs/performance.md).
* No fast-math flag. With ``fastmath={"contract"}`` LLVM chose the products
  to fuse by the code around them, so the copies of one function (compiled
  on its own, or inside each caller and re-optimised there) rounded
  differently, and which copy ran depended on what the process had compiled
  or loaded from the cache before; two inlined copies of the pair terms also
  differed, so capped spheroids depended on the thread count. Without
  fast-math flags LLVM keeps every IEEE result: every copy gives the same
  bits. Reassociation would also make the force sum depend on vectorisation,
  and the stability guard relies on NaN propagating.

The guarantee: a scene gives the same bits on any number of threads, whether
its kernels were compiled in the process or loaded from the cache
(``docs/determinism.md``, ``tests/test_cache_determinism.py``). Never compile
a kernel with plain ``numba.njit`` or a ``fastmath`` option.

Use it as ``@kernel``, or with numba options, ``@kernel(parallel=True)`` or
``@kernel(inline="always")``. ``@kernel(noinline=True)`` marks a serial
kernel that a parallel loop calls per block: LLVM keeps it a function of its
own (``engine.fusion.NoInlineEngineCompiler`` says why). Give such a kernel
``error_model="numpy"`` too (no check of each division for zero: the model
numba compiles a parallel loop's body with) and call it with the loop's
index as ``np.uint64(task)``: it is then compiled once, and as the machine
code numba would have compiled for it inside the loop body (docs/engine.md,
"Compile time: what the kernels' layout costs").
"""
import numba as nb

from .fusion import EngineCompiler, NoInlineEngineCompiler


def kernel(function=None, noinline=False, **options):
    """``numba.njit(function, cache=True, pipeline_class=EngineCompiler,
    **options)``; with ``noinline``, the pipeline that keeps the function
    out of its callers' machine code."""
    pipeline = NoInlineEngineCompiler if noinline else EngineCompiler
    if noinline and options.get("parallel"):
        raise ValueError("kernel: noinline applies to serial kernels only")
    options = {"cache": True, "pipeline_class": pipeline, **options}
    if function is None:
        return nb.njit(**options)
    return nb.njit(function, **options)
