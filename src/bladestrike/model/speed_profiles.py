"""Hub-speed profiles omega(t): validated, evaluated by one kernel, with their breakpoints.

A scene's ``[rotor].omega`` is a number (a constant speed, as before), a distribution, or a
profile table (:func:`parse_profile`):

    { profile = "spin-up", final = W, duration = T }
        omega(t) = (W / T) (t - T / (2 pi) sin(2 pi t / T)) for t < T, W after
        (Kane, Ryan & Banerjee, J. Guidance 10 (1987) 139); C2: omega_dot and omega_ddot
        vanish at both ends
    { profile = "ramp", t = [t0, t1, ...], omega = [w0, w1, ...] }
        piecewise linear through the points (omega_dot jumps at the knots)
    { profile = "table", t = [...], omega = [...] }
        monotone piecewise cubic Hermite (PCHIP, Fritsch & Carlson, SIAM J. Numer. Anal.
        17 (1980) 238, with the slopes of scipy's PchipInterpolator): C1, and on each
        interval between knots monotone and inside the range of its two end values, so
        non-negative knots give a non-negative speed

Knots: t0 = 0 (the beam is at rest in the rotating frame at t = 0), strictly increasing,
finite; speeds finite and >= 0. After the last knot the speed holds its last value. The
beam's own speed limit (gamma = omega T <= MAX_GAMMA) is checked where the beam is known
(:func:`bladestrike.model.speed_profiles.check_profile`).

Arrays: :attr:`SpeedProfile.header` (PROFILE_SIZE,) and :attr:`SpeedProfile.pieces`
(m, 5), as read by :func:`bladestrike.kernels.speed_profiles.profile_speed`.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from .. import validation
from ..kernels import layouts
from ..kernels.speed_profiles import profile_speeds
from .rotating import critical_speed

#: Profile kinds of a scene's ``[rotor].omega = { profile = ... }``.
PROFILES = ("spin-up", "ramp", "table")
_KEYS = {"spin-up": ("final", "duration"), "ramp": ("t", "omega"), "table": ("t", "omega")}


@dataclass(frozen=True)
class SpeedProfile:
    """A validated hub-speed profile (build it with :func:`spin_up`, :func:`ramp`,
    :func:`table` or :func:`parse_profile`).

    Attributes
    ----------
    kind : {"spin-up", "ramp", "table"}
    knots : tuple of float
        Knot times [s] (spin-up: 0 and its duration).
    speeds : tuple of float
        Speeds at the knots [rad/s] (spin-up: 0 and its final speed).
    header : ndarray, shape (PROFILE_SIZE,)
    pieces : ndarray, shape (m, 5)
        The kernel arrays (module docstring of :mod:`bladestrike.kernels.speed_profiles`).
    """

    kind: str
    knots: tuple
    speeds: tuple
    header: np.ndarray = field(compare=False, repr=False)
    pieces: np.ndarray = field(compare=False, repr=False)

    @property
    def is_constant(self):
        """Whether the speed never changes: such a profile is a constant speed."""
        return min(self.speeds) == max(self.speeds)

    @property
    def final(self):
        """Speed after the last knot [rad/s]."""
        return self.speeds[-1]

    def speed(self, t):
        """omega(t) [rad/s] and omega_dot(t) [rad/s^2] at times ``t`` [s] (>= 0).

        Returns
        -------
        ndarray, shape (2,) + shape of t
        """
        t = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(t)) or np.any(t < 0.0):
            raise ValueError("t must be finite times >= 0 [s]")
        out = np.empty((2, t.size))
        profile_speeds(self.header, self.pieces, np.ascontiguousarray(t.ravel()), out)
        return out.reshape((2,) + t.shape)

    @property
    def breakpoints(self):
        """Piece starts [s], shape (m,): where omega_dot (ramp) or a higher derivative may
        jump; an integrator step never crosses one."""
        return self.pieces[:, 0].copy()

    def speed_range(self, t_end):
        """(lowest, highest) speed over [0, t_end] [rad/s]: every piece is monotone, so the
        extremes are at knots or at t_end."""
        inside = [w for t, w in zip(self.knots, self.speeds) if t <= t_end]
        inside.append(float(self.speed(t_end)[0]))
        return min(inside), max(inside)

    def max_rate(self):
        """Largest |omega_dot| over all t [rad/s^2] (spin-up: 2 W / T; pieces: the largest
        |derivative| of each cubic at its ends and its vertex)."""
        rate = 0.0
        if self.kind == "spin-up":
            rate = 2.0 * self.final / self.knots[1]
        ends = np.append(self.pieces[1:, 0], self.pieces[-1, 0])
        for (t0, _, c1, c2, c3), t1 in zip(self.pieces, ends):
            h = t1 - t0
            points = [0.0, h] + ([-c2 / (3.0 * c3)] if c3 != 0.0 else [])
            rate = max(rate, *(abs(c1 + s * (2.0 * c2 + 3.0 * c3 * s))
                               for s in points if 0.0 <= s <= h))
        return rate

    def first_time_at(self, speed, t_end):
        """Earliest t in [0, t_end] [s] with omega(t) >= ``speed`` [rad/s], or None.

        Every piece is monotone (module docstring): the first piece whose larger end
        reaches the speed holds the crossing, found by bisection to round-off in t.
        """
        starts = list(self.knots) + [math.inf]
        for t0, t1 in zip(starts[:-1], starts[1:]):
            if t0 > t_end:
                return None
            t1 = min(t1, t_end)
            w0, w1 = self.speed([t0, t1])[0]
            if w0 >= speed:
                return t0
            if w1 >= speed:
                lo, hi = t0, t1
                while hi - lo > 4 * np.spacing(hi):
                    mid = 0.5 * (lo + hi)
                    if self.speed(mid)[0] >= speed:
                        hi = mid
                    else:
                        lo = mid
                return hi
        return None

    def describe(self):
        """The profile in words, for messages and tables."""
        if self.kind == "spin-up":
            return f"spin-up to {self.final:g} rad/s in {self.knots[1]:g} s"
        points = ", ".join(f"({t:g} s, {w:g} rad/s)" for t, w in zip(self.knots, self.speeds))
        return f"{self.kind} through {points}"


def _make(kind, knots, speeds, code, pieces):
    pieces = np.ascontiguousarray(pieces, dtype=float)
    header = np.zeros(layouts.PROFILE_SIZE)
    header[layouts.PROFILE_CODE] = code
    if code == layouts.PROFILE_SPIN_UP:
        header[layouts.PROFILE_FINAL] = speeds[-1]
        header[layouts.PROFILE_DURATION] = knots[-1]
    for a in (header, pieces):
        a.setflags(write=False)
    return SpeedProfile(kind, tuple(knots), tuple(speeds), header, pieces)


def spin_up(final, duration, name="omega"):
    """The Kane-Ryan-Banerjee spin-up from rest to ``final`` [rad/s] (>= 0) in
    ``duration`` [s] (> 0); errors name ``name.final`` and ``name.duration``."""
    final = validation.non_negative(f"{name}.final", final, "rad/s")
    duration = validation.positive(f"{name}.duration", duration, "s")
    return _make("spin-up", (0.0, duration), (0.0, final), layouts.PROFILE_SPIN_UP,
                 [[duration, final, 0.0, 0.0, 0.0]])


def _points(name, t, omega):
    # Validated knots and speeds (module docstring); messages name the key and the index.
    lists = []
    for key, values in (("t", t), ("omega", omega)):
        if not isinstance(values, (list, tuple, np.ndarray)) or len(values) < 2:
            raise ValueError(f"{name}.{key} must be a list of at least 2 numbers")
        lists.append([validation.finite(f"{name}.{key}[{k}]", v) for k, v in enumerate(values)])
    t, omega = lists
    if len(t) != len(omega):
        raise ValueError(f"{name}.t and {name}.omega must have the same length, got "
                         f"{len(t)} and {len(omega)}")
    if t[0] != 0.0:
        raise ValueError(f"{name}.t[0] must be 0 [s] (the beam is at rest in the rotating "
                         f"frame at t = 0), got {t[0]!r}")
    for k in range(1, len(t)):
        if not t[k] > t[k - 1]:
            raise ValueError(f"{name}.t must be strictly increasing [s], got t[{k}] = "
                             f"{t[k]!r} after t[{k - 1}] = {t[k - 1]!r}")
    for k, w in enumerate(omega):
        validation.non_negative(f"{name}.omega[{k}]", w, "rad/s")
    return np.array(t), np.array(omega)


def _hold(t, omega):
    # The final piece: the last speed held for ever.
    return [t[-1], omega[-1], 0.0, 0.0, 0.0]


def ramp(t, omega, name="omega"):
    """Piecewise linear speed through the knots ``t`` [s] and ``omega`` [rad/s]."""
    t, omega = _points(name, t, omega)
    slope = np.diff(omega) / np.diff(t)
    pieces = [[t[k], omega[k], slope[k], 0.0, 0.0] for k in range(t.size - 1)]
    return _make("ramp", t.tolist(), omega.tolist(), layouts.PROFILE_PIECEWISE,
                 pieces + [_hold(t, omega)])


def pchip_slopes(t, y):
    """Slopes of the monotone cubic Hermite interpolant at the knots (those of scipy's
    PchipInterpolator: weighted harmonic means inside, the three-point shape-preserving
    formula at the ends; two knots: the chord)."""
    h = np.diff(t)
    delta = np.diff(y) / h
    d = np.empty_like(y)
    if y.size == 2:
        d[:] = delta[0]
        return d
    for k in range(1, y.size - 1):
        if delta[k - 1] * delta[k] <= 0.0:
            d[k] = 0.0
        else:
            w1 = 2.0 * h[k] + h[k - 1]
            w2 = h[k] + 2.0 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k])
    for end, (h0, h1, d0, d1) in ((0, (h[0], h[1], delta[0], delta[1])),
                                  (-1, (h[-1], h[-2], delta[-1], delta[-2]))):
        slope = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
        if np.sign(slope) != np.sign(d0):
            slope = 0.0
        elif np.sign(d0) != np.sign(d1) and abs(slope) > abs(3.0 * d0):
            slope = 3.0 * d0
        d[end] = slope
    return d


def table(t, omega, name="omega"):
    """PCHIP speed through the knots ``t`` [s] and ``omega`` [rad/s] (module docstring)."""
    t, omega = _points(name, t, omega)
    d = pchip_slopes(t, omega)
    pieces = []
    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        delta = (omega[k + 1] - omega[k]) / h
        pieces.append([t[k], omega[k], d[k], (3.0 * delta - 2.0 * d[k] - d[k + 1]) / h,
                       (d[k] + d[k + 1] - 2.0 * delta) / h**2])
    return _make("table", t.tolist(), omega.tolist(), layouts.PROFILE_PIECEWISE,
                 pieces + [_hold(t, omega)])


_BUILDERS = {"spin-up": lambda v, key: spin_up(v["final"], v["duration"], key),
             "ramp": lambda v, key: ramp(v["t"], v["omega"], key),
             "table": lambda v, key: table(v["t"], v["omega"], key)}


def parse_profile(key, value):
    """The :class:`SpeedProfile` of a scene table ``{ profile = ..., ... }``.

    Parameters
    ----------
    key : str
        Name used in messages (``"[rotor].omega"``).
    value : dict
        The table, with ``profile`` one of :data:`PROFILES` and its keys.
    """
    kind = validation.choice(f"{key}.profile", value.get("profile"), PROFILES)
    validation.known_keys(key, value, ("profile",) + _KEYS[kind])
    for k in _KEYS[kind]:
        if k not in value:
            raise ValueError(f"{key}: profile = {kind!r} requires {k!r}")
    return _BUILDERS[kind](value, key)


def check_profile(beam, n, direction, profile, t_end, name="omega"):
    """Refuse a profile that the model cannot follow over [0, t_end] [s].

    Raises
    ------
    ValueError
        When the speed leaves [0, MAX_GAMMA / T] (:func:`bladestrike.validation.hub_speed`)
        or reaches the critical speed at which K(omega) stops being positive definite
        (:func:`bladestrike.model.rotating.critical_speed`): the message names the first time
        and the speed.
    """
    if not isinstance(profile, SpeedProfile):
        raise ValueError(f"{name} must be a SpeedProfile, got {type(profile).__name__}")
    high = profile.speed_range(t_end)[1]
    if not high <= validation.MAX_GAMMA / beam.time_scale:
        when = profile.first_time_at(validation.MAX_GAMMA / beam.time_scale, t_end)
        raise ValueError(f"{name}: the profile ({profile.describe()}) reaches "
                         f"{high:.6g} rad/s by t = {t_end:g} s, first above the beam's "
                         f"largest speed {validation.MAX_GAMMA / beam.time_scale:.6g} rad/s "
                         f"(gamma = omega T <= {validation.MAX_GAMMA:g}) at t = {when:.6g} s")
    critical = critical_speed(beam, n, direction)
    if high >= critical:
        when = profile.first_time_at(critical, t_end)
        raise ValueError(
            f"{name}: the stiffness matrix K(omega) is not positive definite from t = "
            f"{when:.6g} s, where the profile ({profile.describe()}) reaches omega = "
            f"{critical:.6g} rad/s ({direction}, hub_radius = {beam.hub_radius:g} m): the "
            f"linear model is unstable there; keep the speed below {critical:.6g} rad/s "
            f"until t = {t_end:g} s (the last strike's window)")
