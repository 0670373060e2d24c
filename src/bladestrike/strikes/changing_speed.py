"""Strikes under a changing hub speed: eq. 9 with omega(t), before and after the impact.

The beam is at rest in the rotating frame at t = 0 and follows

    M q'' + K(omega(t)) q = -omega_dot(t) (r int rho phi + int rho x phi)   (chordwise)
    M q'' + K(omega(t)) q = 0                                              (flapwise)

up to the strike time t_I, where the restitution impact (eq. 16) uses the point's velocity
omega(t_I) (r + a) + phi(a) . qdot(t_I); after it the window keeps following the profile.
The integrator is :mod:`bladestrike.kernels.changing_speed` (exponential midpoint steps, step
doubling, the maxima certified on its closed-form pieces). A constant profile is a
constant speed and takes the constant-speed path
(:func:`bladestrike.strikes.batch.strike_many`): the same bits at the same cost.

:func:`profile_strike_many` is the batch API; :func:`check_profile` refuses a profile whose
speed leaves the beam's range or makes K(omega) indefinite, naming the time and speed.
"""

import functools
import math

import numpy as np

from .. import validation
from ..kernels import layouts
from ..kernels.changing_speed import (
    CONTROL_FLOOR,
    CONTROL_MAX_STEPS,
    CONTROL_RTOL,
    CONTROL_SIZE,
    CONTROL_TOL,
    CONTROL_WINDOW,
    MARCH_INDEFINITE,
    MARCH_OK,
    march,
    profile_strikes,
)
from ..model.force_summation import density_table
from ..model.modes import mode_shapes, mode_table
from ..model.quadrature import quadratures, span_nodes
from ..model.rotating import rotating_solution, stiffness_matrix
from ..model.speed_profiles import check_profile
from ..model.stretch import tip_stretch
from ..outputs import SPEED_COLUMNS, kernel_columns
from ..validation import DEFAULT_PARTICLE_VELOCITY, DEFAULT_WINDOW
from .batch import PEAKS, strike_many
from .checks import validate_strikes
from .options import StrikeOptions
from .threads import on_threads

#: Most step attempts of one integrated segment (a window, or the run to the last strike):
#: a bound on the work of a strike, reached only by tolerances far below the default.
MAX_STEP_ATTEMPTS = 10**6


@functools.lru_cache(maxsize=64)
def system_arrays(beam, n, direction):
    """The kernel system of :mod:`bladestrike.kernels.changing_speed` for (beam, n, direction).

    Returns
    -------
    tuple
        (mats (2, n, n), load (n,), coef (2, 2, n + 1), cinv (n, n), table (5, n), model), and
        the static load norm sqrt(g^T A0^-1 g) [kg^1/2 m] (the energy norm of the static
        response per unit omega_dot at rest).
    """
    quad = quadratures(beam, n, direction)
    c = np.linalg.cholesky(quad.M)
    cinv = np.linalg.inv(c)
    geometric = stiffness_matrix(quad, 1.0, direction) - quad.KB
    mats = np.stack([cinv @ quad.KB @ cinv.T, cinv @ geometric @ cinv.T])
    mats = 0.5 * (mats + mats.transpose(0, 2, 1))
    if direction == "chordwise":
        load = cinv @ (beam.hub_radius * quad.rho_phi + quad.rho_x_phi)
    else:
        load = np.zeros(n)
    L = beam.length
    coef = np.zeros((2, 2, n + 1))
    coef[0, 0, :n] = cinv @ mode_shapes(n, np.array([1.0]))[0, :, 0]
    coef[1] = _root_moment_coefficients(beam, quad, cinv, mats, load, direction)
    model = np.zeros(layouts.MODEL_SIZE)
    model[layouts.MODEL_HUB_RADIUS] = beam.hub_radius
    model[layouts.MODEL_LENGTH] = L
    model[layouts.MODEL_RIGID] = 1.0 if direction == "chordwise" else 0.0
    static = math.sqrt(max(0.0, float(load @ np.linalg.solve(mats[0], load))))
    arrays = tuple(np.ascontiguousarray(a) for a in (mats, load, coef, cinv, mode_table(n),
                                                     model))
    return arrays, static


def _root_moment_coefficients(beam, quad, cinv, mats, load, direction):
    # The root moment by force summation (bladestrike.model.force_summation) at speed
    # omega and rate omega_dot, in p = C^T q: (c0 + omega^2 c2) . p + omega_dot c3, shape
    # (2, n + 1) as the kernel reads it (kernels.changing_speed). With e = C^-1 P1,
    # M(0) = int x f - P1 . q'' - omega^2 (r P0 + P1 - s P1) . q, M q'' = -K q - omega_dot
    # (r P0 + P1), and the Euler load f = -omega_dot rho (r + x) chordwise:
    #   c0 = A0 e,  c2 = A2 e - C^-1 (r P0 + P1 - s P1),  c3 = e . g - int rho x (r + x).
    r = beam.hub_radius
    chordwise = direction == "chordwise"
    e = cinv @ quad.rho_x_phi
    out = np.zeros((2, e.size + 1))
    out[0, :-1] = mats[0] @ e
    out[1, :-1] = mats[1] @ e - cinv @ (r * quad.rho_phi + quad.rho_x_phi
                                        - (quad.rho_x_phi if chordwise else 0.0))
    if chordwise:
        span, rho = density_table(beam)
        x, w, _ = span_nodes(span, 1)          # exact for the cubic rho x (r + x)
        out[0, -1] = e @ load - np.sum(w * np.interp(x, span, rho) * x * (r + x))
    return out


def profile_strike_many(beam, n, profile, location, mass, restitution,
                        particle_velocity=DEFAULT_PARTICLE_VELOCITY, *, time,
                        direction=validation.DEFAULT_DIRECTION, window=DEFAULT_WINDOW,
                        peak_rtol=None, peaks=PEAKS, step_tol=None, linear_limit=None,
                        columns=(), options=None):
    """Restitution strikes at times ``time`` on a beam whose hub follows ``profile``.

    Parameters
    ----------
    beam : Beam or Blade
    n : int
        Number of modes.
    profile : SpeedProfile
        Hub speed omega(t) (:mod:`bladestrike.model.speed_profiles`).
    location, mass, restitution, particle_velocity : float or array_like, shape (N,)
        As in :func:`bladestrike.strikes.batch.strike_many` [m], [kg], [1], [m/s].
    time : float or array_like, shape (N,)
        Strike times t_I [s], >= 0.
    direction : {"chordwise", "flapwise"}
    window : float
        Observation window after each strike [s].
    peak_rtol : float, optional
        Relative tolerance of the maxima on the integrator's solution (default 1e-6).
    peaks : sequence of {"tip", "root"}
        Maxima to compute (the others NaN).
    step_tol : float, optional
        Relative step tolerance (:mod:`bladestrike.kernels.changing_speed`), in
        STEP_TOL_RANGE (default 1e-5).
    linear_limit : float, optional
        Linear-validity limit, a fraction of L (default 0.1).
    columns : sequence of str
        Extra columns among :data:`SPEED_COLUMNS` to return.
    options : StrikeOptions, optional
        The strike options as one object (:class:`bladestrike.strikes.options.StrikeOptions`);
        each of ``peak_rtol``, ``step_tol`` and ``linear_limit`` given replaces its value
        there. Under a changing speed its impact model must be the rigid impact, without
        damping or re-contact.

    Returns
    -------
    dict of ndarray, shape (N,)
        The columns of :func:`bladestrike.strikes.batch.strike_many` (times absolute; energy: the
        vibration energy 1/2 qdot^T M qdot + 1/2 q^T K(omega(t_I)) q just after impact),
        plus the asked ``columns``.
    """
    time = np.atleast_1d(np.asarray(time, dtype=float))
    for v in (time.min(), time.max()) if time.size else ():
        validation.non_negative("time", v, "s")
    if not np.all(np.isfinite(time)):
        raise ValueError("time must be finite times >= 0 [s]")
    window = validation.positive("window", window, "s")
    check_profile(beam, n, direction, profile, float(time.max()) + window)
    options = StrikeOptions.merged(options, peak_rtol=peak_rtol, step_tol=step_tol,
                                   linear_limit=linear_limit)
    _profile_options(options)
    for c in columns:
        validation.choice("columns", c, SPEED_COLUMNS)
    if profile.is_constant:
        sol = rotating_solution(beam, n, profile.final, direction)
        result = strike_many(sol, location, mass, restitution, particle_velocity, time=time,
                             window=window, peaks=peaks, options=options)
        before = 0.0
    else:
        result, before = integrated_strikes(beam, n, direction, profile, location, mass,
                                            restitution, particle_velocity, time, window,
                                            options, peaks)
    count = result["impulse"].size
    omega = profile.speed(np.broadcast_to(time, (count,)))[0]
    result.update(speed_columns(beam, columns, omega, np.broadcast_to(before, (count,))))
    return result


def _profile_options(options):
    # The options a strike under a changing speed takes: the rigid impact alone, undamped,
    # one impact a strike.
    if options.impact.kind != "restitution":
        raise ValueError(f"impact must be the rigid impact (restitution) under a changing "
                         f"speed, got {options.impact.kind!r}")
    if np.any(np.asarray(options.damping) != 0.0):
        raise ValueError("damping must be 0 under a changing speed")
    if options.recontact is not None:
        raise ValueError("recontact must be off under a changing speed")


def speed_columns(beam, names, omega, tip_before):
    """The asked columns of :data:`SPEED_COLUMNS`: the speed at impact [rad/s], the tip
    deflection the profile alone had caused at t_I [m] and the axial tip stretch there [m]
    (:func:`bladestrike.model.stretch.tip_stretch`)."""
    values = {"omega_at_impact": lambda: np.asarray(omega, dtype=float),
              "tip_before_impact": lambda: np.broadcast_to(tip_before,
              np.shape(omega)).astype(float),
              "tip_stretch": lambda: tip_stretch(beam, omega)}
    return {c: values[c]() for c in names}


def _refuse(code, t_fail, omega_fail, what):
    # A march that did not reach its end (only a step limit can: definiteness is checked
    # over the whole profile first).
    if code == MARCH_INDEFINITE:
        raise ValueError(f"{what}: K(omega) is not positive definite at t = {t_fail:.6g} s, "
                         f"omega = {omega_fail:.6g} rad/s")
    raise ValueError(f"{what}: the integrator took {MAX_STEP_ATTEMPTS:,} step attempts "
                     f"and stopped at t = {t_fail:.6g} s (omega = {omega_fail:.6g} rad/s); "
                     f"raise step_tol")


def integrated_strikes(beam, n, direction, profile, location, mass, restitution,
                       particle_velocity, time, window, options, peaks):
    """The strikes of :func:`profile_strike_many` through the integrator, whatever the
    profile (a constant one too: the tests compare that with the constant-speed path). Inputs
    are validated here except the profile (:func:`check_profile`) and ``options`` (a
    :class:`~bladestrike.strikes.options.StrikeOptions` of the rigid impact).

    Returns
    -------
    (dict of ndarray, ndarray)
        The strike columns, and the tip deflection before impact [m], shape (N,).
    """
    speeds = profile.speed_range(float(np.max(time)) + window)
    solution = rotating_solution(beam, n, speeds[1], direction)
    strikes, window, _ = validate_strikes(
        solution, location, mass, restitution, particle_velocity, window, options, peaks,
        PEAKS)
    count = strikes.shape[1]
    time = np.ascontiguousarray(np.broadcast_to(time, (count,)), dtype=float)
    system, static = system_arrays(beam, n, direction)
    control = np.empty(CONTROL_SIZE)
    control[CONTROL_TOL] = options.step_tol
    control[CONTROL_FLOOR] = profile.max_rate() * static
    control[CONTROL_RTOL] = options.peak_rtol
    control[CONTROL_MAX_STEPS] = MAX_STEP_ATTEMPTS
    control[CONTROL_WINDOW] = window
    # The profile's own response, once, recorded at every strike time.
    stops, inverse = np.unique(time, return_inverse=True)
    at = np.empty((stops.size, 2, n))
    start = np.zeros((2, n))
    code, _, t_fail, w_fail = march(*system[:3], profile.header, profile.pieces, 0.0,
                                    float(stops[-1]), start, control, stops, at,
                                    np.zeros(2, dtype=np.bool_), np.empty((2, 2)))
    if code != MARCH_OK:
        _refuse(code, t_fail, w_fail, "the run to the strike time")
    before = np.ascontiguousarray(at[inverse])
    out = np.empty((layouts.OUT_STRIKE_ROWS, count))
    status = np.zeros((count, 3))
    want = np.array([p in peaks for p in PEAKS])
    on_threads(count, profile_strikes, system, profile.header, profile.pieces, control, want,
               np.ascontiguousarray(strikes), time, before, out, status)
    bad = np.flatnonzero(status[:, 0] != MARCH_OK)
    if bad.size:
        i = int(bad[0])
        _refuse(int(status[i, 0]), status[i, 1], status[i, 2], f"the window of strike {i}")
    result = kernel_columns(out, time)
    if "tip" in peaks:
        result["linear_validity_exceeded"] = result["max_tip_deflection"] > \
            options.linear_limit * beam.length
    return result, before[:, 0] @ system[2][0, 0, :-1]
