"""The literal flags as IR constants (engine/pruning.py): the branch a flag
rules out is dropped before typing, so the kernels it calls are never
compiled; the kernel's results are those of the branch taken."""
import numba as nb
from numba import literally, types

from engine import specialise
from engine.fusion import EngineCompiler


def _callees():
    """Two fresh kernels, to count their compilations."""
    taken = nb.njit(lambda x: x + 1.0)
    ruled_out = nb.njit(lambda x: x + 2.0)
    return taken, ruled_out


def _chooser():
    """A fresh kernel that calls one callee or the other by a literal flag,
    and the two callees."""
    on_true, on_false = _callees()

    @nb.njit(pipeline_class=EngineCompiler)
    def choose(x, flag):
        flag = literally(flag)
        if flag:
            return on_true(x)
        return on_false(x)

    return choose, on_true, on_false


def test_a_literal_flag_drops_the_other_branch_and_its_callees():
    choose, on_true, on_false = _chooser()
    assert specialise.call(choose, 1.0, True) == 2.0
    assert len(on_true.signatures) == 1 and not on_false.signatures
    assert specialise.call(choose, 1.0, False) == 3.0
    assert len(on_false.signatures) == 1


def test_flags_unpacked_together_inline_helpers_and_callees_are_pruned_too():
    in_helper, not_in_helper = _callees()
    in_callee, not_in_callee = _callees()

    @nb.njit(inline="always")
    def helper(x, flag):
        if flag:
            return not_in_helper(x)
        return in_helper(x)

    @nb.njit(pipeline_class=EngineCompiler)
    def callee(x, flag):
        if flag:
            return not_in_callee(x)
        return in_callee(x)

    @nb.njit(pipeline_class=EngineCompiler)
    def outer(x, spheroid, capped):
        spheroid, capped = literally(spheroid), literally(capped)
        return helper(x, spheroid) + callee(x, spheroid and capped)

    assert specialise.call(outer, 1.0, False, True) == 4.0
    assert len(in_helper.signatures) == 1 and not not_in_helper.signatures
    assert len(in_callee.signatures) == 1 and not not_in_callee.signatures
    # the callee got the flag as a literal type
    assert callee.signatures[0][1] == types.literal(False)


def test_plain_booleans_still_ask_for_the_literal_variant():
    choose, _, _ = _chooser()
    assert choose(1.0, True) == 2.0 and choose(1.0, False) == 3.0
    assert [s[1] for s in choose.signatures] == [types.literal(True), types.literal(False)]
