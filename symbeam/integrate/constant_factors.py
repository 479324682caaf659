"""Constant factors first: an SX rewrite that lets a step's per-traversal products be hoisted.

Automatic differentiation of the coupling leaves the step's expressions with constant factors
spread along product chains: the mode-shape slope at the wheel enters as
``g_4 * (g_3 * (2 * (T_1 * g_1)))``, with ``T_1`` a table entry and the ``g`` per-traversal
constants, so every step performs four multiplications where one would do. CasADi's SX
graph does not reassociate, and its common-subexpression elimination does not see that
``x * y`` and ``y * x`` are the same product.

:func:`fold_constant_factors` rebuilds a Function instruction by instruction with each
value held as (constant factor, variable part):

- a product multiplies the constant factors together and the variable parts together;
  ``2 x``, ``-x`` and a division by a constant only change the factor;
- a sum of two terms with the same variable part adds their factors;
- any other operation, and any value used more than once (whose product is then computed
  once, not at each use), materialises ``factor * variable`` first;
- the operands of a product or a sum of two variable parts are put in the order of the
  instructions that made them, so that ``x * y`` and ``y * x`` become one expression for
  ``ca.cse``.

The constant factors are then expressions of the constant inputs alone, which
:func:`casadi.extract_parametric` can take out of the step. The result equals the original
to rounding: the operations are the same real-number algebra, multiplied in another order.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

__all__ = ["fold_constant_factors"]

_UNARY_FACTOR = (ca.OP_NEG, ca.OP_TWICE)


def fold_constant_factors(f: ca.Function, constant_inputs: Sequence[int]) -> ca.Function:
    """``f`` (an SXFunction) with constant factors multiplied first and commuted products shared.

    ``constant_inputs``: indices of the inputs that are constant for the caller (per-traversal
    values); the others are the variables. Same name, inputs and outputs as ``f``.
    """
    if not f.is_a("SXFunction"):
        raise TypeError(f"fold_constant_factors needs an SXFunction, not {f.class_name()}")
    constant = set(constant_inputs)
    inputs = f.sx_in()
    n = f.n_instructions()
    # how often each instruction's result is read (a value read twice is materialised once)
    uses = [0] * n
    writer: dict[int, int] = {}
    for k in range(n):
        op = f.instruction_id(k)
        if op not in (ca.OP_INPUT, ca.OP_CONST):
            for slot in f.instruction_input(k):
                uses[writer[slot]] += 1
        if op != ca.OP_OUTPUT:
            writer[f.instruction_output(k)[0]] = k
    # work slot -> (factor or None for 1, variable part or None for a constant, order key of the variable part)
    work: dict[int, tuple] = {}
    outputs = [[ca.SX(0)] * f.nnz_out(i) for i in range(f.n_out())]

    def value(r) -> ca.SX:
        factor, var, _ = r
        if var is None:
            return factor
        return var if factor is None else factor * var

    def factor_of(r) -> ca.SX:
        return ca.SX(1) if r[0] is None else r[0]

    for k in range(n):
        op = f.instruction_id(k)
        slots = f.instruction_input(k)
        if op == ca.OP_INPUT:
            e = inputs[slots[0]].nz[slots[1]]
            work[f.instruction_output(k)[0]] = (e, None, k) if slots[0] in constant else (None, e, k)
            continue
        if op == ca.OP_CONST:
            work[f.instruction_output(k)[0]] = (ca.SX(f.instruction_constant(k)), None, k)
            continue
        if op == ca.OP_OUTPUT:
            out = f.instruction_output(k)
            outputs[out[0]][out[1]] = value(work[slots[0]])
            continue
        args = [work[s] for s in slots]
        a = args[0]
        b = args[1] if len(args) > 1 else None
        if op in (ca.OP_MUL, ca.OP_ADD) and a[1] is not None and b[1] is not None and a[2] > b[2]:
            a, b = b, a
        if op == ca.OP_MUL:
            if a[1] is None and b[1] is None:
                r = (a[0] * b[0], None, k)
            elif a[1] is None or b[1] is None:
                var = b if a[1] is None else a
                r = (factor_of(a) * factor_of(b), var[1], var[2])  # the constant operand has a factor
            else:
                r = (None if a[0] is None and b[0] is None else factor_of(a) * factor_of(b), a[1] * b[1], k)
        elif op in _UNARY_FACTOR and a[1] is not None:
            r = (ca.SX.unary(op, factor_of(a)), a[1], a[2])
        elif op == ca.OP_DIV and a[1] is not None and b[1] is None:
            r = (factor_of(a) / b[0], a[1], a[2])
        elif op in (ca.OP_ADD, ca.OP_SUB) and a[1] is not None and b[1] is not None and ca.is_equal(a[1], b[1], 0):
            r = (ca.SX.binary(op, factor_of(a), factor_of(b)), a[1], a[2])
        else:
            values = [value(x) for x in (a, b) if x is not None]
            e = ca.SX.unary(op, values[0]) if b is None else ca.SX.binary(op, values[0], values[1])
            r = (e, None, k) if all(x[1] is None for x in (a, b) if x is not None) else (None, e, k)
        if uses[k] > 1 and r[0] is not None and r[1] is not None:
            r = (None, r[0] * r[1], k)
        work[f.instruction_output(k)[0]] = r
    results = [ca.SX(f.sparsity_out(i), ca.vertcat(*outputs[i])) if outputs[i] else ca.SX(f.sparsity_out(i))
               for i in range(f.n_out())]
    return ca.Function(f.name(), inputs, [ca.cse(r) for r in results], f.name_in(), f.name_out())
