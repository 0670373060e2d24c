"""Numba kernels of impact sequences: re-contacts, sticking, and several strikes per realization.

A realization starts with the beam at rest at time 0 and lasts the window [0, T]. Strikes
arrive at given times (one for a single strike, several for a flock); each strike's
particle meets the beam in its state at that moment (the pre-impact velocity term
phi(a) . qdot of the restitution impact, or the contact and pulse models' pre-impact
state), and the response is the superposition that the modal state carries from one
event to the next. Between events every mode responds freely in closed form.

Re-contact. After an impact the particle flies straight at its new velocity. With y the
particle's displacement along the bending direction relative to the rigid motion of its
impact point and u(a, t) = p . eta(t) the point's elastic deflection, the gap is

    g(t) = y(t) - u(a, t),    y(t) = y(t0) + ydot (t - t0),

and the particle meets the beam again at the first t where g returns to 0. Assumption: the
particle stays at the radius r + a of its impact point and its straight flight is measured
along the bending direction, which holds while the blade turns through a small angle; the
particle is followed for a rotation angle ``angle`` after its first impact (a time
angle / omega), and flagged (``truncated``) when it is dropped there, or at the cap of
``max_contacts`` contacts, without being proven to have separated for good.

The first root of g is certified: on each interval [s0, s0 + d] Taylor's theorem gives
g(s0 + x) >= g0 + g1 x + g2 x^2 / 2 + g3 x^3 / 6 - U4 x^4 / 24 (U4 = sum_k R_k Omega_k^4
bounds the fourth derivative of u, R_k its modal amplitudes); intervals where that bound
stays positive hold no contact, the others are halved, left first, until the first sign
change is found to round-off. Fourth order is needed: when sticking ends the force, hence
g'', vanishes, and the gap opens like x^3 (g = g' = g'' = 0 there: the start test).
A particle with ydot >= 0 and y - sum_k R_k exp(-sigma_k t) > 0 has separated for good
(|u| cannot reach it any more).

Chatter and sticking. A small e makes the particle bounce ever closer (e = 0 is the limit:
it is carried). With the restitution model, an impact whose approach speed is below
CHATTER times the particle's first approach speed, or with e = 0, is plastic and is
followed by the sticking phase of :mod:`bladestrike.kernels.contact` (the beam carrying the
particle as a point mass) until the force on the particle turns tensile.

Simplifications: an event that falls inside another particle's contact phase or pulse
is applied at its end; the sticking phase and the contact phase carry one particle.

Structure. :func:`sequence_realizations` runs a range of realizations, its work buffers
allocated once (:func:`_range_buffers`); :func:`_realization` runs one as a loop of events:

1. :func:`_next_event`: the earliest re-contact of a followed particle
   (:func:`_particle_root`) before the next arrival, else that arrival;
2. the free segment's maxima up to the event (searched from the loop itself, which holds
   the peak search's buffers), then :func:`_fly`: the free flight to the event, where the
   particles whose following time has run out are dropped;
3. :func:`_arrive`: the next strike's particle arrives;
4. :func:`_meet`: the particle meets the beam: no approach, the contact cap, or a contact
   (:func:`_impact`: a plastic impact and the sticking phase, or :func:`impact_phase` of the
   impact model), then :func:`_after_contact`: the motion and the tallies at its end;

and :func:`_finish` completes the realization's column of ``out``, which holds its
running tallies meanwhile (:func:`_begin` clears them).

Arrays (fields in :mod:`bladestrike.kernels.layouts`): strikes (SEQUENCE_STRIKE_ROWS, S),
starts (R + 1,) int, out (OUT_ROWS, R), per_strike (PER_ROWS, S), times (R, C), final
(K, 2, n) with K = R or 0. Per range, for the P particles of its largest realization: p
(P, n) (V^T phi(a) of each particle's point), particles (PARTICLE_ROWS, P), flags
(FLAG_ROWS, P) bool, modal (MODAL_ROWS, n), series (SERIES_ROWS, n) complex, phase_max
(2, 2): (max |output|, time since its start) during an impact phase.
"""

import math

import numpy as np

from .._jit import inline_kernel, kernel
from .batch import approach_speed, clear_maxima, copy_state, static_shares
from .contact import contact_damping, contact_impact, sticking_phase
from .free_response import amplitudes, dot, free_state, vibration_energy
from .layouts import (
    CODE_CONTACT,
    CODE_PULSE,
    CODE_RESTITUTION,
    CONTACT_SIZE,
    CONTACT_STIFFNESS,
    FLAG_ACTIVE,
    FLAG_OVERLAPPING,
    FLAG_ROWS,
    FOLLOW_ANGLE,
    FOLLOW_MAX_CONTACTS,
    FOLLOW_ON,
    IMPACT_CODE,
    IMPACT_CONTACT_FIELDS,
    IMPACT_PULSE_FIELDS,
    MODAL_A,
    MODAL_AFTER,
    MODAL_B,
    MODAL_BACK,
    MODAL_PHI,
    MODAL_ROWS,
    MODAL_STATE,
    MODEL_HUB_RADIUS,
    MODEL_LENGTH,
    MODEL_OMEGA,
    MODEL_RIGID,
    OUT_BEAM_VELOCITY,
    OUT_CONTACT_DURATION,
    OUT_CONTACTS,
    OUT_ENERGY,
    OUT_IMPULSE,
    OUT_PARTICLE_VELOCITY,
    OUT_PEAKS,
    OUT_STRIKES,
    OUT_TRUNCATED,
    PARTICLE_CONTACTS,
    PARTICLE_DASHPOT,
    PARTICLE_FIRST,
    PARTICLE_INVERSE_MASS,
    PARTICLE_LIMIT,
    PARTICLE_RIGID,
    PARTICLE_ROWS,
    PARTICLE_VELOCITY,
    PARTICLE_Y,
    PER_BEAM_VELOCITY,
    PER_CONTACTS,
    PER_IMPULSE,
    PER_PARTICLE_VELOCITY,
    PULSE_SIZE,
    SERIES_GAP,
    SERIES_OPENING,
    SERIES_RATES,
    SERIES_RESUME,
    SERIES_ROWS,
    STRIKE_ARRIVAL,
    STRIKE_LOCATION,
    STRIKE_MASS,
    STRIKE_RESTITUTION,
    STRIKE_VELOCITY,
)
from .modes import modal_point
from .peak import segment_peak, table_buffers, window_peak, workspace
from .pulse import phase_search, pulse_impact
from .restitution import restitution_impact, restitution_impulse
from .roots import FOUND, GAVE_UP, envelope, first_root, stack_buffer

#: Approach speed, relative to the particle's first, below which a restitution impact is
#: taken as plastic and followed by sticking.
CHATTER = 1e-6
#: Events without an approach allowed per strike of a realization, and once more, before
#: it is given up as making no progress (and flagged truncated): each such event is an
#: arrival or a graze, so a realization that makes progress has at most a few per strike.
IDLE_EVENTS = 16
#: Outcomes of a particle meeting the beam (:func:`_meet`): the point does not approach;
#: the particle is at the contact cap and dropped; a contact.
NO_APPROACH = 0
DROPPED = 1
CONTACT = 2


@kernel
def _separated(amps, rates, y, v):
    # Proven never to meet the beam again (in free response): moving away and beyond |u|.
    return v >= 0.0 and y > envelope(amps, rates, 0.0)


@kernel
def _deflection(spec, p, modal, series):
    # The point's deflection u(s) = p . eta(s) of the free response from the modal state,
    # as Re sum_k C_k exp(rates_k s) into series[SERIES_GAP] (rows MODAL_A, MODAL_B: work).
    amplitudes(spec, p, modal[MODAL_STATE], modal[MODAL_STATE + 1], modal[MODAL_A],
               modal[MODAL_B])
    for k in range(spec.shape[1]):
        series[SERIES_GAP, k] = complex(modal[MODAL_A, k], -modal[MODAL_B, k])


@inline_kernel
def _take_after(modal):
    # The modal state becomes that at the end of the phase (rows MODAL_AFTER).
    for k in range(modal.shape[1]):
        modal[MODAL_STATE, k] = modal[MODAL_AFTER, k]
        modal[MODAL_STATE + 1, k] = modal[MODAL_AFTER + 1, k]


@inline_kernel
def _raise_peak(tally, w, peak, time):
    # The realization's maximum of output w (0 tip, 1 root) and its time [s] from 0.
    if peak > tally[OUT_PEAKS + 2 * w]:
        tally[OUT_PEAKS + 2 * w] = peak
        tally[OUT_PEAKS + 2 * w + 1] = time


@kernel
def impact_phase(impact, spec, p, inverse_mass, mass, restitution, ydot, overlap, eta, etadot,
                 coef, shares, horizon, search, after, maxima):
    """One impact of a particle on the beam in its current state, by the chosen model.

    Parameters
    ----------
    impact : ndarray, shape (IMPACT_SIZE,)
        Impact model: its code and parameters (:mod:`bladestrike.kernels.layouts`).
    spec : ndarray, shape (3, n)
        Modal spectrum.
    p : ndarray, shape (n,)
        V^T phi(a) at the impact point; ``inverse_mass`` = |p|^2 [1/kg].
    mass, restitution : float
        Particle mass [kg] and coefficient of restitution.
    ydot : float
        Particle velocity relative to the rigid motion of the point [m/s]; the approach
        speed is p . eta' - ydot.
    overlap : float
        Penetration of the contact model's spring at the start [m] (0 at a first touch; > 0
        when a contact its dashpot ended resumes before the gap opened: then the contact
        starts without approach speed).
    eta, etadot : ndarray, shape (n,)
        Modal state at the start of the impact.
    coef : ndarray, shape (2, n)
        Output coefficients (tip deflection, root moment).
    shares : ndarray, shape (2,)
        Their static shares per unit force at the point
        (:func:`bladestrike.kernels.batch.static_shares`), added while a force acts.
    horizon : float
        Longest impact phase followed [s].
    search : tuple
        The pulse's peak search (:func:`bladestrike.kernels.pulse.phase_search`).
    after : ndarray, shape (2, n)
        Written: modal state at the end of the impact phase.
    maxima : ndarray, shape (2, 2)
        Written: (max |output|, time since the start) during the phase (0 when instantaneous).

    Returns
    -------
    duration : float
        Impact phase [s] (0 for the rigid impact, or when the point does not approach).
    dv : float
        Change of the particle's velocity [m/s].
    impulse : float
        Impulse on the particle [N s].
    gap : float
        The gap y - p . eta at the end of the phase [m] (0 but for the contact model, whose
        dashpot can end the contact at a penetration, a negative gap).
    """
    code = int(impact[IMPACT_CODE])
    copy_state(eta, etadot, after)
    relative = approach_speed(p, etadot, ydot)
    clear_maxima(maxima)
    if not (relative > 0.0 or (code == CODE_CONTACT and overlap > 0.0)):
        return 0.0, 0.0, 0.0, 0.0
    if code == CODE_CONTACT:
        contact = impact[IMPACT_CONTACT_FIELDS:IMPACT_CONTACT_FIELDS + CONTACT_SIZE]
        end, dv, impulse, gap = contact_impact(contact, spec, p, mass, restitution, overlap,
                                               ydot, eta, etadot, coef, shares, horizon,
                                               after, maxima)
        return end, dv, impulse, gap
    if code == CODE_PULSE:
        pulse = impact[IMPACT_PULSE_FIELDS:IMPACT_PULSE_FIELDS + PULSE_SIZE]
        # Both maxima, not pruned (free_end 0): a later strike may cut the free phase short.
        # (A new writable array, not a global: a read-only constant would compile the pulse
        # kernels a second time.)
        both = np.ones(2, dtype=np.bool_)
        end, dv, impulse = pulse_impact(pulse, spec, p, mass, restitution, relative, eta,
                                        etadot, coef, shares, horizon, both, 0.0, search,
                                        after, maxima)
        return end, dv, impulse, 0.0
    dv, impulse = restitution_impact(p, inverse_mass, mass, restitution, relative, after)
    return 0.0, dv, impulse, 0.0


@kernel
def _particle_root(spec, p, y, v, ratio, overlapping, span, modal, series, stack):
    """The first time a particle meets the beam again in the free response.

    Parameters
    ----------
    spec : ndarray, shape (3, n)
        Modal spectrum.
    p : ndarray, shape (n,)
        V^T phi(a) at the particle's point.
    y, v : float
        The particle's displacement [m] and velocity [m/s] relative to the point's rigid
        motion.
    ratio : float
        Its contact dashpot over spring c / k_c [s].
    overlapping : bool
        Its last contact ended with the spring still compressed.
    span : float
        Search horizon from now [s].
    modal : ndarray, shape (MODAL_ROWS, n)
        The modal state now (work rows written).
    series : ndarray of complex, shape (SERIES_ROWS, n)
        The rates; the amplitudes are written.
    stack : ndarray
        Work buffer of :func:`bladestrike.kernels.roots.first_root`.

    Returns
    -------
    status : int
        FOUND, NONE or GAVE_UP (:func:`bladestrike.kernels.roots.first_root`).
    s : float
        The time from now [s].
    opens : bool
        True when the event is the opening of a gap that the contact dashpot left
        closed (the particle can then touch the beam afresh), not a contact.
    """
    _deflection(spec, p, modal, series)
    rates = series[SERIES_RATES]
    if not overlapping:
        status, s = first_root(series[SERIES_GAP], rates, y, v, span, stack)
        return status, s, False
    # The dashpot ended the contact with the spring still compressed: the contact resumes
    # when the free-flight force k d + c d' turns compressive again (a zero of
    # g + (c / k) g'), unless the penetration d = -g vanishes first (the gap opens).
    for k in range(spec.shape[1]):
        series[SERIES_RESUME, k] = series[SERIES_GAP, k] * (1.0 + ratio * rates[k])
        series[SERIES_OPENING, k] = -series[SERIES_GAP, k]
    status, s = first_root(series[SERIES_RESUME], rates, y + ratio * v, v, span, stack)
    status2, s2 = first_root(series[SERIES_OPENING], rates, -y, -v, span, stack)
    if status2 == FOUND and (status != FOUND or s2 < s):
        return FOUND, s2, True
    if status2 == GAVE_UP:
        return GAVE_UP, s, False
    return status, s, False


@kernel
def _next_event(spec, t, horizon, count, p, particles, flags, modal, series, stack, tally):
    """The earliest event of the followed particles in [t, horizon] [s].

    ``count`` particles, their rows of ``p``, ``particles`` and ``flags``; ``modal``,
    ``series``, ``stack`` as :func:`_particle_root`. A particle whose search gave up is
    dropped and flagged in ``tally`` (OUT_ROWS,), the realization's column of ``out``.

    Returns
    -------
    t_event : float
        The event's time [s] (``horizon`` without one).
    who : int
        Its particle, or -1 (no event before the horizon).
    opening : bool
        The event opens a gap (:func:`_particle_root`).
    """
    t_event = horizon
    who = -1
    opening = False
    for q in range(count):
        if not flags[FLAG_ACTIVE, q]:
            continue
        end = min(horizon, particles[PARTICLE_LIMIT, q])
        if end <= t:
            continue
        status, s, opens = _particle_root(
            spec, p[q], particles[PARTICLE_Y, q], particles[PARTICLE_VELOCITY, q],
            particles[PARTICLE_DASHPOT, q], flags[FLAG_OVERLAPPING, q], end - t, modal,
            series, stack)
        if status == GAVE_UP:
            flags[FLAG_ACTIVE, q] = False       # unresolved: dropped, and said so
            tally[OUT_TRUNCATED] = 1.0
        elif status == FOUND and t + s < t_event:
            t_event = t + s
            who = q
            opening = opens
    return t_event, who, opening


@kernel
def _fly(spec, t, t_event, who, count, p, particles, flags, modal, series, tally):
    """The free flight from t to t_event [s]: the modal state and the particles move on,
    and the particles whose following time has run out by t_event (but ``who``, the
    particle of the event there) are dropped, flagged in ``tally`` when not proven
    separated for good. Parameters as :func:`_next_event`."""
    free_state(spec, modal[MODAL_STATE], modal[MODAL_STATE + 1], t_event - t, modal[MODAL_AFTER],
            modal[MODAL_AFTER + 1])
    for q in range(count):
        particles[PARTICLE_Y, q] += particles[PARTICLE_VELOCITY, q] * (t_event - t)
    _take_after(modal)
    for q in range(count):
        if flags[FLAG_ACTIVE, q] and particles[PARTICLE_LIMIT, q] <= t_event and q != who:
            flags[FLAG_ACTIVE, q] = False
            _deflection(spec, p[q], modal, series)
            if not _separated(series[SERIES_GAP], series[SERIES_RATES],
                              particles[PARTICLE_Y, q], particles[PARTICLE_VELOCITY, q]):
                tally[OUT_TRUNCATED] = 1.0


@kernel
def _arrive(model, follow, vectors, table, strikes, i, q, t, p, particles, modal, per_strike):
    """Strike i arrives at t [s] as particle q.

    Its point's modal direction p[q] = V^T phi(a) and inverse mass, its motion relative to
    the point's rigid motion, the end of its following (the hub's rotation through
    ``follow``'s angle), and its per-strike row (beam velocity at arrival, no contact yet).
    ``model``, ``follow``, ``strikes``, ``per_strike`` as :func:`sequence_realizations`;
    ``vectors`` (n, n) V and ``table`` (5, n) its eigenfunction table; ``modal`` holds the
    state at t (row MODAL_PHI is written).
    """
    omega = model[MODEL_OMEGA]
    location = strikes[STRIKE_LOCATION, i]
    velocity = strikes[STRIKE_VELOCITY, i]
    phi = modal[MODAL_PHI]
    point = p[q]
    modal_point(table, vectors, location / model[MODEL_LENGTH], phi, point)
    particles[PARTICLE_INVERSE_MASS, q] = 0.0
    for k in range(vectors.shape[0]):
        particles[PARTICLE_INVERSE_MASS, q] += point[k] * point[k]
    particles[PARTICLE_Y, q] = dot(point, modal[MODAL_STATE])
    particles[PARTICLE_RIGID, q] = model[MODEL_RIGID] * omega * (model[MODEL_HUB_RADIUS]
                                                                 + location)
    particles[PARTICLE_VELOCITY, q] = velocity - particles[PARTICLE_RIGID, q]
    particles[PARTICLE_FIRST, q] = -1.0
    particles[PARTICLE_LIMIT, q] = math.inf if omega == 0.0 else t + follow[FOLLOW_ANGLE] / omega
    particles[PARTICLE_CONTACTS, q] = 0.0
    per_strike[PER_BEAM_VELOCITY, i] = dot(point, modal[MODAL_STATE + 1]) \
        - particles[PARTICLE_VELOCITY, q] + velocity
    per_strike[PER_IMPULSE, i] = 0.0
    per_strike[PER_CONTACTS, i] = 0.0
    per_strike[PER_PARTICLE_VELOCITY, i] = velocity


@kernel
def _impact(impact, spec, coef, shares, sticking, p, inverse_mass, mass, restitution, ydot,
            relative, overlap, end, search, modal, phase_max):
    """One contact of a particle with the beam, by the impact model or by sticking.

    Parameters
    ----------
    impact, spec, coef, shares
        As :func:`impact_phase`.
    sticking : bool
        The impact is plastic and the beam carries the particle
        (:func:`bladestrike.kernels.contact.sticking_phase`); otherwise :func:`impact_phase`.
    p : ndarray, shape (n,)
        V^T phi(a) at the particle's point; ``inverse_mass`` = |p|^2 [1/kg].
    mass, restitution : float
        Particle mass [kg] and coefficient of restitution.
    ydot, relative : float
        The particle's velocity relative to the point's rigid motion and the approach
        speed p . eta' - ydot [m/s].
    overlap : float
        Pre-compression of the contact spring [m] (:func:`impact_phase`).
    end : float
        Longest phase followed [s].
    search : tuple
        The pulse's peak search (:func:`bladestrike.kernels.pulse.phase_search`).
    modal : ndarray, shape (MODAL_ROWS, n)
        The modal state at the start (with ``sticking`` the plastic impact's jump of eta'
        is applied to it); the rows MODAL_AFTER are written with the state at the end.
    phase_max : ndarray, shape (2, 2)
        Written as ``maxima`` by :func:`impact_phase`.

    Returns
    -------
    phase : float
        The phase's duration [s].
    ydot_after : float
        The particle's relative velocity at its end [m/s].
    impulse : float
        Impulse on the particle [N s].
    gap : float
        The gap at its end [m] (:func:`impact_phase`).
    """
    eta = modal[MODAL_STATE]
    etadot = modal[MODAL_STATE + 1]
    after = modal[MODAL_AFTER:MODAL_AFTER + 2]
    if sticking:
        impulse, dv = restitution_impulse(relative, 0.0, mass, 0.0, inverse_mass)
        for k in range(p.shape[0]):
            etadot[k] -= impulse * p[k]
        phase, ydot_end, _ = sticking_phase(spec, p, mass, eta, etadot, coef, shares, end,
                                            after, phase_max)
        return phase, ydot_end, impulse + mass * (ydot_end - ydot - dv), 0.0
    phase, dv, impulse, gap = impact_phase(impact, spec, p, inverse_mass, mass, restitution,
                                           ydot, overlap, eta, etadot, coef, shares, end,
                                           search, after, phase_max)
    return phase, ydot + dv, impulse, gap


@kernel
def _meet(impact, follow, spec, coef, statics, strikes, i, q, t, duration, p, particles, flags,
          modal, phase_max, search, tally):
    """Particle q (strike i) meets the beam at t [s]: a contact, or none.

    A point that does not approach (an arrival behind a receding point, or a graze)
    leaves the particle flying on, to be caught later; a particle at the contact cap is
    dropped and flagged in ``tally``; otherwise the contact (:func:`_impact`), followed to
    the window's end (``duration`` [s]) or the end of the particle's following, is flagged
    too when the particle is still carried there. The particle's velocity, first approach
    speed and spring state are updated. Arrays as :func:`sequence_realizations` and
    :func:`_impact`.

    Returns
    -------
    met : int
        NO_APPROACH, DROPPED or CONTACT.
    phase, impulse, gap
        The contact's duration [s], impulse [N s] and final gap [m] (0 without one).
    """
    point = p[q]
    v = particles[PARTICLE_VELOCITY, q]
    relative = dot(point, modal[MODAL_STATE + 1]) - v
    overlap = dot(point, modal[MODAL_STATE]) - particles[PARTICLE_Y, q] \
        if flags[FLAG_OVERLAPPING, q] else 0.0
    recontact = follow[FOLLOW_ON] > 0.0
    flags[FLAG_ACTIVE, q] = recontact
    if not (relative > 0.0 or overlap > 0.0):
        return NO_APPROACH, 0.0, 0.0, 0.0
    if particles[PARTICLE_CONTACTS, q] >= int(follow[FOLLOW_MAX_CONTACTS]):
        flags[FLAG_ACTIVE, q] = False
        tally[OUT_TRUNCATED] = 1.0
        return DROPPED, 0.0, 0.0, 0.0
    if particles[PARTICLE_FIRST, q] < 0.0:
        particles[PARTICLE_FIRST, q] = relative
    mass = strikes[STRIKE_MASS, i]
    e = strikes[STRIKE_RESTITUTION, i]
    limit = particles[PARTICLE_LIMIT, q]
    span = (min(duration, limit) if recontact else duration) - t
    sticking = recontact and int(impact[IMPACT_CODE]) == CODE_RESTITUTION \
        and (e == 0.0 or relative <= CHATTER * particles[PARTICLE_FIRST, q])
    shares = np.empty(2)
    static_shares(statics, point, strikes[STRIKE_LOCATION, i], shares)
    phase, ydot, impulse, gap = _impact(impact, spec, coef, shares, sticking, point,
                                        particles[PARTICLE_INVERSE_MASS, q], mass, e, v,
                                        relative, overlap, span, search, modal, phase_max)
    if sticking and phase >= span and t + phase >= limit:
        tally[OUT_TRUNCATED] = 1.0              # still carried when the particle is dropped
    particles[PARTICLE_VELOCITY, q] = ydot
    flags[FLAG_OVERLAPPING, q] = gap < 0.0
    if gap < 0.0:
        stiffness = impact[IMPACT_CONTACT_FIELDS + CONTACT_STIFFNESS]
        particles[PARTICLE_DASHPOT, q] = contact_damping(e, stiffness, mass) / stiffness
    return CONTACT, phase, impulse, gap


@kernel
def _after_contact(spec, i, q, t, phase, impulse, gap, count, p, particles, modal, phase_max,
                   tally, stamps, per_strike):
    """The end of a contact: the particles fly on, the beam takes its state after the
    phase, and the contact joins the tallies.

    Parameters
    ----------
    spec : ndarray, shape (3, n)
        Modal spectrum.
    i, q : int
        The strike and its particle in the realization.
    t, phase : float
        Start [s] and duration [s] of the contact.
    impulse : float
        Its impulse on the particle [N s].
    gap : float
        The gap y - p . eta at its end [m] (negative: the spring is still compressed).
    count : int
        Particles of the realization.
    p, particles, modal, phase_max
        As :func:`_meet`, which wrote the state at the end of the phase and its maxima.
    tally : ndarray, shape (OUT_ROWS,)
        The realization's column of ``out``.
    stamps : ndarray, shape (C,)
        Its row of ``times``.
    per_strike : ndarray, shape (PER_ROWS, S)
    """
    contacts = int(tally[OUT_CONTACTS])
    if contacts < stamps.shape[0]:
        stamps[contacts] = t
    tally[OUT_CONTACTS] += 1.0
    particles[PARTICLE_CONTACTS, q] += 1.0
    per_strike[PER_CONTACTS, i] = particles[PARTICLE_CONTACTS, q]
    per_strike[PER_IMPULSE, i] += impulse
    tally[OUT_IMPULSE] += impulse
    for w in range(2):
        _raise_peak(tally, w, phase_max[w, 0], t + phase_max[w, 1])
    for qq in range(count):
        particles[PARTICLE_Y, qq] += particles[PARTICLE_VELOCITY, qq] * phase
    _take_after(modal)
    particles[PARTICLE_Y, q] = dot(p[q], modal[MODAL_STATE]) + gap
    tally[OUT_CONTACT_DURATION] += phase
    tally[OUT_ENERGY] = vibration_energy(spec, modal[MODAL_STATE], modal[MODAL_STATE + 1])
    per_strike[PER_PARTICLE_VELOCITY, i] = particles[PARTICLE_VELOCITY, q] \
        + particles[PARTICLE_RIGID, q]


@kernel
def _begin(count, flags, modal, tally, stamps):
    """A realization's start: the beam at rest, no particle followed, no tally yet, its
    contact times NaN (arrays as :func:`_after_contact`)."""
    for q in range(count):
        flags[FLAG_ACTIVE, q] = False
        flags[FLAG_OVERLAPPING, q] = False
    for k in range(modal.shape[1]):
        modal[MODAL_STATE, k] = 0.0
        modal[MODAL_STATE + 1, k] = 0.0
    for f in range(tally.shape[0]):
        tally[f] = 0.0
    for c in range(stamps.shape[0]):
        stamps[c] = np.nan


@kernel
def _finish(want, r, j0, count, modal, tally, per_strike, final):
    """Complete realization r's column ``tally`` of ``out``: its first strike's (column j0)
    beam and particle velocities (NaN without a strike), NaN for the maxima not searched
    (the tallies hold every output's maxima during the impact phases), its number of
    strikes; and its final modal state when ``final`` (K, 2, n) has K > 0."""
    tally[OUT_BEAM_VELOCITY] = np.nan
    tally[OUT_PARTICLE_VELOCITY] = np.nan
    if count > 0:
        tally[OUT_BEAM_VELOCITY] = per_strike[PER_BEAM_VELOCITY, j0]
        tally[OUT_PARTICLE_VELOCITY] = per_strike[PER_PARTICLE_VELOCITY, j0]
    for w in range(2):
        if not want[w]:
            tally[OUT_PEAKS + 2 * w] = np.nan
            tally[OUT_PEAKS + 2 * w + 1] = np.nan
    tally[OUT_STRIKES] = count
    if final.shape[0] > 0:
        copy_state(modal[MODAL_STATE], modal[MODAL_STATE + 1], final[r])


@kernel
def _realization(r, model, impact, follow, modes, strikes, starts, window, results, work):
    """Realization r, from the beam at rest at 0 to the window's end, event by event.

    Parameters as :func:`sequence_realizations`; ``work`` holds the range's buffers
    (:func:`_range_buffers`).
    """
    vectors, table, spec, coef, statics = modes
    duration, rtol, want, tables = window
    out, per_strike, times, final = results
    p, particles, flags, modal, series, phase_max, stack, peak_work, own, search = work
    eta, etadot = modal[MODAL_STATE], modal[MODAL_STATE + 1]
    a, b, back = modal[MODAL_A], modal[MODAL_B], modal[MODAL_BACK:MODAL_BACK + 2]
    j0 = starts[r]
    j1 = starts[r + 1]
    count = j1 - j0
    tally = out[:, r]
    stamps = times[r]
    _begin(count, flags, modal, tally, stamps)
    t = 0.0
    nxt = j0
    idle_events = 0
    while True:
        horizon = duration
        if nxt < j1:
            horizon = min(duration, max(t, strikes[STRIKE_ARRIVAL, nxt]))
        t_event, who, opening = _next_event(spec, t, horizon, count, p, particles, flags, modal,
                                            series, stack, tally)
        for w in range(2):
            # The free segment's maxima: a step between would pass (and reference-count)
            # the peak search's buffers once more per event.
            if want[w] and t_event > t:
                if t_event >= duration:
                    peak, tau = window_peak(spec, coef[w], eta, etadot, t, duration, rtol,
                                            tables, peak_work, a, b, back, own)
                else:
                    peak, tau = segment_peak(spec, coef[w], eta, etadot, t_event - t, rtol, own,
                                             a, b)
                    tau += t
                _raise_peak(tally, w, peak, tau)
        _fly(spec, t, t_event, who, count, p, particles, flags, modal, series, tally)
        t = t_event
        if t >= duration:
            break
        if who >= 0:
            q = who
            if opening:
                flags[FLAG_OVERLAPPING, q] = False  # the gap opens: a first touch comes next
                continue
        else:
            q = nxt - j0
            _arrive(model, follow, vectors, table, strikes, nxt, q, t, p, particles, modal,
                    per_strike)
            nxt += 1
        met, phase, impulse, gap = _meet(impact, follow, spec, coef, statics, strikes, j0 + q, q, t,
                                         duration, p, particles, flags, modal, phase_max, search,
                                         tally)
        if met == NO_APPROACH:
            idle_events += 1
            if idle_events > IDLE_EVENTS * (count + 1):
                tally[OUT_TRUNCATED] = 1.0      # no progress: give up on this realization
                break
        elif met == CONTACT:
            _after_contact(spec, j0 + q, q, t, phase, impulse, gap, count, p, particles, modal,
                           phase_max, tally, stamps, per_strike)
            t += phase
    _finish(want, r, j0, count, modal, tally, per_strike, final)


@kernel
def _range_buffers(spec, most, tables, rtol):
    """Work buffers of a range of realizations whose largest holds ``most`` strikes.

    Returns (p, particles, flags, modal, series, phase_max, stack, peak_work, own, search):
    the arrays of the module docstring (series with its rates), the work buffer of
    :func:`bladestrike.kernels.roots.first_root`, a peak-search workspace for the window's
    ``tables``, the buffers of a segment's own tables (:mod:`bladestrike.kernels.peak`) and
    the pulse's search at the tolerance ``rtol`` (:func:`bladestrike.kernels.pulse.phase_search`).
    They are allocated once per range: allocation per realization would make the threads
    contend for the allocator.
    """
    n = spec.shape[1]
    size = max(most, 1)
    series = np.empty((SERIES_ROWS, n), dtype=np.complex128)
    for k in range(n):
        series[SERIES_RATES, k] = complex(-spec[1, k], spec[2, k])
    return (np.empty((size, n)), np.zeros((PARTICLE_ROWS, size)),
            np.zeros((FLAG_ROWS, size), dtype=np.bool_), np.zeros((MODAL_ROWS, n)), series,
            np.zeros((2, 2)), stack_buffer(), workspace(n, tables), table_buffers(n),
            phase_search(n, rtol))


@kernel
def sequence_realizations(lo, hi, model, impact, follow, modes, strikes, starts, window,
                          results):
    """Impact sequences of the realizations lo .. hi - 1 at one speed.

    Each realization is computed alone, so its values do not depend on the range.

    Parameters
    ----------
    lo, hi : int
        The realizations computed.
    model : ndarray, shape (MODEL_SIZE,)
        The rotating beam (:mod:`bladestrike.kernels.layouts`).
    impact : ndarray, shape (IMPACT_SIZE,)
        Impact model: its code and parameters.
    follow : ndarray, shape (FOLLOW_SIZE,)
        Re-contact on or off, the rotation angle [rad] for which a particle is followed
        after its first impact, the largest number of contacts per particle.
    modes : tuple
        (vectors, table, spec, coef, statics): the M-orthonormal rotating modes V (n, n),
        the eigenfunction table (5, n) (:func:`bladestrike.model.modes.mode_table`), the
        modal spectrum (3, n) (:func:`bladestrike.kernels.free_response.spectrum`), the
        output coefficients (2, n): tip deflection, root moment, and their static weights
        (2, n + 1) (:func:`bladestrike.kernels.batch.static_shares`).
    strikes : ndarray, shape (SEQUENCE_STRIKE_ROWS, S)
        Rows STRIKE_* (location, mass, restitution, particle velocity, arrival time in the
        window [s]); the strikes of realization r are the columns
        starts[r] .. starts[r + 1] - 1, in arrival order.
    starts : ndarray of int, shape (R + 1,)
    window : tuple
        (duration, rtol, want, tables): the window [s], the peak-search relative
        tolerance, the peak searches to run (bool (2,): tip deflection, root moment) and
        the window's peak tables (:func:`bladestrike.kernels.peak.peak_tables`).
    results : tuple
        (out, per_strike, times, final), written:

        out : ndarray, shape (OUT_ROWS, R)
            Per realization: the first strike's beam velocity and final particle
            velocity, the total impulse, the vibration energy after the last impact, the
            maxima over the window and their times (from 0), the total contact time, the
            number of contacts and of strikes, and 1 when a particle was dropped (angle or
            contact cap) without having separated for good.
        per_strike : ndarray, shape (PER_ROWS, S)
            Per strike: beam velocity at arrival, total impulse, final particle velocity,
            contacts.
        times : ndarray, shape (R, C)
            When C > 0: the first C contact times of each realization [s] (NaN after the
            last).
        final : ndarray, shape (K, 2, n)
            When K = R: the modal state (eta, eta') at the end of the window (a phase
            still on there is cut at the window's end).
    """
    most = np.int64(0)      # not a literal 0: numba would compile _range_buffers for it too
    for r in range(lo, hi):
        most = max(most, starts[r + 1] - starts[r])
    work = _range_buffers(modes[2], most, window[3][0], window[1])
    for r in range(lo, hi):
        _realization(r, model, impact, follow, modes, strikes, starts, window, results, work)
