"""One strike's result (:class:`StrikeResult`): its scalars, and the time history and
beam shapes of its response after the impact."""

from dataclasses import dataclass

import numpy as np

from .. import validation
from ..model.force_summation import root_static_weights
from ..model.impact import ImpactModel
from ..model.modes import mode_shapes
from ..model.rotating import RotatingSolution
from .free_response import response_series
from .sequence import sequence_many


class LinearValidityWarning(UserWarning):
    """A strike's maximum tip deflection exceeds the linear-validity limit."""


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

    def _root_share(self):
        # The root moment's static share of the modes left out per unit force at the
        # strike's point (kernels.batch.static_shares), added while a force acts.
        solution = self.solution
        point = mode_shapes(solution.n, np.array([self.location / solution.beam.length]))
        return self.location - (point[0][:, 0] @ solution.vectors) @ root_static_weights(
            solution)

    def _series(self, coef, t, shares=None):
        # Outputs coef . eta (less share F while a force acts; shares (P,), default 0) at
        # absolute times t.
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
            shares = np.zeros(coef.shape[0]) if shares is None else np.asarray(shares, float)
            series(*args, np.array(coef, dtype=float), shares,
                   np.ascontiguousarray(tau[during]), part)
            out[:, during] = part
        return out

    def tip_deflection(self, t):
        """Tip deflection u2(L, t) [m] at absolute times ``t`` [s] (0 before impact)."""
        return self._series(self.solution.tip_coefficients[None, :], t)[0]

    def root_moment(self, t):
        """Root bending moment EI u2''(0, t) [N m] at absolute times ``t`` [s], by force
        summation (:mod:`bladestrike.model.force_summation`). For a re-contact sequence,
        while a contact is on, the modal sum alone: without the static share of the modes
        left out that the sequence's maxima include."""
        return self._series(self.solution.root_moment_coefficients[None, :], t,
                            [self._root_share()])[0]

    def series(self, samples_per_period=validation.SERIES_SAMPLES_PER_PERIOD):
        """Tip deflection and root moment over the window, sampled finely enough to resolve
        the fastest included mode.

        Parameters
        ----------
        samples_per_period : int
            Samples per period 2 pi / Omega_n of the fastest mode, >= 2 (default 20).

        Returns
        -------
        dict of ndarray, shape (S,)
            ``t`` [s]: S equally spaced absolute times from the strike time t_I to
            t_I + window inclusive, S - 1 = ceil(window Omega_n samples_per_period / (2 pi));
            ``tip_deflection`` [m]; ``root_moment`` [N m]. (For a re-contact sequence each
            sample re-runs the sequence up to it: slower.)
        """
        if isinstance(samples_per_period, bool) or not isinstance(
                samples_per_period, (int, np.integer)) or samples_per_period < 2:
            raise ValueError(f"samples_per_period must be an integer >= 2, got "
                             f"{samples_per_period!r}")
        fastest = float(self.solution.frequencies[-1]) / (2.0 * np.pi)
        steps = max(1, int(np.ceil(self.window * fastest * samples_per_period)))
        t = self.time + np.linspace(0.0, self.window, steps + 1)
        coef = np.stack([self.solution.tip_coefficients,
                         self.solution.root_moment_coefficients])
        tip, moment = self._series(coef, t, [0.0, self._root_share()])
        return {"t": t, "tip_deflection": tip, "root_moment": moment}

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
