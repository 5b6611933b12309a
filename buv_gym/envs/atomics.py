"""Atomic loads and stores of int64 array elements, the CPU's cycle counter, a call through a compiled
function's address and arrays over raw memory, for compiled code that hands work between threads
without the GIL (``buv_gym.envs.threads``) and reads the kernel's table (``buv_gym.envs.boundary``):
numba has none of them, and a plain load in a spin loop may be hoisted out of it by the compiler."""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array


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


def array_at(context: Any, builder: Any, ret: Any, address: Any, shape: list[Any], strides: list[Any]) -> Any:
    """LLVM code of an array of type ``ret`` over the memory at ``address`` (an int64 value) with these
    shape and strides (bytes; LLVM values), owned by no one: no reference count (the caller keeps the
    memory alive while the array is used)."""
    ary = make_array(ret)(context, builder)
    item = context.get_data_type(ret.dtype)
    populate_array(
        ary,
        data=builder.inttoptr(address, item.as_pointer()),
        shape=shape,
        strides=strides,
        itemsize=context.get_constant(types.intp, context.get_abi_sizeof(item)),
        meminfo=None,
    )
    return ary._getvalue()


def _int64_table_at(typingctx: Any, address: Any, length: Any) -> Any:
    """The int64 array of ``length`` values at ``address``, owned by no one (a kernel table the caller
    keeps alive while the worker uses it)."""
    ret = types.Array(types.int64, 1, "C")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return array_at(context, builder, ret, args[0], [args[1]], [context.get_constant(types.intp, 8)])

    return ret(address, length), codegen


def _call_compiled(typingctx: Any, address: Any, lo: Any, hi: Any, table: Any) -> Any:
    """Call the numba-compiled function at ``address`` (``step.task_step``'s native entry for (int64,
    int64, int64[::1]): :func:`compiled_address`) on ``(lo, hi, table)``; returns its status (0: done).
    A call through the address, not a compiled call: the caller's compilation does not link and
    optimise the whole kernel again."""
    argtys = (types.int64, types.int64, types.Array(types.int64, 1, "C"))

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        call_conv = context.call_conv
        fnty = call_conv.get_function_type(types.none, argtys)
        fn = builder.inttoptr(args[0], ir.PointerType(fnty))
        retty = call_conv.get_return_type(types.none).pointee
        ret = cgutils.alloca_once(builder, retty)
        builder.store(cgutils.get_null_value(retty), ret)
        excinfo = cgutils.alloca_once(builder, fnty.args[1].pointee, name="excinfo")
        packed = list(call_conv._get_arg_packer(argtys).as_arguments(builder, args[1:]))
        status = builder.call(fn, [ret, excinfo, *packed])
        return builder.sext(status, ir.IntType(64))

    return types.int64(address, lo, hi, table), codegen


def compiled_address(dispatcher: Any, args: tuple[Any, ...]) -> int:
    """The native entry's address of ``dispatcher``'s overload for the types of ``args`` (compiled or
    loaded from the cache if need be), for :func:`call_compiled`."""
    from numba import typeof

    sig = tuple(typeof(a) for a in args)
    if sig not in dispatcher.overloads:
        dispatcher.compile(sig)
    cres = dispatcher.overloads[sig]
    return int(cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name))


atomic_load: Any = intrinsic(_atomic_load)
atomic_store: Any = intrinsic(_atomic_store)
cycle_counter: Any = intrinsic(_cycle_counter)
int64_table_at: Any = intrinsic(_int64_table_at)
call_compiled: Any = intrinsic(_call_compiled)
