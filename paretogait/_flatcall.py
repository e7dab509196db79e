"""Calls of flat-convention C functions (:mod:`paretogait.codegen`) from Numba-compiled code, or from Python.

Separate from :mod:`paretogait.codegen` so that generating and caching C needs no Numba;
``paretogait.codegen.call_flat`` / ``call_ptr2`` resolve here on first use.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np

_VOID2 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)


from numba import config as _numba_config
from numba import njit

if _numba_config.DISABLE_JIT:

    _PY_FUNCS: dict[int, Any] = {}

    def _py_func(fptr: int) -> Any:
        f = _PY_FUNCS.get(int(fptr))
        if f is None:
            f = _PY_FUNCS[int(fptr)] = _VOID2(int(fptr))
        return f

    def call_ptr2(fptr: int, a: int, b: int) -> None:
        """Call the C function ``void f(void*, void*)`` at address ``fptr`` (ctypes: JIT disabled)."""
        _py_func(fptr)(int(a), int(b))

    def call_flat(fptr: int, x: np.ndarray, y: np.ndarray) -> None:
        """``f(x, y)`` for the flat-convention function at ``fptr`` (ctypes: JIT disabled)."""
        _py_func(fptr)(x.ctypes.data, y.ctypes.data)

else:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def call_ptr2(typingctx: Any, fptr: Any, a: Any, b: Any) -> Any:
        """Call the C function ``void f(void*, void*)`` at address ``fptr`` (all three integers)."""
        if not all(isinstance(t, types.Integer) for t in (fptr, a, b)):
            return None
        sig = types.void(fptr, a, b)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            i8p = ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [i8p, i8p])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(f, [builder.inttoptr(args[1], i8p), builder.inttoptr(args[2], i8p)])
            return context.get_dummy_value()

        return sig, codegen

    @njit(cache=True, inline="always")
    def call_flat(fptr: int, x: np.ndarray, y: np.ndarray) -> None:
        """``f(x, y)`` for the flat-convention function at ``fptr`` (contiguous float64 arrays)."""
        call_ptr2(fptr, x.ctypes.data, y.ctypes.data)


@njit(cache=True)
def _call_rows(fptr: int, X: np.ndarray, Y: np.ndarray) -> None:
    for k in range(X.shape[0]):
        call_flat(fptr, X[k], Y[k])
