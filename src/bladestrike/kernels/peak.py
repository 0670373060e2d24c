"""Numba kernels: closed-form modal superposition and certified peak search.

Convention: float64 arrays, SI units, 0-based, no Python objects. After an impact every
rotating mode is a (modally damped) oscillator, so any linear output (tip deflection, root
moment, deflection at a point) is, with tau the time since impact,

    y(tau) = sum_k exp(-sigma_k tau) (a_k cos(omega_k tau) + b_k sin(omega_k tau)),
    a_k = c_k eta_k(0),  b_k = c_k (etadot_k(0) + sigma_k eta_k(0)) / omega_k,

with c_k the output's coefficient for mode k, sigma_k = zeta_k Omega_k and omega_k =
Omega_k sqrt(1 - zeta_k^2) (zeta_k = 0, the paper's undamped beam, gives sigma_k = 0 and
omega_k = Omega_k). Each term is Re(C_k exp(s_k tau)) with C_k = a_k - i b_k and s_k =
-sigma_k + i omega_k; |s_k| = Omega_k and the envelope decays, so for tau >= 0

    |d^j/dtau^j term_k| <= R_k Omega_k^j,   R_k = |C_k| = hypot(a_k, b_k):

every bound below, written with these, holds with damping as without. The modal spectrum
is one array ``spec`` of shape (3, n): rows Omega_k, sigma_k, omega_k
(:func:`bladestrike.kernels.free_response.spectrum`), modes in ascending Omega_k. Sums used below:
D_j = sum_k R_k Omega_k^j; the tail T_s = sum_{k >= s} R_k of the modes after the s
slowest bounds their part of y everywhere in the window.

Peak search (:func:`peak_abs`) finds max |y| over [0, duration] in three stages.

1. Screen. The fine grid has h = duration / intervals, GRID_PER_PERIOD or more intervals
   per period of the fastest mode. On an interval of width w the cubic Hermite interpolant
   H of the end values and slopes of a part y_p of the sum (the modes k in p) satisfies
   |y_p - H| <= sum_{k in p} R_k Omega_k^4 w^4 / 384, and H lies in the convex hull of its
   Bernstein coefficients (y0, y0 + w y0' / 3, y1 - w y1' / 3, y1) and of those of its two
   halves, so the largest of their sizes, B, bounds max|H| with no branch: a loop over
   intervals vectorises. Samples are taken in single precision from tables of exp(s_k t_j)
   shared by every strike at the same spectrum and window (:func:`peak_tables`); their
   rounding, and that of B and of the comparisons, is at most

       e_p = GRID_ROUNDING (2 s + 15) 2^-24 (sum_{k in p} R_k + w sum_{k in p} R_k Omega_k)

   (s modes: a sum of 2 s rounded products bounded by R_k resp. R_k Omega_k, each factor
   rounded once; the dozen operations of B; the value weights of the Hermite basis are
   positive and sum to 1 and the slope weights are at most 4/27 in size). Thresholds
   compared with single-precision bounds are first moved down to a single-precision number
   below them (:func:`_below`).

   Low-mode screen. The amplitudes of a tip deflection fall fast with the mode number, so
   the window's maximum is governed by the lowest modes. A coarse level is every m-th fine
   point (m a power of two, at most MAX_STRIDE), on which the s slowest modes have
   COARSE_PER_PERIOD or more intervals per period; the window's tables hold one level per
   distinct s (:func:`fill_tables`), and per strike the level of least estimated work is
   chosen (:func:`_choose_level`; none for amplitudes that do not fall, such as a root
   moment's: then the fine grid is screened with every mode). With y_s the s slowest modes
   and T_s the tail, on a coarse interval of width H = m h

       |y| <= |y_s| + T_s <= B_s + sum_{k<s} R_k Omega_k^4 H^4 / 384 + e_s + T_s.

   The coarse points are sampled with the s slow modes; the two coarse intervals at the
   largest of them are sampled on the fine grid with every mode first, the best fine sample
   is evaluated exactly (double precision, from the tables) and the fine interval next to
   it where the interpolant is largest is settled at once (stages 2 and 3) and skipped
   later: the running best value, which prunes, comes early and is a local maximum of y.
   Then only the runs of coarse intervals whose bound can still beat it are sampled on the
   fine grid with every mode (runs at most MERGE_POINTS fine points apart as one).

   Every sampled fine interval whose bound B + sum_k R_k Omega_k^4 h^4 / 384 + e_n, and
   then whose interpolant's exact maximum plus the same allowance, can still beat the best
   value is stored as a candidate with the position of that maximum.
2. Newton. Each candidate, highest bound first, whose interpolant's maximum lies inside it
   is polished by Newton's method on y' = 0 in double precision, from that maximum rounded
   to 1 / 2^START_BITS of the interval (reached by table rotations); a step rotates the
   phasors by a Taylor series of exp of the order its phase needs, or by sin and cos of its
   phases when it is above TAYLOR_PHASE, and Newton stops where the next step would change
   the value by at most 4 eps |y|. With y*, y', y'' there (off by at most e0, e1, e2, the
   rounding of an evaluation, below) and r the distance to the far end of the interval,
   Taylor's theorem bounds |y| on the whole interval by |y*| + e0 + (|y'| + e1) r when
   D_3 r <= 3 (|y''| - e2), y* y'' < 0 and 2 |y*| >= (|y''| + e2) r^2 (the cubic term
   cannot beat the curvature, and y cannot swing to -y*); then the interval is settled.
3. Refinement, for the candidates still open, in double precision with values and slopes
   at the ends of every piece (phasors rotated by tables, no sin/cos): the interval is cut
   into 2^L pieces at once, L the shallowest level (at most MAX_SEED) whose remainder is
   within what the candidate's interpolant leaves below the bar, or within half the
   tolerance; then pieces are halved, depth first, while they can beat the best value. A
   piece of width w is bounded by the smaller of B and its interpolant's maximum, plus

       sum_k R_k min(Omega_k^4 w^4 / 384, 2 + (8/27) Omega_k w) + e0 + (8/27) w e1

   (per mode, the fourth-derivative remainder, or |term| + |its interpolant|). At
   MAX_LEVEL levels a piece's width times D_1 is below e0, so its bound is below the bar.

The value is certified: the returned maximum M is within e0 of a value |y| takes, and

    max |y| <= M (1 + rtol) + noise,   noise = ROUNDOFF_FACTOR n eps D_0,

since every discarded interval's bound is at most M (1 + rtol) + noise. e0 = noise / 2
bounds the rounding of a double-precision evaluation of y: a phasor there is one table
entry (1 eps) times at most REANCHOR segment steps, one fine point and either START_BITS +
NEWTON_STEPS Newton rotations or 2^MAX_SEED + MAX_LEVEL refinement rotations, each a
complex product adding at most 2.2 eps (sqrt(5) u for the product, 1 eps for its factor):
below 330 eps of exp(s_k t); the sum adds (n + 1) eps D_0, and ROUNDOFF_FACTOR = 1024 covers
both for every n >= 1. e1 = e0 D_1 / D_0 and e2 = e0 D_2 / D_0 bound the same for y' and y''.
Where the maximum is interior and isolated its time is the polished point's, within
sqrt(4 eps |y* / y''|) of the critical point.

In the code, :func:`_peak_search` runs the stages segment by segment: a segment is the G
fine intervals whose phasors a table holds; its amplitudes (the C_k exp(s_k t) at its start)
are advanced from the previous segment by one multiplication and re-anchored with exact
sin/cos every REANCHOR segments, so that the tables of one segment serve the whole window
whatever its length (the drift bound is tested on windows of 1e4 periods). The sum of the
moduli of a segment's amplitudes bounds |y| from its start to the window's end, since every
exp(-sigma_k tau) falls: once it is below the bar M (1 + rtol) + noise / 2 (its own rounding
allowed for), nothing later can beat the best value and the search ends there (with modal
damping the high modes fade and this happens; undamped it costs n moduli a segment). Its stored
candidates are settled by :func:`_resolve` (stages 2 and 3) when the list of CANDIDATES
fills and at the segment's end. Helpers with one call site are inlined at the IR level
(``inline_kernel``) and take scalars or the few work arrays (an inlined helper costs an
atomic reference count per array argument and call); :func:`_resolve`, :func:`_refine`,
:func:`_hermite_max` and :func:`_peak_search` are kernels of their own, each compiled once.
:func:`_refine` runs only for the rare candidates that Newton does not settle, and inlined
into :func:`_resolve` it made numba's compilation of that function 2.5 times longer (a
cold ``bladestrike strike``: 57 s inlined, 43 s as a kernel, 2026-12-16).
"""

import math

import numpy as np

from .._jit import inline_kernel, kernel
from .free_response import amplitudes, exp_phase, free_state
from .free_response import phasor as _phasor

#: Fine grid intervals per period of the fastest mode (at least; rounded up so that the
#: coarsest stride divides the window's intervals).
GRID_PER_PERIOD = 2
#: Coarse grid intervals per period of the fastest low mode (at least).
COARSE_PER_PERIOD = 4
#: Largest coarse stride, in fine intervals (a power of two).
MAX_STRIDE = 64
#: Fewest coarse intervals of a window at the coarsest stride: a shorter window gets a
#: finer coarsest stride (it is cheap to screen anyway).
MIN_COARSE_INTERVALS = 8
#: Largest number of coarse levels: one per power of two up to MAX_STRIDE.
MAX_COARSE_LEVELS = 6
#: Fine table entries (modes x points) of one grid segment: the segment stays in cache.
SEGMENT_ENTRIES = 8192
#: Runs of coarse intervals to sample that are at most this many fine points apart are
#: sampled as one (a sampling call costs about as much as this many more points).
MERGE_POINTS = 48
#: Candidate intervals stored before they are settled.
CANDIDATES = 64
#: Segments of the phasor recurrence between exact re-anchoring.
REANCHOR = 64
#: Deepest refinement level; h / 2^48 is below the resolution of t in double precision.
MAX_LEVEL = 48
#: Deepest first level of a refinement (2^MAX_SEED pieces at once).
MAX_SEED = 5
#: Newton iterations of a polish (quadratic convergence: 4 usually suffice).
NEWTON_STEPS = 8
#: Rounding allowance of the search, noise = ROUNDOFF_FACTOR n eps sum_k R_k: twice the
#: rounding of one double-precision evaluation (module docstring).
ROUNDOFF_FACTOR = 1024.0
_EPS = np.finfo(np.float64).eps
#: Largest phase Omega_k |s| of a Newton step rotated by a Taylor series of exp instead of
#: sin and cos; the series' orders by phase: _TAYLOR_ORDERS[i] terms after 1 for phases up
#: to _TAYLOR_PHASES[i], each truncation below 3e-21 (0.05^11 / 11!, 1e-2^8 / 8!,
#: 1e-3^6 / 6!, 1e-5^4 / 4!).
TAYLOR_PHASE = 0.05
_TAYLOR_PHASES = (1e-5, 1e-3, 1e-2, TAYLOR_PHASE)
_TAYLOR_ORDERS = (3, 5, 7, 10)
#: 1 / j! for j = 0..10.
_INVERSE_FACTORIAL = np.array([1.0 / math.factorial(j) for j in range(11)])
#: Bits of the fraction of a fine interval at which a polish starts: its interpolant's
#: maximum rounded to 1 / 2^START_BITS, reached by START_BITS rotations from the tables.
START_BITS = 6
#: Unit roundoff of single precision (2^-24), in which the grid screens run.
_EPS32 = 2.0**-24
#: Safety factor on the rounding bound of the single-precision grids.
GRID_ROUNDING = 2.0

# Rows of the workspace's ``floats`` (shape (FLOAT_ROWS, max(n + 1, MAX_LEVEL + 2))).
_RADIUS = 0        # R_k
_TAIL = 1          # T_s, s = 0..n
_SEG_A = 2         # the segment's amplitudes (a, b at its start)
_SEG_B = 3
_NODE_A = 4        # amplitudes at a candidate's left end
_NODE_B = 5
_WORK_A = 6        # amplitudes at the point being evaluated
_WORK_B = 7
_REMAINDER = 8     # per refinement level L: the bound's remainder for width h / 2^L
_STEP_A = 9        # a step's rotations exp(s_k step) (real, imaginary parts)
_STEP_B = 10
FLOAT_ROWS = 11


@inline_kernel
def _derivatives(spec, floats, row):
    # y, y', y'' at a point whose amplitudes are (a, b) = floats[row], floats[row + 1]:
    # y = sum_k Re(C_k), C_k = a_k - i b_k the terms there, and d/dt multiplies C_k by
    # s_k = -sigma_k + i omega_k.
    y = 0.0
    yp = 0.0
    ypp = 0.0
    for k in range(spec.shape[1]):
        sg = spec[1, k]
        w = spec[2, k]
        a = floats[row, k]
        b = floats[row + 1, k]
        y += a
        yp += w * b - sg * a
        ypp += (sg * sg - w * w) * a - 2.0 * sg * w * b
    return y, yp, ypp


@inline_kernel
def _rotate(a, b, er, ei):
    # The amplitude pair (a, b) of C = a - i b moved on by a phasor er + i ei: C (er + i
    # ei). Scalars only: an inlined helper that takes arrays costs a reference count per
    # array and call.
    return a * er + b * ei, b * er - a * ei


@inline_kernel
def _node_amplitudes(spec, nodes, j, floats, row):
    # Amplitudes at fine node j of the segment into floats[row], floats[row + 1], from the
    # segment's (floats[_SEG_A], floats[_SEG_B]).
    n = spec.shape[1]
    for k in range(n):
        floats[row, k], floats[row + 1, k] = _rotate(floats[_SEG_A, k], floats[_SEG_B, k],
                                                     nodes[j, k], nodes[j, n + k])


@kernel
def peak_tables(spec, duration):
    """Tables shared by every peak search over one window at one modal spectrum.

    Parameters
    ----------
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`), modes in ascending
        Omega_k.
    duration : float
        Window length [s].

    Returns
    -------
    tables : tuple
        (head, grid, nodes, levels, rot), written by :func:`fill_tables`:

        head : ndarray, shape (2, max(2 n, 4))
            Row 0: exp(s_k G h) (real and imaginary parts in columns 0..n-1 and n..2n-1),
            the phasor step from one segment to the next; row 1: h [s], the number of fine
            intervals in the window, G (fine intervals of a segment) and the number of
            coarse levels, in columns 0..3.
        grid : ndarray of float32, shape (2 n + rows, G + 1)
            Rows k and n + k: real and imaginary parts of exp(s_k t_j) at the segment's
            fine points t_j = j h, j = 0..G, in single precision for the fine screen; then
            the coarse levels: level l's rows o_l + k and o_l + s_l + k (k < s_l) hold
            exp(s_k t_J) at its points t_J = J m_l h, J = 0..G / m_l.
        nodes : ndarray, shape (G + 1, 2 n)
            exp(s_k t_j) in double precision, point by point (exact values at fine points).
        levels : ndarray of int, shape (MAX_COARSE_LEVELS, 3)
            Per coarse level: stride m_l, low modes s_l, first row o_l.
        rot : ndarray, shape (MAX_LEVEL + 1, 2, n)
            exp(s_k h / 2^(L + 1)) (rows 0, 1: real, imaginary): the rotation from the left
            end of a refinement piece of level L (width h / 2^L) to its middle.
    """
    n = spec.shape[1]
    intervals, g, stride = _grid_size(spec, duration)
    levels = np.zeros((MAX_COARSE_LEVELS, 3), dtype=np.int64)
    _, rows = _levels(spec, duration / intervals, stride, levels)
    tables = (np.zeros((2, max(2 * n, 4))), np.empty((rows, g + 1), dtype=np.float32),
              np.empty((g + 1, 2 * n)), levels, np.empty((MAX_LEVEL + 1, 2, n)))
    fill_tables(spec, duration, tables)
    return tables


@kernel
def _grid_size(spec, duration):
    # Fine intervals of the window, fine intervals G of a segment and the coarsest stride
    # (module docstring): the stride is the largest power of two up to MAX_STRIDE that
    # leaves MIN_COARSE_INTERVALS coarse intervals and resolves the slowest mode at
    # COARSE_PER_PERIOD; both counts are multiples of it.
    n = spec.shape[1]
    fastest = spec[0, 0]
    for k in range(n):
        fastest = max(fastest, spec[0, k])
    raw = max(1, int(math.ceil(duration * fastest * GRID_PER_PERIOD / (2.0 * math.pi))))
    h = duration / raw
    stride = 1
    while (2 * stride <= MAX_STRIDE and 2 * stride * MIN_COARSE_INTERVALS <= raw
           and spec[0, 0] * 2 * stride * h * COARSE_PER_PERIOD <= 2.0 * math.pi):
        stride *= 2
    intervals = -(-raw // stride) * stride
    g = -(-max(64, SEGMENT_ENTRIES // n) // stride) * stride
    return intervals, min(g, intervals), stride


@kernel
def _levels(spec, h, stride, levels):
    # The coarse levels for fine step h and strides up to ``stride``: for each stride m =
    # 2, 4, .. the slow modes s (Omega_k m h <= 2 pi / COARSE_PER_PERIOD), kept when 1 <= s
    # < n, the coarsest stride of each s. Writes (m, s, first row in the grid table) into
    # ``levels``; returns their number and the rows of the grid table, 2 n + 2 sum_l s_l.
    n = spec.shape[1]
    count = 0
    rows = 2 * n
    m = 2
    while m <= stride:
        s = 0
        while s < n and spec[0, s] * m * h * COARSE_PER_PERIOD <= 2.0 * math.pi:
            s += 1
        if 1 <= s < n:
            if count > 0 and levels[count - 1, 1] == s:
                count -= 1
                rows -= 2 * s
            levels[count, 0] = m
            levels[count, 1] = s
            levels[count, 2] = rows
            rows += 2 * s
            count += 1
        m *= 2
    return count, rows


@kernel
def table_buffers(n):
    """Buffers for :func:`fill_tables` large enough for any window of n modes, and a
    workspace (:func:`workspace`) for them: (tables, work)."""
    g = -(-max(64, SEGMENT_ENTRIES // n) // MAX_STRIDE) * MAX_STRIDE
    head = np.zeros((2, max(2 * n, 4)))
    head[1, 2] = g
    tables = (head, np.empty((2 * n * (1 + MAX_COARSE_LEVELS), g + 1), dtype=np.float32),
              np.empty((g + 1, 2 * n)), np.zeros((MAX_COARSE_LEVELS, 3), dtype=np.int64),
              np.empty((MAX_LEVEL + 1, 2, n)))
    return tables, workspace(n, head)


@kernel
def fill_tables(spec, duration, tables):
    """:func:`peak_tables` into given buffers (each at least as large as it returns)."""
    head, grid, nodes, levels, rot = tables
    n = spec.shape[1]
    intervals, g, stride = _grid_size(spec, duration)
    h = duration / intervals
    for j in range(g + 1):
        for k in range(n):
            c, s = _phasor(spec, k, j * h)
            nodes[j, k] = c
            nodes[j, n + k] = s
            grid[k, j] = c
            grid[n + k, j] = s
    for k in range(n):
        head[0, k], head[0, n + k] = _phasor(spec, k, g * h)
    count, _ = _levels(spec, h, stride, levels)
    for lvl in range(count):
        m = levels[lvl, 0]
        s = levels[lvl, 1]
        row = levels[lvl, 2]
        for k in range(s):
            for j in range(g // m + 1):
                grid[row + k, j] = nodes[j * m, k]
                grid[row + s + k, j] = nodes[j * m, n + k]
    head[1, 0] = h
    head[1, 1] = intervals
    head[1, 2] = g
    head[1, 3] = count
    for lvl in range(MAX_LEVEL + 1):
        for k in range(n):
            rot[lvl, 0, k], rot[lvl, 1, k] = _phasor(spec, k, h / 2.0 ** (lvl + 1))


@kernel
def workspace(n, head):
    """Buffers of one peak search over windows of the tables whose ``head`` is given,
    reused from strike to strike: (floats, stack, samples, candidates)."""
    g = int(head[1, 2])
    floats = np.empty((FLOAT_ROWS, max(n + 1, MAX_LEVEL + 2)))   # rows _RADIUS .. _STEP_B
    # offset, level, bound, ends, amplitudes of a refinement piece
    stack = np.empty(((1 << MAX_SEED) + 2 * MAX_LEVEL + 4, 7 + 2 * n))
    samples = np.empty((2, 3, g + 1), dtype=np.float32)   # fine, coarse: y, y', bound
    candidates = np.empty((CANDIDATES, 3))                # fine point, bound, u*
    return floats, stack, samples, candidates


@inline_kernel
def _bernstein(y0, y1, m0, m1, third, half):
    # max |b_i| over the Bernstein coefficients, after one halving, of the cubic Hermite
    # interpolant of values y0, y1 and slopes m0, m1 (d/dt) at the ends of an interval of
    # width w = 3 ``third`` (``half`` = 0.5, both in the type of the samples: float32
    # samples stay float32): the interpolant lies in their convex hull, so this bounds
    # max |H| (module docstring). Branch-free, so that loops over intervals vectorise.
    b1 = y0 + third * m0
    b2 = y1 - third * m1
    l1 = half * (y0 + b1)
    r2 = half * (b2 + y1)
    inner = half * (b1 + b2)
    l2 = half * (l1 + inner)
    r1 = half * (inner + r2)
    v = max(max(abs(y0), abs(y1)), max(abs(l1), abs(r2)))
    return max(v, max(max(abs(l2), abs(r1)), abs(half * (l2 + r1))))


@kernel
def _hermite_max(y0, y1, m0, m1, h):
    # max |H| over [0, 1] of the cubic Hermite interpolant of values y0, y1 and slopes
    # h m0, h m1 (m: d/dt) at the ends of an interval of width h.
    # Returns the maximum and the position u in [0, 1] where the interpolant attains it.
    c1 = h * m0
    c2 = -3.0 * y0 + 3.0 * y1 - 2.0 * h * m0 - h * m1
    c3 = 2.0 * y0 - 2.0 * y1 + h * m0 + h * m1
    best = abs(y0)
    where = 0.0
    if abs(y1) > best:
        best = abs(y1)
        where = 1.0
    # Interior critical points: roots of H'(u) = c1 + 2 c2 u + 3 c3 u^2.
    qa = 3.0 * c3
    qb = 2.0 * c2
    u1 = -1.0
    u2 = -1.0
    if qa == 0.0:
        if qb != 0.0:
            u1 = -c1 / qb
    else:
        disc = qb * qb - 4.0 * qa * c1
        if disc >= 0.0:
            r = math.sqrt(disc)
            u1 = (-qb - r) / (2.0 * qa)
            u2 = (-qb + r) / (2.0 * qa)
    for u in (u1, u2):
        if 0.0 < u < 1.0:
            v = abs(y0 + u * (c1 + u * (c2 + u * c3)))
            if v > best:
                best = v
                where = u
    return best, where


@inline_kernel
def _shift_amplitudes(spec, floats, step, fastest):
    # The amplitudes in the work rows of ``floats`` moved on by ``step`` [s]: a step with
    # Omega_k |step| <= TAYLOR_PHASE (``fastest`` = Omega_n) rotates by a Taylor series of
    # exp, of the order its phase needs (truncation below 3e-21), evaluated by Horner's
    # rule for every mode at once (the loop over the modes inside vectorises, where one
    # mode's chain of dependent products would wait on each); a larger step takes sin and
    # cos of its phases.
    n = spec.shape[1]
    phase = fastest * abs(step)
    if phase <= TAYLOR_PHASE:
        order = _TAYLOR_ORDERS[-1]
        for o in range(len(_TAYLOR_PHASES) - 1, -1, -1):
            if phase <= _TAYLOR_PHASES[o]:
                order = _TAYLOR_ORDERS[o]
        top = _INVERSE_FACTORIAL[order]
        for k in range(n):
            floats[_STEP_A, k] = top
            floats[_STEP_B, k] = 0.0
        for c in range(order - 1, -1, -1):   # Horner: e = 1 / c! + e x
            f = _INVERSE_FACTORIAL[c]
            for k in range(n):
                xr = -spec[1, k] * step
                xi = spec[2, k] * step
                er = floats[_STEP_A, k]
                ei = floats[_STEP_B, k]
                floats[_STEP_A, k] = f + er * xr - ei * xi
                floats[_STEP_B, k] = er * xi + ei * xr
        for k in range(n):
            floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(
                floats[_WORK_A, k], floats[_WORK_B, k], floats[_STEP_A, k], floats[_STEP_B, k])
    else:
        for k in range(n):
            er, ei = exp_phase(spec[1, k], spec[2, k], step)
            floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(
                floats[_WORK_A, k], floats[_WORK_B, k], er, ei)


@kernel
def _polish(spec, floats, t, lo, hi, fastest):
    # Newton on y' = 0 from the offset t of a point whose amplitudes there are in the work
    # rows of ``floats``, kept inside [lo, hi] (offsets from that point); the work rows end
    # as the amplitudes at the last accepted point. Returns (y, y', y'') there, its offset
    # and the number of evaluations. Quadratic convergence: it stops where the next step
    # would change the value by at most about 4 eps |y| (the point is then within
    # sqrt(4 eps |y / y''|) of the critical point); steps rotate by _shift_amplitudes.
    step = 0.0
    evaluations = 0
    for i in range(NEWTON_STEPS + 1):
        if i > 0:
            _shift_amplitudes(spec, floats, step, fastest)
            t += step
        y, yp, ypp = _derivatives(spec, floats, _WORK_A)
        evaluations += 1
        if i == NEWTON_STEPS or ypp == 0.0:
            break
        step = -yp / ypp
        # Converged when the step would change the value by at most about eps |y|.
        if abs(ypp) * step * step <= 4.0 * _EPS * abs(y) or not (lo <= t + step <= hi):
            break
    return y, yp, ypp, t, evaluations


#: The same Newton inlined into its caller: the location table's path (kernels.location_table) calls
#: it once a strike, where a call's reference counts cost as much as the step; the full
#: search keeps the one compiled copy above, which bounds its compilation time.
_polish_inline = inline_kernel(_polish.py_func)


@inline_kernel
def _remainder(lvl, h, spec, floats, e0, e1):
    # The refinement bound's remainder for a piece of width w = h / 2^lvl (module
    # docstring, stage 3).
    w = h / 2.0**lvl
    total = e0 + (8.0 / 27.0) * w * e1
    for k in range(spec.shape[1]):
        x = spec[0, k] * w
        total += floats[_RADIUS, k] * min(x * x * x * x / 384.0, 2.0 + (8.0 / 27.0) * x)
    return total


@inline_kernel
def _push(stack, top, offset, lvl, bound, yl, ypl, yr, ypr, floats, row):
    # Stack entry ``top`` of a refinement piece: its offset in the interval, level, bound,
    # end values and slopes, and its left end's amplitudes floats[row], floats[row + 1].
    n = (stack.shape[1] - 7) // 2     # the workspace's stack: 7 + 2 n columns
    stack[top, 0] = offset
    stack[top, 1] = lvl
    stack[top, 2] = bound
    stack[top, 3] = yl
    stack[top, 4] = ypl
    stack[top, 5] = yr
    stack[top, 6] = ypr
    for k in range(n):
        stack[top, 7 + k] = floats[row, k]
        stack[top, 7 + n + k] = floats[row + 1, k]


@inline_kernel
def _first_level(spec, h, crest, bar_rtol, noise, e0, e1, best, floats):
    # The first level of _refine, 2^first pieces at once: the shallowest whose remainder
    # is within what the interval's maximum (about ``crest``) leaves below the bar, or
    # within half the tolerance (so that the pieces at a maximum found settle there), at
    # most MAX_SEED. Levels 1..first of floats[_REMAINDER] are written.
    bar = best * bar_rtol + noise
    margin = max(0.5 * (bar - best), bar - crest)
    filled = 0
    while filled < MAX_SEED and (filled == 0 or floats[_REMAINDER, filled] > margin):
        filled += 1
        floats[_REMAINDER, filled] = _remainder(filled, h, spec, floats, e0, e1)
    return filled


@kernel
def _refine(spec, t0, h, ends, crest, bar_rtol, noise, e0, e1, best, tbest, rot, floats,
            stack):
    # Stage 3 on the fine interval [t0, t0 + h], whose left end has the amplitudes in
    # floats[_NODE_A], floats[_NODE_B] and whose ends have the values and slopes ``ends``
    # (y0, y0', y1, y1'): halving, depth first, while a piece can beat the best value;
    # ``crest`` is about the interval's maximum (its interpolant's), e0, e1 bound the
    # rounding of an evaluation of y and y'. Returns the new (best, tbest, evaluations).
    n = spec.shape[1]
    filled = _first_level(spec, h, crest, bar_rtol, noise, e0, e1, best, floats)
    first = filled
    w = h / 2.0**first
    pieces = 1 << first
    yl = ends[0]
    ypl = ends[1]
    for side in range(2):       # the ends are values of |y| too
        if abs(ends[2 * side]) > best:
            best = abs(ends[2 * side])
            tbest = t0 + side * h
    top = 0
    evaluations = 0
    for i in range(pieces):
        # The node rows: the amplitudes at the piece's left end; the work rows: its right end.
        if i < pieces - 1:
            for k in range(n):
                floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(
                    floats[_NODE_A, k], floats[_NODE_B, k], rot[first - 1, 0, k],
                    rot[first - 1, 1, k])
            yr, ypr, _ = _derivatives(spec, floats, _WORK_A)
            evaluations += 1
            if abs(yr) > best:
                best = abs(yr)
                tbest = t0 + (i + 1) * w
        else:
            yr = ends[2]
            ypr = ends[3]
        bound = _bernstein(yl, yr, ypl, ypr, w / 3.0, 0.5)
        if bound + floats[_REMAINDER, first] > best * bar_rtol + noise:
            bound, _ = _hermite_max(yl, yr, ypl, ypr, w)
        if bound + floats[_REMAINDER, first] > best * bar_rtol + noise:
            _push(stack, top, i * w, first, bound + floats[_REMAINDER, first], yl, ypl, yr,
                  ypr, floats, _NODE_A)
            top += 1
        yl = yr
        ypl = ypr
        for k in range(n):
            floats[_NODE_A, k] = floats[_WORK_A, k]
            floats[_NODE_B, k] = floats[_WORK_B, k]
    # Then halving, depth first: a pop pushes at most two pieces, so the stack never
    # holds more than two entries per level beyond the first level's.
    while top > 0:
        top -= 1
        lvl = int(stack[top, 1])
        if stack[top, 2] <= best * bar_rtol + noise or lvl >= MAX_LEVEL:
            continue
        while filled <= lvl:
            filled += 1
            floats[_REMAINDER, filled] = _remainder(filled, h, spec, floats, e0, e1)
        d = h / 2.0 ** (lvl + 1)
        for k in range(n):
            floats[_WORK_A, k] = stack[top, 7 + k]
            floats[_WORK_B, k] = stack[top, 7 + n + k]
            floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(
                floats[_WORK_A, k], floats[_WORK_B, k], rot[lvl, 0, k], rot[lvl, 1, k])
        ym, ypm, _ = _derivatives(spec, floats, _WORK_A)
        evaluations += 1
        offset = stack[top, 0]
        if abs(ym) > best:
            best = abs(ym)
            tbest = t0 + offset + d
        yl = stack[top, 3]
        ypl = stack[top, 4]
        yr = stack[top, 5]
        ypr = stack[top, 6]
        left, _ = _hermite_max(yl, ym, ypl, ypm, d)
        right, _ = _hermite_max(ym, yr, ypm, ypr, d)
        # The left piece keeps the entry (its left amplitudes are the parent's); the right
        # one takes the next with the middle's.
        stack[top, 1] = lvl + 1
        stack[top, 2] = left + floats[_REMAINDER, lvl + 1]
        stack[top, 5] = ym
        stack[top, 6] = ypm
        top += 1
        _push(stack, top, offset + d, lvl + 1, right + floats[_REMAINDER, lvl + 1], ym, ypm, yr,
              ypr, floats, _WORK_A)
        top += 1
    return best, tbest, evaluations


@kernel
def _resolve(spec, rtol, noise, hermite, sums, best, tbest, polished, ncand, j0, h, duration,
             nodes, rot, floats, stack, candidates):
    # Settle the stored candidate fine intervals of the segment starting at fine point j0,
    # highest bound first, until none can beat ``best``: Newton from the interpolant's
    # maximum (it usually lands on the interval's maximum and raises ``best``), its Taylor
    # ball, then refinement (module docstring, stages 2 and 3). ``hermite`` is the fine
    # screen's allowance (a candidate's bound less its interpolant's maximum) and ``sums``
    # = (D_0, D_1, D_2, D_3); ``polished``: whether ``best`` is a Newton point. Returns the
    # new (best, tbest, polished, evaluations).
    n = spec.shape[1]
    fastest = spec[0, n - 1]
    d0, d1, d2, d3 = sums
    e0 = 0.5 * noise
    e1 = e0 * d1 / d0
    e2 = e0 * d2 / d0
    evaluations = 0
    for _ in range(ncand):
        c = 0
        for i in range(1, ncand):
            if candidates[i, 1] > candidates[c, 1]:
                c = i
        bound = candidates[c, 1]
        candidates[c, 1] = -1.0
        if bound <= best * (1.0 + rtol) + noise:
            break
        j = int(candidates[c, 0])
        t0 = (j0 + j) * h
        _node_amplitudes(spec, nodes, j, floats, _NODE_A)
        if 0.0 < candidates[c, 2] < 1.0:
            # Newton first when the interpolant's maximum is inside the interval (at an
            # end, the interval's maximum is at the end too, most likely, and Newton would
            # go to the neighbour's). The start: that maximum rounded to q / 2^START_BITS
            # of the interval, reached by the rotations of the bits of q (rot[i - 1]:
            # h / 2^i).
            q = min((1 << START_BITS) - 1, int(candidates[c, 2] * (1 << START_BITS) + 0.5))
            for k in range(n):
                floats[_WORK_A, k] = floats[_NODE_A, k]
                floats[_WORK_B, k] = floats[_NODE_B, k]
                for i in range(1, START_BITS + 1):
                    if q & (1 << (START_BITS - i)):
                        floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(
                            floats[_WORK_A, k], floats[_WORK_B, k], rot[i - 1, 0, k],
                            rot[i - 1, 1, k])
            y, yp, ypp, t, e = _polish(spec, floats, q * h / (1 << START_BITS), max(-h, -t0),
                                       min(2.0 * h, duration - t0), fastest)
            evaluations += e
            if abs(y) > best:
                best = abs(y)
                tbest = t0 + t
                polished = True
            if bound <= best * (1.0 + rtol) + noise:
                continue
            # The Taylor ball around the polished point (module docstring, stage 2).
            r = max(abs(t), abs(h - t))
            c2 = abs(ypp) - e2
            if (y * ypp < 0.0 and c2 > 0.0 and d3 * r <= 3.0 * c2
                    and (abs(ypp) + e2) * r * r <= 2.0 * abs(y)
                    and abs(y) + e0 + (abs(yp) + e1) * r <= best * (1.0 + rtol) + noise):
                continue
        # Values and slopes at both ends: the right end's amplitudes go through the work
        # rows, the left's stay in the node rows for the refinement.
        _node_amplitudes(spec, nodes, j + 1, floats, _WORK_A)
        y1, yp1, _ = _derivatives(spec, floats, _WORK_A)
        y0, yp0, _ = _derivatives(spec, floats, _NODE_A)
        before = best
        best, tbest, e = _refine(spec, t0, h, (y0, yp0, y1, yp1), bound - hermite, 1.0 + rtol,
                                 noise, e0, e1, best, tbest, rot, floats, stack)
        evaluations += e
        polished = polished and best == before
    return best, tbest, polished, evaluations


@inline_kernel
def _radii(a, b, spec, floats):
    # R_k = hypot(a_k, b_k) into floats[_RADIUS] and into floats[_TAIL, s] the sum of R_k
    # over the modes after the s slowest (T_s). Returns D_0 .. D_3 (module docstring).
    n = a.shape[0]
    freq = spec[0]
    d0 = 0.0
    d1 = 0.0
    d2 = 0.0
    d3 = 0.0
    for k in range(n):
        r = math.hypot(a[k], b[k])
        floats[_RADIUS, k] = r
        d0 += r
        d1 += r * freq[k]
        d2 += r * freq[k] * freq[k]
        d3 += r * freq[k] * freq[k] * freq[k]
    floats[_TAIL, n] = 0.0
    for k in range(n - 1, -1, -1):
        floats[_TAIL, k] = floats[_TAIL, k + 1] + floats[_RADIUS, k]
    return d0, d1, d2, d3


@inline_kernel
def _allowance(spec, floats, s, width):
    # What a screen on intervals of ``width`` [s] with the s slowest modes adds to their
    # interpolant's maximum: the tail T_s, the Hermite remainder and the rounding of the
    # single-precision samples (module docstring, stage 1). Returns it and sum_{k<s} R_k.
    low = 0.0
    d1_low = 0.0
    fourth = 0.0
    for k in range(s):
        x = spec[0, k] * width
        low += floats[_RADIUS, k]
        d1_low += floats[_RADIUS, k] * spec[0, k]
        fourth += floats[_RADIUS, k] * x * x * x * x
    scale = GRID_ROUNDING * (2 * s + 15) * _EPS32
    return floats[_TAIL, s] + fourth / 384.0 + scale * (low + width * d1_low), low


@inline_kernel
def _choose_level(spec, floats, h, levels, count):
    # The coarse level of least estimated work per fine interval, s / m + f (1 + 1 / m) n
    # (mode-point products), against n for the fine screen alone (-1). f = min(1,
    # (A / L)^1.5) models the share of coarse intervals that survive (A, L: _allowance):
    # the share of a window where |y_s| + T_s can still reach the maximum was 21 % for s = 1
    # at A / L = 0.4 and 4.8 % for s = 2 at 0.11 on campaigns/bench.toml.
    # Returns the level, its stride m, its slow modes s, its first row in the grid table
    # and its allowance A (-1, 1, 0, 0, 0 for the fine screen alone).
    n = spec.shape[1]
    choice = -1
    least = float(n)
    chosen = 0.0
    for lvl in range(count):
        m = levels[lvl, 0]
        s = levels[lvl, 1]
        allowance, low = _allowance(spec, floats, s, m * h)
        if low > 0.0:
            ratio = allowance / low
            survive = min(1.0, ratio * math.sqrt(ratio))
            work = s / m + survive * (1.0 + 1.0 / m) * n
            if work < least:
                least = work
                choice = lvl
                chosen = allowance
    if choice < 0:
        return choice, 1, 0, 0, 0.0
    return choice, levels[choice, 0], levels[choice, 1], levels[choice, 2], chosen


@inline_kernel
def _segment_amplitudes(a, b, spec, head, seg, start, floats):
    # The amplitudes floats[_SEG_A], floats[_SEG_B] of grid segment ``seg`` (starting at
    # ``start`` [s]), A_k exp(s_k start) with A_k = a_k - i b_k, so that the segment's
    # tables of exp(s_k (t - start)) serve every segment. Advanced from the previous
    # segment by the step exp(s_k G h) (row 0 of the head), re-anchored exactly every
    # REANCHOR segments to bound the drift of the recurrence.
    n = a.shape[0]
    if seg == 0:
        for k in range(n):
            floats[_SEG_A, k] = a[k]
            floats[_SEG_B, k] = b[k]
    elif seg % REANCHOR == 0:
        for k in range(n):
            c, s = _phasor(spec, k, start)
            floats[_SEG_A, k] = a[k] * c + b[k] * s
            floats[_SEG_B, k] = b[k] * c - a[k] * s
    else:
        for k in range(n):
            floats[_SEG_A, k], floats[_SEG_B, k] = _rotate(floats[_SEG_A, k], floats[_SEG_B, k],
                                                           head[0, k], head[0, n + k])


@inline_kernel
def _envelope_sum(floats, n):
    # sum_k |A_k exp(s_k t0)| of the segment's amplitudes (start t0), rounding included:
    # |y(t)| is at most that for every t >= t0, as exp(-sigma_k t) falls (a bound that
    # decays with the modal damping, module docstring).
    total = 0.0
    for k in range(n):
        total += math.hypot(floats[_SEG_A, k], floats[_SEG_B, k])
    return total * (1.0 + 4.0 * (n + 1) * _EPS)


@inline_kernel
def _sample(spec, grid, row, modes, floats, lo, hi, width, samples, which, top):
    # Samples of the modes 0..modes-1 at the points lo..hi of the grid table's rows row + k
    # and row + modes + k (exp(s_k t_j): real, imaginary parts), in single precision into
    # samples[which]: rows 0, 1 y and y', row 2 for each interval j (lo <= j < hi, of
    # ``width`` [s]) the bound max |b_i| of its interpolant's Bernstein coefficients after
    # one halving (module docstring). Returns the largest |y| sample and its point when
    # ``top`` (else 0 and lo).
    # Unsigned indices: the compiler then drops the negative-index wraparound, which
    # would keep it from vectorising the loops (views instead cost a reference count each).
    first = np.uint64(lo)
    count = np.uint64(hi - lo + 1)
    one = np.uint64(1)
    for k in range(modes):
        ak = np.float32(floats[_SEG_A, k])
        bk = np.float32(floats[_SEG_B, k])
        # y' = Re(A_k s_k z): (omega br - sigma ar) Re z - (omega ar + sigma br) Im z.
        wa = np.float32(spec[2, k] * floats[_SEG_A, k] + spec[1, k] * floats[_SEG_B, k])
        wb = np.float32(spec[2, k] * floats[_SEG_B, k] - spec[1, k] * floats[_SEG_A, k])
        rc = row + k
        rs = row + modes + k
        if k == 0:
            for i in range(count):
                j = first + i
                samples[which, 0, j] = ak * grid[rc, j] + bk * grid[rs, j]
                samples[which, 1, j] = wb * grid[rc, j] - wa * grid[rs, j]
        else:
            for i in range(count):
                j = first + i
                samples[which, 0, j] += ak * grid[rc, j] + bk * grid[rs, j]
                samples[which, 1, j] += wb * grid[rc, j] - wa * grid[rs, j]
    third = np.float32(width / 3.0)
    half = np.float32(0.5)
    for i in range(count - one):
        j = first + i
        samples[which, 2, j] = _bernstein(samples[which, 0, j], samples[which, 0, j + one],
                                          samples[which, 1, j], samples[which, 1, j + one],
                                          third, half)
    best = np.float32(0.0)
    where = np.uint64(0)
    for i in range(count if top else np.uint64(0)):
        v = abs(samples[which, 0, first + i])
        if v > best:
            best = v
            where = i
    return best, lo + np.int64(where)


@inline_kernel
def _screen(samples, lo, hi, h, thr, hermite, candidates, ncand, skip):
    # Fine intervals lo..hi-1 of the segment but ``skip`` (settled already), screened with
    # their Bernstein bound, then with their interpolant's maximum; those that can still
    # reach ``thr`` + ``hermite`` are stored in ``candidates`` (fine point, bound, position
    # u* of the interpolant's maximum). Returns (hi, ncand, 0, 0), or, when an interval
    # finds the list full, (its point, ncand, its bound, its u*). Unsigned indices, as in
    # _sample; the Bernstein bounds are compared with a single-precision threshold at most
    # ``thr`` (_below).
    first = np.uint64(lo)
    one = np.uint64(1)
    low = _below(thr)
    for i in range(np.uint64(hi - lo)):
        j = first + i
        if samples[0, 2, j] <= low or lo + np.int64(i) == skip:
            continue
        hmax, u = _hermite_max(np.float64(samples[0, 0, j]), np.float64(samples[0, 0, j + one]),
                               np.float64(samples[0, 1, j]), np.float64(samples[0, 1, j + one]),
                               h)
        if hmax <= thr:
            continue
        point = lo + np.int64(i)
        if ncand == CANDIDATES:
            return point, ncand, hmax + hermite, u
        candidates[ncand, 0] = point
        candidates[ncand, 1] = hmax + hermite
        candidates[ncand, 2] = u
        ncand += 1
    return hi, ncand, 0.0, 0.0


@inline_kernel
def _next_run(samples, block, blocks, bar, stride):
    # The next run of coarse intervals from ``block`` whose bound (samples[1, 2]) exceeds
    # ``bar``: (its first, one past its last); first == end when there is none. Runs apart
    # by at most MERGE_POINTS fine points are joined: a sampling call costs about as much as
    # that many more points.
    while block < blocks and samples[1, 2, block] <= bar:
        block += 1
    end = block
    gap = 0
    while end + gap < blocks and gap * stride <= MERGE_POINTS:
        if samples[1, 2, end + gap] > bar:
            end += gap + 1
            gap = 0
        else:
            gap += 1
    return block, end


@inline_kernel
def _below(x):
    # A single-precision number at most x (x rounded to single precision, then moved down
    # by twice its relative rounding error, 2^-24): comparisons of single-precision bounds
    # with it discard only what a comparison with x would.
    return np.float32(x - abs(x) * 2.0**-22)


@inline_kernel
def _block_span(block, blocks, lvl, stride, coarse_row, low, n, m, h, jc, samples, bar):
    # What block ``block`` of a segment samples: (grid row, modes, first and last fine
    # point, interval width, which samples row, the block to continue from, whether there
    # is nothing to sample). Block -2 samples the coarse points of the low part, block -1
    # the two coarse intervals at its largest sample jc; with a coarse level, a block >= 0
    # is the next run of coarse intervals whose bound can beat ``bar`` (the best so far,
    # raised by the tolerance and noise, less the allowance), and without one block 0 is
    # the whole segment.
    if block == -2:
        return coarse_row, low, 0, blocks, stride * h, 1, block, False
    if block == -1:
        return 0, n, max(0, jc - 1) * stride, min(blocks, jc + 1) * stride, h, 0, block, False
    if lvl < 0:
        return 0, n, 0, m, h, 0, block, False
    first, end = _next_run(samples, block, blocks, _below(bar), stride)
    if end == first:
        return 0, n, 0, 0, h, 0, first, True
    return 0, n, first * stride, end * stride, h, 0, end - 1, False


@inline_kernel
def _screen_range(search, samples, lo, hi, skip, best, tbest, polished, ncand):
    # Screen the fine intervals lo .. hi - 1 of a sampled block: candidates are stored and,
    # whenever the list is full, settled by _resolve (which can raise the bar). ``search``:
    # _resolve's fixed arguments (spec, rtol, noise, hermite, sums, j0, h, duration, nodes,
    # rot, floats, stack, candidates). Returns (best, tbest, polished, ncand, evaluations).
    spec, rtol, noise, hermite, sums, j0, h, duration, nodes, rot, floats, stack, \
        candidates = search
    evaluations = 0
    j = lo
    while j < hi:
        thr = best * (1.0 + rtol) + noise - hermite
        j, ncand, ub, u = _screen(samples, j, hi, h, thr, hermite, candidates, ncand, skip)
        if j < hi:
            # The list is full (interval j waits).
            best, tbest, polished, e = _resolve(
                spec, rtol, noise, hermite, sums, best, tbest, polished, ncand, j0, h,
                duration, nodes, rot, floats, stack, candidates)
            evaluations += e
            candidates[0, 0] = j
            candidates[0, 1] = ub
            candidates[0, 2] = u
            ncand = 1
            j += 1
    return best, tbest, polished, ncand, evaluations


@inline_kernel
def _early_interval(samples, lo, hi, jbest, h, candidates):
    # The early best's interval: of the fine intervals next to the best sample jbest, the
    # one where the Hermite interpolant is largest, stored as the only candidate (Newton
    # from it raises the best to a local maximum of y, usually the window's). Returns its
    # index, which the screen then skips.
    where = 0.0
    top = -1.0
    skip = -1
    for side in range(max(lo, jbest - 1), min(hi, jbest + 1)):
        v, u = _hermite_max(
            np.float64(samples[0, 0, side]), np.float64(samples[0, 0, side + 1]),
            np.float64(samples[0, 1, side]), np.float64(samples[0, 1, side + 1]), h)
        if v > top:
            top = v
            skip = side
            where = u
    candidates[0, 0] = skip
    candidates[0, 1] = math.inf
    candidates[0, 2] = where
    return skip


@inline_kernel
def _polish_best(a, b, spec, floats, best, tbest, h, duration):
    # A best value that came from a sample or a refinement point: Newton from it finds the
    # time of its peak to round-off (the certificate holds for any larger value). Returns
    # (best, its time, evaluations).
    n = a.shape[0]
    for k in range(n):
        c, sn = exp_phase(spec[1, k], spec[2, k], tbest)
        floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(a[k], b[k], c, sn)
    y, _, _, t, e = _polish(spec, floats, 0.0, max(-h, -tbest), min(h, duration - tbest),
                            spec[0, n - 1])
    if abs(y) > best:
        return abs(y), tbest + t, e
    return best, tbest, e


@kernel
def _peak_search(a, b, spec, duration, rtol, tables, work):
    # max |y| over [0, duration], its time and the number of evaluations, with the
    # window's tables (peak_tables) and a workspace (workspace): segment by segment, the
    # low-mode screen (or the fine screen of every mode), then the stored candidates
    # settled by _resolve when the list is full and at the segment's end.
    head, grid, nodes, levels, rot = tables
    floats, stack, samples, candidates = work
    n = a.shape[0]
    d0, d1, d2, d3 = _radii(a, b, spec, floats)
    if d0 == 0.0 or duration == 0.0 or not math.isfinite(d0):
        y0 = 0.0
        for k in range(n):
            y0 += a[k]
        return abs(y0), 0.0, 1
    h, intervals, g = head[1, 0], int(head[1, 1]), int(head[1, 2])
    noise = ROUNDOFF_FACTOR * n * _EPS * d0
    sums = (d0, d1, d2, d3)
    hermite, _ = _allowance(spec, floats, n, h)
    err_y = GRID_ROUNDING * (2 * n + 15) * _EPS32 * d0
    lvl, stride, low, coarse_row, allowance = _choose_level(spec, floats, h, levels,
                                                            int(head[1, 3]))
    best = -1.0
    tbest = 0.0
    polished = False
    evaluations = 0
    # np.int64, not 0: a literal here would have numba compile _resolve once more for
    # the type Literal[int](0) while it infers the loop's types.
    ncand = np.int64(0)
    for seg in range((intervals + g - 1) // g):
        j0 = seg * g
        m = min(g, intervals - j0)
        _segment_amplitudes(a, b, spec, head, seg, j0 * h, floats)
        if best >= 0.0 and _envelope_sum(floats, n) <= best * (1.0 + rtol) + 0.5 * noise:
            break                     # damped: nothing from here on can beat the best
        # Blocks of a segment, one sampling site for all (each inlined copy of it costs
        # compilation time): with a coarse level, block -2 samples its points and block -1
        # the two coarse intervals at the largest low-part sample (for an early best value,
        # not screened), then each run of coarse intervals whose bound can beat the best is
        # sampled and screened; without one, block 0 is the whole segment.
        blocks = 1
        block = 0
        if lvl >= 0:
            blocks = m // stride
            block = -2
        jc = 0
        skip = -1
        while block < blocks:
            row, modes, lo, hi, width, which, block, done = _block_span(
                block, blocks, lvl, stride, coarse_row, low, n, m, h, jc, samples,
                best * (1.0 + rtol) + noise - allowance)
            if done:
                continue
            vbest, jbest = _sample(spec, grid, row, modes, floats, lo, hi, width,
                                   samples, which, block < 0 or lvl < 0)
            evaluations += hi - lo + 1
            if block == -2:
                jc = jbest
                block += 1
                continue
            if block == -1 or lvl < 0 and vbest - err_y > best:
                # The best sample, evaluated exactly: a value of |y| at least vbest - err_y.
                _node_amplitudes(spec, nodes, jbest, floats, _WORK_A)
                y, _, _ = _derivatives(spec, floats, _WORK_A)
                evaluations += 1
                if abs(y) > best:
                    best = abs(y)
                    tbest = (j0 + jbest) * h
                    polished = False
            if block == -1:
                # The early best: settled now, and skipped by the screen.
                skip = _early_interval(samples, lo, hi, jbest, h, candidates)
                best, tbest, polished, e = _resolve(
                    spec, rtol, noise, hermite, sums, best, tbest, polished, np.int64(1), j0, h,
                    duration, nodes, rot, floats, stack, candidates)
                evaluations += e
                block += 1
                continue
            if block >= 0:
                best, tbest, polished, ncand, e = _screen_range(
                    (spec, rtol, noise, hermite, sums, j0, h, duration, nodes, rot, floats,
                     stack, candidates), samples, lo, hi, skip, best, tbest, polished, ncand)
                evaluations += e
            block += 1
        if ncand > 0:
            best, tbest, polished, e = _resolve(
                spec, rtol, noise, hermite, sums, best, tbest, polished, ncand, j0, h, duration,
                nodes, rot, floats, stack, candidates)
            evaluations += e
            ncand = 0
    if not polished:
        best, tbest, e = _polish_best(a, b, spec, floats, best, tbest, h, duration)
        evaluations += e
    return best, tbest, evaluations


@kernel
def peak_abs(a, b, spec, duration, rtol):
    """Maximum of |y(tau)| over [0, duration] and the time at which it occurs.

    Parameters
    ----------
    a, b : ndarray, shape (n,)
        Amplitudes of the response y = sum_k exp(-sigma_k tau) (a_k cos omega_k tau +
        b_k sin omega_k tau) [output unit].
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`): Omega_k > 0 ascending,
        sigma_k, omega_k.
    duration : float
        Window length [s], >= 0.
    rtol : float
        Relative tolerance of the maximum (see module docstring).

    Returns
    -------
    peak : float
        max |y| [output unit].
    tau : float
        Time of the maximum since the window start [s].
    evaluations : int
        Number of sampled points and double-precision evaluations (a cost measure).
    """
    tables = peak_tables(spec, duration)
    return _peak_search(a, b, spec, duration, rtol, tables, workspace(a.shape[0], tables[0]))


@inline_kernel
def segment_peak(spec, c, eta, etadot, duration, rtol, own, a, b):
    """max |c . eta| over [0, duration] of the free response from (eta, eta') and its time,
    searched with tables of its own filled into the buffers ``own`` (:func:`table_buffers`);
    ``a``, ``b`` (n,) are work buffers."""
    # Inlined into the caller: as a kernel of its own it would compile one more copy of
    # the whole search (numba links every callee into each caller's library).
    amplitudes(spec, c, eta, etadot, a, b)
    return buffered_peak(a, b, spec, duration, rtol, own)


@inline_kernel
def buffered_peak(a, b, spec, duration, rtol, own):
    """:func:`peak_abs` of the amplitudes (a, b) with tables of its own filled into the
    buffers ``own`` (:func:`table_buffers` for at least n modes); returns (peak, tau).
    A leading mode of frequency 0 (spec[:, 0] = 0, b[0] = 0) adds the constant a[0]."""
    tables, work = own
    fill_tables(spec, duration, tables)
    peak, tau, _ = _peak_search(a, b, spec, duration, rtol, tables, work)
    return peak, tau


@inline_kernel
def window_peak(spec, c, eta, etadot, start, duration, rtol, tables, work, a, b, back, own):
    """max |c . eta| of the free response from (eta, eta') at ``start`` over [start, duration].

    The response is extended back to 0 and searched with the window's shared ``tables``
    (:func:`peak_tables`) in the workspace ``work``; when the extension's maximum falls
    before ``start`` (only possible for start > 0), the interval is searched on its own
    (:func:`segment_peak` in the buffers ``own``). ``a``, ``b`` (n,) and ``back`` (2, n)
    are work buffers. Returns (peak, its time from 0).
    """
    # Inlined into the caller: as a kernel of its own it would compile one more copy of
    # the whole search (numba links every callee into each caller's library).
    free_state(spec, eta, etadot, -start, back[0], back[1])
    amplitudes(spec, c, back[0], back[1], a, b)
    peak, tau, _ = _peak_search(a, b, spec, duration, rtol, tables, work)
    if tau < start:
        peak, tau = segment_peak(spec, c, eta, etadot, duration - start, rtol, own, a, b)
        tau += start
    return peak, tau
