"""Threads that meet inside one parallel loop: a spin barrier for the steps
of a team (``engine.integrate``, "A step in one parallel loop").

A numba parallel loop costs 2-4 us to start and join on two threads (its
tasks are handed to the thread pool and waited for), and a Heun step on
threads took four of them. A team instead starts once per call: one task per
thread block, each running every step for its block, and the tasks wait for
one another at a barrier between the stages (0.06 us on two idle cores).

The barrier is a counter in an ``int64`` array that only grows: a task that
arrives adds one and waits until the counter reaches ``tasks`` times the
number of barriers passed so far. The addition is a sequentially consistent
atomic read-modify-write and the wait an acquire load, so everything a task
wrote before it arrived is seen by every task that leaves (the C++ memory
model that LLVM implements). numba has no atomics; the three below are
LLVM instructions emitted by ``numba.extending.intrinsic``.

A team needs all its tasks to run at once, on different threads: a task
waiting at a barrier for one that runs after it on the same thread would
wait forever. OpenMP and numba's workqueue give each of ``T`` tasks its own
thread when the pool has ``T`` threads; TBB may not. So a team first meets
at a ``rendezvous`` with a limit on its patience: if not every task has
arrived by then, the waiting task poisons the counter (a compare-and-swap,
so a late arrival cannot slip past) and every task returns without work; the
caller then runs the step the other way (``tests/test_team_step.py``).

A waiting task spins with the CPU's pause hint for a while, then gives its
core away (``sched_yield``) at each look, so that on a machine with more
threads than free cores it does not hold up the task it waits for.

Each task counts the time it waits at the barriers of a call, and the time
of the whole call, in the CPU's time-stamp counter (``cycle_counter``):
what share of a team's time went to waiting says whether its blocks were
balanced and its threads ran at the same speed (``System.team_ticks``;
``tests/thread_bench.py``). Two reads of the counter per barrier, a few
tens of cycles against the microseconds of a stage.
"""
import os
import platform

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .jit import kernel

#: Looks at the counter with only the pause hint before a waiting task starts
#: to give its core away at each look (a few microseconds of spinning).
SPINS_BEFORE_YIELD = 4096
#: Looks (after ``SPINS_BEFORE_YIELD``, each with a yield: about 0.5-4 us)
#: a ``rendezvous`` waits for the other tasks before it gives up.
RENDEZVOUS_PATIENCE = 1 << 20
#: The value a failed rendezvous leaves in the counter.
POISON = -(1 << 62)

_PAUSE = {"x86_64": "llvm.x86.sse2.pause", "AMD64": "llvm.x86.sse2.pause"}.get(
    platform.machine())
_CAN_YIELD = os.name == "posix"
#: Whether ``cycle_counter`` reads a counter: x86-64's time-stamp counter
#: ticks at a constant rate; elsewhere LLVM's cycle counter may trap in user
#: code (AArch64), so there it reads 0.
_HAS_CYCLE_COUNTER = platform.machine() in ("x86_64", "AMD64")


def _element_pointer(context, builder, array_type, array, index):
    ary = context.make_array(array_type)(context, builder, array)
    return cgutils.get_item_pointer(context, builder, array_type, ary, [index])


@intrinsic
def fetch_add(typingctx, array, index, value):
    """``old = array[index]; array[index] += value; return old``, atomically
    (sequentially consistent)."""
    def codegen(context, builder, signature, args):
        pointer = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.atomic_rmw("add", pointer, args[2], "seq_cst")
    return types.int64(array, types.intp, types.int64), codegen


@intrinsic
def load_acquire(typingctx, array, index):
    """``array[index]``, read atomically with acquire order (no later read
    or write moves before it, and it is read anew each time)."""
    def codegen(context, builder, signature, args):
        pointer = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.load_atomic(pointer, "acquire", 8)
    return types.int64(array, types.intp), codegen


@intrinsic
def compare_exchange(typingctx, array, index, expected, value):
    """Set ``array[index] = value`` if it equals ``expected``, atomically;
    returns whether it did."""
    def codegen(context, builder, signature, args):
        pointer = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        pair = builder.cmpxchg(pointer, args[2], args[3], "seq_cst", "seq_cst")
        return builder.extract_value(pair, 1)
    return types.boolean(array, types.intp, types.int64, types.int64), codegen


@intrinsic
def pause_hint(typingctx):
    """The CPU's spin-wait hint (x86 ``pause``); nothing on other CPUs."""
    def codegen(context, builder, signature, args):
        if _PAUSE is not None:
            function = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(ir.VoidType(), []), _PAUSE)
            builder.call(function, [])
        return context.get_dummy_value()
    return types.void(), codegen


@intrinsic
def yield_core(typingctx):
    """``sched_yield()`` (POSIX): let another thread run on this core."""
    def codegen(context, builder, signature, args):
        if _CAN_YIELD:
            function = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(ir.IntType(32), []), "sched_yield")
            builder.call(function, [])
        return context.get_dummy_value()
    return types.void(), codegen


@intrinsic
def cycle_counter(typingctx):
    """The CPU's time-stamp counter (``llvm.readcyclecounter``, x86
    ``rdtsc``); 0 where it has none that user code may read."""
    def codegen(context, builder, signature, args):
        if not _HAS_CYCLE_COUNTER:
            return context.get_constant(types.int64, 0)
        function = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(64), []), "llvm.readcyclecounter")
        return builder.call(function, [])
    return types.int64(), codegen


@kernel(inline="always")
def wait_a_little(looks):
    """The pause between two looks at a counter, the ``looks``-th."""
    if looks < SPINS_BEFORE_YIELD:
        pause_hint()
    else:
        yield_core()


@kernel(inline="always")
def barrier(counter, target):
    """Arrive at a barrier of the team counting in ``counter[0]`` and wait
    until ``target`` arrivals (the team's size times the barriers passed,
    this one included) have been counted. Returns the counter ticks it
    waited (``cycle_counter``)."""
    arrived = cycle_counter()
    fetch_add(counter, 0, 1)
    looks = 0
    while load_acquire(counter, 0) < target:
        wait_a_little(looks)
        looks += 1
    return cycle_counter() - arrived


@kernel(inline="always")
def rendezvous(counter, tasks):
    """The first meeting of a team of ``tasks`` (``counter[0]`` set to 0
    before the team starts). Returns whether all arrived; if one waits
    longer than ``RENDEZVOUS_PATIENCE`` it poisons the counter, and then
    every task of the team, early or late, gets ``False``."""
    if fetch_add(counter, 0, 1) < 0:
        return False
    looks = 0
    while True:
        seen = load_acquire(counter, 0)
        if seen >= tasks:
            return True
        if seen < 0:
            return False
        if looks > SPINS_BEFORE_YIELD + RENDEZVOUS_PATIENCE:
            # Fails if a task arrived since ``seen``: then look again.
            if compare_exchange(counter, 0, seen, POISON):
                return False
        wait_a_little(looks)
        looks += 1


def layer_runs_tasks_together():
    """Whether numba's threading layer runs each task of a parallel loop
    with as many tasks as threads on a thread of its own (OpenMP and
    workqueue do; TBB may not), so that a team can meet. Starts the layer."""
    import numba
    from numba.np.ufunc import parallel
    parallel._launch_threads()
    return numba.threading_layer() in ("omp", "workqueue")
