"""The distributions of the random strike parameters: one class each, in one table.

A distribution is given in a scene as a number (constant) or a table with ``dist``:

    constant   value
    uniform    low, high
    normal     mean, std                      (unbounded: refused for bounded parameters)
    truncnormal mean, std, low, high          (normal restricted to [low, high])
    lognormal  median, sigma                  (log X ~ N(log median, sigma^2))
    beta       a, b, and optionally low, high (a beta(a, b) variable scaled to [low, high])
    empirical  values, weights (optional)     (discrete: values with probabilities ~ weights)

Each is a :class:`Distribution` subclass in :data:`DISTRIBUTIONS`, which
:func:`parse_distribution` dispatches on: a new distribution is one class and one entry.
A class gives its keys, its support, the hull of its draws, its sampling from a generator
and its inverse CDF (what the quasi-random samplers use, :mod:`bladestrike.scene.sampling`).
"""

import math
from dataclasses import dataclass

import numpy as np

from .. import validation

#: Largest |z| that numpy's Generator draws from a standard normal: its ziggurat returns
#: r + x in the tail, x = -log(1 - u) / r with u < 1 in steps of 2^-53 and
#: r = 3.6541528853610088, so |z| < r + 53 log(2) / r = 13.71. A lognormal therefore draws
#: from [median exp(-13.72 sigma), median exp(13.72 sigma)].
NORMAL_DRAW_LIMIT = 13.72

#: Smallest probability a sampler's point is mapped from: 2^-53, the spacing of doubles
#: below 1, so that 1 - U_MIN < 1. A normal's inverse CDF there is 8.1 standard deviations,
#: inside the :data:`NORMAL_DRAW_LIMIT` hull that the scene checks were made for.
U_MIN = 2.0**-53

#: Parameters that must be > 0 wherever a distribution has them.
_POSITIVE = ("std", "sigma", "median", "a", "b")


@dataclass(frozen=True)
class Distribution:
    """A validated distribution of one strike parameter (a subclass per name).

    Attributes
    ----------
    params : tuple of (str, object)
        Its parameters in the order of :attr:`keys` (empirical values and weights as
        tuples).
    name : str
        Its name in a scene (class attribute), one of :data:`DISTRIBUTIONS`.
    keys, optional : tuple of str
        Its parameters, and those of them that may be left out (class attributes).
    """

    params: tuple
    name = None
    keys = ()
    optional = ()

    @property
    def dist(self):
        """The distribution's name."""
        return self.name

    @property
    def p(self):
        """The parameters as a dict."""
        return dict(self.params)

    @property
    def is_constant(self):
        return False

    def support(self):
        """Closed hull (low, high) of the values the distribution can produce."""
        p = self.p
        return p["low"], p["high"]

    def draws(self):
        """Closed hull (low, high) of the values :meth:`sample` can return: the support,
        except where the draws are bounded although the support is not
        (:data:`NORMAL_DRAW_LIMIT`)."""
        return self.support()

    def sample(self, rng, size):
        """Draw ``size`` values from the generator ``rng``."""
        raise NotImplementedError

    def ppf(self, u):
        """Inverse CDF at probabilities ``u`` (array in [0, 1)): the values a sampler's
        points become. u is first kept inside [U_MIN, 1 - U_MIN], so that the unbounded
        distributions stay inside their :meth:`draws` hull."""
        return self._ppf(np.clip(u, U_MIN, 1.0 - U_MIN), self.p)

    def describe(self):
        """Short text, e.g. ``uniform(low=0, high=10)``."""
        args = ", ".join(f"{k}={_fmt(v)}" for k, v in self.params)
        return f"{self.name}({args})"

    @classmethod
    def complete(cls, key, p):
        """The parameters ``p`` (a dict of those given) with defaults filled in, after the
        checks of this distribution beyond each value's own (messages name ``key``)."""
        return p


class Constant(Distribution):
    name = "constant"
    keys = ("value",)

    @property
    def is_constant(self):
        return True

    def support(self):
        return self.p["value"], self.p["value"]

    def sample(self, rng, size):
        return np.full(size, self.p["value"])

    def _ppf(self, u, p):
        return np.full(u.shape, p["value"])

    def describe(self):
        return f"{self.p['value']:g}"


class _Bounded(Distribution):
    # A distribution on [low, high], low < high.
    @classmethod
    def complete(cls, key, p):
        if not p["low"] < p["high"]:
            raise ValueError(f"{key}: low must be < high, got low = {p['low']:g}, high = "
                             f"{p['high']:g}")
        return p


class Uniform(_Bounded):
    name = "uniform"
    keys = ("low", "high")

    def sample(self, rng, size):
        p = self.p
        return rng.uniform(p["low"], p["high"], size)

    def _ppf(self, u, p):
        return p["low"] + (p["high"] - p["low"]) * u


class Normal(Distribution):
    name = "normal"
    keys = ("mean", "std")

    def support(self):
        return -math.inf, math.inf

    def draws(self):
        p = self.p
        spread = NORMAL_DRAW_LIMIT * p["std"]
        return p["mean"] - spread, p["mean"] + spread

    def sample(self, rng, size):
        p = self.p
        return rng.normal(p["mean"], p["std"], size)

    def _ppf(self, u, p):
        from scipy import stats

        return stats.norm.ppf(u, p["mean"], p["std"])


class TruncNormal(_Bounded):
    name = "truncnormal"
    keys = ("mean", "std", "low", "high")

    def sample(self, rng, size):
        return self._ppf(rng.uniform(0.0, 1.0, size), self.p)

    def _ppf(self, u, p):
        from scipy import stats

        a = (p["low"] - p["mean"]) / p["std"]
        b = (p["high"] - p["mean"]) / p["std"]
        x = stats.truncnorm.ppf(u, a, b, loc=p["mean"], scale=p["std"])
        return np.clip(x, p["low"], p["high"])


class LogNormal(Distribution):
    name = "lognormal"
    keys = ("median", "sigma")

    def support(self):
        return 0.0, math.inf  # 0 excluded: X > 0 always

    def draws(self):
        p = self.p
        spread = NORMAL_DRAW_LIMIT * p["sigma"]
        if spread > 700.0:                     # math.exp overflows past 709.78
            return 0.0, math.inf
        return p["median"] * math.exp(-spread), p["median"] * math.exp(spread)

    def sample(self, rng, size):
        p = self.p
        return rng.lognormal(math.log(p["median"]), p["sigma"], size)

    def _ppf(self, u, p):
        from scipy import stats

        return p["median"] * np.exp(p["sigma"] * stats.norm.ppf(u))


class Beta(_Bounded):
    name = "beta"
    keys = ("a", "b", "low", "high")
    optional = ("low", "high")

    @classmethod
    def complete(cls, key, p):
        p.setdefault("low", 0.0)
        p.setdefault("high", 1.0)
        return super().complete(key, p)

    def sample(self, rng, size):
        p = self.p
        return p["low"] + (p["high"] - p["low"]) * rng.beta(p["a"], p["b"], size)

    def _ppf(self, u, p):
        from scipy import stats

        return p["low"] + (p["high"] - p["low"]) * stats.beta.ppf(u, p["a"], p["b"])


class Empirical(Distribution):
    name = "empirical"
    keys = ("values", "weights")
    optional = ("weights",)

    @classmethod
    def complete(cls, key, p):
        w = p.get("weights")
        if w is None:
            p["weights"] = (1.0,) * len(p["values"])
        elif len(w) != len(p["values"]) or min(w) < 0 or sum(w) <= 0:
            raise ValueError(f"{key}.weights must be {len(p['values'])} numbers >= 0 with a "
                             f"positive sum")
        return p

    def support(self):
        return min(self.p["values"]), max(self.p["values"])

    def sample(self, rng, size):
        p = self.p
        values = np.asarray(p["values"], dtype=float)
        w = np.asarray(p["weights"], dtype=float)
        return values[rng.choice(values.size, size=size, p=w / w.sum())]

    def _ppf(self, u, p):
        return discrete_ppf(p["values"], p["weights"], u)


#: Every distribution a scene may name, by name.
DISTRIBUTIONS = {cls.name: cls for cls in (Constant, Uniform, Normal, TruncNormal, LogNormal,
                                           Beta, Empirical)}


def discrete_ppf(values, weights, u):
    """Inverse CDF of the discrete distribution P(values[j]) = weights[j] / sum(weights):
    values[j] for the first j whose cumulative probability exceeds u."""
    values = np.asarray(values)
    cumulative = np.cumsum(np.asarray(weights, dtype=float))
    j = np.searchsorted(cumulative / cumulative[-1], u, side="right")
    return values[np.minimum(j, values.size - 1)]


def _fmt(v):
    if isinstance(v, tuple):
        return "[" + ", ".join(f"{x:g}" for x in v) + "]"
    return f"{v:g}"


def _given(key, cls, value):
    # The parameters given in the table ``value``, each checked on its own.
    validation.known_keys(key, value, ("dist",) + cls.keys)
    p = {}
    for name in cls.keys:
        if name not in value:
            if name in cls.optional:
                continue
            raise ValueError(f"{key}: dist = {cls.name!r} requires {name!r}")
        v = value[name]
        if name in ("values", "weights"):
            if not isinstance(v, list) or not v:
                raise ValueError(f"{key}.{name} must be a non-empty list of numbers")
            v = tuple(validation.finite(f"{key}.{name}", x) for x in v)
        else:
            v = validation.finite(f"{key}.{name}", v)
        p[name] = v
    return p


def parse_distribution(key, value, low, high, low_open=False, why="", cap=math.inf):
    """Build and validate a distribution given in a scene.

    Parameters
    ----------
    key : str
        Name used in messages, e.g. ``"[strikes].mass"``.
    value : number or dict
        A constant, or a table with ``dist`` and its parameters.
    low, high : float
        Physical range of the parameter; the distribution's support must lie inside.
    low_open : bool
        Whether ``low`` itself is excluded (mass > 0).
    why : str
        Appended to the message of a support outside the range: where the range comes from.
    cap : float
        Largest value accepted for a parameter whose physical range has no upper bound
        (``high`` inf) but whose arithmetic has: the distribution's draws
        (:meth:`Distribution.draws`: an unbounded lognormal's are bounded) must stay at
        or below it, and must be finite.

    Raises
    ------
    ValueError
        Naming ``key`` and the allowed range, for unknown names or keys, missing or
        invalid parameters, or a support that leaves the physical range.
    """
    if not isinstance(value, dict):
        value = {"dist": "constant", "value": value}
    cls = DISTRIBUTIONS[validation.choice(f"{key}.dist", value.get("dist"),
                                          tuple(DISTRIBUTIONS))]
    p = cls.complete(key, _given(key, cls, value))
    for name in _POSITIVE:
        if name in p and not p[name] > 0:
            raise ValueError(f"{key}.{name} must be > 0, got {p[name]:g}")
    d = cls(tuple((k, p[k]) for k in cls.keys if k in p))
    lo, hi = d.support()
    bad_low = lo <= low if low_open else lo < low
    # lognormal values are > 0 even though its hull starts at 0 (unless they underflow).
    if cls is LogNormal and low_open and low == 0.0:
        bad_low = not d.draws()[0] > 0.0
    if bad_low or hi > high:
        rng = f"{'(' if low_open else '['}{low:g}, {high:g}]"
        raise ValueError(f"{key}: {d.describe()} can produce values in [{lo:g}, {hi:g}], "
                         f"outside the allowed range {rng}{why}")
    bottom, top = d.draws()
    if not (math.isfinite(bottom) and math.isfinite(top)):
        raise ValueError(f"{key}: {d.describe()} can draw values in [{bottom:g}, {top:g}]; "
                         f"its draws must be finite")
    if not top <= cap:
        raise ValueError(f"{key}: {d.describe()} can draw values up to {top:g}, above the "
                         f"largest accepted, {cap:g}{why}")
    return d
