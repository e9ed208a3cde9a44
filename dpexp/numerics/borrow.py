"""Borrowed array views for the compiled loop: no reference counting in the hot path.

Numba counts references to every array a function or an inlined helper receives, with an atomic
increment and decrement of its owner (NRT_incref / NRT_decref). In the closed loop that was about 140
pairs per step, over a third of a run's time. :func:`borrow` returns a view of the same memory with
no owner (what ``numba.carray`` gives for a raw pointer), for which numba emits no atomic operation.

A borrowed view is valid only while its owner lives, so it is taken of arrays the Python caller owns
for the duration of the compiled call (its arguments), never of an array the compiled function
allocates itself.
"""

from __future__ import annotations

import numba
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def _voidptr(typingctx, addr):
    """The integer address ``addr`` as a void pointer."""

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return types.voidptr(addr), codegen


@njit(cache=True, inline="always")
def borrow(a):
    """A view of the C-contiguous array ``a`` without an owner (see the module docstring)."""
    if not a.flags.c_contiguous:
        raise ValueError("borrow: the array must be C-contiguous")
    return numba.carray(_voidptr(a.ctypes.data), a.shape, a.dtype)
