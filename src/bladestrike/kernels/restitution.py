"""Numba kernels of the paper's rigid restitution impact.

Restitution (reference paper, eqs. 10-16), for the beam's pre-impact modal velocity
qdot and a particle of mass m moving at v_m along the bending direction:

    v_b   = v_rigid + phi(a) . qdot         impact-point velocity before impact [m/s]
    G     = phi(a)^T M^-1 phi(a)            point inverse mass [1/kg]
    J     = m (1 + e) (v_b - v_m) / (1 + m G)   impulse on the particle [N s]
    v_m+  = v_m + J / m                     particle velocity after impact [m/s]
    qdot+ = qdot - J M^-1 phi(a)            (q is continuous)

v_rigid = omega (r + a) in the chordwise direction (the hub's rotation moves the point
along the bending direction); it is 0 flapwise, where the hub's rotation is normal to
the bending direction and the approach speed comes from v_m alone. When v_b <= v_m the
point does not approach the particle: there is no impact and J = 0.

In the rotating modes (p = V^T phi(a), G = |p|^2 since M^-1 = V V^T) the jump is
etadot+ = etadot - J p. :func:`restitution_batch` is the impact stage of a strike batch
(:mod:`bladestrike.kernels.batch`).
"""

from .._jit import kernel
from .batch import approach_speed, copy_state, finish_impact
from .layouts import STRIKE_MASS, STRIKE_RESTITUTION, STRIKE_VELOCITY


@kernel
def restitution_impulse(approach_velocity, particle_velocity, mass, restitution, inverse_mass):
    """Impulse and particle velocity after a restitution impact.

    Parameters
    ----------
    approach_velocity : float
        Impact-point velocity before impact v_b [m/s].
    particle_velocity : float
        Particle velocity before impact v_m [m/s].
    mass : float
        Particle mass m [kg], > 0.
    restitution : float
        Coefficient of restitution e, in [0, 1].
    inverse_mass : float
        Point inverse mass G of the beam at the impact point [1/kg], >= 0.

    Returns
    -------
    impulse : float
        J [N s], >= 0.
    particle_velocity_after : float
        v_m+ [m/s].
    """
    relative = approach_velocity - particle_velocity
    if not relative > 0.0:
        return 0.0, particle_velocity
    # Written so that neither m -> 0 nor m -> inf loses digits (eqs. 17, 18):
    # J = (1 + e) v / (1/m + G) and v_m+ - v_m = (1 + e) v / (1 + m G).
    gain = (1.0 + restitution) * relative
    impulse = gain / (1.0 / mass + inverse_mass)
    return impulse, particle_velocity + gain / (1.0 + mass * inverse_mass)


@kernel
def restitution_impact(p, inverse_mass, mass, restitution, relative, after):
    """One restitution impact on the modal state ``after`` (2, n), changed in place.

    ``relative`` is the approach speed p . eta' - ydot [m/s] (no impact unless > 0).
    Returns (change of the particle's velocity [m/s], impulse [N s]).
    """
    if not relative > 0.0:
        return 0.0, 0.0
    impulse, dv = restitution_impulse(relative, 0.0, mass, restitution, inverse_mass)
    for k in range(p.shape[0]):
        after[1, k] -= impulse * p[k]
    return dv, impulse


@kernel
def restitution_strikes(lo, hi, params, spec, coef, horizon, want, strikes, p, inverse_mass,
                        ydot, before, after, phase_max, out):
    """Impact stage of a strike batch with the restitution model.

    Every impact model's stage takes the same arguments (:mod:`bladestrike.kernels.batch`):
    the range lo .. hi - 1 of the strikes it computes, its parameter array ``params`` (none
    here: shape (0,)), the modal spectrum ``spec``, the output coefficients ``coef`` (2, n),
    the horizon [s] to which an impact phase is followed, ``want`` (2,) bool: the outputs
    whose maxima are asked for (a phase's other maximum may be left 0; no phase here), the
    strikes, the outputs of :func:`bladestrike.kernels.batch.setup_strikes` (``p``,
    ``inverse_mass``, ``ydot``, ``before``), and writes ``after`` (N, 2, n), the modal state
    after impact, ``phase_max`` (maxima during the phase; (0, 2, 2) here: the impact is
    instantaneous) and in ``out`` the rows of the particle velocity, the impulse and the
    contact duration.
    """
    for i in range(lo, hi):
        copy_state(before[i, 0], before[i, 1], after[i])
        relative = approach_speed(p[i], before[i, 1], ydot[i])
        dv, impulse = restitution_impact(p[i], inverse_mass[i], strikes[STRIKE_MASS, i],
                                         strikes[STRIKE_RESTITUTION, i], relative, after[i])
        finish_impact(out, i, strikes[STRIKE_VELOCITY, i] + dv, impulse, 0.0)
