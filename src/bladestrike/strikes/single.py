"""One strike (:func:`strike`): a batch of one, or one realization of the sequence kernel
when the particle is followed, wrapped in a :class:`~bladestrike.strikes.result.StrikeResult`."""

import warnings

import numpy as np

from .. import validation
from ..kernels import layouts
from ..kernels.contact import contact_damping, phase_series
from ..kernels.free_response import spectrum
from ..kernels.pulse import pulse_series, pulse_width
from ..model.modes import mode_shapes
from ..outputs import COLUMNS
from ..validation import DEFAULT_PARTICLE_VELOCITY, DEFAULT_TIME, DEFAULT_WINDOW
from .batch import PEAKS, strike_many
from .options import StrikeOptions
from .result import LinearValidityWarning, StrikeResult
from .sequence import sequence_many


def strike(solution, location, mass, restitution, *, time=DEFAULT_TIME, window=DEFAULT_WINDOW,
           particle_velocity=DEFAULT_PARTICLE_VELOCITY, state=None, peak_rtol=None,
           peaks=PEAKS, linear_limit=None, impact=None, damping=None, recontact=None,
           options=None):
    """One strike on a rotating beam: impulse, energy, maxima and the free response.

    Parameters are those of :func:`strike_many` for a single strike, plus ``time``,
    the strike time t_I [s] (>= 0), which shifts the times of the maxima to absolute time,
    and ``recontact`` (False, True or a :class:`~bladestrike.model.impact.Recontact`;
    default: that of ``options``, else False): follow the particle after the impact,
    through its re-contacts (:mod:`.sequence`; the beam must then be at rest before the
    strike: ``state`` None).

    Returns
    -------
    StrikeResult

    Warns
    -----
    LinearValidityWarning
        When the maximum tip deflection exceeds ``linear_limit * L``.
    """
    time = validation.non_negative("time", time, "s")
    options = StrikeOptions.merged(options, peak_rtol=peak_rtol, linear_limit=linear_limit,
                                   impact=impact, damping=damping, recontact=recontact)
    if options.recontact is not None:
        if state is not None:
            raise ValueError("state must be None with recontact (the sequence starts from "
                             "the beam at rest)")
        return _strike_sequence(solution, location, mass, restitution, time, window,
                                particle_velocity, peaks, options)
    if state is not None:
        state = np.asarray(state, dtype=float)[None]
    zeta = options.damping_ratios(solution.n)
    r = strike_many(solution, location, mass, restitution, particle_velocity, time=time,
                    window=window, peaks=peaks, state=state, modal=True, options=options)
    impact = options.impact
    exceeded = _warn_validity(r, solution, options.linear_limit)
    return StrikeResult(
        solution=solution, time=time, window=float(window), location=float(location),
        mass=float(mass), restitution=float(restitution),
        **_scalars(r),
        eta0=r["modal"][0, 0].copy(), etadot0=r["modal"][0, 1].copy(),
        linear_limit=options.linear_limit, linear_validity_exceeded=exceeded, impact=impact,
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
                     peaks, options):
    # strike() with re-contacts: one realization of the sequence kernel.
    zeta = options.damping_ratios(solution.n)
    rerun = {"particle_velocity": particle_velocity, "options": options}
    r = sequence_many(solution, [0, 1], 0.0, location, mass, restitution, time=time,
                      window=window, peaks=peaks, contact_times=options.recontact.max_contacts,
                      **rerun)
    exceeded = _warn_validity(r, solution, options.linear_limit)
    times = r["contact_times"][0]
    nan = np.full(solution.n, np.nan)
    return StrikeResult(
        solution=solution, time=time, window=float(window), location=float(location),
        mass=float(mass), restitution=float(restitution),
        **_scalars(r),
        eta0=nan, etadot0=nan.copy(), linear_limit=options.linear_limit,
        linear_validity_exceeded=exceeded, impact=options.impact,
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
