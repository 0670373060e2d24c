"""A batch of strikes at one speed (:func:`strike_many`): validate, allocate, run the
three stages of :mod:`bladestrike.kernels.batch` on threads, and return the registry's
columns; spanwise searches after it (:mod:`bladestrike.strikes.spanwise`)."""

import threading

import numpy as np

from .. import validation
from ..kernels import layouts
from ..kernels.batch import finish_strikes, setup_strikes
from ..kernels.contact import contact_strikes
from ..kernels.peak import peak_tables
from ..kernels.pulse import pulse_strikes
from ..kernels.restitution import restitution_strikes
from ..kernels.spanwise import station_peaks
from ..model.blade import section_check
from ..model.modes import mode_table
from ..outputs import SEARCHES, SPAN_SEARCHES, kernel_columns
from ..validation import DEFAULT_PARTICLE_VELOCITY, DEFAULT_WINDOW
from . import location_table
from .checks import checked_column, validate_strikes
from .free_response import model_array, output_coefficients, output_statics
from .options import StrikeOptions
from .spanwise import station_coefficients
from .threads import on_threads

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


#: Modal values per call of the batch kernels: their per-strike buffers (p, the states
#: before and after impact: 5 n floats a strike) stay below 5 n 2^20 floats (40 MiB).
_MODAL_VALUES_PER_CALL = 1 << 20


#: Per Python thread, the work arrays of its last strike batch (_batch_buffers).
_kept = threading.local()


def strike_many(solution, location, mass, restitution,
                particle_velocity=DEFAULT_PARTICLE_VELOCITY, *, time=0.0,
                window=DEFAULT_WINDOW, peak_rtol=None, peaks=PEAKS, state=None, modal=False,
                linear_limit=None, impact=None, damping=None, options=None):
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
    peak_rtol : float, optional
        Relative tolerance of the maxima (default 1e-6).
    peaks : sequence of {"tip", "root", "moment", "strain", "stress", "shear"}
        Maxima to compute; the others are left out (NaN, or for the spanwise ones
        absent) and cost nothing. ``"moment"``, ``"strain"``, ``"stress"`` and ``"shear"``
        are the spanwise outputs of :mod:`bladestrike.strikes.spanwise`, over the free response
        after the impact (for the contact and pulse models the phase itself is not
        searched); the strain needs a blade with extreme-fibre distances, the stress also
        its ``youngs_modulus``.
    state : array_like, shape (N, 2, n) or (2, n), optional
        Pre-impact modal displacement q [m] and velocity qdot [m/s] in the
        stationary-mode coordinates. Default: the beam at rest.
    modal : bool
        Also return the modal initial conditions after impact (key ``"modal"``,
        shape (N, 2, n): eta0, etadot0).
    linear_limit : float, optional
        Linear-validity limit as a fraction of L, in (0, 1] (default 0.1).
    impact : ImpactModel or {"restitution", "contact", "pulse"}, optional
        Impact model (:class:`bladestrike.model.impact.ImpactModel`; a name means its
        default parameters): the paper's rigid impact with coefficient of restitution e;
        a contact spring and dashpot whose dashpot gives the particle the restitution e
        against a rigid target (e >= 1e-3); or a soft-body force pulse of impulse
        m (1 + e) v (default: the rigid impact).
    damping : float or array_like, shape (n,), optional
        Modal damping ratio zeta of every rotating mode, or one per mode, in [0, 0.99]
        (default 0, the paper's undamped beam).
    options : StrikeOptions, optional
        The strike options as one object (:class:`bladestrike.strikes.options.StrikeOptions`;
        a scene's ``model`` is one); each of ``peak_rtol``, ``linear_limit``, ``impact`` and
        ``damping`` given replaces its value there. Its ``recontact`` and ``step_tol`` do
        not apply to one batch at one speed.

    Notes
    -----
    A batch of at least :data:`bladestrike.strikes.location_table.MIN_STRIKES` rigid
    (restitution) strikes on a beam at rest takes the tip and root maxima from a table over
    the impact location wherever it certifies them (:mod:`bladestrike.strikes.location_table`),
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
    options = StrikeOptions.merged(options, peak_rtol=peak_rtol, linear_limit=linear_limit,
                                   impact=impact, damping=damping)
    impact, peak_rtol = options.impact, options.peak_rtol
    # A rigid impact without maxima searches nothing over the window.
    strikes, window, spec = validate_strikes(
        solution, location, mass, restitution, particle_velocity, window, options, peaks,
        PEAKS + SPAN_SEARCHES, searched=bool(peaks) or impact.kind != "restitution")
    spanwise = [p for p in SPAN_SEARCHES if p in peaks]
    for kind in spanwise:
        section_check(solution.beam, solution.direction, kind)
    count = strikes.shape[1]
    time = checked_column("time", time, count, validation.finite)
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
    result = result_columns(out, time, peaks, options.linear_limit * L)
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
    loc_table = location_table.no_table(n)
    if tabled:
        loc_table = location_table.location_table(
            solution, spec, coef, window, rtol, want,
            strikes[layouts.STRIKE_LOCATION] / solution.beam.length, tables, on_threads)
    setup = (model_array(solution), np.ascontiguousarray(solution.vectors),
             np.ascontiguousarray(solution.quad.M), mode_table(n), strikes,
             np.ascontiguousarray(state), p, inverse_mass, ydot, before, rows)
    impact_stage = _IMPACT_STAGES[impact.kind]
    # What an impact stage takes beyond the common arguments: the contact and pulse phases
    # the static shares, the pulse's search also the tolerance.
    phase_args = () if impact.kind == "restitution" else (output_statics(solution),)
    if impact.kind == "pulse":
        phase_args += (rtol,)
    impact_args = (impact.stage_array(), spec, coef, *phase_args, window, want, strikes, p,
                   inverse_mass, ydot, before, after, phase_max, rows)
    finish = (spec, coef, window, rtol, want, after, phase_max, rows, modal, tables, loc_table)

    def stages(lo, hi):
        # A range's three stages on one thread, one after the other: its work arrays are
        # still in that core's cache for the next stage.
        setup_strikes(lo, hi, *setup)
        impact_stage(lo, hi, *impact_args)
        finish_strikes(lo, hi, *finish)

    on_threads(m, stages)
    if rows is not out:
        out[:] = rows


def result_columns(out, time, peaks, limit):
    # The registry's columns of a kernel's ``out`` rows (strike and sequence kernels),
    # with the linear-validity flag when the tip peak was searched.
    result = kernel_columns(out, time)
    if "tip" in peaks:
        result["linear_validity_exceeded"] = result["max_tip_deflection"] > limit
    return result
