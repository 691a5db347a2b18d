"""Array views without reference counting, for the compiled plant's inner loops.

numba reference-counts every array view it makes (an atomic increment and decrement). Per
vehicle and step the row views of the shared batch arrays and of the workspaces cost more than
a tenth of the step on one thread, and far more with two (the counts sit on shared cache
lines). The views here carry no memory-info owner, so numba counts nothing; the caller keeps
the parent array alive (:func:`.integrator.keep_alive`).
"""

from numba import carray, njit, types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic


@intrinsic
def row_ptr(typingctx, arr, i):
    """Pointer to ``arr[i, 0, ...]`` of a C-contiguous array (no reference count taken)."""
    if not isinstance(arr, types.Array) or arr.layout != "C" or arr.ndim < 2:
        raise TypingError("plant kernel batch arrays must be C-contiguous, 2-D or more")

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], sig.args[1], types.intp)
        shape = cgutils.unpack_tuple(builder, ary.shape)
        stride = shape[1]
        for k in range(2, len(shape)):
            stride = builder.mul(stride, shape[k])
        return builder.gep(ary.data, [builder.mul(idx, stride)])

    return types.CPointer(arr.dtype)(arr, i), codegen


@intrinsic
def at_ptr(typingctx, arr, off):
    """Pointer to element ``off`` of a C-contiguous 1-D array (no reference count taken)."""
    if not isinstance(arr, types.Array) or arr.layout != "C" or arr.ndim != 1:
        raise TypingError("at_ptr needs a C-contiguous 1-D array")

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], sig.args[1], types.intp)
        return builder.gep(ary.data, [idx])

    return types.CPointer(arr.dtype)(arr, off), codegen


# Rows of the batch arrays as arrays without a memory-info owner. numba reference-counts every
# array view it makes (an atomic increment and decrement); per vehicle and step the seven row
# views of shared batch arrays cost more than a tenth of the step on one thread and, on the
# shared cache lines, far more with two. The parents outlive these rows (the caller holds them).
@njit(cache=True, inline="always")
def row1(A, i):
    return carray(row_ptr(A, i), A.shape[1])


@njit(cache=True, inline="always")
def row2(A, i):
    return carray(row_ptr(A, i), (A.shape[1], A.shape[2]))
