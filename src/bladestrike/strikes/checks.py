"""Checks of a batch of strikes shared by the strike and sequence APIs: every value finite
and inside its range, the parameters as one (4, N) array (:data:`bladestrike.kernels.layouts`
STRIKE_* rows), and the window, tolerance and spectrum validated."""

import numpy as np

from .. import validation
from ..model.rotating import RotatingSolution
from .free_response import solution_spectrum


def checked_column(name, value, count, check):
    # Vectorised check: every value finite, and the extremes inside the allowed range.
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a scalar or a 1-d array")
    arr = np.broadcast_to(arr, (count,))
    if count:
        # min and max propagate NaN: two passes find any non-finite value too.
        low, high = float(arr.min()), float(arr.max())
        if not (np.isfinite(low) and np.isfinite(high)):
            check(name, float(arr[~np.isfinite(arr)][0]))
        check(name, low)
        check(name, high)
    return arr


def validate_strikes(solution, location, mass, restitution, particle_velocity, window, options,
                     peaks, allowed, searched=True):
    """The checks shared by the batch APIs: the strikes as a (4, N) array (the STRIKE_* rows
    of :mod:`bladestrike.kernels.layouts`), the window [s] and the modal spectrum.

    ``options`` is the call's :class:`~bladestrike.strikes.options.StrikeOptions` (its
    impact model bounds the mass and the restitution); ``peaks`` must be among
    ``allowed``; ``searched``: whether the window is searched (maxima, re-contacts), and so
    bounded by the peak search's work limit; otherwise it only has to be positive.
    """
    if not isinstance(solution, RotatingSolution):
        raise ValueError(f"solution must be a RotatingSolution, got {type(solution).__name__}")
    sizes = {np.size(v) for v in (location, mass, restitution, particle_velocity)} - {1}
    if len(sizes) > 1:
        raise ValueError(f"location, mass, restitution and particle_velocity have "
                         f"incompatible sizes {sorted(sizes)}")
    count = sizes.pop() if sizes else 1
    L = solution.beam.length
    impact = options.impact
    speed = validation.particle_velocity_bound(solution.beam)
    strikes = np.empty((4, count))
    strikes[0] = checked_column("location", location, count,
                                lambda nm, v: validation.in_range(nm, v, 0.0, L, "m"))
    strikes[1] = checked_column("mass", mass, count, lambda nm, v: validation.mass(
        nm, v, solution.beam, impact.max_mass_ratio))
    strikes[2] = checked_column("restitution", restitution, count,
                                lambda nm, v: validation.in_range(nm, v, impact.min_restitution,
                                                                  1.0))
    strikes[3] = checked_column("particle_velocity", particle_velocity, count,
                                lambda nm, v: validation.in_range(nm, v, -speed, speed, "m/s"))
    window = validation.window(window, float(solution.frequencies[-1]), solution.n) \
        if searched else validation.positive("window", window, "s")
    spec = solution_spectrum(solution, options.damping)
    for p in peaks:
        validation.choice("peaks", p, allowed)
    return strikes, window, spec
