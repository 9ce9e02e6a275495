"""The fused multiply-add rewrite of engine kernels (engine/fusion.py)."""
from fractions import Fraction

import numba as nb
import numpy as np

from engine.fusion import EngineCompiler, NoInlineEngineCompiler

# x * y = 1 - 2**-60 exactly, which rounds to 1: a fused x * y - 1 keeps the
# -2**-60 that a rounded product loses.
X = 1.0 + 2.0 ** -30
Y = 1.0 - 2.0 ** -30


def _compile(function):
    return nb.njit(function, pipeline_class=EngineCompiler)


def _exact(x, y, z):
    """``x * y + z`` rounded once."""
    return float(Fraction(x) * Fraction(y) + Fraction(z))


def test_a_product_used_once_by_an_addition_or_subtraction_is_fused():
    @_compile
    def forms(x, y, minus_one, one):
        return x * y + minus_one, minus_one + x * y, x * y - one, one - x * y

    tiny = 2.0 ** -60
    assert _exact(X, Y, -1.0) == -tiny and X * Y - 1.0 == 0.0
    assert forms(X, Y, -1.0, 1.0) == (-tiny, -tiny, -tiny, tiny)


def test_in_place_accumulation_is_fused_too():
    @_compile
    def accumulate(x, y, out):
        total = -1.0
        total += x * y
        out[0] -= x * y
        return total

    out = np.ones(1)
    assert accumulate(X, Y, out) == -2.0 ** -60
    assert out[0] == 2.0 ** -60


def test_a_product_used_twice_or_mixed_with_integers_is_left_alone():
    @_compile
    def unfused(x, y, i, j):
        product = x * y
        return product - 1.0, product, x * y - 1, i * j + 3

    assert unfused(X, Y, 4, 5) == (0.0, 1.0, 0.0, 23)


def test_a_noinline_kernel_stays_a_function_of_its_own():
    """``kernel(noinline=True)`` (engine.fusion.NoInlineEngineCompiler): the
    LLVM function carries ``noinline``, and its caller calls it rather than
    inlining it; a plain kernel's function does not."""
    import re

    import pytest

    from engine.jit import kernel

    def add_one(x):
        return x + 1.0

    def definition(function, signature):
        llvm = function.inspect_llvm(signature)
        name = function.overloads[signature].fndesc.mangled_name
        return re.search(r"define [^\n]*@\"?" + re.escape(name) + r"\"?\(.*", llvm).group(0)

    kept = nb.njit(add_one, pipeline_class=NoInlineEngineCompiler)
    plain = nb.njit(add_one, pipeline_class=EngineCompiler)
    kept(1.0)
    plain(1.0)
    signature = (nb.float64,)
    attributes = {f: re.findall(r"#(\d+)", definition(f, signature)) for f in (kept, plain)}
    for function, groups in attributes.items():
        llvm = function.inspect_llvm(signature)
        text = " ".join(re.search(r"attributes #" + g + r" = \{([^}]*)\}", llvm).group(1)
                        for g in groups)
        assert ("noinline" in text) == (function is kept)
    with pytest.raises(ValueError, match="serial kernels only"):
        kernel(noinline=True, parallel=True)
