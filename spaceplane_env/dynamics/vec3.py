"""Small fixed-size linear algebra for the compiled kernels: 3-vectors and 3x3 blocks as tuples.

Inlined into their callers (``inline="always"``), so they take the caller's fast-math flags and
compile to the same arithmetic as the expressions written out; the tuples vanish in the
compiled code. Symmetric 3x3 blocks are 6-tuples (xx, xy, xz, yy, yz, zz), general ones
row-major 9-tuples.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def cross3(a, b):
    """a x b of two 3-tuples."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


@njit(cache=True, inline="always")
def add_sym(s, g, w):
    """The symmetric block s (xx, xy, xz, yy, yz, zz) + the upper triangle of g w^T."""
    return (
        s[0] + g[0] * w[0],
        s[1] + g[0] * w[1],
        s[2] + g[0] * w[2],
        s[3] + g[1] * w[1],
        s[4] + g[1] * w[2],
        s[5] + g[2] * w[2],
    )


@njit(cache=True, inline="always")
def sub_outer(s, g, u):
    """The 3x3 block s (row-major 9-tuple) - g u^T."""
    return (
        s[0] - g[0] * u[0],
        s[1] - g[0] * u[1],
        s[2] - g[0] * u[2],
        s[3] - g[1] * u[0],
        s[4] - g[1] * u[1],
        s[5] - g[1] * u[2],
        s[6] - g[2] * u[0],
        s[7] - g[2] * u[1],
        s[8] - g[2] * u[2],
    )


@njit(cache=True, inline="always")
def sym_adjugate(s):
    """The adjugate (cofactors) of the symmetric block ``s``, and its determinant: s^-1 is the
    adjugate over the determinant."""
    a, b, c, d, e, f = s
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    c11 = a * f - c * c
    c12 = b * c - a * e
    c22 = a * d - b * b
    return (c00, c01, c02, c11, c12, c22), a * c00 + b * c01 + c * c02


@njit(cache=True, inline="always")
def put3(out, o, v):
    """out[o : o + 3] = the 3-tuple v."""
    out[o] = v[0]
    out[o + 1] = v[1]
    out[o + 2] = v[2]
