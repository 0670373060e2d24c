"""Python API of a strike: validate, allocate, call the kernel, wrap the results.

:func:`strike_many` evaluates a batch of strikes at one speed (arrays in, columns out);
:func:`strike` is one strike and returns a :class:`StrikeResult` that can also give the
time history and beam shapes of its free response.
"""

import os
import threading
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba
import numpy as np

from . import location_table, validation
from .impact_model import ImpactModel, Recontact
from .kernels import layouts
from .kernels.batch import STRIKES_PER_BLOCK, finish_strikes, setup_strikes
from .kernels.contact import contact_damping, contact_strikes, phase_series
from .kernels.free import evaluate_series, spectrum
from .kernels.peak import peak_tables
from .kernels.pulse import pulse_series, pulse_strikes, pulse_width
from .kernels.restitution import restitution_strikes
from .kernels.sequence import sequence_realizations
from .kernels.spanwise import station_peaks
from .modes import mode_shapes, mode_table
from .outputs import COLUMNS, SEARCHES, SPAN_SEARCHES, STRIKE_COLUMNS, kernel_columns
from .rotating import RotatingSolution
from .spanwise import section_check, station_coefficients
from .validation import (  # the defaults, defined once there
    DEFAULT_DAMPING,
    DEFAULT_IMPACT,
    DEFAULT_LINEAR_LIMIT,
    DEFAULT_PARTICLE_VELOCITY,
    DEFAULT_PEAK_RTOL,
    DEFAULT_TIME,
    DEFAULT_WINDOW,
)


#: Peak searches of the strike and sequence kernels (the default: all of them).
PEAKS = SEARCHES
#: Output columns of each spanwise search: maximum, location (None: the root), time.
_SPAN_COLUMNS = {"moment": ("max_bending_moment", "bending_moment_location",
                            "time_of_max_bending_moment"),
                 "strain": ("max_bending_strain", "bending_strain_location",
                            "time_of_max_bending_strain"),
                 "stress": ("max_bending_stress", "bending_stress_location",
                            "time_of_max_bending_stress"),
                 "shear": ("max_root_shear", None, "time_of_max_root_shear")}
#: The impact stage of a strike batch, per impact model (:mod:`bladestrike.kernels.batch`).
_IMPACT_STAGES = {"restitution": restitution_strikes, "contact": contact_strikes,
                  "pulse": pulse_strikes}
#: Ranges of strikes per thread of a batch: enough to even out the strikes' unequal costs.
_RANGES_PER_THREAD = 8
#: Modal values per call of the batch kernels: their per-strike buffers (p, the states
#: before and after impact: 5 n floats a strike) stay below 5 n 2^20 floats (40 MiB).
_MODAL_VALUES_PER_CALL = 1 << 20
#: Per Python thread, the work arrays of its last strike batch (_batch_buffers).
_kept = threading.local()
#: Thread pools of on_threads, by their number of workers (a forked child starts its own:
#: the parent's workers do not exist there).
_pools = {}
_pools_lock = threading.Lock()
if hasattr(os, "register_at_fork"):      # not on Windows, which does not fork
    os.register_at_fork(after_in_child=_pools.clear)


class LinearValidityWarning(UserWarning):
    """A strike's maximum tip deflection exceeds the linear-validity limit."""


def _column(name, value, count, check):
    # Vectorised check: every value finite, and the extremes inside the allowed range.
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a scalar or a 1-d array")
    arr = np.broadcast_to(arr, (count,))
    if count:
        # min and max propagate NaN: two passes find any non-finite value too.
        low, high = float(arr.min()), float(arr.max())
        if not (np.isfinite(low) and np.isfinite(high)):
            check(name, float(arr[~np.isfinite(arr)][0]))
        check(name, low)
        check(name, high)
    return arr


def strike_many(solution, location, mass, restitution,
                particle_velocity=DEFAULT_PARTICLE_VELOCITY, *, time=0.0,
                window=DEFAULT_WINDOW, peak_rtol=DEFAULT_PEAK_RTOL, peaks=PEAKS,
                state=None, modal=False, linear_limit=DEFAULT_LINEAR_LIMIT,
                impact=DEFAULT_IMPACT, damping=DEFAULT_DAMPING):
    """Impact and response of a batch of strikes on one rotating beam.

    Parameters
    ----------
    solution : RotatingSolution
        The beam at its speed.
    location : float or array_like, shape (N,)
        Impact location a from the root [m], in [0, L].
    mass : float or array_like
        Particle mass m [kg], > 0.
    restitution : float or array_like
        Coefficient of restitution e, in [0, 1].
    particle_velocity : float or array_like
        Particle velocity v_m before impact along the bending direction [m/s].
    time : float or array_like
        Strike time t_I [s], added to the times of the maxima (default 0: times since
        impact).
    window : float
        Observation window after impact [s], > 0; when it is searched (maxima asked for, or
        the contact and pulse models' phase) at most the peak search's limit
        (:func:`bladestrike.validation.window`).
    peak_rtol : float
        Relative tolerance of the maxima.
    peaks : sequence of {"tip", "root", "moment", "strain", "stress", "shear"}
        Maxima to compute; the others are left out (NaN, or for the spanwise ones
        absent) and cost nothing. ``"moment"``, ``"strain"``, ``"stress"`` and ``"shear"``
        are the spanwise outputs of :mod:`bladestrike.spanwise`, over the free response
        after the impact (for the contact and pulse models the phase itself is not
        searched); the strain needs a blade with extreme-fibre distances, the stress also
        its ``youngs_modulus``.
    state : array_like, shape (N, 2, n) or (2, n), optional
        Pre-impact modal displacement q [m] and velocity qdot [m/s] in the
        stationary-mode coordinates. Default: the beam at rest.
    modal : bool
        Also return the modal initial conditions after impact (key ``"modal"``,
        shape (N, 2, n): eta0, etadot0).
    linear_limit : float
        Linear-validity limit as a fraction of L, in (0, 1] (default 0.1).
    impact : ImpactModel or {"restitution", "contact", "pulse"}
        Impact model (:class:`bladestrike.impact_model.ImpactModel`; a name means its
        default parameters): the paper's rigid impact with coefficient of restitution e;
        a contact spring and dashpot whose dashpot gives the particle the restitution e
        against a rigid target (e >= 1e-3); or a soft-body force pulse of impulse
        m (1 + e) v.
    damping : float or array_like, shape (n,)
        Modal damping ratio zeta of every rotating mode, or one per mode, in [0, 0.99]
        (default 0, the paper's undamped beam).

    Notes
    -----
    A batch of at least :data:`bladestrike.location_table.MIN_STRIKES` rigid
    (restitution) strikes on a beam at rest takes the tip and root maxima from a table over
    the impact location wherever it certifies them (:mod:`bladestrike.location_table`),
    with the same certificate as the peak search, which computes the others. The two can
    differ in the last bits of a maximum, so the same strike in a smaller batch can too;
    a batch's rows do not depend on what the table held before, nor on the threads.

    Returns
    -------
    dict of ndarray
        ``beam_velocity, particle_velocity, impulse, energy, max_tip_deflection,
        time_of_max, max_root_moment, time_of_max_root_moment (``time`` plus the time
        since impact), contact_duration [s] (0 for the rigid impact)``, each shape (N,)
        (:data:`bladestrike.outputs.COLUMNS`); with the
        tip peak also ``linear_validity_exceeded`` (bool, max_tip_deflection >
        linear_limit * L). For the contact and pulse models, times count from the start of
        the impact and ``modal`` holds the free response after it, extended back to its
        start. Each spanwise search asked for adds its columns
        (:data:`bladestrike.outputs.COLUMNS`): ``max_bending_moment``,
        ``bending_moment_location`` [m], ``time_of_max_bending_moment``;
        ``max_bending_strain``, ``bending_strain_location``, ``time_of_max_bending_strain``;
        ``max_bending_stress`` [Pa], ``bending_stress_location``,
        ``time_of_max_bending_stress``; ``max_root_shear``, ``time_of_max_root_shear``.
    """
    impact = ImpactModel.of(impact)
    # A rigid impact without maxima searches nothing over the window.
    strikes, window, peak_rtol, linear_limit, spec = validate_strikes(
        solution, location, mass, restitution, particle_velocity, window, peak_rtol, peaks,
        linear_limit, impact, damping, PEAKS + SPAN_SEARCHES,
        searched=bool(peaks) or impact.kind != "restitution")
    spanwise = [p for p in SPAN_SEARCHES if p in peaks]
    for kind in spanwise:
        section_check(solution.beam, solution.direction, kind)
    count = strikes.shape[1]
    time = _column("time", time, count, validation.finite)
    beam = solution.beam
    n = solution.n
    L = beam.length
    if state is None:
        state_arr = np.zeros((0, 2, n))
    else:
        state_arr = np.asarray(state, dtype=float)
        if state_arr.shape == (2, n):
            state_arr = np.broadcast_to(state_arr, (count, 2, n))
        if state_arr.shape != (count, 2, n):
            raise ValueError(f"state must have shape (2, {n}) or ({count}, 2, {n}), "
                             f"got {np.shape(state)}")
        if not np.all(np.isfinite(state_arr)):
            raise ValueError("state must be finite")
        state_arr = np.ascontiguousarray(state_arr)
    want = np.array([p in peaks for p in PEAKS])
    out = np.empty((layouts.OUT_STRIKE_ROWS, count))
    modal_arr = np.empty((count if modal or spanwise else 0, 2, n))
    per_call = max(1, _MODAL_VALUES_PER_CALL // n)
    # The location table's rule depends on the batch alone (location_table module).
    tabled = (impact.kind == "restitution" and state is None and bool(np.any(want))
              and count >= location_table.MIN_STRIKES)
    buffers = _batch_buffers(min(count, per_call), n)
    for lo in range(0, count, per_call):
        hi = min(count, lo + per_call)
        _strike_batch(solution, impact, spec, np.ascontiguousarray(strikes[:, lo:hi]),
                      state_arr[lo:hi], peak_rtol, window, want, out[:, lo:hi],
                      modal_arr[lo:hi], tabled, buffers)
    result = _columns(out, time, peaks, linear_limit * L)
    for kind in spanwise:
        result.update(_spanwise(solution, kind, modal_arr, result["contact_duration"], spec,
                                window, peak_rtol, time))
    if modal:
        result["modal"] = modal_arr
    return result


def _spanwise(solution, kind, modal, start, spec, window, rtol, time):
    # The columns of one spanwise search (_SPAN_COLUMNS) of free responses ``modal`` that
    # hold from ``start`` [s] since impact, over the window.
    x, coef = station_coefficients(solution, kind)
    out = np.empty((3, modal.shape[0]))
    on_threads(modal.shape[0], station_peaks, coef, modal, spec,
               np.ascontiguousarray(start, dtype=float), window, rtol,
               peak_tables(spec, window), out)
    peak, location, when = _SPAN_COLUMNS[kind]
    result = {peak: out[0], when: time + out[2]}
    if location is not None:
        found = np.isfinite(out[1])
        result[location] = np.full(out.shape[1], np.nan)
        result[location][found] = x[out[1, found].astype(np.int64)]
    return result


def on_threads(count, kernel, *args):
    """Run ``kernel(lo, hi, *args)`` over the strikes 0 .. count - 1, in ranges on numba's
    number of threads (the kernels release the GIL). Each strike is computed alone, so
    the values do not depend on the threads or the ranges. ``kernel`` may be a Python
    function that calls kernels; it must not call on_threads itself."""
    threads = min(numba.get_num_threads(), -(-count // STRIKES_PER_BLOCK))
    if threads <= 1:
        kernel(0, count, *args)
        return
    step = max(STRIKES_PER_BLOCK, -(-count // (_RANGES_PER_THREAD * threads)))
    pool = _pool(threads)
    for done in [pool.submit(kernel, lo, min(count, lo + step), *args)
                 for lo in range(0, count, step)]:
        done.result()


def _pool(threads):
    # The process's thread pool of ``threads`` workers, started on first use and kept:
    # starting threads for every call cost more than a small batch's strikes.
    with _pools_lock:
        pool = _pools.get(threads)
        if pool is None:
            pool = _pools[threads] = ThreadPoolExecutor(max_workers=threads,
                                                       thread_name_prefix="bladestrike")
        return pool


def _batch_buffers(m, n):
    # The work arrays of _strike_batch for batches of up to m strikes of n modes: p,
    # inverse_mass, ydot, before, after. Writing to fresh memory costs a quarter of a
    # strike's time, so each Python thread keeps the last set it used for its next call.
    kept = getattr(_kept, "buffers", None)
    if kept is None or kept[0].shape[0] < m or kept[0].shape[1] != n:
        kept = (np.empty((m, n)), np.empty(m), np.empty(m), np.empty((m, 2, n)),
                np.empty((m, 2, n)))
        _kept.buffers = kept
    return kept


def _strike_batch(solution, impact, spec, strikes, state, rtol, window, want, out, modal,
                  tabled, buffers):
    # The three stages of kernels.batch on strikes (STRIKE_ROWS, m); out and modal are
    # written (``out`` through a copy when it is not contiguous; ``modal``, a slice of
    # the strikes, always is). ``tabled``: the maxima come from a location table
    # where it certifies them; ``buffers``: from _batch_buffers.
    m = strikes.shape[1]
    n = solution.n
    coef = output_coefficients(solution)
    p, inverse_mass, ydot, before, after = (b[:m] for b in buffers)
    rows = out if out.flags.c_contiguous else np.empty(out.shape)
    phase_max = np.empty((0 if impact.kind == "restitution" else m, 2, 2))
    tables = peak_tables(spec, window)
    rest = location_table.no_table(n)
    if tabled:
        rest = location_table.location_table(
            solution, spec, coef, window, rtol, want,
            strikes[layouts.STRIKE_LOCATION] / solution.beam.length, tables, on_threads)
    setup = (_model(solution), np.ascontiguousarray(solution.vectors),
             np.ascontiguousarray(solution.quad.M), mode_table(n), strikes,
             np.ascontiguousarray(state), p, inverse_mass, ydot, before, rows)
    impact_stage = _IMPACT_STAGES[impact.kind]
    impact_args = (impact.stage_array(), spec, coef, window, strikes, p, inverse_mass, ydot,
                   before, after, phase_max, rows)
    finish = (spec, coef, window, rtol, want, after, phase_max, rows, modal, tables, rest)

    def stages(lo, hi):
        # A range's three stages on one thread, one after the other: its work arrays are
        # still in that core's cache for the next stage.
        setup_strikes(lo, hi, *setup)
        impact_stage(lo, hi, *impact_args)
        finish_strikes(lo, hi, *finish)

    on_threads(m, stages)
    if rows is not out:
        out[:] = rows


def validate_strikes(solution, location, mass, restitution, particle_velocity, window, peak_rtol,
              peaks, linear_limit, impact, damping, allowed, searched=True):
    # The checks shared by strike_many and sequence_many (peaks among ``allowed``); the
    # strikes as a (4, N) array. ``searched``: whether the window is searched (maxima,
    # re-contacts), and so bounded by the peak search's work limit; otherwise it only has
    # to be positive.
    if not isinstance(solution, RotatingSolution):
        raise ValueError(f"solution must be a RotatingSolution, got {type(solution).__name__}")
    sizes = {np.size(v) for v in (location, mass, restitution, particle_velocity)} - {1}
    if len(sizes) > 1:
        raise ValueError(f"location, mass, restitution and particle_velocity have "
                         f"incompatible sizes {sorted(sizes)}")
    count = sizes.pop() if sizes else 1
    L = solution.beam.length
    strikes = np.empty((4, count))
    strikes[0] = _column("location", location, count,
                         lambda nm, v: validation.in_range(nm, v, 0.0, L, "m"))
    strikes[1] = _column("mass", mass, count, lambda nm, v: validation.mass(
        nm, v, solution.beam, impact.max_mass_ratio))
    strikes[2] = _column("restitution", restitution, count, lambda nm, v: validation.in_range(
        nm, v, impact.min_restitution, 1.0))
    speed = validation.particle_velocity_bound(solution.beam)
    strikes[3] = _column("particle_velocity", particle_velocity, count,
                         lambda nm, v: validation.in_range(nm, v, -speed, speed, "m/s"))
    window = validation.window(window, float(solution.frequencies[-1]), solution.n) \
        if searched else validation.positive("window", window, "s")
    peak_rtol = validation.peak_rtol(peak_rtol)
    linear_limit = validation.linear_limit(linear_limit)
    spec = solution_spectrum(solution, damping)
    for p in peaks:
        validation.choice("peaks", p, allowed)
    return strikes, window, peak_rtol, linear_limit, spec


def _columns(out, time, peaks, limit):
    # The registry's columns of a kernel's ``out`` rows (strike and sequence kernels),
    # with the linear-validity flag when the tip peak was searched.
    result = kernel_columns(out, time)
    if "tip" in peaks:
        result["linear_validity_exceeded"] = result["max_tip_deflection"] > limit
    return result


def _model(solution):
    # The kernels' ``model`` array (kernels.layouts).
    model = np.empty(layouts.MODEL_SIZE)
    model[layouts.MODEL_OMEGA] = solution.omega
    model[layouts.MODEL_HUB_RADIUS] = solution.beam.hub_radius
    model[layouts.MODEL_LENGTH] = solution.beam.length
    model[layouts.MODEL_RIGID] = 1.0 if solution.direction == "chordwise" else 0.0
    return model


def sequence_many(solution, starts, arrival, location, mass, restitution,
                  particle_velocity=DEFAULT_PARTICLE_VELOCITY,
                  *, time=0.0, window=DEFAULT_WINDOW, peak_rtol=DEFAULT_PEAK_RTOL, peaks=PEAKS,
                  recontact=True, contact_times=0, final_state=False,
                  linear_limit=DEFAULT_LINEAR_LIMIT, impact=DEFAULT_IMPACT,
                  damping=DEFAULT_DAMPING):
    """Impact sequences of many realizations on one rotating beam (:mod:`.sequence`).

    Parameters
    ----------
    solution : RotatingSolution
    starts : array_like of int, shape (R + 1,)
        Realization r holds the strikes starts[r] .. starts[r + 1] - 1 (starts[0] = 0,
        non-decreasing, starts[R] = S); a realization may hold no strike.
    arrival : float or array_like, shape (S,)
        Arrival time of each strike in its realization's window [s], in [0, window),
        non-decreasing within a realization.
    location, mass, restitution, particle_velocity
        Per strike, as in :func:`strike_many`.
    time : float or array_like, shape (R,)
        Absolute time of each realization's start [s], added to the times of the maxima
        (default 0: times from the window's start).
    window : float
        The realization's window [s], > 0; the beam is at rest at its start.
    recontact : bool or Recontact
        Follow each particle after its impacts (re-contacts, sticking); False: each
        strike is one impact, as in the paper.
    contact_times : int
        Number of contact times to return per realization (0: none).
    final_state : bool
        Also return the modal state at the window's end (key ``"final_state"``, shape
        (R, 2, n): eta, eta' in the rotating modes).
    peak_rtol, peaks, linear_limit, impact, damping
        As in :func:`strike_many`; re-contact is not modelled for the pulse model (the
        soft body is consumed by its squash-up).

    Returns
    -------
    dict
        Per realization (shape (R,)): ``beam_velocity`` and ``particle_velocity`` of its
        first strike (the latter after its last contact; NaN without a strike),
        ``impulse`` (total), ``energy`` (after the last impact), ``max_tip_deflection``,
        ``time_of_max``, ``max_root_moment``, ``time_of_max_root_moment`` (``time`` plus
        the time from the window's start), ``contact_duration`` (total), ``contacts``, ``strikes``,
        ``recontact_truncated``, and with the tip peak ``linear_validity_exceeded``;
        ``per_strike``: dict of ``beam_velocity``, ``impulse``, ``particle_velocity``,
        ``contacts`` of every strike (shape (S,)); ``contact_times`` shape (R, C) [s].
    """
    impact = ImpactModel.of(impact)
    follow = Recontact.of(recontact)
    validation.recontact(follow is not None, impact.kind)
    strikes, window, peak_rtol, linear_limit, spec = validate_strikes(
        solution, location, mass, restitution, particle_velocity, window, peak_rtol, peaks,
        linear_limit, impact, damping, PEAKS)
    starts = np.asarray(starts)
    if starts.ndim != 1 or starts.size < 1 or not np.issubdtype(starts.dtype, np.integer) \
            or starts[0] != 0 or np.any(np.diff(starts) < 0):
        raise ValueError("starts must be a 1-d array of non-decreasing integers from 0")
    total = int(starts[-1])
    if strikes.shape[1] == 1 and total != 1:
        strikes = np.ascontiguousarray(np.broadcast_to(strikes, (4, total)))
    if strikes.shape[1] != total:
        raise ValueError(f"starts ends at {total} but {strikes.shape[1]} strikes are given")
    arrival = _column("arrival", arrival, total,
                      lambda nm, v: validation.in_range(nm, v, 0.0, window, "s"))
    if total and (arrival.max() >= window):
        raise ValueError(f"arrival must be in [0, {window:g}) [s] (inside the window), got "
                         f"{arrival.max()!r}")
    order_ok = np.ones(total, dtype=bool)
    order_ok[1:] = np.diff(arrival) >= 0
    order_ok[starts[:-1][starts[:-1] < total]] = True
    if not order_ok.all():
        raise ValueError("arrival must be non-decreasing within each realization")
    if isinstance(contact_times, bool) or not isinstance(contact_times, (int, np.integer)) \
            or contact_times < 0:
        raise ValueError(f"contact_times must be an integer >= 0, got {contact_times!r}")
    count = starts.size - 1
    time = _column("time", time, count, validation.finite)
    table = np.empty((layouts.SEQUENCE_STRIKE_ROWS, total))
    table[:layouts.STRIKE_ROWS] = strikes
    table[layouts.STRIKE_ARRIVAL] = arrival
    out = np.empty((layouts.OUT_ROWS, count))
    per = np.empty((layouts.PER_ROWS, total))
    times = np.empty((count, int(contact_times)))
    final = np.empty((count if final_state else 0, 2, solution.n))
    modes = (np.ascontiguousarray(solution.vectors), mode_table(solution.n), spec,
             output_coefficients(solution))
    searched = (window, peak_rtol, np.array([p in peaks for p in PEAKS]),
                peak_tables(spec, window))
    on_threads(count, sequence_realizations, _model(solution), impact.array(),
                Recontact.array(follow), modes, table,
                np.ascontiguousarray(starts, dtype=np.int64), searched, (out, per, times, final))
    result = _columns(out, time, peaks, linear_limit * solution.beam.length)
    result["per_strike"] = kernel_columns(per, registry=STRIKE_COLUMNS)
    result["contact_times"] = times
    if final_state:
        result["final_state"] = final
    return result


def output_coefficients(solution):
    """Kernel output coefficients, shape (2, n): tip deflection, root moment."""
    return np.ascontiguousarray(np.vstack([solution.tip_coefficients,
                                           solution.root_moment_coefficients]))


def solution_spectrum(solution, damping=DEFAULT_DAMPING):
    """Kernel modal spectrum (:func:`bladestrike.kernels.free.spectrum`) of a rotating
    solution; ``damping`` is validated (one ratio or one per mode, in [0, 0.99])."""
    return spectrum(solution.frequencies, validation.damping(damping, solution.n))


def response_series(solution, modal, coef, tau, damping=DEFAULT_DAMPING):
    """Linear outputs of many free responses at given times (strikes shared among threads).

    Parameters
    ----------
    solution : RotatingSolution
    modal : ndarray, shape (N, 2, n)
        Modal initial conditions after impact, as returned by
        ``strike_many(..., modal=True)["modal"]``.
    coef : ndarray, shape (p, n)
        Output coefficients, e.g. ``solution.tip_coefficients[None]``,
        ``solution.root_moment_coefficients[None]`` or ``solution.shape_coefficients(x)``.
    tau : array_like, shape (m,)
        Times since impact [s], >= 0.
    damping : float or array_like
        Modal damping ratios (as in :func:`strike_many`).

    Returns
    -------
    ndarray, shape (N, p, m)
    """
    tau = np.ascontiguousarray(tau, dtype=float)
    if tau.ndim != 1 or not np.all(np.isfinite(tau)) or np.any(tau < 0.0):
        raise ValueError("tau must be a 1-d array of finite times since impact >= 0 [s]")
    if tau.size and tau.max() > 0.0:         # as far as a window may reach
        validation.window(float(tau.max()), float(solution.frequencies[-1]), solution.n,
                          "tau")
    modal = np.ascontiguousarray(modal, dtype=float)
    coef = np.array(coef, dtype=float)      # a writable copy: one compiled signature
    out = np.empty((modal.shape[0], coef.shape[0], tau.size))
    on_threads(modal.shape[0], evaluate_series, coef, modal,
                solution_spectrum(solution, damping), tau, out)
    return out


@dataclass(frozen=True, eq=False)
class StrikeResult:
    """One strike and its free response.

    Attributes
    ----------
    solution : RotatingSolution
    time : float
        Strike time t_I [s].
    window : float
        Observation window [s].
    location, mass, restitution : float
        The strike [m], [kg], [1].
    beam_velocity, particle_velocity, impulse, energy : float
        [m/s], [m/s], [N s], [J].
    max_tip_deflection : float
        max |tip deflection| over [t_I, t_I + window] [m].
    time_of_max : float
        Absolute time of that maximum [s].
    max_root_moment : float
        max |root bending moment| over the window [N m].
    time_of_max_root_moment : float
        Absolute time of that maximum [s].
    eta0, etadot0 : ndarray, shape (n,)
        Modal coordinates and velocities just after impact.
    linear_limit : float
        Linear-validity limit, a fraction of L.
    linear_validity_exceeded : bool
        ``max_tip_deflection > linear_limit * L``: the small-deflection model is not
        valid for this strike.
    impact : ImpactModel
        Impact model.
    contact_duration : float
        Duration of the contact phase or force pulse [s] (0 for the rigid impact).
    phase : tuple or None
        (kernel, arguments) evaluating the outputs during the contact phase or pulse.
    damping : ndarray, shape (n,)
        Modal damping ratios.
    contacts : int
        Number of contacts (1 unless re-contacts were followed).
    contact_times : tuple of float
        Absolute times of the contacts [s].
    recontact_truncated : bool
        The particle was dropped (angle or contact cap) while it could still meet the beam.
    sequence : dict or None
        For a re-contact sequence: the arguments that re-run it (then eta0 and etadot0
        are NaN: the response is not one free response; the histories are exact).
    """

    solution: RotatingSolution
    time: float
    window: float
    location: float
    mass: float
    restitution: float
    beam_velocity: float
    particle_velocity: float
    impulse: float
    energy: float
    max_tip_deflection: float
    time_of_max: float
    max_root_moment: float
    time_of_max_root_moment: float
    eta0: np.ndarray
    etadot0: np.ndarray
    linear_limit: float
    linear_validity_exceeded: bool
    impact: ImpactModel = ImpactModel()
    contact_duration: float = 0.0
    phase: tuple = None
    damping: np.ndarray = 0.0
    contacts: int = 1
    contact_times: tuple = ()
    recontact_truncated: bool = False
    sequence: dict = None

    def _series(self, coef, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise ValueError("t must be a finite scalar or 1-d array of times [s]")
        tau = t - self.time
        if tau.max() > 0.0:                  # as far after the strike as a window may reach
            validation.window(float(tau.max()), float(self.solution.frequencies[-1]),
                              self.solution.n, "t - time")
        out = np.zeros((coef.shape[0], t.size))
        if self.sequence is not None:
            # A sequence's state at tau is the end state of the same sequence over the
            # window [0, tau] (its events before tau do not depend on the window).
            for j in np.flatnonzero(tau > 0.0):
                end = sequence_many(self.solution, [0, 1], 0.0, self.location, self.mass,
                                    self.restitution, window=float(tau[j]), peaks=(),
                                    final_state=True, **self.sequence)["final_state"][0, 0]
                out[:, j] = coef @ end
            return out
        free = tau >= self.contact_duration
        modal = np.stack([self.eta0, self.etadot0])[None]
        out[:, free] = response_series(self.solution, modal, coef, tau[free], self.damping)[0]
        during = (tau >= 0.0) & ~free
        if during.any():
            part = np.empty((coef.shape[0], int(during.sum())))
            series, args = self.phase
            series(*args, np.array(coef, dtype=float),
                   np.ascontiguousarray(tau[during]), part)
            out[:, during] = part
        return out

    def tip_deflection(self, t):
        """Tip deflection u2(L, t) [m] at absolute times ``t`` [s] (0 before impact)."""
        return self._series(self.solution.tip_coefficients[None, :], t)[0]

    def root_moment(self, t):
        """Root bending moment EI u2''(0, t) [N m] at absolute times ``t`` [s]."""
        return self._series(self.solution.root_moment_coefficients[None, :], t)[0]

    def shape(self, x, t):
        """Deflection u2(x, t) [m] at positions ``x`` [m] and one absolute time ``t`` [s]."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        for v in (x.min(), x.max()):
            validation.in_range("x", v, 0.0, self.solution.beam.length, "m")
        return self._series(self.solution.shape_coefficients(x), [t])[:, 0]

    def modal_energy(self):
        """Vibration energy of each rotating mode just after impact [J], shape (n,)
        (for the contact and pulse models: of the free response extended back to the
        impact's start)."""
        w = self.solution.frequencies
        return 0.5 * (self.etadot0**2 + (w * self.eta0) ** 2)


def strike(solution, location, mass, restitution, *, time=DEFAULT_TIME, window=DEFAULT_WINDOW,
           particle_velocity=DEFAULT_PARTICLE_VELOCITY, state=None,
           peak_rtol=DEFAULT_PEAK_RTOL, peaks=PEAKS, linear_limit=DEFAULT_LINEAR_LIMIT,
           impact=DEFAULT_IMPACT, damping=DEFAULT_DAMPING,
           recontact=False):
    """One strike on a rotating beam: impulse, energy, maxima and the free response.

    Parameters are those of :func:`strike_many` for a single strike, plus ``time``,
    the strike time t_I [s] (>= 0), which shifts the times of the maxima to absolute time,
    and ``recontact`` (False, True or a :class:`~bladestrike.impact_model.Recontact`):
    follow the particle after the impact, through its re-contacts (:mod:`.sequence`; the
    beam must then be at rest before the strike: ``state`` None).

    Returns
    -------
    StrikeResult

    Warns
    -----
    LinearValidityWarning
        When the maximum tip deflection exceeds ``linear_limit * L``.
    """
    time = validation.non_negative("time", time, "s")
    follow = Recontact.of(recontact)
    if follow is not None:
        if state is not None:
            raise ValueError("state must be None with recontact (the sequence starts from "
                             "the beam at rest)")
        return _strike_sequence(solution, location, mass, restitution, time, window,
                                particle_velocity, peak_rtol, peaks, linear_limit, impact,
                                damping, follow)
    if state is not None:
        state = np.asarray(state, dtype=float)[None]
    zeta = validation.damping(damping, solution.n)
    r = strike_many(solution, location, mass, restitution, particle_velocity, time=time,
                    window=window, peak_rtol=peak_rtol, peaks=peaks, state=state, modal=True,
                    linear_limit=linear_limit, impact=impact, damping=zeta)
    impact = ImpactModel.of(impact)
    exceeded = _warn_validity(r, solution, linear_limit)
    return StrikeResult(
        solution=solution, time=time, window=float(window), location=float(location),
        mass=float(mass), restitution=float(restitution),
        **_scalars(r),
        eta0=r["modal"][0, 0].copy(), etadot0=r["modal"][0, 1].copy(),
        linear_limit=float(linear_limit), linear_validity_exceeded=exceeded, impact=impact,
        phase=_phase(solution, impact, location, mass, restitution, particle_velocity, state,
                     r["impulse"][0], r["beam_velocity"][0], zeta), damping=zeta)


def _scalars(r):
    # The StrikeResult fields of a one-strike result r: its columns of the strike kernel.
    return {c.name: float(r[c.name][0]) for c in COLUMNS.values()
            if c.slot is not None and c.slot < layouts.OUT_STRIKE_ROWS}


def _warn_validity(r, solution, linear_limit):
    # LinearValidityWarning for a one-strike result r; returns whether it was exceeded.
    exceeded = bool(r.get("linear_validity_exceeded", [False])[0])
    L = solution.beam.length
    if exceeded:
        warnings.warn(f"max tip deflection {r['max_tip_deflection'][0]:.4g} m is "
                      f"{100 * r['max_tip_deflection'][0] / L:.3g} % of L = {L:g} m, above the "
                      f"linear-validity limit of {100 * linear_limit:g} % of L: the "
                      f"small-deflection model is not valid for this strike",
                      LinearValidityWarning, stacklevel=3)
    return exceeded


def _strike_sequence(solution, location, mass, restitution, time, window, particle_velocity,
                     peak_rtol, peaks, linear_limit, impact, damping, follow):
    # strike() with re-contacts: one realization of the sequence kernel.
    zeta = validation.damping(damping, solution.n)
    rerun = {"particle_velocity": particle_velocity, "recontact": follow, "impact": impact,
             "damping": zeta}
    r = sequence_many(solution, [0, 1], 0.0, location, mass, restitution, time=time,
                      window=window, peak_rtol=peak_rtol, peaks=peaks, contact_times=follow.max_contacts,
                      linear_limit=linear_limit, **rerun)
    exceeded = _warn_validity(r, solution, linear_limit)
    times = r["contact_times"][0]
    nan = np.full(solution.n, np.nan)
    return StrikeResult(
        solution=solution, time=time, window=float(window), location=float(location),
        mass=float(mass), restitution=float(restitution),
        **_scalars(r),
        eta0=nan, etadot0=nan.copy(), linear_limit=float(linear_limit),
        linear_validity_exceeded=exceeded, impact=ImpactModel.of(impact),
        damping=zeta, contacts=int(r["contacts"][0]),
        contact_times=tuple(float(time + x) for x in times[np.isfinite(times)]),
        recontact_truncated=bool(r["recontact_truncated"][0]), sequence=rerun)


def _phase(solution, impact, location, mass, restitution, particle_velocity, state, impulse,
           beam_velocity, zeta):
    # The kernel and arguments that evaluate one strike's outputs during its contact phase
    # or force pulse (None for the rigid impact, or when nothing touched the beam).
    if impact.kind == "restitution" or impulse == 0.0:
        return None
    n = solution.n
    p = mode_shapes(n, np.array([location / solution.beam.length]))[0][:, 0] @ solution.vectors
    p = np.ascontiguousarray(p)
    if state is None:
        eta = np.zeros((2, n))
    else:
        eta = np.ascontiguousarray((solution.vectors.T @ solution.quad.M @ state[0].T).T)
    freq = solution.frequencies
    # The kernels' own parameter arrays, so that the phase is set up as the kernel set it up.
    if impact.kind == "contact":
        k = impact.contact_array()[layouts.CONTACT_STIFFNESS]
        rigid = solution.omega * (solution.beam.hub_radius + location) \
            if solution.direction == "chordwise" else 0.0
        return phase_series, (spectrum(freq, zeta), p, float(mass), k,
                              contact_damping(float(restitution), k, float(mass)), eta[0],
                              eta[1], 0.0, float(particle_velocity) - rigid, True)
    pulse = impact.pulse_array()
    width = pulse_width(pulse[layouts.PULSE_DURATION], float(mass), pulse[layouts.PULSE_DENSITY],
                        pulse[layouts.PULSE_ASPECT], beam_velocity - float(particle_velocity))
    return pulse_series, (spectrum(freq, zeta), p, int(pulse[layouts.PULSE_SHAPE]), width,
                          float(impulse), eta[0], eta[1])
