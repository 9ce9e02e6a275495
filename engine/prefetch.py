"""Software prefetch: ask the CPU to bring data into its caches before a
loop needs them, without waiting for them (``llvm.prefetch``, an LLVM
instruction that numba has no words for, emitted through
``numba.extending.intrinsic``). A prefetch is a hint: it changes no value,
only when the data arrive.

Why (docs/performance.md, "Prefetching the pipelined step"): the first
force pass of the pipelined Heun step (``integrate``) reads the state of
each particle first as the partner of an earlier one, up to ``lag`` chunks
ahead of the chunk it works on, in an order the CPU's own prefetchers do not
follow, so at ``N = 65536`` each such read waited on the L3 cache or memory.
"""
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .jit import kernel

#: Rows of an ``(n, 3)`` float64 array between two prefetches: 48 bytes,
#: less than a 64-byte cache line, so every line of the rows is asked for.
ROWS_PER_PREFETCH = 2


@intrinsic
def prefetch_row(typingctx, array, row):
    """Prefetch the cache line of ``array[row, 0]`` (a 2-D array) for
    reading, into every level of the cache."""
    def codegen(context, builder, signature, args):
        array_type = signature.args[0]
        ary = context.make_array(array_type)(context, builder, args[0])
        zero = context.get_constant(types.intp, 0)
        pointer = cgutils.get_item_pointer(context, builder, array_type, ary, [args[1], zero])
        i32 = ir.IntType(32)
        function = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [pointer.type, i32, i32, i32]),
            "llvm.prefetch.p0")
        # read (0), highest locality (3), data cache (1)
        builder.call(function, [pointer, i32(0), i32(3), i32(1)])
        return context.get_dummy_value()
    return types.void(array, types.intp), codegen


@kernel(inline="always")
def prefetch_rows(array, start, end):
    """Prefetch rows ``start .. end - 1`` of a C-contiguous ``(n, 3)``
    float64 array."""
    for row in range(start, end, ROWS_PER_PREFETCH):
        prefetch_row(array, row)
    if end > start:
        prefetch_row(array, end - 1)
