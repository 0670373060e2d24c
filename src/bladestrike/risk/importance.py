"""Cross-entropy importance sampling with a defensive mixture of normals.

The density (Rubinstein & Kroese, The Cross-Entropy Method, 2004, with the defensive
mixture of Hesterberg, Technometrics 37 (1995) 185-194):

    q(z) = alpha phi(z) + (1 - alpha) sum_k pi_k N(z; mu_k, diag(s_k^2)),    alpha = 0.1,

phi the standard normal density in d dimensions, and at most two components with their
own means and spreads (0.75 <= s_ki <= 1). The defensive part bounds the likelihood ratio,
w = phi / q <= 1 / alpha, so the estimator's variance is at most P / alpha whatever the
components: a region of the event that they miss can make the estimate noisy, never
infinite in variance. The spreads follow a region that is narrow in some input (the tip
region of docs/risk.md is 0.14 wide in z_location); they stay above 1 / sqrt(2) because
where the event's region runs on to infinity (heavier birds always fail there),
int phi^2 / N(mu, s^2) is finite only for s^2 > 1/2: narrower spreads made the weights of
the region's far side heavy-tailed, the estimates' error skewed and their own cov too small
where they were low (measured there with a bound of 0.1: 31 of 40 intervals held the truth;
with 0.75, 38 of 40 and 75 of 80).

Stages: N points from the current q; the stage's level is the min of VALUE and the (1 - rho)
quantile of the outputs (rho = 0.1); the points at or above it, weighted by w, give the next
components (the last stage's, whose level is VALUE, the estimate's) by weighted
expectation-maximisation of a mixture of diagonal normals (the cross-entropy update of that
family). Two components are kept where the elite points form two groups: EM from the two
elite points farthest apart, kept if the means end at least :data:`SEPARATION` apart and
each carries at least :data:`LEAST_WEIGHT` of the weight; else one, the weighted mean and
spread. So a second failure region is followed as long as the stages' elite points hold
it; a region that none of them reaches is not. A union of conditions (a series system,
``"A>a|B>b"``) has each condition searched on its own, so that one region whose margin is
nearer at the first stages does not hide the other, and the estimate is drawn from the
mixture of all their components (docs/risk.md shows a scene with two regions).

Estimate, in two stages: once the level is VALUE, a first batch of N points from the last q
gives the terms t = 1[y > VALUE] w and their cov c0 = std(t) / (sqrt(N) mean(t)); the total
number of points is then fixed, n = max(N, ceil(N (c0 / target)^2)) (capped by
``max_strikes``), and drawn in batches of N. P = mean(t) over the n points,
cov = std(t) / (sqrt(n) P), the 95 % interval P (1 -+ 1.96 cov) (normal: the terms are
independent and bounded by 1 / alpha). n depends on the first batch only, not on the
interval that the others give.
"""

import math

import numpy as np
from scipy.special import logsumexp

from .statistics import normal_interval

#: Weight of the standard normal in the mixture (Hesterberg 1995).
DEFENSIVE = 0.1
#: Elite fraction of a stage.
RHO = 0.1
#: Two components are kept if their means are at least this far apart [standard units]
#: and each has at least this share of the elite weight.
SEPARATION = 3.0
LEAST_WEIGHT = 0.05
#: Bounds of a component's spread in each input [standard units] (module docstring).
LEAST_SPREAD = 0.75
MOST_SPREAD = 1.0
EM_ITERATIONS = 50
MAX_STAGES = 30
INTERVAL = "normal"


def _log_normal_ratio(z, means, sds):
    # log N(z; mu_k, diag(s_k^2)) - log phi(z) for every point and component: (n, K).
    u = (z[:, None, :] - means[None]) / sds[None]
    return (-np.log(sds).sum(axis=1)[None]
            - 0.5 * (u * u).sum(axis=2) + 0.5 * (z * z).sum(axis=1)[:, None])


class Mixture:
    """q(z) of the module docstring: ``means`` and ``sds`` (K, d) and ``weights`` (K,) of
    the components, the defensive standard normal added."""

    def __init__(self, means, weights, sds=None):
        self.means = np.atleast_2d(np.asarray(means, dtype=float))
        self.weights = np.asarray(weights, dtype=float)
        self.sds = np.ones_like(self.means) if sds is None else \
            np.atleast_2d(np.asarray(sds, dtype=float))

    def sample(self, rng, n):
        """n points from q: a component per point (0: the standard normal), then its
        normal draw."""
        p = np.concatenate([[DEFENSIVE], (1.0 - DEFENSIVE) * self.weights])
        which = rng.choice(p.size, size=n, p=p / p.sum())
        d = self.means.shape[1]
        shift = np.vstack([np.zeros(d), self.means])[which]
        spread = np.vstack([np.ones(d), self.sds])[which]
        return shift + spread * rng.standard_normal((n, d))

    def ratio(self, z):
        """w = phi(z) / q(z)."""
        log_q = np.logaddexp(math.log(DEFENSIVE), math.log1p(-DEFENSIVE)
                             + logsumexp(_log_normal_ratio(z, self.means, self.sds),
                                         b=self.weights, axis=1))
        return np.exp(-log_q)

    def describe(self):
        return {"shifts": self.means.tolist(), "spreads": self.sds.tolist(),
                "weights": self.weights.tolist(), "defensive": DEFENSIVE}


def _spread(z, w, mean):
    # Weighted standard deviation of each input about ``mean``, within the bounds.
    sd = np.sqrt((w[:, None] * (z - mean) ** 2).sum(axis=0) / w.sum())
    return np.clip(sd, LEAST_SPREAD, MOST_SPREAD)


def _em(z, w, means):
    # Weighted EM of a mixture of diagonal normals from the starting means (K, d).
    pi = np.full(len(means), 1.0 / len(means))
    sds = np.ones_like(means)
    for _ in range(EM_ITERATIONS):
        log_r = _log_normal_ratio(z, means, sds) + np.log(pi)
        r = np.exp(log_r - logsumexp(log_r, axis=1, keepdims=True)) * w[:, None]
        mass = r.sum(axis=0)
        if np.any(mass <= 0.0):
            return means, sds, pi
        means = (r.T @ z) / mass[:, None]
        sds = np.array([_spread(z, r[:, k], means[k]) for k in range(len(means))])
        pi = mass / mass.sum()
    return means, sds, pi


def fit_shifts(z, w):
    """The next components from the elite points ``z`` (n, d) weighted by ``w`` (module
    docstring): a Mixture of one or two normals."""
    mean = (w[:, None] * z).sum(axis=0) / w.sum()
    if len(z) >= 4:
        first = z[np.argmax(((z - mean) ** 2).sum(axis=1))]
        second = z[np.argmax(((z - first) ** 2).sum(axis=1))]
        means, sds, pi = _em(z, w, np.vstack([first, second]))
        if np.linalg.norm(means[0] - means[1]) >= SEPARATION and pi.min() >= LEAST_WEIGHT:
            return Mixture(means, pi, sds)
    return Mixture(mean, [1.0], _spread(z, w, mean))


def _planned_points(first, size, used, max_strikes, target_cov):
    # The points of the estimate that the target needs and those planned (capped by the
    # strikes left), fixed from its first batch's terms (module docstring).
    p = first.mean()
    left = size * max(1, (size + max(0, max_strikes - used)) // size)
    if p <= 0.0:
        return left, left
    c0 = first.std(ddof=1) / (math.sqrt(first.size) * p)
    wanted = max(size, math.ceil(size * (c0 / target_cov) ** 2))
    return wanted, min(wanted, left)


def _search(model, part, value, rng, size, max_strikes, levels):
    # The cross-entropy stages for one limit state (``part``: None for the model's output,
    # k for the margin of a union's k-th condition, its event > 0): the last density and
    # the last stage's own estimate of that part's probability.
    q = Mixture(np.zeros((1, model.d)), [1.0])
    for _ in range(MAX_STAGES):
        z = q.sample(rng, size)
        y = model(z, level=len(levels))
        if part is not None:
            y = model.margins[part]
        level = min(value, float(np.quantile(y, 1.0 - RHO)))
        levels.append({"threshold": level, "condition": part or 0, **q.describe()})
        hit = y >= level
        if level >= value:
            # The last density fitted at the event itself (the cross-entropy optimum of
            # the family for the event, not for the level below it).
            found = float(np.mean((y > value) * q.ratio(z)))
            return (fit_shifts(z[hit], q.ratio(z[hit])) if hit.sum() >= 2 else q), found
        if model.evaluations + size > max_strikes:
            return q, float(np.mean((y > value) * q.ratio(z)))
        q = fit_shifts(z[hit], q.ratio(z[hit]))
    return q, 0.0


def union_density(found):
    """One Mixture from the searches of a union's conditions, ``found`` [(Mixture, P_k)]:
    every component kept, each condition's share in proportion to its estimate P_k (equal
    shares where none reached its event)."""
    p = np.array([pk for _, pk in found])
    share = p / p.sum() if p.sum() > 0 else np.full(len(found), 1.0 / len(found))
    return Mixture(np.vstack([q.means for q, _ in found]),
                   np.concatenate([s * q.weights for (q, _), s in zip(found, share)]),
                   np.vstack([q.sds for q, _ in found]))


def importance_sampling(model, value, rng, size, target_cov, max_strikes):
    """Cross-entropy importance sampling (module docstring): the result dict's
    method-specific part, ``probability``, ``cov``, ``ci95_low``, ``ci95_high``,
    ``interval``, ``replicates`` (the points of the estimate), ``target_reached`` (as many
    points as the first batch asked for were drawn), ``levels`` (each stage's level,
    condition and density) and ``density`` (the estimate's). A model with ``parts`` > 1 (a
    union) has each condition searched on its own margin (``model.margins[k] > 0``), and
    the estimate drawn from the union of their densities (:func:`union_density`)."""
    levels = []
    parts = getattr(model, "parts", 1)
    if parts == 1:
        q, _ = _search(model, None, value, rng, size, max_strikes, levels)
    else:
        q = union_density([_search(model, k, 0.0, rng, size, max_strikes, levels)
                           for k in range(parts)])
    stage = len(levels)
    terms = []
    while True:
        z = q.sample(rng, size)
        terms.append((model(z, level=stage) > value) * q.ratio(z))
        if len(terms) == 1:
            wanted, planned = _planned_points(terms[0], size, model.evaluations,
                                              max_strikes, target_cov)
        if len(terms) * size >= planned:
            break
    t = np.concatenate(terms)
    p = float(t.mean())
    cov = float(t.std(ddof=1) / (math.sqrt(t.size) * p)) if p > 0 else math.inf
    lo, hi = normal_interval(p, cov)
    return {"probability": p, "cov": cov, "lo": lo, "hi": hi, "interval": INTERVAL,
            "replicates": int(t.size),
            "target_reached": bool(t.size >= wanted and p > 0), "levels": levels,
            "density": q.describe()}
