"""Legal values of every option and the range checks applied before any kernel runs.

A refused value raises :class:`ValueError` whose message names the parameter and its
allowed range; the command line turns that into exit status 2.
"""

import contextlib
import math
import numbers

import numpy as np

#: Bending directions: ``chordwise`` is in the plane of rotation (the paper's case),
#: ``flapwise`` is out of it and has no ``-omega^2 M`` softening term.
DIRECTIONS = ("chordwise", "flapwise")

#: Impact models (:mod:`bladestrike.impact_model`): the paper's rigid restitution impact,
#: a contact spring and dashpot, a soft-body force pulse.
IMPACT_MODELS = ("restitution", "contact", "pulse")

#: Force-pulse shapes of the pulse model. The default is
#: the half-sine: a smooth pulse's force spectrum falls like 1/Omega^2 and the rectangle's
#: only like 1/Omega, so the root moment (which weighs high modes most) of a rectangular
#: pulse converges slowly in the number of modes (docs/impact-models.md).
PULSE_SHAPES = ("rect", "half-sine")
DEFAULT_PULSE_SHAPE = "half-sine"

#: Smallest coefficient of restitution the contact model accepts: a dashpot ending its
#: contact when the force vanishes reaches e -> 0 only as the damping ratio -> infinity
#: (e ~ 1 / (4 zeta^2)); e = 1e-3 needs zeta ~ 16.
CONTACT_MIN_RESTITUTION = 1e-3

#: Default substitute-bird density [kg/m^3] and length-to-diameter ratio of the pulse
#: model's projectile (gelatine with 10 % porosity, a cylinder twice as long as it is wide,
#: as reviewed by Heimbs, Computers & Structures 89 (2011) 2093-2112).
BIRD_DENSITY = 950.0
BIRD_ASPECT = 2.0

#: Default contact stiffness k_c [N/m] of the contact model: a 0.1 kg particle then stays
#: in contact for about 2.6 ms at the paper's tip (e = 1), and 40 and 80 modes agree to
#: 3e-4 in impulse and maxima (docs/impact-models.md).
DEFAULT_CONTACT_STIFFNESS = 1e5

#: Largest number of modes accepted. The eigenfunctions stay accurate far beyond it;
#: the cap keeps quadrature and peak-search cost bounded.
MAX_MODES = 200

#: Peak-search relative tolerance range. Below 1e-12 the bound is dominated by the
#: rounding of the modal sum itself and cannot be certified.
PEAK_RTOL_RANGE = (1e-12, 1e-1)

#: Default linear-validity limit: a strike whose maximum tip deflection exceeds this
#: fraction of L is flagged. (The paper, discussing its Fig. 2, warns that the tip
#: deflection at omega = 10 rad/s may exceed the valid limit of the linear model; the
#: 10 % figure is this project's choice.)
DEFAULT_LINEAR_LIMIT = 0.1


def _as_float(name, value):
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def finite(name, value):
    """Return ``value`` as float; refuse NaN and inf."""
    return _as_float(name, value)


def positive(name, value, unit=""):
    """Return ``value`` as float; it must be finite and > 0."""
    value = _as_float(name, value)
    if not value > 0.0:
        raise ValueError(f"{name} must be > 0{_unit(unit)} (finite), got {value!r}")
    return value


def non_negative(name, value, unit=""):
    """Return ``value`` as float; it must be finite and >= 0."""
    value = _as_float(name, value)
    if not value >= 0.0:
        raise ValueError(f"{name} must be >= 0{_unit(unit)} (finite), got {value!r}")
    return value


def in_range(name, value, low, high, unit=""):
    """Return ``value`` as float; it must lie in the closed interval [low, high]."""
    value = _as_float(name, value)
    if not low <= value <= high:
        raise ValueError(f"{name} must be in [{low:g}, {high:g}]{_unit(unit)}, got {value!r}")
    return value


def mode_count(value):
    """Return the number of modes as int in [1, MAX_MODES]."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, np.integer)):
        raise ValueError(f"modes must be an integer in [1, {MAX_MODES}], got {value!r}")
    if not 1 <= int(value) <= MAX_MODES:
        raise ValueError(f"modes must be an integer in [1, {MAX_MODES}], got {value!r}")
    return int(value)


def choice(name, value, legal):
    """Return ``value`` if it is one of ``legal``."""
    if value not in legal:
        raise ValueError(f"{name} must be one of {', '.join(legal)}; got {value!r}")
    return value


def peak_rtol(value):
    """Return the peak-search relative tolerance, within PEAK_RTOL_RANGE."""
    return in_range("peak_rtol", value, *PEAK_RTOL_RANGE)


def linear_limit(value):
    """Return the linear-validity limit, a fraction of L in (0, 1]."""
    try:
        number = _as_float("linear_limit", value)
    except ValueError:
        number = math.nan
    if not 0.0 < number <= 1.0:
        raise ValueError(f"linear_limit must be in (0, 1] (a fraction of the beam length), "
                         f"got {value!r}")
    return number


def _unit(unit):
    return f" [{unit}]" if unit else ""


def known_keys(section, table, allowed):
    """Refuse keys of a scene-file table that are not in ``allowed``.

    Parameters
    ----------
    section : str
        Name of the table, used in the message (e.g. ``"[beam]"``).
    table : dict
    allowed : iterable of str
    """
    if not isinstance(table, dict):
        raise ValueError(f"{section} must be a table, got {type(table).__name__}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ValueError(f"unknown key {section}.{unknown[0]}; allowed keys: "
                         f"{', '.join(sorted(allowed))}")
    return table


@contextlib.contextmanager
def section(name):
    """Re-raise a ValueError from the block with the scene section prefixed to its key.

    The range checks start their messages with the parameter name (``length must be ...``);
    inside ``with section("[beam]")`` that becomes ``[beam].length must be ...``.
    """
    try:
        yield
    except ValueError as exc:
        text = str(exc)
        raise ValueError(text if text.startswith("[") else f"{name}.{text}") from None


#: Largest modal damping ratio accepted: the closed forms are those of underdamped modes.
MAX_DAMPING = 0.99


def damping(value, n):
    """Modal damping ratios zeta_k as an array of shape (n,), each in [0, MAX_DAMPING].

    ``value`` is one ratio for every mode or a sequence of n ratios (mode 1 first).
    """
    arr = np.asarray(value, dtype=float) if not isinstance(value, (str, bool)) else None
    if arr is None or arr.ndim > 1 or (arr.ndim == 1 and arr.size != n):
        raise ValueError(f"damping must be one ratio or a list of {n} ratios (one per mode), "
                         f"each in [0, {MAX_DAMPING:g}], got {value!r}")
    arr = np.broadcast_to(arr, (n,)).copy()
    bad = ~(np.isfinite(arr) & (arr >= 0.0) & (arr <= MAX_DAMPING))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"damping of mode {k + 1} must be in [0, {MAX_DAMPING:g}] (a modal "
                         f"damping ratio), got {float(arr[k])!r}")
    return arr
