"""Impact sequences of many realizations (:func:`sequence_many`): re-contacts, sticking
and flocks through :mod:`bladestrike.kernels.sequence`."""

import numpy as np

from .. import validation
from ..kernels import layouts
from ..kernels.peak import peak_tables
from ..kernels.sequence import sequence_realizations
from ..model.impact import Recontact
from ..model.modes import mode_table
from ..outputs import STRIKE_COLUMNS, kernel_columns
from ..validation import DEFAULT_PARTICLE_VELOCITY, DEFAULT_WINDOW
from .batch import PEAKS, result_columns
from .checks import checked_column, validate_strikes
from .free_response import model_array, output_coefficients, output_statics
from .options import StrikeOptions
from .threads import on_threads


def sequence_many(solution, starts, arrival, location, mass, restitution,
                  particle_velocity=DEFAULT_PARTICLE_VELOCITY,
                  *, time=0.0, window=DEFAULT_WINDOW, peak_rtol=None, peaks=PEAKS,
                  recontact=None, contact_times=0, final_state=False, linear_limit=None,
                  impact=None, damping=None, options=None):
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
    recontact : bool or Recontact, optional
        Follow each particle after its impacts (re-contacts, sticking); False: each
        strike is one impact, as in the paper. Default: that of ``options`` when given,
        else True.
    contact_times : int
        Number of contact times to return per realization (0: none).
    final_state : bool
        Also return the modal state at the window's end (key ``"final_state"``, shape
        (R, 2, n): eta, eta' in the rotating modes).
    peak_rtol, peaks, linear_limit, impact, damping, options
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
    if recontact is None and options is None:
        recontact = True
    options = StrikeOptions.merged(options, peak_rtol=peak_rtol, linear_limit=linear_limit,
                                   impact=impact, damping=damping, recontact=recontact)
    impact, follow = options.impact, options.recontact
    validation.recontact(follow is not None, impact.kind)
    strikes, window, spec = validate_strikes(
        solution, location, mass, restitution, particle_velocity, window, options, peaks,
        PEAKS)
    starts = np.asarray(starts)
    if starts.ndim != 1 or starts.size < 1 or not np.issubdtype(starts.dtype, np.integer) \
            or starts[0] != 0 or np.any(np.diff(starts) < 0):
        raise ValueError("starts must be a 1-d array of non-decreasing integers from 0")
    total = int(starts[-1])
    if strikes.shape[1] == 1 and total != 1:
        strikes = np.ascontiguousarray(np.broadcast_to(strikes, (4, total)))
    if strikes.shape[1] != total:
        raise ValueError(f"starts ends at {total} but {strikes.shape[1]} strikes are given")
    arrival = checked_column("arrival", arrival, total,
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
    time = checked_column("time", time, count, validation.finite)
    table = np.empty((layouts.SEQUENCE_STRIKE_ROWS, total))
    table[:layouts.STRIKE_ROWS] = strikes
    table[layouts.STRIKE_ARRIVAL] = arrival
    out = np.empty((layouts.OUT_ROWS, count))
    per = np.empty((layouts.PER_ROWS, total))
    times = np.empty((count, int(contact_times)))
    final = np.empty((count if final_state else 0, 2, solution.n))
    modes = (np.ascontiguousarray(solution.vectors), mode_table(solution.n), spec,
             output_coefficients(solution), output_statics(solution))
    searched = (window, options.peak_rtol, np.array([p in peaks for p in PEAKS]),
                peak_tables(spec, window))
    on_threads(count, sequence_realizations, model_array(solution), impact.array(),
                Recontact.array(follow), modes, table,
                np.ascontiguousarray(starts, dtype=np.int64), searched, (out, per, times, final))
    result = result_columns(out, time, peaks, options.linear_limit * solution.beam.length)
    result["per_strike"] = kernel_columns(per, registry=STRIKE_COLUMNS)
    result["contact_times"] = times
    if final_state:
        result["final_state"] = final
    return result
