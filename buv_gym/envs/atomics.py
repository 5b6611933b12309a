"""Atomic loads and stores of int64 array elements and the CPU's cycle counter, for compiled code that
hands work between threads without the GIL (``buv_gym.envs.threads``): numba has neither, and a plain
load in a spin loop may be hoisted out of it by the compiler."""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array


def _element_pointer(context: Any, builder: Any, array_type: Any, array: Any, index: Any) -> Any:
    data = make_array(array_type)(context, builder, array).data
    return builder.gep(data, [index])


def _atomic_load(typingctx: Any, array: Any, index: Any) -> Any:
    """``array[index]`` read with sequentially consistent ordering (``array``: int64, C-contiguous)."""
    if not (isinstance(array, types.Array) and array.dtype == types.int64 and isinstance(index, types.Integer)):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        ptr = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.load_atomic(ptr, "seq_cst", 8)

    return types.int64(array, index), codegen


def _atomic_store(typingctx: Any, array: Any, index: Any, value: Any) -> Any:
    """``array[index] = value`` written with sequentially consistent ordering."""
    if not (isinstance(array, types.Array) and array.dtype == types.int64 and isinstance(index, types.Integer)):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        ptr = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        val = context.cast(builder, args[2], signature.args[2], types.int64)
        builder.store_atomic(val, ptr, "seq_cst", 8)
        return context.get_dummy_value()

    return types.void(array, index, value), codegen


def _cycle_counter(typingctx: Any) -> Any:
    """The CPU's cycle (time-stamp) counter, ``llvm.readcyclecounter``: a clock for spin limits."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.int64(), codegen


def _int64_table_at(typingctx: Any, address: Any, length: Any) -> Any:
    """The int64 array of ``length`` values at ``address``, owned by no one (a kernel table the caller
    keeps alive while the worker uses it)."""
    ret = types.Array(types.int64, 1, "C")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        from numba.np.arrayobj import populate_array

        ary = make_array(ret)(context, builder)
        item = context.get_data_type(types.int64)
        populate_array(
            ary,
            data=builder.inttoptr(args[0], item.as_pointer()),
            shape=[args[1]],
            strides=[context.get_constant(types.intp, 8)],
            itemsize=context.get_constant(types.intp, 8),
            meminfo=None,
        )
        return ary._getvalue()

    return ret(address, length), codegen


atomic_load: Any = intrinsic(_atomic_load)
atomic_store: Any = intrinsic(_atomic_store)
cycle_counter: Any = intrinsic(_cycle_counter)
int64_table_at: Any = intrinsic(_int64_table_at)
