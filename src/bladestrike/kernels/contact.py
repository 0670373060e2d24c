"""Numba kernels of the contact-spring impact and of a carried particle, in closed form.

Model. The particle (mass m) meets the beam at x = a through a linear spring k_c and a
dashpot c acting on the penetration delta = (rigid displacement of the point + u(a, t)) -
(particle displacement); the contact force F = k_c delta + c delta' acts while it is
compressive (F > 0), on the beam as -F at a and on the particle as +F. In the rotating
modes (q = V eta, V M-orthonormal, p = V^T phi(a)) and with y = particle displacement -
rigid displacement of the point (the rigid speed is constant, so it drops out):

    eta'' + 2 sigma eta' + Omega^2 eta = -p F,    m y'' = F,
    F = k_c (p . eta - y) + c (p . eta' - y')

from eta, eta' of the pre-impact state, y = p . eta (contact starts at delta = 0) and
y' = v_m - v_rigid; sigma_k = zeta_k Omega_k is the modal damping (0 in the paper). The
dashpot is set from the requested e as c = 2 zeta sqrt(k_c m), with zeta the damping ratio
whose rigid-wall restitution (force criterion) is e
(:func:`bladestrike.kernels.contact.contact_damping_ratio`): e is the particle's coefficient of
restitution against a rigid target, and what the flexible beam gives back is the result.

Sticking. A particle carried by the beam (the limit of a plastic impact, e = 0, and of a
chatter of ever smaller re-contacts) is a point mass m added at x = a: with y = p . eta,

    (I + m p p^T) eta'' + 2 sigma eta' + Omega^2 eta = 0,
    F = m p . eta'' = -m p . (Omega^2 eta + 2 sigma eta') / (1 + m G),   G = |p|^2,

((I + m p p^T)^-1 = I - m p p^T / (1 + m G)) until the force F on the particle turns
tensile (F <= 0): the particle then leaves with the point's velocity.

Closed form. Each phase is linear, z' = A z, with z = (eta, y, eta', y') (2N entries,
N = n + 1) in contact and z = (eta, eta') (N = n) when sticking; A = W diag(s) W^-1
(complex eigen-decomposition, LAPACK through numba), so z(t) = Re W (exp(s t) * beta),
beta = W^-1 z(0), and every linear quantity (the force, the
tip deflection, the root moment) is Re sum_j g_j exp(s_j t).

End of a phase: the first t > 0 where F = 0, certified by
:func:`bladestrike.kernels.roots.first_root`
(a narrow dip of F below zero is found too: a stiff, heavily damped contact has them). The
state there gives the beam's free response afterwards; the impulse is J = m (y'(t_e) -
y'(0)). The maxima of the outputs during the phase are taken on a grid of
SAMPLES_PER_PERIOD steps per period of the fastest phase mode (max |s_j|) and refined
by Newton on y' = 0 from the best sample (the free phase after it has the certified search
of :mod:`bladestrike.kernels.peak`).
"""

import math

import numpy as np

from .._jit import kernel
from .batch import approach_speed, clear_maxima, copy_state, finish_impact, static_shares
from .free_response import dot
from .layouts import (
    CONTACT_STIFFNESS,
    STRIKE_LOCATION,
    STRIKE_MASS,
    STRIKE_RESTITUTION,
    STRIKE_VELOCITY,
)
from .roots import exp_sum, first_root, stack_buffer

#: Grid steps per period of the fastest contact-phase mode.
SAMPLES_PER_PERIOD = 16
#: Steps of the phasor recurrence between exact re-anchoring.
REANCHOR = 256
#: Newton iterations polishing a contact-phase maximum.
NEWTON_STEPS = 12


@kernel
def kelvin_voigt_restitution(zeta):
    """Coefficient of restitution of a mass on a spring and dashpot against a rigid wall.

    m x'' + c x' + k x = 0 from x = 0, x' = v; the contact ends when the force k x + c x'
    returns to zero (it is never tensile), at time t_e, and then e = exp(-beta t_e) with
    beta = zeta omega_0 (the velocity there is exactly -v exp(-beta t_e)). This is the
    force criterion of Schwager & Poeschel, Granular Matter 9 (2007) 465-469:

        zeta < 1:  omega_d t_e = atan2(2 zeta w, zeta^2 - w^2),  w = sqrt(1 - zeta^2)
        zeta = 1:  omega_0 t_e = 2
        zeta > 1:  W omega_0 t_e = ln((zeta + W) / (zeta - W)),  W = sqrt(zeta^2 - 1)

    Parameters
    ----------
    zeta : float
        Damping ratio c / (2 sqrt(k m)), >= 0.

    Returns
    -------
    float
        e in (0, 1]; e(0) = 1, e(1) = exp(-2), decreasing.
    """
    if zeta <= 0.0:
        return 1.0
    if zeta < 1.0:
        w = math.sqrt(1.0 - zeta * zeta)
        # pi - atan2(y, -x) = atan2(y, x) for y > 0: no cancellation as w -> 0.
        return math.exp(-zeta / w * math.atan2(2.0 * zeta * w, zeta * zeta - w * w))
    if zeta == 1.0:
        return math.exp(-2.0)
    big = math.sqrt(zeta * zeta - 1.0)
    # ln((zeta + W) / (zeta - W)) = 2 ln(zeta + W) (as (zeta + W)(zeta - W) = 1), written
    # with log1p so that W -> 0 loses no digits.
    return math.exp(-zeta / big * 2.0 * math.log1p(zeta - 1.0 + big))


@kernel
def contact_damping(restitution, stiffness, mass):
    """Dashpot c = 2 zeta sqrt(k_c m) [N s/m] of the contact model, zeta from
    :func:`contact_damping_ratio` (restitution e, stiffness k_c [N/m], mass m [kg])."""
    return 2.0 * contact_damping_ratio(restitution) * math.sqrt(stiffness * mass)


@kernel
def contact_damping_ratio(restitution):
    """Damping ratio zeta whose rigid-wall restitution is ``restitution`` (inverse of
    :func:`kelvin_voigt_restitution`, by bisection on log(zeta) to round-off).

    Parameters
    ----------
    restitution : float
        e in [CONTACT_MIN_RESTITUTION, 1] (:data:`bladestrike.validation.CONTACT_MIN_RESTITUTION`).
    """
    if restitution >= 1.0:
        return 0.0
    lo = -30.0                       # zeta = e^-30: e = 1 - O(1e-13)
    hi = 10.0                        # zeta = e^10: e ~ 1e-9
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if kelvin_voigt_restitution(math.exp(mid)) > restitution:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15:
            break
    return math.exp(0.5 * (lo + hi))


@kernel
def _add_beam(a, spec, N):
    # Rows of the n beam modes in a state matrix of 2N rows: eta' = eta', and the
    # stiffness and modal damping of eta'' = -Omega^2 eta - 2 sigma eta' + ...
    n = spec.shape[1]
    for i in range(N):
        a[i, N + i] = 1.0
    for i in range(n):
        a[N + i, i] -= spec[0, i] * spec[0, i]
        a[N + i, N + i] -= 2.0 * spec[1, i]


@kernel
def contact_matrix(spec, p, mass, stiffness, damping):
    """State matrix of the contact phase, state order (eta, y, eta', y').

    Parameters
    ----------
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`): Omega_k [rad/s],
        sigma_k [1/s].
    p : ndarray, shape (n,)
        Modal values at the contact point, V^T phi(a) [1].
    mass : float
        Particle mass m [kg].
    stiffness, damping : float
        Contact spring k_c [N/m] and dashpot c [N s/m].

    Returns
    -------
    ndarray of complex, shape (2N, 2N), N = n + 1
    """
    n = spec.shape[1]
    N = n + 1
    a = np.zeros((2 * N, 2 * N), dtype=np.complex128)
    u = np.empty(N)
    u[:n] = p
    u[n] = -1.0
    for i in range(N):
        inv = 1.0 if i < n else 1.0 / mass
        for j in range(N):
            a[N + i, j] = -inv * stiffness * u[i] * u[j]
            a[N + i, N + j] = -inv * damping * u[i] * u[j]
    _add_beam(a, spec, N)
    return a


@kernel
def sticking_matrix(spec, p, mass):
    """State matrix of the beam carrying the particle at the contact point, state (eta, eta').

    Parameters are those of :func:`contact_matrix`. Returns shape (2n, 2n), complex.
    """
    n = spec.shape[1]
    a = np.zeros((2 * n, 2 * n), dtype=np.complex128)
    _add_beam(a, spec, n)
    g = 0.0
    for k in range(n):
        g += p[k] * p[k]
    scale = mass / (1.0 + mass * g)
    # (I - scale p p^T) (-Omega^2 eta - 2 sigma eta'): the identity part is _add_beam's.
    for i in range(n):
        for j in range(n):
            a[n + i, j] += scale * p[i] * p[j] * spec[0, j] * spec[0, j]
            a[n + i, n + j] += scale * p[i] * p[j] * 2.0 * spec[1, j]
    return a


@kernel
def _start(spec, p, eta0, etadot0, overlap, ydot0, particle):
    # Initial state: (eta, y, eta', y') with y = p . eta - overlap when ``particle``, else
    # (eta, eta').
    n = spec.shape[1]
    N = n + 1 if particle else n
    z0 = np.zeros(2 * N, dtype=np.complex128)
    pe = 0.0
    for k in range(n):
        z0[k] = eta0[k]
        z0[N + k] = etadot0[k]
        pe += p[k] * eta0[k]
    if particle:
        z0[n] = pe - overlap
        z0[N + n] = ydot0
    return z0


@kernel
def _rows(spec, p, mass, stiffness, damping, coef, shares, particle):
    # Rows over the state giving the force F on the particle (row 0) and the outputs coef
    # less share F (rows 1..; the static share of the modes left out, kernels.batch.
    # static_shares): contact when ``particle``, else the sticking force.
    n = spec.shape[1]
    N = n + 1 if particle else n
    rows = np.zeros((1 + coef.shape[0], 2 * N))
    if particle:
        for k in range(n):
            rows[0, k] = stiffness * p[k]
            rows[0, N + k] = damping * p[k]
        rows[0, n] = -stiffness
        rows[0, N + n] = -damping
    else:
        g = 0.0
        for k in range(n):
            g += p[k] * p[k]
        scale = -mass / (1.0 + mass * g)
        for k in range(n):
            rows[0, k] = scale * p[k] * spec[0, k] * spec[0, k]
            rows[0, N + k] = scale * p[k] * 2.0 * spec[1, k]
    for o in range(coef.shape[0]):
        for k in range(n):
            rows[1 + o, k] = coef[o, k]
        for j in range(2 * N):
            rows[1 + o, j] -= shares[o] * rows[0, j]
    return rows


@kernel
def _solution(spec, p, mass, stiffness, damping, eta0, etadot0, overlap, ydot0, particle):
    # Eigen-decomposition A = W diag(s) W^-1 and amplitudes beta = W^-1 z(0) of one phase.
    if particle:
        a = contact_matrix(spec, p, mass, stiffness, damping)
    else:
        a = sticking_matrix(spec, p, mass)
    s, w = np.linalg.eig(a)
    return s, w, np.linalg.solve(w, _start(spec, p, eta0, etadot0, overlap, ydot0, particle))


@kernel
def _coefficients(s, w, beta, rows):
    # Coefficients g_j = (row . W[:, j]) beta_j of every row's quantity as
    # Re sum_j g_j exp(s_j t): the force (row 0) and the outputs (rows 1..); and the
    # fastest rate max |s_j| [1/s].
    m = s.shape[0]
    coefs = np.zeros((rows.shape[0], m), dtype=np.complex128)
    fastest = 0.0
    for j in range(m):
        fastest = max(fastest, abs(s[j]))
        for r in range(rows.shape[0]):
            acc = 0.0 + 0.0j
            for k in range(m):
                acc += rows[r, k] * w[k, j]
            coefs[r, j] = acc * beta[j]
    return coefs, fastest


@kernel
def phase_series(spec, p, mass, stiffness, damping, eta0, etadot0, overlap, ydot0, particle,
                 coef, shares, tau, out):
    """Linear outputs during a contact (``particle`` True) or sticking phase.

    Parameters are those of :func:`contact_phase` and :func:`sticking_phase`; ``coef``
    has shape (P, n) and ``shares`` (P,), ``tau`` shape (T,) [s] (times since the phase
    began, within it), and ``out`` (P, T) is written.
    """
    s, w, beta = _solution(spec, p, mass, stiffness, damping, eta0, etadot0, overlap, ydot0,
                           particle)
    coefs, _ = _coefficients(s, w, beta, _rows(spec, p, mass, stiffness, damping, coef,
                                               shares, particle))
    for o in range(coef.shape[0]):
        for t in range(tau.shape[0]):
            out[o, t] = 0.0
            for j in range(s.shape[0]):
                out[o, t] += (coefs[1 + o, j] * np.exp(s[j] * tau[t])).real


@kernel
def _sampled_maxima(outs, s, end, h):
    # max |output| of each output (rows of ``outs``, coefficients over the rates s) on
    # the samples every h [s] of (0, end] (and at end), with their times. The phasors
    # exp(s_j t) are advanced by one multiplication per step and re-anchored with the
    # exact exponential every REANCHOR steps (an exp per term per sample would cost more
    # than the rest of the step).
    m = s.shape[0]
    step = np.empty(m, dtype=np.complex128)
    ph = np.ones(m, dtype=np.complex128)            # exp(s_j t) at the current sample
    for j in range(m):
        step[j] = np.exp(s[j] * h)
    best = np.zeros(2)
    tbest = np.zeros(2)
    t = 0.0
    i = 0
    while t < end:
        i += 1
        t_next = min(i * h, end)
        if i % REANCHOR == 0 or t_next == end:
            for j in range(m):
                ph[j] = np.exp(s[j] * t_next)
        else:
            for j in range(m):
                ph[j] *= step[j]
        for o in range(2):
            v = 0.0
            for j in range(m):
                v += (outs[o, j] * ph[j]).real
            if abs(v) > best[o]:
                best[o] = abs(v)
                tbest[o] = t_next
        t = t_next
    return best, tbest


@kernel
def _polished_maximum(g, s, best, t0, h, end):
    # The maximum |Re sum_j g_j exp(s_j t)| from its best sample (value ``best`` at t0):
    # Newton on y' = 0 from t0, kept within h of it and inside the phase [0, end]; the
    # end point counts too. Returns (max, its time [s]).
    x = t0
    for _ in range(NEWTON_STEPS):
        _, yp, ypp, _ = exp_sum(g, s, x)
        if ypp == 0.0:
            break
        xn = min(max(x - yp / ypp, max(0.0, t0 - h)), min(end, t0 + h))
        if xn == x:
            break
        x = xn
    tbest = t0
    for cand in (x, end):
        v = abs(exp_sum(g, s, cand)[0])
        if v > best:
            best = v
            tbest = cand
    return best, tbest


@kernel
def _end_state(s, w, beta, p, end, particle, state_out):
    # The state at the phase's end: eta, eta' into state_out; returns y' and y there
    # (the point's p . eta', p . eta when sticking).
    n = p.shape[0]
    N = n + 1 if particle else n
    m = s.shape[0]
    ez = np.exp(s * end) * beta
    for k in range(n):
        a0 = 0.0
        a1 = 0.0
        for j in range(m):
            a0 += (w[k, j] * ez[j]).real
            a1 += (w[N + k, j] * ez[j]).real
        state_out[0, k] = a0
        state_out[1, k] = a1
    ydot_end = 0.0
    y_end = 0.0
    if particle:
        for j in range(m):
            ydot_end += (w[N + n, j] * ez[j]).real
            y_end += (w[n, j] * ez[j]).real
    else:
        for k in range(n):
            ydot_end += p[k] * state_out[1, k]
            y_end += p[k] * state_out[0, k]
    return ydot_end, y_end


@kernel
def _phase(spec, p, mass, stiffness, damping, eta0, etadot0, overlap, ydot0, particle, coef,
           shares, horizon, state_out, maxima):
    # One contact or sticking phase: its end, the state there (eta, eta' into state_out)
    # and the output maxima; returns (end, y' and y at the end).
    s, w, beta = _solution(spec, p, mass, stiffness, damping, eta0, etadot0, overlap, ydot0,
                           particle)
    coefs, fastest = _coefficients(s, w, beta, _rows(spec, p, mass, stiffness, damping, coef,
                                                     shares, particle))
    outs = coefs[1:]
    # The end: the first zero of the force (certified, :mod:`bladestrike.kernels.roots`), or
    # the horizon; F = -Re sum (-g_j) exp(s_j t).
    _, end = first_root(-coefs[0], s, 0.0, 0.0, horizon, stack_buffer())
    h = 2.0 * math.pi / (SAMPLES_PER_PERIOD * fastest)
    best, tbest = _sampled_maxima(outs, s, end, h)
    for o in range(2):
        maxima[o, 0], maxima[o, 1] = _polished_maximum(outs[o], s, best[o], tbest[o], h, end)
    ydot_end, y_end = _end_state(s, w, beta, p, end, particle, state_out)
    return end, ydot_end, y_end


@kernel
def contact_phase(spec, p, mass, stiffness, damping, eta0, etadot0, overlap, ydot0, coef,
                  shares, horizon, state_out, maxima):
    """The contact phase of one strike: its end, the state there, and the output maxima.

    Parameters
    ----------
    spec, p, mass, stiffness, damping
        As :func:`contact_matrix`.
    eta0, etadot0 : ndarray, shape (n,)
        Modal state at the start of contact.
    overlap : float
        Penetration p . eta0 - y at the start [m]: 0 at a first touch, > 0 when a contact
        that the dashpot ended resumes before the gap has opened.
    ydot0 : float
        Particle velocity relative to the rigid motion of the point, v_m - v_rigid [m/s];
        the approach speed is p . etadot0 - ydot0 > 0.
    coef : ndarray, shape (2, n)
        Output coefficients per rotating mode (tip deflection, root moment).
    shares : ndarray, shape (2,)
        Static share of the modes left out per unit force, per output
        (:func:`bladestrike.kernels.batch.static_shares`): an output is coef . eta - share F.
    horizon : float
        Longest contact followed [s] (the window): a contact still on at the horizon ends
        there.
    state_out : ndarray, shape (2, n)
        Written: eta, eta' at the end of contact.
    maxima : ndarray, shape (2, 2)
        Written: (max |output|, its time) over the contact phase, per output.

    Returns
    -------
    duration : float
        Contact duration t_e [s].
    ydot_end, y_end : float
        y' [m/s] and y [m] at the end of contact (the penetration p . eta - y there is not
        0 when the dashpot ends the contact).
    """
    # np.bool_, not a literal True or False (here and in sticking_phase): numba would compile
    # _phase and each of its steps once more for each literal value.
    return _phase(spec, p, mass, stiffness, damping, eta0, etadot0, overlap, ydot0,
                  np.bool_(True), coef, shares, horizon, state_out, maxima)


@kernel
def sticking_phase(spec, p, mass, eta0, etadot0, coef, shares, horizon, state_out, maxima):
    """The beam carrying the particle until the force on it turns tensile.

    Parameters are those of :func:`contact_phase` (``eta0``, ``etadot0``: the state just
    after the plastic impact, when particle and point move together). Returns the phase's
    duration [s] and the particle's velocity and displacement relative to the rigid motion
    when it leaves, p . eta' [m/s] and p . eta [m].
    """
    return _phase(spec, p, mass, 0.0, 0.0, eta0, etadot0, 0.0, 0.0, np.bool_(False), coef,
                  shares, horizon, state_out, maxima)


@kernel
def contact_impact(contact, spec, p, mass, restitution, overlap, ydot, eta0, etadot0, coef,
                   shares, horizon, after, maxima):
    """One contact of the particle (relative velocity ydot [m/s], spring pre-compressed by
    ``overlap`` [m]) with the beam in the state (eta0, eta0').

    ``contact`` is a contact parameter array (:mod:`bladestrike.kernels.layouts`); ``shares``
    as for :func:`contact_phase`, ``after`` and ``maxima`` are written as by it. Returns
    (the duration of the contact [s], the change of the particle's velocity [m/s], the
    impulse [N s], the gap y - p . eta at its end [m]: negative when the dashpot ended it
    at a penetration).
    """
    stiffness = contact[CONTACT_STIFFNESS]
    end, ydot_end, y_end = contact_phase(
        spec, p, mass, stiffness, contact_damping(restitution, stiffness, mass), eta0, etadot0,
        overlap, ydot, coef, shares, horizon, after, maxima)
    return end, ydot_end - ydot, mass * (ydot_end - ydot), y_end - dot(p, after[0])


@kernel
def contact_strikes(lo, hi, contact, spec, coef, statics, horizon, want, strikes, p,
                    inverse_mass, ydot, before, after, phase_max, out):
    """Impact stage of a strike batch with the contact model.

    As :func:`bladestrike.kernels.pulse.pulse_strikes` (without its ``rtol``), with the
    contact parameters ``contact`` and the maxima during the contact phase (of both outputs,
    whatever ``want``).
    """
    shares = np.empty(2)
    for i in range(lo, hi):
        copy_state(before[i, 0], before[i, 1], after[i])
        clear_maxima(phase_max[i])
        end, dv, impulse = 0.0, 0.0, 0.0
        if approach_speed(p[i], before[i, 1], ydot[i]) > 0.0:
            static_shares(statics, p[i], strikes[STRIKE_LOCATION, i], shares)
            end, dv, impulse, _ = contact_impact(
                contact, spec, p[i], strikes[STRIKE_MASS, i], strikes[STRIKE_RESTITUTION, i],
                0.0, ydot[i], before[i, 0], before[i, 1], coef, shares, horizon, after[i],
                phase_max[i])
        finish_impact(out, i, strikes[STRIKE_VELOCITY, i] + dv, impulse, end)

