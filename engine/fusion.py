"""Fused multiply-adds decided by the source, not by LLVM: the compiler pass
behind ``engine.jit.kernel`` (why: see ``engine.jit`` and docs/determinism.md).

``FuseMultiplyAdd`` runs on numba's typed IR, after the inlining of
``inline="always"`` helpers and before the parallel loops are outlined. It
rewrites every float64 ``x * y`` whose only use is an addition or a
subtraction in the same block into one call of ``llvm.fma`` (``x * y + z``
rounded once):

    x * y + z,  z + x * y  ->  fma(x, y, z)
    x * y - z              ->  fma(x, y, -z)
    z - x * y              ->  fma(-x, y, z)

(``+=`` and ``-=`` alike). When both operands are such products the left one
is fused. Negation is exact, so each form is ``x * y +- z`` rounded once. The
rule reads only the function's own IR, so every copy of a computation (in
every kernel that inlines it, compiled now or loaded from the cache) is fused
the same way. LLVM receives no fast-math flag and may not change any result.

Tests: ``tests/test_cache_determinism.py`` (and the bit-for-bit tests of
``tests/test_engine_api.py``); ``tests/test_fusion.py`` checks the rewrite.
"""
import operator

from llvmlite import ir as llvm_ir
from numba.core import ir, types
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import FunctionPass, register_pass
from numba.core.lowering import Lower
from numba.core.typed_passes import NativeLowering
from numba.core.ir_utils import mk_unique_var
from numba.core.typed_passes import InlineOverloads
from numba.core.untyped_passes import IRProcessing
from numba.extending import intrinsic

from .pruning import LiteralFlagConstants


def _fma_intrinsic(negate_product, negate_addend):
    """An intrinsic ``f(x, y, z) = (+-x) * y + (+-z)``, rounded once."""

    def typer(typingctx, x, y, z):
        if not all(arg == types.float64 for arg in (x, y, z)):
            return None

        def codegen(context, builder, signature, args):
            x, y, z = args
            if negate_product:
                x = builder.fneg(x)
            if negate_addend:
                z = builder.fneg(z)
            double = llvm_ir.DoubleType()
            fma = builder.module.declare_intrinsic(
                "llvm.fma", [double], llvm_ir.FunctionType(double, [double] * 3))
            return builder.call(fma, [x, y, z])

        return types.float64(types.float64, types.float64, types.float64), codegen

    return typer


def _intrinsic(name, negate_product, negate_addend):
    typer = _fma_intrinsic(negate_product, negate_addend)
    typer.__name__ = name
    return intrinsic(typer)


#: ``x * y + z``, ``x * y - z`` and ``z - x * y``, each rounded once.
multiply_add = _intrinsic("multiply_add", False, False)
multiply_subtract = _intrinsic("multiply_subtract", False, True)
negated_multiply_add = _intrinsic("negated_multiply_add", True, False)

_ADD = (operator.add, operator.iadd)
_SUBTRACT = (operator.sub, operator.isub)


def _arithmetic(expr):
    """``(operator, lhs, rhs)`` of a binary (or in-place) operation, else None."""
    if not isinstance(expr, ir.Expr):
        return None
    if expr.op == "binop":
        return expr.fn, expr.lhs, expr.rhs
    if expr.op == "inplace_binop":
        return expr.immutable_fn, expr.lhs, expr.rhs
    return None


def _use_counts(blocks):
    """How many times each variable is read."""
    counts = {}
    for block in blocks.values():
        for stmt in block.body:
            target = stmt.target if isinstance(stmt, ir.Assign) else None
            for var in stmt.list_vars():
                if var is not target:
                    counts[var.name] = counts.get(var.name, 0) + 1
    return counts


def _float64(typemap, *variables):
    return all(typemap.get(var.name) == types.float64 for var in variables)


@register_pass(mutates_CFG=False, analysis_only=False)
class FuseMultiplyAdd(FunctionPass):
    """The rewrite of the module docstring."""

    _name = "engine_fuse_multiply_add"

    def __init__(self):
        FunctionPass.__init__(self)

    def run_pass(self, state):
        func_ir, typemap, calltypes = state.func_ir, state.typemap, state.calltypes
        uses = _use_counts(func_ir.blocks)
        fused = 0
        for block in func_ir.blocks.values():
            body = []
            # Single-use float64 products of this block not yet fused:
            # target name -> (position in ``body``, product expression).
            products = {}
            for stmt in block.body:
                if isinstance(stmt, ir.Assign):
                    replacement = self._fused(stmt, products, typemap, calltypes, block,
                                              body, func_ir, state.typingctx)
                    # A redefinition of a product or of a factor (the IR is no
                    # longer SSA once phis are stripped) ends its candidacy.
                    for name, (_, product) in list(products.items()):
                        if stmt.target.name in (name, product.lhs.name, product.rhs.name):
                            del products[name]
                    if replacement is not None:
                        fused += 1
                        stmt = replacement
                    elif self._is_product(stmt, typemap, uses):
                        products[stmt.target.name] = (len(body), stmt.value)
                body.append(stmt)
            block.body = [stmt for stmt in body if stmt is not None]
        return fused > 0

    @staticmethod
    def _is_product(stmt, typemap, uses):
        """Whether ``stmt`` is ``t = x * y`` in float64 with ``t`` read once
        (and not one of its own factors)."""
        arithmetic = _arithmetic(stmt.value)
        if (arithmetic is None or stmt.value.op != "binop"
                or arithmetic[0] is not operator.mul):
            return False
        _, x, y = arithmetic
        return (uses.get(stmt.target.name) == 1
                and stmt.target.name not in (x.name, y.name)
                and _float64(typemap, stmt.target, x, y))

    @staticmethod
    def _fused(stmt, products, typemap, calltypes, block, body, func_ir, typingctx):
        """``stmt`` as a fused call when it adds or subtracts a pending
        product, else None; the product's statement in ``body`` becomes None
        and the callee's definition is appended to ``body``."""
        arithmetic = _arithmetic(stmt.value)
        if arithmetic is None:
            return None
        fn, lhs, rhs = arithmetic
        if (fn not in _ADD + _SUBTRACT or lhs.name == rhs.name
                or not _float64(typemap, stmt.target, lhs, rhs)):
            return None
        if lhs.name in products:
            product_name, addend = lhs.name, rhs
            function = multiply_add if fn in _ADD else multiply_subtract
        elif rhs.name in products:
            product_name, addend = rhs.name, lhs
            function = multiply_add if fn in _ADD else negated_multiply_add
        else:
            return None
        position, product = products.pop(product_name)
        body[position] = None  # the product's only use is replaced here
        loc = stmt.loc
        callee = ir.Var(block.scope, mk_unique_var("$fused"), loc)
        function_type = typingctx.resolve_value_type(function)
        signature = typingctx.resolve_function_type(
            function_type, (types.float64,) * 3, {})
        typemap[callee.name] = function_type
        body.append(ir.Assign(ir.Global(function.__name__, function, loc), callee, loc))
        call = ir.Expr.call(callee, (product.lhs, product.rhs, addend), (), loc)
        calltypes[call] = signature
        definitions = func_ir._definitions
        definitions.pop(product_name, None)
        definitions[stmt.target.name] = [
            call if value is stmt.value else value
            for value in definitions.get(stmt.target.name, [])]
        return ir.Assign(call, stmt.target, loc)


class EngineCompiler(CompilerBase):
    """numba's nopython pipeline with ``FuseMultiplyAdd`` after the inlining
    of overloads (before the parallel loops are formed), and the literal
    flags as constants before numba's branch pruning
    (``engine.pruning.LiteralFlagConstants``)."""

    def define_pipelines(self):
        pipeline = DefaultPassBuilder.define_nopython_pipeline(self.state)
        pipeline.add_pass_after(LiteralFlagConstants, IRProcessing)
        pipeline.add_pass_after(FuseMultiplyAdd, InlineOverloads)
        self.adapt(pipeline)
        pipeline.finalize()
        return [pipeline]

    def adapt(self, pipeline):
        """A hook for the variants below."""


class _NoInlineLower(Lower):
    """numba's lowering, with the LLVM attribute ``noinline`` on the function."""

    def setup_function(self, fndesc):
        super().setup_function(fndesc)
        self.function.attributes.add("noinline")


@register_pass(mutates_CFG=True, analysis_only=False)
class NoInlineLowering(NativeLowering):
    """``NativeLowering`` whose function LLVM never inlines into a caller."""
    _name = "engine_noinline_lowering"

    @property
    def lowering_class(self):
        return _NoInlineLower


class NoInlineEngineCompiler(EngineCompiler):
    """``EngineCompiler`` for a function that stays its own machine-code
    function (``engine.jit.kernel(noinline=True)``).

    Why: the body of a parallel loop is compiled into a function that
    receives the loop's arrays through memory. When LLVM inlined the per-block
    work (``forces.block_forces``, the integrator's block steps) into it, the
    step ran about 30 % slower than when the work stayed a function of its
    own that takes the arrays as arguments (docs/performance.md). Serial
    kernels only: a parallel kernel is lowered by numba's parfor lowering."""

    def adapt(self, pipeline):
        for index, (pass_class, description) in enumerate(pipeline.passes):
            if pass_class is NativeLowering:
                pipeline.passes[index] = (NoInlineLowering, description)
                return
        raise ValueError("noinline kernel: numba's pipeline has no NativeLowering pass")
