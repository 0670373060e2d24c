"""The seeded random streams of a campaign's strike parameters, and its samplers.

Randomness is drawn here, at the boundary: kernels only ever see arrays.

Streams: strike i belongs to block ``i // BLOCK``; block b draws from its own generator
``PCG64(SeedSequence(seed, spawn_key=(b,)))``, always a full block of every random
parameter in the fixed order of :data:`PARAMETERS`. The value of strike i therefore
depends only on the seed and i, never on the chunk size, the number of strikes asked
for, the thread count or a resume.

Samplers (``[strikes].sampler``, :data:`bladestrike.validation.SAMPLERS`):

    random   each parameter drawn from the block's generator (the default)
    sobol    the block is one scrambled Sobol' point set of BLOCK = 2^13 points
             (scipy.stats.qmc.Sobol, scrambled with the block's generator) in as many
             dimensions as the scene has random parameters, in the order of PARAMETERS
    lhs      the block is one Latin hypercube of BLOCK points (scipy.stats.qmc.LatinHypercube)

A point u in [0, 1)^d becomes the strike's parameters through each distribution's
inverse CDF (:meth:`Distribution.ppf`; the empirical one is discrete: value j where the
cumulative weight first exceeds u). The blocks are independent scrambles, so a campaign
of R blocks is R independent randomised-QMC estimates: their spread gives the
confidence intervals (:mod:`bladestrike.risk.statistics`). A flock's strike count is
placed the same way, one dimension per realization; its strikes' parameters, whose number varies
from one realization to the next, are drawn independently from the block's generator.

The distributions themselves are :mod:`bladestrike.scene.distributions`.
"""

import math
from dataclasses import dataclass

import numpy as np

from .. import validation
from .distributions import U_MIN, Distribution, discrete_ppf, parse_distribution

#: Strikes per random block (fixed: part of the definition of a campaign's rows).
BLOCK = 8192

#: Random strike parameters in stream order.
PARAMETERS = ("time", "location", "mass", "restitution", "omega")


def unit_points(sampler, dimensions, rng, size):
    """``size`` points in [0, 1)^dimensions of a sampler (``"sobol"``: a scrambled Sobol'
    point set, ``size`` a power of two; ``"lhs"``: a Latin hypercube), randomised by the
    generator ``rng``. Shape (size, dimensions)."""
    from scipy.stats import qmc

    if sampler == "sobol":
        return qmc.Sobol(dimensions, scramble=True, rng=rng).random_base2(
            int(size).bit_length() - 1)
    return qmc.LatinHypercube(dimensions, rng=rng).random(size)


def block_generator(seed, block):
    """The random generator of one block of strikes."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(block,))))


def draw(distributions, seed, start, stop, sampler="random"):
    """Strike parameters of strikes ``start .. stop - 1``.

    Parameters
    ----------
    distributions : dict
        Name (of :data:`PARAMETERS`) -> Distribution.
    seed : int
        Campaign seed (>= 0).
    start, stop : int
        Strike index range.
    sampler : str
        One of :data:`bladestrike.validation.SAMPLERS` (module docstring).

    Returns
    -------
    dict of ndarray
        One array of length ``stop - start`` per parameter.
    """
    out = {name: np.empty(stop - start) for name in PARAMETERS}
    for block in range(start // BLOCK, (stop - 1) // BLOCK + 1 if stop > start else 0):
        rng = block_generator(seed, block)
        b0 = block * BLOCK
        lo, hi = max(start, b0), min(stop, b0 + BLOCK)
        for name, values in _block_values(distributions, sampler, rng).items():
            out[name][lo - start:hi - start] = values[lo - b0:hi - b0]
    return out


def _block_values(distributions, sampler, rng):
    # Every parameter of one full block, in the order of PARAMETERS.
    random = [name for name in PARAMETERS if not distributions[name].is_constant]
    points = None if sampler == "random" or not random else \
        unit_points(sampler, len(random), rng, BLOCK)
    values = {}
    for name in PARAMETERS:
        d = distributions[name]
        if d.is_constant:
            values[name] = np.full(BLOCK, d.p["value"])
        elif points is None:
            values[name] = d.sample(rng, BLOCK)
        else:
            values[name] = d.ppf(points[:, random.index(name)])
    return values


#: Largest number of strikes in one realization of a flock.
MAX_FLOCK = 1000
#: Largest mean of a Poisson strike count (P(N > MAX_FLOCK) < 1e-300 below it).
MAX_POISSON_MEAN = 100.0


@dataclass(frozen=True)
class Flock:
    """Several strikes per realization: how many, and when in the window.

    Attributes
    ----------
    count : tuple
        ("constant", k), ("poisson", mean) or ("empirical", values, weights): the number
        of strikes of a realization (integers in [0, MAX_FLOCK]).
    arrival : Distribution
        Arrival time of each strike after the realization's start [s], inside the window;
        the strikes of a realization are sorted by arrival. A Poisson count with uniform
        arrivals is a Poisson process over the arrival interval.
    """

    count: tuple
    arrival: Distribution

    def describe(self):
        kind = self.count[0]
        if kind == "constant":
            text = f"{self.count[1]}"
        elif kind == "poisson":
            text = f"poisson(mean={self.count[1]:g})"
        else:
            text = f"empirical(values={list(self.count[1])}, weights={list(self.count[2])})"
        return {"count": text, "arrival": self.arrival.describe()}

    def sample_counts(self, rng, size, sampler="random"):
        """``size`` strike counts (int64) drawn from ``rng``, or for a quasi-random
        ``sampler`` placed by its points through the count's inverse CDF."""
        kind = self.count[0]
        if kind == "constant":
            return np.full(size, self.count[1], dtype=np.int64)
        if sampler != "random":
            from scipy.stats import poisson

            u = np.clip(unit_points(sampler, 1, rng, size)[:, 0], U_MIN, 1.0 - U_MIN)
            if kind == "poisson":
                n = poisson.ppf(u, self.count[1])
                return np.minimum(n, MAX_FLOCK).astype(np.int64)
            return discrete_ppf(self.count[1], self.count[2], u).astype(np.int64)
        if kind == "poisson":
            return np.minimum(rng.poisson(self.count[1], size), MAX_FLOCK).astype(np.int64)
        values = np.asarray(self.count[1], dtype=np.int64)
        w = np.asarray(self.count[2], dtype=float)
        return values[rng.choice(values.size, size=size, p=w / w.sum())]


def _count_value(key, value):
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_FLOCK:
        raise ValueError(f"{key} must be an integer in [0, {MAX_FLOCK}], got {value!r}")
    return value


def parse_flock(table, window):
    """Validate a scene's [flock] table (keys ``count``, ``arrival``) for a window [s]."""
    validation.known_keys("[flock]", table, ("count", "arrival"))
    for key in ("count", "arrival"):
        if key not in table:
            raise ValueError(f"[flock].{key} is required")
    value = table["count"]
    if not isinstance(value, dict):
        count = ("constant", _count_value("[flock].count", value))
    else:
        dist = validation.choice("[flock].count.dist", value.get("dist"),
                                 ("constant", "poisson", "empirical"))
        keys = {"constant": ("value",), "poisson": ("mean",),
                "empirical": ("values", "weights")}[dist]
        validation.known_keys("[flock].count", value, ("dist",) + keys)
        if dist == "constant":
            count = ("constant", _count_value("[flock].count.value", value.get("value")))
        elif dist == "poisson":
            mean = validation.finite("[flock].count.mean", value.get("mean", math.nan)) \
                if "mean" in value else None
            if mean is None or not 0.0 < mean <= MAX_POISSON_MEAN:
                raise ValueError(f"[flock].count.mean must be in (0, {MAX_POISSON_MEAN:g}], "
                                 f"got {value.get('mean')!r}")
            count = ("poisson", mean)
        else:
            values = value.get("values")
            if not isinstance(values, list) or not values:
                raise ValueError("[flock].count.values must be a non-empty list of integers")
            values = tuple(_count_value("[flock].count.values", v) for v in values)
            weights = value.get("weights", [1.0] * len(values))
            if not isinstance(weights, list) or len(weights) != len(values):
                raise ValueError(f"[flock].count.weights must be {len(values)} numbers >= 0 "
                                 f"with a positive sum")
            weights = tuple(validation.finite("[flock].count.weights", w) for w in weights)
            if min(weights) < 0 or sum(weights) <= 0:
                raise ValueError(f"[flock].count.weights must be {len(values)} numbers >= 0 "
                                 f"with a positive sum")
            count = ("empirical", values, weights)
    arrival = parse_distribution("[flock].arrival", table["arrival"], 0.0, window)
    if arrival.support()[1] >= window:
        raise ValueError(f"[flock].arrival: {arrival.describe()} can produce values up to "
                         f"{arrival.support()[1]:g}, not inside the window [0, {window:g}) s")
    return Flock(count, arrival)


#: Per-strike parameters of a flock, in stream order.
FLOCK_PARAMETERS = ("arrival", "location", "mass", "restitution")


def draw_flock(flock, distributions, seed, start, stop, sampler="random"):
    """Strikes of realizations ``start .. stop - 1`` of a flock campaign.

    Block b of realizations draws from ``PCG64(SeedSequence(seed, spawn_key=(b, 1)))``
    (independent of the realizations' own stream): the counts of the whole block, then
    arrival, location, mass and restitution of all its strikes, in that order. A
    realization's strikes therefore depend only on the seed and its index. A quasi-random
    ``sampler`` places the counts (module docstring); the strikes are drawn as before.

    Returns
    -------
    starts : ndarray of int64, shape (stop - start + 1,)
        Realization r's strikes are the entries starts[r] .. starts[r + 1] - 1.
    strikes : dict of ndarray
        ``arrival, location, mass, restitution`` per strike, sorted by arrival within
        each realization.
    """
    counts = []
    parts = {name: [] for name in FLOCK_PARAMETERS}
    for block in range(start // BLOCK, (stop - 1) // BLOCK + 1 if stop > start else 0):
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
            seed, spawn_key=(block, 1))))
        b0 = block * BLOCK
        n = flock.sample_counts(rng, BLOCK, sampler)
        total = int(n.sum())
        values = {"arrival": flock.arrival.sample(rng, total)}
        for name in FLOCK_PARAMETERS[1:]:
            d = distributions[name]
            values[name] = np.full(total, d.p["value"]) if d.is_constant else d.sample(rng, total)
        offsets = np.concatenate([[0], np.cumsum(n)])
        lo, hi = max(start, b0) - b0, min(stop, b0 + BLOCK) - b0
        sel = slice(offsets[lo], offsets[hi])
        owner = np.repeat(np.arange(lo, hi), n[lo:hi])
        order = np.lexsort((values["arrival"][sel], owner))
        counts.append(n[lo:hi])
        for name in FLOCK_PARAMETERS:
            parts[name].append(values[name][sel][order])
    counts = np.concatenate(counts) if counts else np.zeros(0, dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return starts, {name: (np.concatenate(v) if v else np.zeros(0)) for name, v in parts.items()}
