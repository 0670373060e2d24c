"""Numba kernels: a hub-speed profile omega(t) and its rate omega_dot(t) from packed arrays.

Convention as in :mod:`bladestrike.kernels`. A profile is two arrays (built by
:class:`bladestrike.model.speed_profiles.SpeedProfile`):

    header  (PROFILE_SIZE,)   PROFILE_CODE, PROFILE_FINAL [rad/s], PROFILE_DURATION [s]
    pieces  (m, 5)            per piece: its start t_j [s] and the coefficients c0..c3 of
                              omega(t) = c0 + c1 s + c2 s^2 + c3 s^3, s = t - t_j; the last
                              piece holds the final speed (c1 = c2 = c3 = 0) for ever

For PROFILE_SPIN_UP, before the first piece's start (the duration T) the speed is the
spin-up of Kane, Ryan & Banerjee (J. Guidance 10 (1987) 139):

    omega(t) = (W / T) (t - T / (2 pi) sin(2 pi t / T)),
    omega_dot(t) = (W / T) (1 - cos(2 pi t / T)),      0 <= t < T,

W the final speed. A piece start is a breakpoint: the step of the integrator
(:mod:`bladestrike.kernels.changing_speed`) never crosses one.
"""

import math

from .._jit import inline_kernel, kernel
from .layouts import PROFILE_CODE, PROFILE_DURATION, PROFILE_FINAL, PROFILE_SPIN_UP


@inline_kernel
def profile_speed(header, pieces, t):
    """(omega [rad/s], omega_dot [rad/s^2]) of the profile at time ``t`` [s] (>= 0)."""
    if header[PROFILE_CODE] == PROFILE_SPIN_UP and t < pieces[0, 0]:
        rate = header[PROFILE_FINAL] / header[PROFILE_DURATION]
        x = 2.0 * math.pi * t / header[PROFILE_DURATION]
        return (rate * (t - header[PROFILE_DURATION] / (2.0 * math.pi) * math.sin(x)),
                rate * (1.0 - math.cos(x)))
    j = pieces.shape[0] - 1
    while j > 0 and t < pieces[j, 0]:
        j -= 1
    s = t - pieces[j, 0]
    c0, c1, c2, c3 = pieces[j, 1], pieces[j, 2], pieces[j, 3], pieces[j, 4]
    return c0 + s * (c1 + s * (c2 + s * c3)), c1 + s * (2.0 * c2 + s * 3.0 * c3)


@kernel
def profile_speeds(header, pieces, t, out):
    """omega and omega_dot at times ``t`` (m,) [s] into ``out`` (2, m)."""
    for i in range(t.shape[0]):
        out[0, i], out[1, i] = profile_speed(header, pieces, t[i])
