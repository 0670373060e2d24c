"""Numba kernels of the cantilever eigenfunctions: values and xi-derivatives from a mode table.

The stable form and the mode table (float64, shape (5, n): rows b, sigma, A, exp(-b) and
delta = b - (2 i + 1) HALF_PI) are described in :mod:`bladestrike.model.modes`, which builds the
table; positions are xi = x / L.

:func:`eval_modes` evaluates every mode with its own exponential, cosine and sine. The
values at one point (:func:`eval_phi_at`, a strike's impulse direction) take them for the
modes i >= 1 from three of them: with h = HALF_PI xi, the roots are b_i = (2 i + 1) HALF_PI
+ delta_i (|delta_i| <= 0.0184 for i >= 1, and falling like 2 exp(-b_i)), so

    exp(-b_i xi) = exp(-h)^(2 i + 1) exp(-delta_i xi),
    exp(i b_i xi) = exp(i h)^(2 i + 1) exp(i delta_i xi),

the powers by one multiplication a mode and the small factors by their Taylor series
(truncation below 3e-19 for |delta_i xi| <= 0.0184: terms to t^6 for cos, t^7 for sin and
exp). Each multiplication rounds by a few units of the last place u, so mode i is within
about 4 (i + 1) u of the formula evaluated exactly (measured against 40-digit arithmetic
for 200 modes; tests/test_modes.py holds the bound (8 (i + 1) + 16) u), against about 2 b_i u ~ 6
(i + 1) u from rounding
the argument b_i xi of the direct evaluation.
"""

import math

from .._jit import inline_kernel, kernel

#: pi / 2 as the recurrence of eval_phi_at uses it (the table's delta_i is relative to it).
HALF_PI = math.pi / 2.0


@inline_kernel
def _hyperbolic(table, i, decay):
    # (grow - mirror, grow + mirror) of mode i from decay = exp(-b xi): grow = A exp(b (xi
    # - 1)) = A E / decay and mirror = A exp(-b (1 + xi)) = A E decay, E = exp(-b) (no
    # underflow for b < 700, i.e. beyond MAX_MODES).
    ae = table[2, i] * table[3, i]
    grow = ae / decay
    mirror = ae * decay
    return grow - mirror, grow + mirror


@inline_kernel
def _mode_terms(table, i, xi):
    # The pieces of mode i at xi: (grow - mirror, grow + mirror, decay, cos, sin), decay =
    # exp(-b xi): one exponential serves all three.
    z = table[0, i] * xi
    decay = math.exp(-z)
    odd, even = _hyperbolic(table, i, decay)
    return odd, even, decay, math.cos(z), math.sin(z)


@inline_kernel
def _phi(table, i, odd, decay, c, s):
    # phi_i from the pieces of _mode_terms.
    return odd + (decay - c) + table[1, i] * s


@kernel
def eval_modes(table, xi, out):
    """Evaluate eigenfunctions and their first two xi-derivatives.

    Parameters
    ----------
    table : ndarray, shape (5, n)
        Mode table from :func:`bladestrike.model.modes.mode_table`.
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
            out[0, i, j] = _phi(table, i, odd, decay, c, s)
            out[1, i, j] = b * (even - decay + s + sigma * c)
            out[2, i, j] = b * b * (odd + decay + c - sigma * s)


@inline_kernel
def eval_phi_at(table, xi, out):
    """Eigenfunction values phi_i(xi) at one position, written into ``out`` (n,): mode 0
    directly, the others by the recurrence of the module docstring."""
    n = table.shape[1]
    odd, _, decay, c, s = _mode_terms(table, 0, xi)
    out[0] = _phi(table, 0, odd, decay, c, s)
    if n < 2:
        return
    h = HALF_PI * xi
    r = math.exp(-h)
    gr = math.cos(h)
    gi = math.sin(h)
    r2 = r * r                      # exp(-2 h) and exp(2 i h): the step from mode to mode
    g2r = gr * gr - gi * gi
    g2i = 2.0 * gr * gi
    power = r * r2                  # exp(-3 h) and exp(3 i h) = wr + i wi: mode 1
    wr = gr * g2r - gi * g2i
    wi = gr * g2i + gi * g2r
    for i in range(1, n):
        if i > 1:
            power *= r2
            wr, wi = wr * g2r - wi * g2i, wr * g2i + wi * g2r
        t = table[4, i] * xi
        t2 = t * t
        ct = 1.0 - t2 * (1.0 / 2.0 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0)))
        st = t * (1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0))))
        et = 1.0 - t * (1.0 - t * (1.0 / 2.0 - t * (1.0 / 6.0 - t * (
            1.0 / 24.0 - t * (1.0 / 120.0 - t * (1.0 / 720.0 - t * (1.0 / 5040.0)))))))
        decay = power * et
        odd, _ = _hyperbolic(table, i, decay)
        out[i] = _phi(table, i, odd, decay, wr * ct - wi * st, wr * st + wi * ct)


@inline_kernel
def matvec(matrix, vector, out):
    """out = matrix @ vector with explicit loops (no BLAS call, no allocation)."""
    for j in range(matrix.shape[0]):
        acc = 0.0
        for k in range(matrix.shape[1]):
            acc += matrix[j, k] * vector[k]
        out[j] = acc


@inline_kernel
def matvec_transposed(matrix, vector, out):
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
    matvec_transposed(vectors, phi, out)
