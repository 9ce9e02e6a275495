"""The scene's literal flags as constants of the IR, so that numba drops the
branches of the other variants before it types the code: the compiler pass
``LiteralFlagConstants`` behind ``engine.jit.kernel``.

The kernels take the scene's choices (``spheroid``, ``capped``, ``heun``, the
measured groups) as literal arguments (docs/engine.md). numba types a literal
argument as its value, but its branch pruning (``DeadBranchPrune``) reads only
conditions on constants of the IR, never on a literal argument: without this
pass both branches of every ``if spheroid:`` are typed, every kernel they
call is compiled, and LLVM throws the dead one away only afterwards. A sphere
variant compiled the Perram–Wertheim solve, and a Heun step the Verlet step
(measured: docs/testing.md, "What the fast tier costs").

The pass runs before numba's first ``DeadBranchPrune``. For each argument
typed as a literal boolean it replaces the argument's definition,
``x = arg(i)``, by the constant ``x = const(value)``, and then every copy of
it (``x.1 = literally(x)``, the items of ``a, b = literally(a),
literally(b)``, which numba names anew) by the constant too. numba's own
pruning then removes the untaken branches, also those of the
``inline="always"`` helpers once they are inlined (it prunes again after
inlining). The flags still reach the kernels they call as literal types
(a constant of the IR is typed as a literal), so those are pruned alike.

The code that remains is the code that ran before: LLVM removed the dead
branches anyway, and the fused multiply-adds (``engine.fusion``) of the live
code are the same (checked: the same floating-point operations in every
compiled kernel, docs/testing.md). A call with plain booleans (no literal
types) is left alone: ``numba.literally`` then asks for the literal variant
as before.

Tests: the bit-for-bit tests (tests/test_cache_determinism.py,
tests/test_reference_values.py) and tests/test_fusion.py.
"""
import numba
from numba.core import ir, types
from numba.core.compiler_machinery import FunctionPass, register_pass


def _single_definition(func_ir, var):
    definitions = func_ir._definitions.get(var.name, [])
    return definitions[0] if len(definitions) == 1 else None


def _flag_value(func_ir, value, flags, depth=0):
    """The flag ``value`` (an IR expression) passes on, or None: a variable
    known to hold a flag, a copy of one, ``literally(flag)``, or an item of
    a tuple of such (``a, b = literally(a), literally(b)``)."""
    if depth > 8:
        return None
    if isinstance(value, ir.Var):
        if value.name in flags:
            return flags[value.name]
        definition = _single_definition(func_ir, value)
        return None if definition is None else _flag_value(func_ir, definition, flags,
                                                           depth + 1)
    if not isinstance(value, ir.Expr):
        return None
    if value.op == "call":
        callee = _single_definition(func_ir, value.func)
        if (isinstance(callee, (ir.Global, ir.FreeVar)) and callee.value is numba.literally
                and len(value.args) == 1 and not value.kws):
            return _flag_value(func_ir, value.args[0], flags, depth + 1)
        return None
    if value.op == "static_getitem" and isinstance(value.index, int):
        source = _single_definition(func_ir, value.value)
        if isinstance(source, ir.Expr) and source.op == "exhaust_iter":
            source = _single_definition(func_ir, source.value)
        if (isinstance(source, ir.Expr) and source.op == "build_tuple"
                and value.index < len(source.items)):
            return _flag_value(func_ir, source.items[value.index], flags, depth + 1)
    return None


def _make_constant(func_ir, stmt, value):
    constant = ir.Const(value, stmt.value.loc)
    func_ir._definitions[stmt.target.name] = [
        constant if definition is stmt.value else definition
        for definition in func_ir._definitions.get(stmt.target.name, [])]
    stmt.value = constant


@register_pass(mutates_CFG=False, analysis_only=False)
class LiteralFlagConstants(FunctionPass):
    """The rewrite of the module docstring."""

    _name = "engine_literal_flag_constants"

    def __init__(self):
        FunctionPass.__init__(self)

    def run_pass(self, state):
        func_ir = state.func_ir
        literal = {index: argument.literal_value for index, argument in enumerate(state.args)
                   if isinstance(argument, types.BooleanLiteral)}
        if not literal:
            return False
        flags = {}  # variable name -> the flag's value
        for block in func_ir.blocks.values():
            for stmt in block.body:
                if (isinstance(stmt, ir.Assign) and isinstance(stmt.value, ir.Arg)
                        and stmt.value.index in literal
                        and len(func_ir._definitions.get(stmt.target.name, [])) == 1):
                    flags[stmt.target.name] = literal[stmt.value.index]
                    _make_constant(func_ir, stmt, flags[stmt.target.name])
        changed = bool(flags)
        while changed:
            changed = False
            for block in func_ir.blocks.values():
                for stmt in block.body:
                    if (not isinstance(stmt, ir.Assign) or stmt.target.name in flags
                            or isinstance(stmt.value, (ir.Const, ir.Arg))
                            or len(func_ir._definitions.get(stmt.target.name, [])) != 1):
                        continue
                    value = _flag_value(func_ir, stmt.value, flags)
                    if value is not None:
                        flags[stmt.target.name] = value
                        _make_constant(func_ir, stmt, value)
                        changed = True
        return bool(flags)
