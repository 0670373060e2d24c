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
"""

import math

import numpy as np
from numba import prange

from .._jit import kernel, parallel_kernel
from .batch import STRIKES_PER_BLOCK, approach_speed, copy_state, transpose_times
from .contact import contact_damping, contact_impact, sticking_phase
from .free import advance, amplitudes, dot, vibration_energy
from .layouts import (CODE_CONTACT, CODE_PULSE, CODE_RESTITUTION, CONTACT_SIZE,
                      CONTACT_STIFFNESS, FOLLOW_ANGLE, FOLLOW_MAX_CONTACTS, FOLLOW_ON,
                      IMPACT_CODE, IMPACT_CONTACT_FIELDS, IMPACT_PULSE_FIELDS, MODEL_HUB_RADIUS,
                      MODEL_LENGTH, MODEL_OMEGA, MODEL_RIGID, OUT_BEAM_VELOCITY,
                      OUT_CONTACT_DURATION, OUT_CONTACTS, OUT_ENERGY, OUT_IMPULSE, OUT_PARTICLE_VELOCITY,
                      OUT_PEAKS, OUT_STRIKES, OUT_TRUNCATED, PER_BEAM_VELOCITY, PER_CONTACTS,
                      PER_IMPULSE, PER_PARTICLE_VELOCITY, PULSE_SIZE, STRIKE_ARRIVAL,
                      STRIKE_LOCATION, STRIKE_MASS, STRIKE_RESTITUTION, STRIKE_VELOCITY)
from .modes import eval_phi_at
from .peak import peak_tables, segment_peak, table_buffers, window_peak, workspace
from .pulse import pulse_impact
from .restitution import restitution_impact, restitution_impulse
from .roots import FOUND, GAVE_UP, envelope, first_root, stack_buffer

#: Approach speed, relative to the particle's first, below which a restitution impact is
#: taken as plastic and followed by sticking.
CHATTER = 1e-6

@kernel
def _separated(amps, rates, y, v):
    # Proven never to meet the beam again (in free response): moving away and beyond |u|.
    return v >= 0.0 and y > envelope(amps, rates, 0.0)


@kernel
def _deflection(spec, p, eta, etadot, a, b, amps):
    # The point's deflection u(s) = p . eta(s) of the free response from (eta, eta') as
    # Re sum_k amps_k exp(rates_k s), rates_k = -sigma_k + i omega_k (a, b: work buffers).
    amplitudes(spec, p, eta, etadot, a, b)
    for k in range(spec.shape[1]):
        amps[k] = complex(a[k], -b[k])


@kernel
def impact_phase(impact, spec, p, inverse_mass, mass, restitution, ydot, overlap, eta, etadot,
                 coef, horizon, after, maxima):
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
    horizon : float
        Longest impact phase followed [s].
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
    maxima[:, :] = 0.0
    if not (relative > 0.0 or (code == CODE_CONTACT and overlap > 0.0)):
        return 0.0, 0.0, 0.0, 0.0
    if code == CODE_CONTACT:
        contact = impact[IMPACT_CONTACT_FIELDS:IMPACT_CONTACT_FIELDS + CONTACT_SIZE]
        end, dv, impulse, gap = contact_impact(contact, spec, p, mass, restitution, overlap,
                                               ydot, eta, etadot, coef, horizon, after, maxima)
        return end, dv, impulse, gap
    if code == CODE_PULSE:
        pulse = impact[IMPACT_PULSE_FIELDS:IMPACT_PULSE_FIELDS + PULSE_SIZE]
        end, dv, impulse = pulse_impact(pulse, spec, p, mass, restitution, relative, eta,
                                        etadot, coef, horizon, after, maxima)
        return end, dv, impulse, 0.0
    dv, impulse = restitution_impact(p, inverse_mass, mass, restitution, relative, after)
    return 0.0, dv, impulse, 0.0


@parallel_kernel
def sequence_batch(model, impact, follow, vectors, table, spec, coef, strikes, starts, rtol,
                   duration, want, out, per_strike, times, final):
    """Impact sequences of many realizations at one speed.

    Parameters
    ----------
    model : ndarray, shape (MODEL_SIZE,)
        The rotating beam (:mod:`bladestrike.kernels.layouts`).
    impact : ndarray, shape (IMPACT_SIZE,)
        Impact model: its code and parameters.
    follow : ndarray, shape (FOLLOW_SIZE,)
        Re-contact on or off, the rotation angle [rad] for which a particle is followed
        after its first impact, the largest number of contacts per particle.
    vectors : ndarray, shape (n, n)
        M-orthonormal rotating modes V.
    table : ndarray, shape (4, n)
        Eigenfunction table.
    spec : ndarray, shape (3, n)
        Modal spectrum.
    coef : ndarray, shape (2, n)
        Output coefficients: tip deflection, root moment.
    strikes : ndarray, shape (SEQUENCE_STRIKE_ROWS, S)
        Rows STRIKE_* (location, mass, restitution, particle velocity, arrival time in the
        window [s]); the strikes of realization r are the columns
        starts[r] .. starts[r + 1] - 1, in arrival order.
    starts : ndarray of int, shape (R + 1,)
    rtol : float
        Peak-search relative tolerance.
    duration : float
        Window [s].
    want : ndarray of bool, shape (2,)
        Peak searches to run (tip deflection, root moment).
    out : ndarray, shape (OUT_ROWS, R)
        Written per realization: the first strike's beam velocity and final particle
        velocity, the total impulse, the vibration energy after the last impact, the
        maxima over the window and their times (from 0), the total contact time, the
        number of contacts and of strikes, and 1 when a particle was dropped (angle or
        contact cap) without having separated for good.
    per_strike : ndarray, shape (PER_ROWS, S)
        Written per strike: beam velocity at arrival, total impulse, final particle
        velocity, contacts.
    times : ndarray, shape (R, C)
        Written when C > 0: the first C contact times of each realization [s] (NaN after
        the last).
    final : ndarray, shape (K, 2, n)
        Written when K = R: the modal state (eta, eta') at the end of the window (a phase
        still on there is cut at the window's end).
    """
    n = vectors.shape[0]
    count = starts.shape[0] - 1
    omega = model[MODEL_OMEGA]
    hub = model[MODEL_HUB_RADIUS]
    length = model[MODEL_LENGTH]
    rigid = model[MODEL_RIGID]
    recontact = follow[FOLLOW_ON] > 0.0
    angle = follow[FOLLOW_ANGLE]
    cap = int(follow[FOLLOW_MAX_CONTACTS])
    stick_ok = recontact and int(impact[IMPACT_CODE]) == CODE_RESTITUTION
    stiffness = impact[IMPACT_CONTACT_FIELDS + CONTACT_STIFFNESS]
    most = 0
    for r in range(count):
        most = max(most, starts[r + 1] - starts[r])
    tables, grid, rot, half, split = peak_tables(spec, duration)
    blocks = (count + STRIKES_PER_BLOCK - 1) // STRIKES_PER_BLOCK
    for blk in prange(blocks):
        # Buffers allocated once per block of realizations (allocation inside the loop
        # would make the threads contend for the allocator).
        work = workspace(n, tables)
        own = table_buffers(n)
        stack = stack_buffer()
        buf = np.empty((5, n))
        phi, eta, etadot, a, b = buf[0], buf[1], buf[2], buf[3], buf[4]
        amps = np.empty(n, dtype=np.complex128)
        amps2 = np.empty(n, dtype=np.complex128)
        amps3 = np.empty(n, dtype=np.complex128)
        rates = np.empty(n, dtype=np.complex128)
        for k in range(n):
            rates[k] = complex(-spec[1, k], spec[2, k])
        after = np.empty((2, n))
        back = np.empty((2, n))
        phase_max = np.zeros((2, 2))
        pvec = np.empty((max(most, 1), n))
        inv_mass = np.zeros(max(most, 1))
        y = np.zeros(max(most, 1))
        v = np.zeros(max(most, 1))
        limit = np.zeros(max(most, 1))
        first = np.zeros(max(most, 1))
        active = np.zeros(max(most, 1), dtype=np.bool_)
        overlapping = np.zeros(max(most, 1), dtype=np.bool_)
        ck = np.zeros(max(most, 1))          # contact dashpot over spring, c / k_c [s]
        best = np.zeros((2, 2))
        for r in range(blk * STRIKES_PER_BLOCK, min(count, (blk + 1) * STRIKES_PER_BLOCK)):
            active[:] = False
            overlapping[:] = False
            best[:, :] = 0.0
            j0 = starts[r]
            j1 = starts[r + 1]
            eta[:] = 0.0
            etadot[:] = 0.0
            t = 0.0
            nxt = j0
            contacts = 0
            contact_time = 0.0
            impulse_total = 0.0
            energy = 0.0
            truncated = False
            recorded = 0
            steps = 0
            idle = 16 * (j1 - j0) + 16
            for c in range(times.shape[1]):
                times[r, c] = np.nan
            while True:
                horizon = duration
                if nxt < j1:
                    horizon = min(duration, max(t, strikes[STRIKE_ARRIVAL, nxt]))
                # The earliest re-contact before the next arrival (or the opening of a gap
                # left closed by the contact dashpot).
                t_event = horizon
                who = -1
                opening = False
                for q in range(j1 - j0):
                    if not active[q]:
                        continue
                    end = min(horizon, limit[q])
                    if end <= t:
                        continue
                    _deflection(spec, pvec[q], eta, etadot, a, b, amps)
                    opens = False
                    if overlapping[q]:
                        # The dashpot ended the contact with the spring still compressed:
                        # the contact resumes when the free-flight force k d + c d' turns
                        # compressive again (a zero of g + (c / k) g'), unless the
                        # penetration d = -g vanishes first (the gap opens).
                        for k in range(n):
                            amps2[k] = amps[k] * (1.0 + ck[q] * rates[k])
                            amps3[k] = -amps[k]
                        status, s = first_root(amps2, rates, y[q] + ck[q] * v[q], v[q],
                                               end - t, stack)
                        status2, s2 = first_root(amps3, rates, -y[q], -v[q], end - t, stack)
                        if status2 == FOUND and (status != FOUND or s2 < s):
                            status, s, opens = FOUND, s2, True
                        elif status2 == GAVE_UP:
                            status = GAVE_UP
                    else:
                        status, s = first_root(amps, rates, y[q], v[q], end - t, stack)
                    if status == GAVE_UP:
                        active[q] = False       # unresolved: dropped, and said so
                        truncated = True
                    elif status == FOUND and t + s < t_event:
                        t_event = t + s
                        who = q
                        opening = opens
                # The free segment [t, t_event]: its maxima, then the state at its end.
                if t_event > t:
                    for w in range(2):
                        if not want[w]:
                            continue
                        if t_event >= duration:
                            peak, tau = window_peak(spec, coef[w], eta, etadot, t, duration,
                                                    rtol, tables, grid, rot, half, split, work,
                                                    a, b, back, own)
                        else:
                            peak, tau = segment_peak(spec, coef[w], eta, etadot, t_event - t,
                                                     rtol, own, a, b)
                            tau += t
                        if peak > best[w, 0]:
                            best[w, 0] = peak
                            best[w, 1] = tau
                advance(spec, eta, etadot, t_event - t, after[0], after[1])
                for q in range(j1 - j0):
                    y[q] += v[q] * (t_event - t)
                eta[:] = after[0]
                etadot[:] = after[1]
                t = t_event
                for q in range(j1 - j0):
                    if active[q] and limit[q] <= t and q != who:
                        active[q] = False
                        _deflection(spec, pvec[q], eta, etadot, a, b, amps)
                        if not _separated(amps, rates, y[q], v[q]):
                            truncated = True
                if t >= duration:
                    break
                if who >= 0:
                    q = who
                else:
                    # The next strike arrives.
                    q = nxt - j0
                    location = strikes[STRIKE_LOCATION, nxt]
                    eval_phi_at(table, location / length, phi)
                    transpose_times(vectors, phi, pvec[q])
                    inv_mass[q] = 0.0
                    for k in range(n):
                        inv_mass[q] += pvec[q, k] * pvec[q, k]
                    y[q] = dot(pvec[q], eta)
                    v[q] = strikes[STRIKE_VELOCITY, nxt] - rigid * omega * (hub + location)
                    first[q] = -1.0
                    limit[q] = math.inf if omega == 0.0 else t + angle / omega
                    per_strike[PER_BEAM_VELOCITY, nxt] = dot(pvec[q], etadot) - v[q] \
                        + strikes[STRIKE_VELOCITY, nxt]
                    per_strike[PER_IMPULSE, nxt] = 0.0
                    per_strike[PER_CONTACTS, nxt] = 0.0
                    per_strike[PER_PARTICLE_VELOCITY, nxt] = strikes[STRIKE_VELOCITY, nxt]
                    nxt += 1
                i = j0 + q
                p = pvec[q]
                if who >= 0 and opening:
                    overlapping[q] = False      # the gap opens: a first touch comes next
                    continue
                relative = dot(p, etadot) - v[q]
                overlap = dot(p, eta) - y[q] if overlapping[q] else 0.0
                if not (relative > 0.0 or overlap > 0.0):
                    # No approach (an arrival behind a receding point, or a graze): the
                    # particle flies on and may be caught later.
                    active[q] = recontact
                    steps += 1
                    if steps > idle:
                        truncated = True        # no progress: give up on this realization
                        break
                    continue
                active[q] = recontact
                if per_strike[PER_CONTACTS, i] >= cap:
                    active[q] = False
                    truncated = True
                    continue
                if first[q] < 0.0:
                    first[q] = relative
                mass = strikes[STRIKE_MASS, i]
                e = strikes[STRIKE_RESTITUTION, i]
                if recontact:
                    end = min(duration, limit[q]) - t
                else:
                    end = duration - t
                if stick_ok and (e == 0.0 or relative <= CHATTER * first[q]):
                    # Plastic impact, then the beam carries the particle.
                    impulse, dv = restitution_impulse(relative, 0.0, mass, 0.0, inv_mass[q])
                    for k in range(n):
                        etadot[k] -= impulse * p[k]
                    phase, ydot_end, _ = sticking_phase(spec, p, mass, eta, etadot, coef, end,
                                                        after, phase_max)
                    impulse += mass * (ydot_end - v[q] - dv)
                    v[q] = ydot_end
                    gap = 0.0
                    if phase >= end and t + phase >= limit[q]:
                        truncated = True        # still carried when the particle is dropped
                else:
                    phase, dv, impulse, gap = impact_phase(impact, spec, p, inv_mass[q], mass, e,
                                                           v[q], overlap, eta, etadot, coef, end,
                                                           after, phase_max)
                    v[q] += dv
                    overlapping[q] = gap < 0.0
                    if overlapping[q]:
                        ck[q] = contact_damping(e, stiffness, mass) / stiffness
                if recorded < times.shape[1]:
                    times[r, recorded] = t
                    recorded += 1
                contacts += 1
                per_strike[PER_CONTACTS, i] += 1.0
                per_strike[PER_IMPULSE, i] += impulse
                impulse_total += impulse
                for w in range(2):
                    if want[w] and phase_max[w, 0] > best[w, 0]:
                        best[w, 0] = phase_max[w, 0]
                        best[w, 1] = t + phase_max[w, 1]
                for qq in range(j1 - j0):
                    y[qq] += v[qq] * phase
                eta[:] = after[0]
                etadot[:] = after[1]
                y[q] = dot(p, eta) + gap
                t += phase
                contact_time += phase
                energy = vibration_energy(spec, eta, etadot)
                per_strike[PER_PARTICLE_VELOCITY, i] = \
                    v[q] + rigid * omega * (hub + strikes[STRIKE_LOCATION, i])
            out[OUT_BEAM_VELOCITY, r] = np.nan
            out[OUT_PARTICLE_VELOCITY, r] = np.nan
            if j1 > j0:
                out[OUT_BEAM_VELOCITY, r] = per_strike[PER_BEAM_VELOCITY, j0]
                out[OUT_PARTICLE_VELOCITY, r] = per_strike[PER_PARTICLE_VELOCITY, j0]
            out[OUT_IMPULSE, r] = impulse_total
            out[OUT_ENERGY, r] = energy
            for w in range(2):
                out[OUT_PEAKS + 2 * w, r] = best[w, 0] if want[w] else np.nan
                out[OUT_PEAKS + 2 * w + 1, r] = best[w, 1] if want[w] else np.nan
            out[OUT_CONTACT_DURATION, r] = contact_time
            out[OUT_CONTACTS, r] = contacts
            out[OUT_STRIKES, r] = j1 - j0
            out[OUT_TRUNCATED, r] = 1.0 if truncated else 0.0
            if final.shape[0] > 0:
                final[r, 0] = eta
                final[r, 1] = etadot
