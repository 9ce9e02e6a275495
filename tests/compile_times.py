"""Where a cold run's compilation goes: CPU seconds per kernel, from numba's
compile events (docs/testing.md, "What the fast tier costs").

A pytest plugin; with an empty numba cache, from the repository root::

    PYTHONPATH=tests .venv/bin/python -m pytest -p compile_times -n 0

(one process: ``-n 0``; under pytest-xdist each worker counts its own and
none prints). At the end it prints, per kernel, how many specialisations
numba compiled and the CPU seconds of this thread spent compiling each
(its own work, without the kernels it compiled on the way: numba compiles a
callee while it types the caller), and of that the time LLVM took to
optimise and emit the machine code (``CodeLibrary.finalize``). With
``$COMPILE_TIMES`` set, every compiled signature is also written there as
JSON. CPU time of the compiling thread, not wall time, so that other load
on the machine counts less.
"""
import collections
import json
import os
import time

from numba.core import codegen, event

#: (kernel, signature) -> [own CPU seconds, LLVM seconds, compilations]
RECORDS = collections.defaultdict(lambda: [0.0, 0.0, 0])
_stack = []  # [key, start, CPU seconds of the compilations nested in it]


class _Listener(event.Listener):
    def on_start(self, ev):
        function = ev.data["dispatcher"].py_func
        key = (f"{function.__module__}.{function.__qualname__}", str(ev.data["args"]))
        _stack.append([key, time.thread_time(), 0.0])

    def on_end(self, ev):
        key, start, nested = _stack.pop()
        total = time.thread_time() - start
        if _stack:
            _stack[-1][2] += total
        record = RECORDS[key]
        record[0] += total - nested
        record[2] += 1


def _timed_finalize(finalize):
    def timed(self):
        start = time.thread_time()
        try:
            return finalize(self)
        finally:
            if _stack:
                RECORDS[_stack[-1][0]][1] += time.thread_time() - start
    return timed


def pytest_configure(config):
    event.register("numba:compile", _Listener())
    codegen.CPUCodeLibrary.finalize = _timed_finalize(codegen.CPUCodeLibrary.finalize)


def pytest_terminal_summary(terminalreporter):
    if not RECORDS:
        return  # nothing compiled here (or under pytest-xdist's controller)
    by_kernel = collections.defaultdict(lambda: [0.0, 0.0, 0])
    for (kernel, _), (own, llvm, count) in RECORDS.items():
        row = by_kernel[kernel]
        row[0] += own
        row[1] += llvm
        row[2] += count
    total = sum(row[0] for row in by_kernel.values())
    terminalreporter.section(f"numba compilation: {total:.0f} CPU s in "
                             f"{sum(row[2] for row in by_kernel.values())} specialisations")
    terminalreporter.write_line(f"{'kernel':48s} {'n':>4s} {'CPU s':>7s} {'LLVM s':>7s}")
    for kernel, (own, llvm, count) in sorted(by_kernel.items(), key=lambda kv: -kv[1][0]):
        if own >= 0.5:
            terminalreporter.write_line(f"{kernel:48s} {count:4d} {own:7.1f} {llvm:7.1f}")
    path = os.environ.get("COMPILE_TIMES")
    if path:
        with open(path, "w") as out:
            json.dump([dict(kernel=kernel, signature=signature, cpu_seconds=own,
                            llvm_seconds=llvm, compilations=count)
                       for (kernel, signature), (own, llvm, count) in RECORDS.items()],
                      out, indent=1)
        terminalreporter.write_line(f"written to {path}")
