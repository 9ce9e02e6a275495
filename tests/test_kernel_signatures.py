"""No argument walls: every compiled kernel of the engine takes few arguments.

The engine's data travels as named records (``engine.records``), so a kernel
takes a handful of them rather than dozens of arrays in an order that a swap
would break silently. This test reads the source (no compilation): every
function of ``engine/*.py`` decorated with ``kernel``, ``njit`` or ``jit``
(bare or called with options) may take at most ``MAX_DATA_ARGUMENTS``
besides the scene's literal flags (``FLAGS``), and ``MAX_ARGUMENTS`` in all,
except the scalar contact geometry of ``engine/contact.py`` listed in
``SCALAR_GEOMETRY`` (vectors as tuples) and the two per-pair helpers of
``PER_PAIR_HELPERS``, each with a bound of its own so that none can grow.
"""
import ast
from pathlib import Path

import pytest

ENGINE = Path(__file__).resolve().parents[1] / "engine"

#: The scene's flags, and whether a block's rows hold crossing pairs
#: (``forces.own_spheroid_pairs``): they must stay constant arguments of
#: their own for numba to remove the unused branches (``engine/records.py``).
FLAGS = {"spheroid", "capped", "heun", "stress", "velocity", "contacts", "energy",
         "holds_crossing"}

#: The most arguments a kernel may take besides the flags (records hold the
#: data), and in all (``measure._pair_row``: five flags, and the row index
#: besides the ten of ``measure.pair_rows``, whose parallel loop calls it).
MAX_DATA_ARGUMENTS = 8
MAX_ARGUMENTS = 11

#: Inline scalar functions of the contact geometry (docs/model.md, section 3):
#: they take vectors as 3-tuples and a spheroid's semi-axes as a 2-tuple
#: (``engine/contact.py``), and no array. Their bound is checked separately
#: so that it cannot grow (it was 16 while they took every component as an
#: argument of its own).
SCALAR_GEOMETRY = {"spheroid_contact", "_contact_function_curvature",
                   "_contact_function_value", "_contact_function_slope",
                   "separated_along_centre_line", "_solve_shape_system"}
MAX_SCALAR_GEOMETRY_ARGUMENTS = 8

#: Inline helpers called once per listed pair inside the pair loops: they
#: take the arrays of the records one by one, because a record field read
#: in the pair loop costs an atomic reference count per array and pair
#: (alpha = 1.02 ran 43 % slower on one thread; docs/performance.md).
PER_PAIR_HELPERS = {"pair_separation", "pair_contact"}
MAX_PER_PAIR_ARGUMENTS = 11

DECORATORS = {"kernel", "njit", "jit"}


def _decorator_name(node):
    target = node.func if isinstance(node, ast.Call) else node
    if isinstance(target, ast.Attribute):
        return target.attr
    return getattr(target, "id", None)


def kernels():
    """``(file name, function name, argument names)`` of every kernel."""
    found = []
    for path in sorted(ENGINE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.FunctionDef) and any(
                    _decorator_name(d) in DECORATORS for d in node.decorator_list):
                args = node.args
                names = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
                names += [a.arg for a in (args.vararg, args.kwarg) if a is not None]
                found.append((path.name, node.name, tuple(names)))
    return found


def test_kernels_are_found():
    names = {name for _, name, _ in kernels()}
    # the step, the force pass and a measurement kernel are all seen
    assert {"advance", "block_forces", "pair_rows", "spheroid_contact"} <= names
    assert SCALAR_GEOMETRY <= names


@pytest.mark.parametrize("where, name, arguments", kernels(),
                         ids=[f"{where}:{name}" for where, name, _ in kernels()])
def test_kernel_takes_few_arguments(where, name, arguments):
    if name in SCALAR_GEOMETRY:
        assert where == "contact.py"
        assert len(arguments) <= MAX_SCALAR_GEOMETRY_ARGUMENTS
        return
    if name in PER_PAIR_HELPERS:
        assert where == "forces.py"
        assert len(arguments) <= MAX_PER_PAIR_ARGUMENTS
        return
    data = [a for a in arguments if a not in FLAGS]
    assert len(data) <= MAX_DATA_ARGUMENTS, (
        f"{where}: {name} takes {len(data)} data arguments: pass records "
        f"(engine/records.py)")
    assert len(arguments) <= MAX_ARGUMENTS
