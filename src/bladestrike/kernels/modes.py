"""Numba kernels of the cantilever eigenfunctions: values and xi-derivatives from a mode table.

The stable form and the mode table (float64, shape (4, n): rows b, sigma, A, exp(-b)) are
described in :mod:`bladestrike.modes`, which builds the table; positions are xi = x / L.
"""

import math

from .._jit import inline_kernel, kernel


@inline_kernel
def _mode_terms(table, i, xi):
    # The pieces of mode i at xi: (grow - mirror, grow + mirror, decay, cos, sin) with
    # grow = A exp(b (xi - 1)), mirror = A exp(-b (1 + xi)), decay = exp(-b xi). One
    # exponential serves all three: grow = A E / decay, mirror = A E decay, E = exp(-b)
    # (no underflow for b < 700, i.e. beyond MAX_MODES).
    b = table[0, i]
    z = b * xi
    decay = math.exp(-z)
    ae = table[2, i] * table[3, i]
    grow = ae / decay
    mirror = ae * decay
    return grow - mirror, grow + mirror, decay, math.cos(z), math.sin(z)


@kernel
def eval_modes(table, xi, out):
    """Evaluate eigenfunctions and their first two xi-derivatives.

    Parameters
    ----------
    table : ndarray, shape (4, n)
        Mode table from :func:`bladestrike.modes.mode_table`.
    xi : ndarray, shape (m,)
        Positions x / L in [0, 1].
    out : ndarray, shape (3, n, m)
        Written: out[0] = phi, out[1] = dphi/dxi, out[2] = d2phi/dxi2.
    """
    n = table.shape[1]
    for i in range(n):
        b = table[0, i]
        sigma = table[1, i]
        for j in range(xi.shape[0]):
            odd, even, decay, c, s = _mode_terms(table, i, xi[j])
            out[0, i, j] = odd + (decay - c) + sigma * s
            out[1, i, j] = b * (even - decay + s + sigma * c)
            out[2, i, j] = b * b * (odd + decay + c - sigma * s)


@inline_kernel
def eval_phi_at(table, xi, out):
    """Eigenfunction values phi_i(xi) at one position, written into ``out`` (n,)."""
    for i in range(table.shape[1]):
        odd, _, decay, c, s = _mode_terms(table, i, xi)
        out[i] = odd + (decay - c) + table[1, i] * s


@inline_kernel
def transpose_times(matrix, vector, out):
    """out = matrix^T @ vector with explicit loops (no BLAS call, no allocation)."""
    for k in range(matrix.shape[1]):
        acc = 0.0
        for j in range(matrix.shape[0]):
            acc += matrix[j, k] * vector[j]
        out[k] = acc


@inline_kernel
def modal_point(table, vectors, xi, phi, out):
    """The point's modal vector p = V^T phi(xi) into ``out`` (n,) (``phi`` (n,): written
    with the eigenfunction values phi(xi)); V: M-orthonormal modes (n, n) in columns."""
    eval_phi_at(table, xi, phi)
    transpose_times(vectors, phi, out)
