"""Subset simulation with adaptive conditional sampling, replicated for an interval.

One run (Au & Beck, Probabilistic Engineering Mechanics 16 (2001) 263-277): N standard
normal points; each level's threshold b_j is the (1 - p0) quantile of the output among
the level's points (p0 = 0.1), and the N p0 points above it seed Markov chains of
1 / p0 states that give the next level's N points, until b_j reaches the event's value.
P = p0^m P_m. The chains move by adaptive conditional sampling (Papaioannou, Betz, Zwirglmaier
& Straub, Probabilistic Engineering Mechanics 41 (2015) 89-103, their algorithm 5): the
candidate is v = rho z + sigma xi, xi standard normal, which leaves the standard normal
density invariant, and is kept if its output stays above b_j; per coordinate
sigma_i = min(1, lambda s_i) with s_i the spread of the level's seeds, and lambda adapted
after every step of the chains towards an acceptance rate of 0.44
(log lambda += (a - 0.44) / sqrt(step)), carried from level to level and starting at 0.6
in each run. Every chain evaluates one candidate a step: a level j >= 1 evaluates
N (1 - p0) strikes.

A union of conditions (``model.parts`` > 1, a series system) is estimated by
inclusion-exclusion, P(A or B) = P(A) + P(B) - P(A and B), one subset run for each
intersection of conditions (:func:`replicate`): a union's regions can lie apart, where one
run's chains cannot cross from one to the other and the share of seeds in each is left to
chance (measured on docs/risk.md's two-region scene: 12 % low), while an intersection is
where all its conditions hold at once.

Each run also gives Au & Beck's own cov (their eq. 29, the chains' correlation within a
level counted, the levels taken as independent): cov^2 = sum_j (1 - p_j) / (N p_j)
(1 + gamma_j). On a narrow event region the levels are correlated and that figure is too
small (docs/risk.md measures it), so the interval does not rest on it:

Replicates, in two stages (Stein, Annals of Mathematical Statistics 16 (1945) 243-258).
``pilot`` independent runs give the mean P0 and standard deviation s0 of a run's estimate;
the number of runs is then fixed once, R = max(pilot, ceil((s0 / (P0 target_cov))^2)),
capped by what ``max_strikes`` leaves at the pilot's strikes a run. The estimate is the mean
of the R runs, cov = s0 / (sqrt(R) P), and the 95 % interval P -+ t s0 / sqrt(R) with t
the 0.975 quantile of Student's t with pilot - 1 degrees of freedom. The runs are
independent and identically distributed, and R depends on the pilot's spread only, never on
the interval that the later runs give: stopping when an interval's own width reaches the
target would make the width, and so the coverage, depend on where the estimates fell. A run
that ``max_strikes`` cut short is left out; with fewer than two finished runs (a budget too
small) the interval is Au & Beck's, normal: P (1 -+ 1.96 cov), over every run.
"""

import math

import numpy as np

from .statistics import normal_interval

#: Conditional probability of a level.
P0 = 0.1
#: Most levels of a run (P0^30 = 1e-30).
MAX_LEVELS = 30
#: Target acceptance rate of the conditional sampling and the first scale lambda of a run
#: (Papaioannou et al. 2015).
ACCEPTANCE = 0.44
FIRST_SCALE = 0.6
#: An intersection of a union's conditions whose P falls below this share of the largest
#: single condition's counts as 0 (its run stops there).
NEGLIGIBLE = 1e-3
INTERVAL_REPLICATES = "replicate-t"
INTERVAL_PER_LEVEL = "per-level"


def chain_gamma(indicator, chains):
    """Au & Beck (2001) eq. 29: the correlation factor of a level's indicator, the samples
    ordered (chain, step) in ``indicator`` of shape (chains, steps)."""
    n = indicator.size
    steps = indicator.shape[1]
    p = indicator.mean()
    r0 = p * (1.0 - p)
    if r0 == 0.0 or steps < 2:
        return 0.0
    gamma = 0.0
    for tau in range(1, steps):
        r = (indicator[:, :-tau] * indicator[:, tau:]).sum() / (n - tau * chains) - p * p
        gamma += 2.0 * (1.0 - tau * chains / n) * r / r0
    return gamma


def subset_run(model, value, rng, size, budget, run, floor=0.0):
    """One subset simulation, the ``run``-th: (P, Au & Beck's cov, levels, finished) within
    ``budget`` evaluations of ``model`` (module docstring). A run whose product of
    conditional probabilities falls below ``floor`` stops there with P = 0 (its true P is
    below ``floor``: an intersection negligible beside its union)."""
    z = rng.standard_normal((size, model.d))
    y = model(z, level=0, run=run)
    seeds = int(round(P0 * size))
    steps = size // seeds
    p, cov2, levels, gamma, scale = 1.0, 0.0, [], 0.0, FIRST_SCALE
    for _ in range(MAX_LEVELS):
        order = np.argsort(y)[::-1]
        b = float(y[order[seeds - 1]]) if seeds < size else -math.inf
        if b >= value or model.evaluations + size - seeds > budget:
            pm = float((y > value).mean())
            levels.append({"threshold": value, "conditional_probability": pm})
            p *= pm
            cov2 += (1.0 - pm) / (size * pm) * (1.0 + gamma) if pm > 0 else math.inf
            return p, math.sqrt(cov2), levels, b >= value
        # Level threshold midway between the seeds' smallest output and the next below it.
        b = 0.5 * (y[order[seeds - 1]] + y[order[seeds]])
        pj = float((y > b).mean())
        levels.append({"threshold": float(b), "conditional_probability": pj})
        if pj == 0.0 or p * pj < floor:
            # Below the floor, or the seeds tie above every other value (the output's
            # plateau, which no level splits: unfinished, but for an intersection, whose
            # plateau lies below its event).
            return 0.0, 0.0 if floor > 0 else math.inf, levels, floor > 0
        p *= pj
        cov2 += (1.0 - pj) / (size * pj) * (1.0 + gamma)
        z, y, gamma, scale = conditional_chains(model, z[order[:seeds]], y[order[:seeds]], b,
                                                steps, rng, value, scale, (len(levels), run))
    return p, math.inf, levels, False


def conditional_chains(model, z, y, b, steps, rng, value, scale, label):
    """Adaptive conditional sampling from the seeds (z, y), every chain advanced together
    (module docstring): the next level's points, their outputs, the correlation factor of
    the indicator of the next threshold (estimated on ``value``'s side: the event itself,
    as the chains go) and the scale lambda reached. ``label``: (level, run) of the
    candidates in the record."""
    chains, d = z.shape
    zs = np.empty((chains, steps, d))
    ys = np.empty((chains, steps))
    zs[:, 0], ys[:, 0] = z, y
    spread = z.std(axis=0, ddof=1) if chains > 1 else np.ones(d)
    for s in range(1, steps):
        sigma = np.minimum(1.0, scale * spread)
        cur = zs[:, s - 1]
        cand = np.sqrt(1.0 - sigma * sigma) * cur + sigma * rng.standard_normal(cur.shape)
        yc = model(cand, *label)
        ok = yc > b
        zs[:, s] = np.where(ok[:, None], cand, cur)
        ys[:, s] = np.where(ok, yc, ys[:, s - 1])
        scale *= math.exp((ok.mean() - ACCEPTANCE) / math.sqrt(s))
    gamma = chain_gamma((ys > min(value, np.quantile(ys, 1.0 - P0))).astype(float), chains)
    return zs.reshape(-1, d), ys.reshape(-1), gamma, scale


class Intersection:
    """The limit state min_{i in S} m_i of a union's conditions S (their intersection, the
    event > 0), called as the model: ``model.margins`` after the model's call."""

    def __init__(self, model, members):
        self.model, self.members = model, list(members)
        self.d = model.d

    @property
    def evaluations(self):
        return self.model.evaluations

    def __call__(self, z, level=0, run=0):
        self.model(z, level, run)
        return self.model.margins[self.members].min(axis=0)


def union_terms(parts):
    """Inclusion-exclusion of a union of ``parts`` conditions: [(sign, members)] over every
    non-empty set of conditions, P(union) = sum sign P(intersection of members)."""
    from itertools import combinations

    return [((-1) ** (k + 1), members) for k in range(1, parts + 1)
            for members in combinations(range(parts), k)]


def replicate(model, value, rng, size, budget, index):
    """One replicate: a subset run of the event, or for a union (``model.parts`` > 1) one
    run of every intersection of its conditions, P = sum sign P_S by inclusion-exclusion.
    Each intersection is one region where each condition is, where a union's regions lie
    apart and chains cannot cross from one to another; an intersection run stops once its
    P is below NEGLIGIBLE of the replicate's largest single condition (P = 0 for it: a bias
    below that share). Returns a dict ``probability``, ``cov`` (Au & Beck's), ``finished``
    (and the union's ``terms``: each intersection's P) and the last run's levels. The runs
    are labelled ``index * terms + term`` in the record."""
    parts = getattr(model, "parts", 1)
    if parts == 1:
        p, cov, levels, finished = subset_run(model, value, rng, size, budget, index)
        return {"probability": p, "cov": cov, "finished": finished}, levels
    terms = union_terms(parts)
    found, largest = [], 0.0
    for t, (sign, members) in enumerate(terms):
        floor = NEGLIGIBLE * largest if len(members) > 1 else 0.0
        p, cov, levels, finished = subset_run(Intersection(model, members), 0.0, rng, size,
                                              budget, index * len(terms) + t, floor)
        largest = max(largest, p) if len(members) == 1 else largest
        found.append((sign, p, cov, finished))
    total = sum(sign * p for sign, p, _, _ in found)
    var = sum((cov * p) ** 2 for _, p, cov, _ in found if p > 0)
    return {"probability": total,
            "cov": math.sqrt(var) / total if total > 0 else math.inf,
            "finished": all(f for *_, f in found),
            "terms": [{"conditions": list(m), "sign": sg, "probability": p}
                      for (sg, m), (_, p, _, _) in zip(terms, found)]}, levels


def planned_runs(estimates, per_run, left, pilot, target_cov):
    """The number of runs the target needs and the number planned, fixed after the pilot
    (module docstring): from the pilot's ``estimates``, capped by the ``left`` evaluations
    at ``per_run`` a run."""
    mean = float(np.mean(estimates))
    sd = float(np.std(estimates, ddof=1))
    if mean <= 0.0:
        return pilot, pilot
    wanted = max(pilot, math.ceil((sd / (mean * target_cov)) ** 2))
    return wanted, min(wanted, pilot + int(left // per_run))


def subset_simulation(model, value, rng, size, target_cov, max_strikes, pilot):
    """Replicated subset simulation (module docstring): the result dict's method-specific
    part, ``probability``, ``cov``, ``ci95_low``, ``ci95_high``, ``interval``,
    ``replicates``, ``pilot_replicates``, ``target_reached`` (every run the pilot asked for
    ran), ``runs`` (each replicate's P, Au & Beck cov, ``finished``, and a union's
    ``terms``) and, but for a union, ``levels`` (the last run's)."""
    from scipy import stats

    runs, planned, wanted = [], pilot, pilot
    while len(runs) < planned and model.evaluations < max_strikes:
        run, levels = replicate(model, value, rng, size, max_strikes, len(runs))
        runs.append(run)
        if not run["finished"]:
            break
        if len(runs) == pilot:
            wanted, planned = planned_runs([r["probability"] for r in runs],
                                           model.evaluations / pilot,
                                           max_strikes - model.evaluations, pilot, target_cov)
    # A run the budget cut short is left out of the replicates (what cut it is the budget,
    # not its estimate), unless fewer than two finished.
    finished = [r for r in runs if r["finished"]]
    if len(finished) >= 2:
        runs = finished
    estimates = np.array([r["probability"] for r in runs])
    p = float(estimates.mean())
    first = min(pilot, len(runs))
    out = {"replicates": len(runs), "pilot_replicates": first, "runs": runs}
    if getattr(model, "parts", 1) == 1:
        out["levels"] = levels
    if len(finished) >= 2:
        s0 = float(np.std(estimates[:first], ddof=1))
        half = stats.t.ppf(0.975, first - 1) * s0 / math.sqrt(len(runs))
        cov = s0 / (math.sqrt(len(runs)) * p) if p > 0 else math.inf
        out.update(interval=INTERVAL_REPLICATES, lo=max(0.0, p - half), hi=p + half)
    else:
        total = estimates.sum()
        cov = math.sqrt(sum((r["cov"] * r["probability"]) ** 2 for r in runs)) / total \
            if total > 0 else math.inf
        lo, hi = normal_interval(p, cov)
        out.update(interval=INTERVAL_PER_LEVEL, lo=lo, hi=hi)
    # The target is reached when every run it asked for ran (the design's cov; the cov
    # above also moves with the later runs' mean).
    out.update(probability=p, cov=cov,
               target_reached=bool(len(runs) >= wanted and len(finished) == len(runs)
                                   and p > 0))
    return out
