"""Slow, obvious reference for sequences of impacts: solve_ivp from event to event.

Nothing here calls the kernels or the engine's impact code: the eigenfunctions are the
textbook form in mpmath (:func:`reference.mode_row`), the mass and stiffness matrices are
the reference's own quadrature of them (:func:`reference.modal_matrices`, K(omega) by
:func:`reference.stiffness`), the rotating modes come from scipy.linalg.eigh, the contact
dashpot from the rigid-wall oscillator (:func:`reference.wall_damping_ratio`), and the
response is a direct DOP853 integration of

    (M + sum_stuck m_p phi_p phi_p^T) q'' + C q' + K q = -sum_spring phi_p F_p
    m_p y_p'' = F_p

piece by piece: every piece ends at the next arrival, at the end of a particle's follow-up,
at the end of the window or at a terminal event, whose time is solve_ivp's own root of the
event function on the dense output. phi_p = phi(a_p / L) are the stationary cantilever
modes at the particle's location (normalised to phi_i(1) = 2 (-1)^(i+1)); y_p is the
particle's displacement along the bending direction less the rigid displacement of its
point, whose speed is v_r = omega (r + a_p) chordwise and 0 flapwise. Out of contact the
particle flies freely (y_p'' = 0) and the gap g_p = y_p - phi_p . q is >= 0; a contact
starts when g_p falls to zero with the approach speed phi_p . q' - y_p' > 0.

Models:

restitution
    A contact is instantaneous: J = m (1 + e) rel / (1 + m G), rel = phi . q' - y',
    G = phi^T Meff^-1 phi, q' -= J Meff^-1 phi, y' += J / m (Meff: M plus the masses of the
    particles stuck at that time). When contacts are followed, an impact with e = 0, or
    whose rel is at most ``chatter`` times the particle's first approach speed, is plastic
    (e = 0) and the particle is then carried (stuck) until its contact force m phi . q''
    falls to zero; the plastic impact and the carrying count as one contact.
contact
    A spring k_c and a dashpot c = 2 zeta(e) sqrt(k_c m) act in contact (zeta(e) from
    :func:`reference.wall_damping_ratio`),
    F = k_c (phi . q - y) + c (phi . q' - y'), until F falls to zero. The dashpot may end
    a contact with the spring still compressed (phi . q - y > 0); the contact then resumes
    when the free-flight force F rises through zero again, unless the penetration
    vanishes first. Otherwise the next contact starts when the penetration crosses zero
    upward after having been negative.

A particle arriving at t <= T is followed, when contacts are followed, for a hub rotation
``angle`` after its arrival (a contact on at the end of it is completed) and for at most
``max_contacts`` contacts. A gap that reaches zero without going negative (touching) is
no contact. Maxima are sampled on every piece's dense output and the best sample refined
by a bounded scalar optimiser, as in :func:`reference.dense_max_abs`.
"""

import functools
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import eigh
from scipy.optimize import minimize_scalar

from reference import load_integrals, modal_matrices, mode_row, stiffness, wall_damping_ratio

#: Stand-in for a gap that is exactly zero but not closing: touching is not contact.
_TOUCH = 1e-300
#: Absolute tolerance of the integration per unit of the state's scale.
_ATOL = 1e-15
#: Most events in a row at one instant before the sequence is declared stuck.
_STALL = 100
#: Largest integration step per period of the fastest rotating mode (keeps every sign
#: change of an event function visible at the step ends).
_STEPS_PER_PERIOD = 16


@functools.cache
def _mode_row(n, xi, derivative):
    # phi_i(xi) (derivative 0) or d2 phi_i / d xi^2 (derivative 2), i = 1..n, textbook form.
    row = mode_row(n, xi, derivative)
    row.setflags(write=False)
    return row


class _Particle:
    """One strike's particle: its data, and where it stands in the sequence.

    ``state`` is "pending" (not arrived), "free" (followed in free flight), "spring"
    (contact model, in contact), "stuck" (restitution model, carried) or "gone" (no longer
    followed). In free flight y(t) = y + yd (t - t_ref). ``fresh`` is the time of the last
    separation or arrival at which the gap was zero by construction (None otherwise).
    """

    def __init__(self, strike, n, beam, omega, direction, model, contact_stiffness, angle):
        self.time = float(strike["time"])
        self.location = float(strike["location"])
        self.mass = float(strike["mass"])
        self.restitution = float(strike["restitution"])
        self.velocity = float(strike.get("particle_velocity", 0.0))
        self.phi = _mode_row(n, self.location / beam.length, 0)
        chordwise = direction == "chordwise"
        self.rigid = omega * (beam.hub_radius + self.location) if chordwise else 0.0
        if model == "contact" and not self.restitution > 0.0:
            raise ValueError("the contact model needs e > 0 (its dashpot grows without bound "
                             "as e -> 0)")
        self.damping = (2.0 * wall_damping_ratio(self.restitution)
                        * math.sqrt(contact_stiffness * self.mass) if model == "contact" else 0.0)
        self.forget = self.time + angle / omega if omega > 0.0 else math.inf
        self.state = "pending"
        self.y = 0.0
        self.yd = self.velocity - self.rigid
        self.t_ref = self.time
        self.fresh = None
        self.overlap = False
        self.contacts = 0
        self.impulse = 0.0
        self.first_rel = None
        self.start = None
        self.start_yd = None


class _Sequence:
    """The beam, its particles and the integration from event to event."""

    def __init__(self, beam, n, omega, strikes, window, direction, zeta, model,
                 contact_stiffness, recontact, angle, max_contacts, chatter,
                 samples_per_period):
        if model not in ("restitution", "contact"):
            raise ValueError(f"model must be 'restitution' or 'contact', got {model!r}")
        quad = modal_matrices(beam, n)
        self.n = n
        self.M = np.array(quad.M)
        self.K = np.array(stiffness(quad, omega, direction))
        lam, vectors = eigh(self.K, self.M)
        self.freq = np.sqrt(lam)
        zeta = np.zeros(n) if zeta is None else np.asarray(zeta, float)
        self.C = self.M @ vectors @ np.diag(2.0 * zeta * self.freq) @ vectors.T @ self.M
        self.tip = _mode_row(n, 1.0, 0)
        # The root moment by force summation (reference.root_moment_row's derivation):
        # M(0) = -sum_p F_p a_p - P1 . (q'' + M^-1 C q') + omega^2 (s P1 - r P0 - P1) . q
        # with F_p the force on particle p (its spring's, or m_p phi_p . q'' when carried).
        p0, p1 = load_integrals(beam, n)
        s = 1.0 if direction == "chordwise" else 0.0
        self.moment_weights = p1
        self.moment_row = omega**2 * (s * p1 - beam.hub_radius * p0 - p1)
        self.damping_rate = np.linalg.solve(self.M, self.C)
        self.T = float(window)
        self.model = model
        self.k_c = float(contact_stiffness)
        self.recontact = bool(recontact)
        self.max_contacts = int(max_contacts)
        self.chatter = float(chatter)
        self.samples_per_period = int(samples_per_period)
        self.particles = [_Particle(s, n, beam, omega, direction, model, contact_stiffness,
                                    angle) for s in strikes]
        speed = max([abs(p.yd) for p in self.particles] + [0.0]) or 1.0
        self.scale = (speed / self.freq[0], speed)
        self.max_step = 2.0 * math.pi / self.freq[-1] / _STEPS_PER_PERIOD
        self.t = 0.0
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.pieces = []
        self.contact_times = []
        self.contact_duration = 0.0
        self.energy = 0.0

    # -- the beam ---------------------------------------------------------------------

    def _in(self, *states):
        return [p for p in self.particles if p.state in states]

    def _effective_mass(self):
        M = self.M.copy()
        for p in self._in("stuck"):
            M += p.mass * np.outer(p.phi, p.phi)
        return M

    def _beam_energy(self):
        return 0.5 * self.qd @ self.M @ self.qd + 0.5 * self.q @ self.K @ self.q

    # -- contacts ---------------------------------------------------------------------

    def _arrive(self, p):
        p.y = p.phi @ self.q
        p.t_ref = self.t
        rel = p.phi @ self.qd - p.yd
        if rel > 0.0:
            self._contact(p, rel)
        elif self.recontact:
            p.state, p.fresh = "free", self.t
        else:
            p.state = "gone"

    def _contact(self, p, rel):
        p.contacts += 1
        self.contact_times.append(self.t)
        if p.first_rel is None:
            p.first_rel = rel
        p.start = self.t
        if p.overlap:                       # resumed: the spring is still compressed
            p.y = p.y + p.yd * (self.t - p.t_ref)
            p.overlap = False
        else:
            p.y = p.phi @ self.q
        p.start_yd = p.yd
        if self.model == "contact":
            p.state = "spring"
            return
        # A gap that closes with no approach speed (rel <= 0, the beam overtaking a
        # particle that left it at its own speed) is a plastic contact without impulse.
        plastic = self.recontact and (p.restitution == 0.0
                                      or rel <= self.chatter * max(p.first_rel, 0.0))
        w = np.linalg.solve(self._effective_mass(), p.phi)
        e = 0.0 if plastic else p.restitution
        J = p.mass * (1.0 + e) * max(rel, 0.0) / (1.0 + p.mass * (p.phi @ w))
        self.qd = self.qd - J * w
        p.yd += J / p.mass
        p.impulse += J
        p.start_yd = p.yd
        if plastic:
            p.state = "stuck"
        else:
            self._end(p)

    def _end(self, p):
        # The contact of p ends now: account for it, then follow p in free flight or drop it.
        p.impulse += p.mass * (p.yd - p.start_yd)
        self.contact_duration += self.t - p.start
        self.energy = self._beam_energy()
        p.t_ref = self.t
        if not self.recontact or p.contacts >= self.max_contacts or self.t >= p.forget:
            p.state = "gone"
        else:
            p.state = "free"
            # The dashpot leaves a penetration (a negative gap) at separation; without it
            # the gap is zero there and opens.
            p.fresh = None if p.damping > 0.0 else self.t
            p.overlap = self.model == "contact" and p.phi @ self.q - p.y > 0.0

    def _stuck_forces(self):
        qdd = np.linalg.solve(self._effective_mass(), -self.C @ self.qd - self.K @ self.q)
        return [(p.mass * (p.phi @ qdd), p) for p in self._in("stuck")]

    def _release_slack(self):
        # A carried particle whose contact force is tensile leaves at once (after an impulse
        # elsewhere, or a plastic impact into a decelerating beam). A force that is zero
        # (a plastic impact on the beam at rest) is left to the event, which sees its trend.
        while True:
            forces = self._stuck_forces()
            if not forces:
                return
            force, p = min(forces, key=lambda fp: fp[0])
            if force >= 0.0:
                return
            p.y, p.yd = p.phi @ self.q, p.phi @ self.qd
            self._end(p)

    # -- integration ------------------------------------------------------------------

    def _piece(self, stop):
        n = self.n
        spring = self._in("spring")
        free = self._in("free")
        stuck = self._in("stuck")
        Minv = np.linalg.inv(self._effective_mass())
        C, K, k_c = self.C, self.K, self.k_c

        def spring_force(p, j, s):
            return k_c * (p.phi @ s[:n] - s[j]) + p.damping * (p.phi @ s[n:2 * n] - s[j + 1])

        def rhs(t, s):
            out = np.empty_like(s)
            out[:n] = s[n:2 * n]
            force = -C @ s[n:2 * n] - K @ s[:n]
            for i, p in enumerate(spring):
                j = 2 * n + 2 * i
                F = spring_force(p, j, s)
                force -= F * p.phi
                out[j] = s[j + 1]
                out[j + 1] = F / p.mass
            out[n:2 * n] = Minv @ force
            return out

        def gap_event(p):
            def event(t, s):
                g = p.y + p.yd * (t - p.t_ref) - p.phi @ s[:n]
                if p.fresh is not None:
                    # g vanishes at p.fresh: divide the zero out (the sign is kept), with
                    # the opening speed as the limit there.
                    if t <= p.fresh:
                        return max(p.yd - p.phi @ s[n:2 * n], _TOUCH)
                    g /= t - p.fresh
                return g if g != 0.0 else _TOUCH
            return event

        def spring_event(p, j):
            return lambda t, s: spring_force(p, j, s)

        def free_force(p):
            # The spring force a free particle would feel (contact resumes when it rises
            # through zero while the spring is still compressed).
            def event(t, s):
                y = p.y + p.yd * (t - p.t_ref)
                return k_c * (p.phi @ s[:n] - y) + p.damping * (p.phi @ s[n:2 * n] - p.yd)
            return event

        def penetration(p):
            return lambda t, s: p.phi @ s[:n] - (p.y + p.yd * (t - p.t_ref))

        def stuck_event(p):
            return lambda t, s: p.mass * (p.phi @ rhs(t, s)[n:2 * n])

        kinds = ([("gap", p, gap_event(p)) for p in free if not p.overlap]
                 + [("resume", p, free_force(p)) for p in free if p.overlap]
                 + [("open", p, penetration(p)) for p in free if p.overlap]
                 + [("spring", p, spring_event(p, 2 * n + 2 * i)) for i, p in enumerate(spring)]
                 + [("stuck", p, stuck_event(p)) for p in stuck])
        for kind, _, event in kinds:
            event.terminal = True
            event.direction = 1.0 if kind == "resume" else -1.0
        s0 = np.concatenate([self.q, self.qd] + [[p.y, p.yd] for p in spring])
        dq, dv = self.scale
        atol = _ATOL * np.concatenate([np.full(n, dq), np.full(n, dv),
                                       np.tile([dq, dv], len(spring))])
        sol = solve_ivp(rhs, (self.t, stop), s0, method="DOP853", rtol=1e-12, atol=atol,
                        dense_output=True, events=[e for _, _, e in kinds] or None,
                        max_step=self.max_step)
        if sol.status < 0:
            raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]:.17g} s: {sol.message}")
        fired = [i for i, te in enumerate(sol.t_events or []) if te.size]
        if fired:
            i = fired[0]
            t_end, s_end = sol.t_events[i][0], sol.y_events[i][0]
        else:
            t_end, s_end = stop, sol.y[:, -1]
        if t_end > self.t:
            self.pieces.append((self.t, t_end, self._outputs(sol.sol, spring, stuck, Minv)))
        self.t = t_end
        self.q, self.qd = s_end[:n].copy(), s_end[n:2 * n].copy()
        for i, p in enumerate(spring):
            p.y, p.yd = s_end[2 * n + 2 * i], s_end[2 * n + 2 * i + 1]
        if not fired:
            for p in free:
                if p.forget <= self.t:
                    p.state = "gone"
            return
        kind, p, _ = kinds[fired[0]]
        if kind == "gap" or kind == "resume":
            self._contact(p, p.phi @ self.qd - p.yd)
        elif kind == "open":
            p.overlap = False
            p.fresh = self.t
        elif kind == "spring":
            self._end(p)
        else:
            p.y, p.yd = p.phi @ self.q, p.phi @ self.qd
            self._end(p)

    def run(self):
        arrivals = sorted((p for p in self.particles if p.time <= self.T), key=lambda p: p.time)
        k = stalled = 0
        while True:
            while k < len(arrivals) and arrivals[k].time <= self.t:
                self._arrive(arrivals[k])
                k += 1
            self._release_slack()
            if self.t >= self.T:
                break
            stops = [self.T] + [p.forget for p in self._in("free") if p.forget > self.t]
            if k < len(arrivals):
                stops.append(arrivals[k].time)
            start = self.t
            self._piece(min(stops))
            stalled = stalled + 1 if self.t == start else 0
            if stalled > _STALL:
                raise RuntimeError(f"no progress past t = {self.t!r} s: {stalled} events there")
        # Contacts still on at the end of the window are cut there.
        for p in self._in("spring", "stuck"):
            if p.state == "stuck":
                p.y, p.yd = p.phi @ self.q, p.phi @ self.qd
            p.impulse += p.mass * (p.yd - p.start_yd)
            self.contact_duration += self.t - p.start
            self.energy = self._beam_energy()
            p.state = "gone"

    def _outputs(self, dense, spring, stuck, Minv):
        # The piece's outputs at times t (an array): (tip deflection, root moment) rows.
        n, K, C = self.n, self.K, self.C
        k_c = self.k_c

        def outputs(t):
            state = dense(np.atleast_1d(t))
            q, qd = state[:n], state[n:2 * n]
            force = -C @ qd - K @ q
            moment = self.moment_row @ q
            for i, p in enumerate(spring):
                j = 2 * n + 2 * i
                f = k_c * (p.phi @ q - state[j]) + p.damping * (p.phi @ qd - state[j + 1])
                force -= np.outer(p.phi, f)
                moment -= f * p.location
            acc = Minv @ force
            for p in stuck:
                moment -= p.mass * (p.phi @ acc) * p.location
            moment -= self.moment_weights @ (acc + self.damping_rate @ qd)
            # Without the contact forces' terms: the modal sum alone, as a free response.
            modal = self.moment_weights @ np.linalg.solve(self.M, K @ q) + self.moment_row @ q
            return np.vstack([self.tip @ q, moment, modal])
        return outputs

    def history(self, which, times):
        """Output ``which`` (0: tip deflection, 1: root moment, 2: the root moment's modal
        sum without the contact forces' static terms) at ``times`` in [0, T] from
        the pieces' dense outputs (0 before the first piece: the beam is at rest until the
        first arrival)."""
        out = np.zeros(len(times))
        for j, t in enumerate(times):
            for a, b, f in self.pieces:
                if a <= t <= b:
                    out[j] = f(t)[which, 0]
                    break
        return out

    def max_abs(self, which):
        """max over the window of |output ``which``| and its time [s] (0, 0 for an empty
        window)."""
        per_time = self.freq[-1] / (2.0 * math.pi) * self.samples_per_period
        best, best_t, best_piece, best_h = 0.0, 0.0, None, 0.0
        for a, b, f in self.pieces:
            t = np.linspace(a, b, max(2, math.ceil((b - a) * per_time) + 1))
            values = np.abs(f(t)[which])
            j = int(np.argmax(values))
            if values[j] > best:
                best, best_t, best_piece, best_h = values[j], t[j], (a, b, f), t[1] - t[0]
        if best_piece is None:
            return best, best_t
        a, b, f = best_piece
        res = minimize_scalar(lambda s: -abs(f(s)[which, 0]),
                              bounds=(max(a, best_t - best_h), min(b, best_t + best_h)),
                              method="bounded", options={"xatol": 1e-13})
        if -res.fun >= best:
            return -res.fun, float(res.x)
        return best, best_t


def simulate(beam, n, omega, strikes, window, *, direction="chordwise", zeta=None,
             model="restitution", contact_stiffness=1e5, recontact=True, angle=0.2,
             max_contacts=100, chatter=1e-6, samples_per_period=64, history_times=None):
    """A sequence of particle strikes on a beam at rest, integrated by solve_ivp.

    Parameters
    ----------
    beam : bladestrike.Beam
    n : int
        Number of stationary cantilever modes.
    omega : float
        Hub speed [rad/s], >= 0.
    strikes : list of dict
        One per particle, keys ``time`` (arrival [s]), ``location`` (a [m], 0..L),
        ``mass`` (m [kg]), ``restitution`` (e) and optionally ``particle_velocity``
        (v_m [m/s] along the bending direction, default 0).
    window : float
        End T [s] of the window [0, T]; nothing happens after it, and contacts still on
        at T are cut there.
    direction : {"chordwise", "flapwise"}
    zeta : array_like, shape (n,), optional
        Damping ratio of each rotating mode (ascending frequency), default zeros.
    model : {"restitution", "contact"}
    contact_stiffness : float
        k_c [N/m] of the contact model.
    recontact : bool
        Follow each particle after its first contact (else it has at most one contact,
        at its arrival).
    angle : float
        Hub rotation [rad] after its arrival during which a particle is followed (no
        limit when omega = 0); a contact on at the end of it is completed.
    max_contacts : int
        Most contacts per particle.
    chatter : float
        Restitution model with recontact: an impact whose approach speed is at most this
        fraction of the particle's first is plastic and starts a sticking phase.
    samples_per_period : int
        Samples of the response per period of the fastest rotating mode for the maxima.
    history_times : array_like, optional
        Times [s] in [0, T] at which to return the tip deflection and the root moment.

    Returns
    -------
    dict
        ``contact_times`` (list of contact start times [s]), ``impulse`` (total impulse on
        the particles [N s]), ``per_strike_impulse`` [N s] and ``per_strike_contacts``
        (lists in the order of ``strikes``), ``particle_velocity`` (list of final
        absolute particle velocities y' + v_r [m/s]; v_m for a particle arriving after T),
        ``energy`` (beam energy 0.5 q'^T M q' + 0.5 q^T K q [J] right after the last
        contact ended, 0 without contact), ``max_tip_deflection`` [m] and
        ``time_of_max_tip`` [s] (max of |phi(1) . q| over [0, T]), ``max_root_moment``
        [N m] and ``time_of_max_root`` [s] (max of |M(0, t)|, the root moment by force
        summation, _Sequence.__init__), ``contact_duration`` (time spent in contact or
        sticking, summed over the particles [s]); with ``history_times``, ``tip_history``
        [m], ``root_history`` and ``root_modal_history`` (without the contact forces'
        terms) [N m] there.
    """
    run = _Sequence(beam, n, omega, strikes, window, direction, zeta, model, contact_stiffness,
                    recontact, angle, max_contacts, chatter, samples_per_period)
    run.run()
    tip, tip_t = run.max_abs(0)
    root, root_t = run.max_abs(1)
    out = {
        "contact_times": [float(t) for t in run.contact_times],
        "impulse": float(sum(p.impulse for p in run.particles)),
        "per_strike_impulse": [float(p.impulse) for p in run.particles],
        "per_strike_contacts": [p.contacts for p in run.particles],
        "particle_velocity": [float(p.yd + p.rigid) if p.state != "pending" else p.velocity
                              for p in run.particles],
        "energy": float(run.energy),
        "max_tip_deflection": float(tip),
        "time_of_max_tip": float(tip_t),
        "max_root_moment": float(root),
        "time_of_max_root": float(root_t),
        "contact_duration": float(run.contact_duration),
    }
    if history_times is not None:
        times = np.asarray(history_times, float)
        out["tip_history"] = run.history(0, times)
        out["root_history"] = run.history(1, times)
        out["root_modal_history"] = run.history(2, times)
    return out
