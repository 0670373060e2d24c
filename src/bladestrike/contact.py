"""Numba kernels of the contact-spring impact: the contact phase in closed form.

Model. The particle (mass m) meets the beam at x = a through a linear spring k_c and a
dashpot c acting on the penetration delta = (rigid displacement of the point + u(a, t)) -
(particle displacement); the contact force F = k_c delta + c delta' acts while it is
compressive (F > 0), on the beam as -F at a and on the particle as +F. In the rotating
modes (q = V eta, V M-orthonormal, p = V^T phi(a)) and with y = particle displacement -
rigid displacement of the point (the rigid speed is constant, so it drops out):

    eta'' + Omega^2 eta = -p F,    m y'' = F,    F = k_c (p . eta - y) + c (p . eta' - y')

from eta, eta' of the pre-impact state, y = p . eta (contact starts at delta = 0) and
y' = v_m - v_rigid. The dashpot is set from the requested e as c = 2 zeta sqrt(k_c m), with
zeta the damping ratio whose rigid-wall restitution (force criterion) is e
(:func:`bladestrike.impact.contact_damping_ratio`): e is the particle's coefficient of
restitution against a rigid target, and what the flexible beam gives back is the result.

Closed form. With z = (eta, y, eta', y') (2N entries, N = n + 1) the contact phase is
z' = A z; A = W diag(s) W^-1 (complex eigen-decomposition, LAPACK through numba), so
z(t) = Re W (exp(s t) * beta), beta = W^-1 z(0), and every linear quantity (the force, the
tip deflection, the root moment) is Re sum_j g_j exp(s_j t).

End of contact: the first t > 0 where F = 0, found on a grid of SAMPLES_PER_PERIOD steps
per period of the fastest contact-phase mode (max |s_j|) and refined by bisection to
round-off; a dip of F below zero narrower than that grid step would be missed. The state
there gives the beam's free response afterwards; the impulse is J = m (y'(t_e) - y'(0)).
The maxima of the outputs during the contact phase are taken on the same grid and refined
by Newton on y' = 0 from the best sample (the free phase after it has the certified search
of :mod:`bladestrike.kernel`).
"""

import math

import numpy as np

from ._jit import kernel

#: Grid steps per period of the fastest contact-phase mode.
SAMPLES_PER_PERIOD = 16
#: Bisection steps refining the end of contact (the bracket shrinks to round-off).
BISECTION_STEPS = 80
#: Steps of the phasor recurrence between exact re-anchoring.
REANCHOR = 256
#: Newton iterations polishing a contact-phase maximum.
NEWTON_STEPS = 12


@kernel
def contact_modes(freq, p, mass, stiffness, damping):
    """Eigen-decomposition of the contact phase.

    Parameters
    ----------
    freq : ndarray, shape (n,)
        Rotating natural frequencies Omega_k [rad/s].
    p : ndarray, shape (n,)
        Modal values at the contact point, V^T phi(a) [1].
    mass : float
        Particle mass m [kg].
    stiffness, damping : float
        Contact spring k_c [N/m] and dashpot c [N s/m].

    Returns
    -------
    s : ndarray of complex, shape (2N,)
        Eigenvalues [1/s].
    w : ndarray of complex, shape (2N, 2N)
        Eigenvectors (columns), state order (eta, y, eta', y').
    """
    n = freq.shape[0]
    N = n + 1
    a = np.zeros((2 * N, 2 * N), dtype=np.complex128)
    u = np.empty(N)
    u[:n] = p
    u[n] = -1.0
    for i in range(N):
        a[i, N + i] = 1.0
        inv = 1.0 if i < n else 1.0 / mass
        for j in range(N):
            a[N + i, j] = -inv * stiffness * u[i] * u[j]
            a[N + i, N + j] = -inv * damping * u[i] * u[j]
        if i < n:
            a[N + i, i] -= freq[i] * freq[i]
    return np.linalg.eig(a)


@kernel
def _contact_solution(freq, p, mass, stiffness, damping, eta0, etadot0, ydot0):
    # Eigen-decomposition and modal amplitudes beta = W^-1 z(0) of one contact phase.
    n = freq.shape[0]
    N = n + 1
    s, w = contact_modes(freq, p, mass, stiffness, damping)
    z0 = np.zeros(2 * N, dtype=np.complex128)
    pe = 0.0
    for k in range(n):
        z0[k] = eta0[k]
        z0[N + k] = etadot0[k]
        pe += p[k] * eta0[k]
    z0[n] = pe
    z0[N + n] = ydot0
    return s, w, np.linalg.solve(w, z0)


@kernel
def contact_series(freq, p, mass, stiffness, damping, eta0, etadot0, ydot0, coef, tau, out):
    """Linear outputs during a contact phase at given times since its start.

    Parameters are those of :func:`contact_phase`; ``coef`` has shape (P, n), ``tau``
    shape (T,) [s] (within the contact phase), and ``out`` (P, T) is written.
    """
    n = freq.shape[0]
    s, w, beta = _contact_solution(freq, p, mass, stiffness, damping, eta0, etadot0, ydot0)
    for o in range(coef.shape[0]):
        for j in range(s.shape[0]):
            g = 0.0 + 0.0j
            for k in range(n):
                g += coef[o, k] * w[k, j]
            g *= beta[j]
            for t in range(tau.shape[0]):
                if j == 0:
                    out[o, t] = 0.0
                out[o, t] += (g * np.exp(s[j] * tau[t])).real


@kernel
def _series(g, s, t):
    # Re sum_j g_j exp(s_j t) and its first two derivatives.
    y = 0.0
    yp = 0.0
    ypp = 0.0
    for j in range(s.shape[0]):
        e = g[j] * np.exp(s[j] * t)
        y += e.real
        yp += (s[j] * e).real
        ypp += (s[j] * s[j] * e).real
    return y, yp, ypp


@kernel
def contact_phase(freq, p, mass, stiffness, damping, eta0, etadot0, ydot0, coef, horizon,
                  state_out, maxima):
    """The contact phase of one strike: its end, the state there, and the output maxima.

    Parameters
    ----------
    freq, p, mass, stiffness, damping
        As :func:`contact_modes`.
    eta0, etadot0 : ndarray, shape (n,)
        Modal state at the start of contact.
    ydot0 : float
        Particle velocity relative to the rigid motion of the point, v_m - v_rigid [m/s];
        the approach speed is p . etadot0 - ydot0 > 0.
    coef : ndarray, shape (2, n)
        Output coefficients per rotating mode (tip deflection, root moment).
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
    ydot_end : float
        y' at the end of contact [m/s].
    """
    n = freq.shape[0]
    N = n + 1
    s, w, beta = _contact_solution(freq, p, mass, stiffness, damping, eta0, etadot0, ydot0)
    # Coefficients of the force and of the outputs: g_j = (row . W[:, j]) beta_j.
    m = 2 * N
    force = np.zeros(m, dtype=np.complex128)
    outs = np.zeros((2, m), dtype=np.complex128)
    fastest = 0.0
    for j in range(m):
        fastest = max(fastest, abs(s[j]))
        acc = -stiffness * w[n, j] - damping * w[N + n, j]
        for k in range(n):
            acc += stiffness * p[k] * w[k, j] + damping * p[k] * w[N + k, j]
        force[j] = acc * beta[j]
        for o in range(2):
            c = 0.0 + 0.0j
            for k in range(n):
                c += coef[o, k] * w[k, j]
            outs[o, j] = c * beta[j]
    h = 2.0 * math.pi / (SAMPLES_PER_PERIOD * fastest)
    step = np.empty(m, dtype=np.complex128)
    ph = np.ones(m, dtype=np.complex128)            # exp(s_j t) at the current sample
    for j in range(m):
        step[j] = np.exp(s[j] * h)
    best = np.zeros(2)
    tbest = np.zeros(2)
    t = 0.0
    end = horizon
    i = 0
    while t < horizon:
        # The phasors are advanced by one multiplication per step and re-anchored with the
        # exact exponential every REANCHOR steps (an exp per term per sample would cost
        # more than the rest of the step).
        i += 1
        t_next = i * h
        if i % REANCHOR == 0:
            for j in range(m):
                ph[j] = np.exp(s[j] * t_next)
        else:
            for j in range(m):
                ph[j] *= step[j]
        f = 0.0
        for j in range(m):
            f += (force[j] * ph[j]).real
        if f <= 0.0 or t_next >= horizon:
            lo = t
            hi = min(t_next, horizon)
            if f <= 0.0:
                for _ in range(BISECTION_STEPS):
                    mid = 0.5 * (lo + hi)
                    if mid <= lo or mid >= hi:
                        break
                    if _series(force, s, mid)[0] > 0.0:
                        lo = mid
                    else:
                        hi = mid
                end = hi
            else:
                end = hi
            break
        for o in range(2):
            v = 0.0
            for j in range(m):
                v += (outs[o, j] * ph[j]).real
            if abs(v) > best[o]:
                best[o] = abs(v)
                tbest[o] = t_next
        t = t_next
    # Newton polish of each output's best sample, kept inside the contact phase; the end
    # point counts too.
    for o in range(2):
        g = outs[o]
        t0 = tbest[o]
        x = t0
        for _ in range(NEWTON_STEPS):
            _, yp, ypp = _series(g, s, x)
            if ypp == 0.0:
                break
            xn = min(max(x - yp / ypp, max(0.0, t0 - h)), min(end, t0 + h))
            if xn == x:
                break
            x = xn
        for cand in (x, end):
            v = abs(_series(g, s, cand)[0])
            if v > best[o]:
                best[o] = v
                tbest[o] = cand
        maxima[o, 0] = best[o]
        maxima[o, 1] = tbest[o]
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
    for j in range(m):
        ydot_end += (w[N + n, j] * ez[j]).real
    return end, ydot_end
