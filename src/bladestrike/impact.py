"""Impact models: each maps a strike to the beam's modal velocity jump.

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

The functions here are jitted so that the batched kernel and the Python API share one
implementation.
"""

import math

from ._jit import kernel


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


#: Smallest coefficient of restitution the contact model accepts: a dashpot ending its
#: contact when the force vanishes reaches e -> 0 only as the damping ratio -> infinity
#: (e ~ 1 / (4 zeta^2)); e = 1e-3 needs zeta ~ 16.
CONTACT_MIN_RESTITUTION = 1e-3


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
        e in [CONTACT_MIN_RESTITUTION, 1].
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
