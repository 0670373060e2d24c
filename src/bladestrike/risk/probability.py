"""Rare exceedance probabilities: crude Monte Carlo, subset simulation, importance sampling.

The event is ``COLUMN > VALUE`` for an output of a scene, per strike. Its random inputs (the
scene's distributions among time, location, mass, restitution and rotor speed) are written
as independent standard normal variables z: input i is F_i^-1(Phi(z_i)) (inverse CDF of its
distribution, :meth:`bladestrike.scene.distributions.Distribution.ppf`), so every method
works in the standard normal space, where the density is known and smooth. One seeded generator
(``PCG64(SeedSequence(seed))``) drives a run: the same scene, event, method and seed give
the same answer.

Methods, each run until the estimate's coefficient of variation is at most ``target_cov``
or ``max_strikes`` strikes have been evaluated:

* ``mc``: batches of independent points; P = k / N, cov = sqrt((1 - P) / (N P)), and the
  95 % Wilson interval.
* ``subset`` (Au & Beck, Probabilistic Engineering Mechanics 16 (2001) 263-277): N points;
  each level's threshold b_j is the (1 - p0) quantile of the output among the level's
  points (p0 = 0.1), and the N p0 points above it seed Markov chains (the modified
  Metropolis algorithm: a component-wise random walk of unit standard deviation accepted
  with the ratio of standard normal densities, the candidate kept only if its output stays
  above b_j) that give the next level's N points; until b_j reaches VALUE.
  P = p0^m P_m, with cov^2 = sum_j (1 - p_j) / (N p_j) (1 + gamma_j) (gamma_j from the
  correlation of the chains' indicators, Au & Beck eq. 29; gamma_0 = 0). Independent runs
  are repeated and averaged until the average's cov, sqrt(sum_r cov_r^2 P_r^2) / sum_r P_r,
  reaches the target.
* ``importance``: the cross-entropy method (Rubinstein & Kroese, The Cross-Entropy Method,
  2004) with the family N(mu, I): each stage draws N points from the current density, sets
  its level to the min of VALUE and the (1 - rho) quantile (rho = 0.1), and moves mu to the
  likelihood-weighted mean of the points above it; once the level is VALUE, points are drawn
  from the last density in batches of N, P = mean(1[Y > VALUE] w) with w = phi(z) / q(z),
  cov = std(1 w) / (sqrt(N) P).

With ``out``, every strike a method evaluates is written to Parquet with its level and run
(:mod:`bladestrike.campaign.evaluations`), and a killed run resumes to the same rows and
result: the model is called with the level and run of its points, for that record only.

Intervals of ``subset`` and ``importance``: P (1 -+ 1.96 cov), the lower end kept >= 0 (a
normal approximation of the estimator). Subset simulation's cov counts the correlation
within each level's chains but not between levels: on a narrow event region it can be
several times too small (docs/risk.md gives a measured case).
"""

import dataclasses
import math

import numpy as np

from .. import validation
from ..outputs import OUTPUT_COLUMNS
from ..scene.sampling import PARAMETERS
from .sensitivity import random_inputs
from .statistics import parse_condition, wilson_interval

METHODS = ("subset", "importance", "mc")
DEFAULT_METHOD = "subset"
DEFAULT_TARGET_COV = 0.1
DEFAULT_MAX_STRIKES = 1_000_000
#: Points per subset level and per importance-sampling stage or batch. Subset simulation
#: with 2000 a level (200 chains) came out 35 % low at P ~ 4e-7 on campaigns/bench.toml's
#: tip deflection (a failure region its few chains did not cover), against importance
#: sampling and subset simulation with 8000 a level, which agree (docs/risk.md).
DEFAULT_LEVEL_SIZE = 10000
#: Conditional probability of a subset level and the elite fraction of a cross-entropy stage.
P0 = 0.1
#: Most levels of a subset run or stages of the cross-entropy search (P0^30 = 1e-30).
MAX_LEVELS = 30
Z95 = 1.959963984540054


def parse_event(text):
    """``"COLUMN>VALUE"`` -> (column, value); the column an output column."""
    return parse_condition(text, ">", OUTPUT_COLUMNS, "event")


class _Model:
    # The scene's output as a function of standard normal points z (N, d).
    def __init__(self, scene, column):
        from ..campaign.rows import outputs_at

        self.names = random_inputs(scene)
        if not self.names:
            raise ValueError("scene: no random input (every one of time, location, mass, "
                             "restitution and [rotor].omega is a constant)")
        self.scene = dataclasses.replace(scene, columns=(column,), strike_table=False)
        self.column = column
        self.evaluations = 0
        self.record = None
        self._outputs_at = outputs_at

    @property
    def d(self):
        return len(self.names)

    def __call__(self, z, level=0, run=0):
        # ``level`` and ``run`` label the points in the record (module docstring).
        from scipy.special import ndtr  # here: see summary.rqmc_interval

        u = ndtr(z)
        inputs = {}
        for name in PARAMETERS:
            dist = self.scene.distributions[name]
            inputs[name] = dist.ppf(u[:, self.names.index(name)]) if name in self.names \
                else np.full(z.shape[0], dist.p["value"])
        self.evaluations += z.shape[0]

        def compute():
            return self._outputs_at(self.scene, inputs)[self.column]

        y = (compute() if self.record is None
             else self.record(z, inputs, level, run, compute)).astype(float)
        if not np.all(np.isfinite(y)):
            raise ValueError(f"event: {self.column} is not finite on every strike")
        return y


def _result(method, p, cov, lo, hi, evaluations, levels=None):
    out = {"probability": float(p), "cov": float(cov), "ci95_low": float(lo),
           "ci95_high": float(hi), "evaluations": int(evaluations), "method": method}
    if levels is not None:
        out["levels"] = levels
    return out


def _normal_interval(p, cov):
    return max(0.0, p * (1.0 - Z95 * cov)), p * (1.0 + Z95 * cov)


def crude_mc(model, value, rng, size, target_cov, max_strikes):
    """Crude Monte Carlo in batches of ``size`` (module docstring)."""
    k = n = 0
    while True:
        m = min(size, max_strikes - n)
        k += int((model(rng.standard_normal((m, model.d))) > value).sum())
        n += m
        p = k / n
        cov = math.sqrt((1.0 - p) / (n * p)) if k else math.inf
        if cov <= target_cov or n >= max_strikes:
            lo, hi = wilson_interval(k, n)
            return _result("mc", p, cov, lo, hi, n)


def _chain_gamma(indicator, chains):
    # Au & Beck (2001) eq. 29: the correlation factor of a level's indicator, the samples
    # ordered (chain, step) in ``indicator`` of shape (chains, steps).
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


def _subset_run(model, value, rng, size, budget, run):
    # One subset simulation, the run-th: (P, cov, levels, finished) within ``budget``
    # evaluations.
    z = rng.standard_normal((size, model.d))
    y = model(z, level=0, run=run)
    seeds = int(round(P0 * size))
    steps = size // seeds
    p, cov2, levels = 1.0, 0.0, []
    gamma = 0.0
    for _ in range(MAX_LEVELS):
        order = np.argsort(y)[::-1]
        b = float(y[order[seeds - 1]]) if seeds < size else -math.inf
        if b >= value or model.evaluations + size > budget:
            pm = float((y > value).mean())
            levels.append({"threshold": value, "conditional_probability": pm})
            p *= pm
            cov2 += (1.0 - pm) / (size * pm) * (1.0 + gamma) if pm > 0 else math.inf
            return p, math.sqrt(cov2), levels, b >= value
        # Level threshold midway between the seeds' smallest output and the next below it.
        b = 0.5 * (y[order[seeds - 1]] + y[order[seeds]])
        pj = float((y > b).mean())
        levels.append({"threshold": float(b), "conditional_probability": pj})
        p *= pj
        cov2 += (1.0 - pj) / (size * pj) * (1.0 + gamma)
        z, y, gamma = _chains(model, z[order[:seeds]], y[order[:seeds]], b, steps, rng, value,
                              (len(levels), run))
    return p, math.inf, levels, False


def _chains(model, z, y, b, steps, rng, value, label):
    # Modified Metropolis chains from the seeds (z, y), all advanced together: the next
    # level's points, their outputs and the correlation factor of the indicator of
    # the next threshold (estimated on ``value``'s side: the event itself, as the chains go).
    # ``label``: (level, run) of the candidates in the record.
    chains, d = z.shape
    zs = np.empty((chains, steps, d))
    ys = np.empty((chains, steps))
    zs[:, 0], ys[:, 0] = z, y
    for s in range(1, steps):
        cur = zs[:, s - 1]
        cand = cur + rng.standard_normal(cur.shape)
        ratio = np.exp(0.5 * (cur * cur - cand * cand))
        keep = rng.random(cur.shape) < ratio
        cand = np.where(keep, cand, cur)
        moved = np.any(keep, axis=1)
        yc = ys[:, s - 1].copy()
        if moved.any():
            yc[moved] = model(cand[moved], *label)
        ok = moved & (yc > b)
        zs[:, s] = np.where(ok[:, None], cand, cur)
        ys[:, s] = np.where(ok, yc, ys[:, s - 1])
    gamma = _chain_gamma((ys > min(value, np.quantile(ys, 1.0 - P0))).astype(float), chains)
    return zs.reshape(-1, d), ys.reshape(-1), gamma


def subset_simulation(model, value, rng, size, target_cov, max_strikes):
    """Subset simulation, independent runs averaged to the target cov (module docstring)."""
    runs = []
    while model.evaluations < max_strikes:
        p, cov, levels, finished = _subset_run(model, value, rng, size, max_strikes, len(runs))
        runs.append((p, cov, levels))
        total = sum(r[0] for r in runs)
        cov_mean = math.sqrt(sum((r[1] * r[0]) ** 2 for r in runs)) / total if total > 0 \
            else math.inf
        if not finished or cov_mean <= target_cov:
            break
    p = total / len(runs)
    lo, hi = _normal_interval(p, cov_mean)
    return _result("subset", p, cov_mean, lo, hi, model.evaluations, runs[-1][2])


def importance_sampling(model, value, rng, size, target_cov, max_strikes):
    """Cross-entropy importance sampling with a shifted standard normal (module docstring)."""
    mu = np.zeros(model.d)
    levels = []
    for _ in range(MAX_LEVELS):
        z = mu + rng.standard_normal((size, model.d))
        y = model(z, level=len(levels))
        level = min(value, float(np.quantile(y, 1.0 - P0)))
        w = np.exp(-z @ mu + 0.5 * mu @ mu)            # phi(z) / q(z)
        hit = y >= level
        levels.append({"threshold": level, "shift": mu.tolist()})
        if level >= value or model.evaluations + size > max_strikes:
            break
        mu = (w[hit, None] * z[hit]).sum(axis=0) / w[hit].sum()
    terms = []
    while True:
        z = mu + rng.standard_normal((size, model.d))
        terms.append((model(z, level=len(levels)) > value) * np.exp(-z @ mu + 0.5 * mu @ mu))
        t = np.concatenate(terms)
        p = float(t.mean())
        cov = float(t.std(ddof=1) / (math.sqrt(t.size) * p)) if p > 0 else math.inf
        if cov <= target_cov or model.evaluations + size > max_strikes:
            lo, hi = _normal_interval(p, cov)
            return _result("importance", p, cov, lo, hi, model.evaluations, levels)


def scene_probability(scene, event, method=DEFAULT_METHOD, target_cov=DEFAULT_TARGET_COV,
                      max_strikes=DEFAULT_MAX_STRIKES, seed=None, size=DEFAULT_LEVEL_SIZE,
                      out=None, resume=False, chunk_size=None):
    """P(COLUMN > VALUE) per strike of a scene (module docstring).

    Parameters
    ----------
    scene : Scene
        A scene without [flock].
    event : str
        ``"COLUMN>VALUE"``, COLUMN an output column.
    method : str
        One of :data:`METHODS`.
    target_cov : float
        Coefficient of variation to reach, in (0, 1].
    max_strikes : int
        Most strikes evaluated, in [100, 10^9].
    seed : int, optional
        Seed (default: the scene's).
    size : int
        Points per subset level / importance stage or batch / crude batch, in [100, 10^7].
    out : path or URL, optional
        Write every evaluated strike, with its level, to this directory, and the result
        (:mod:`bladestrike.campaign.evaluations`; read it back with
        :func:`bladestrike.campaign.read_probability`).
    resume : bool
        Continue the run in ``out`` (same scene, event, method, seed, target cov, most
        strikes, level size and chunk size): the result and the rows are those of an
        uninterrupted run.
    chunk_size : int, optional
        Least strikes per chunk file of ``out`` (default 65536, or the run's on resume).

    Returns
    -------
    dict
        ``probability``, ``cov``, ``ci95_low``, ``ci95_high``, ``evaluations``, ``method``,
        and ``levels`` (subset: each level's threshold and conditional probability;
        importance: each cross-entropy stage's level and shift), plus ``event``; with the
        scene's [exposure] also its rates (:meth:`bladestrike.scene.exposure.Exposure.rates`).
    """
    column, value = parse_event(event)
    method = validation.choice("method", method, METHODS)
    target_cov = validation.in_range("target_cov", target_cov, 1e-4, 1.0)
    max_strikes = validation.integer("max_strikes", max_strikes, 100, 10**9)
    size = validation.integer("size", size, 100, 10**7)
    seed = scene.seed if seed is None else validation.seed_value("seed", seed)
    model = _Model(scene, column)
    if out is not None:
        from ..campaign.evaluations import Evaluations

        identity = {"event": f"{column}>{value!r}", "method": method, "seed": seed,
                    "target_cov": target_cov, "max_strikes": max_strikes, "level_size": size}
        model.record = Evaluations(out, scene, model.names, column, identity, resume,
                                   chunk_size)
    elif resume or chunk_size is not None:
        raise ValueError("out is required with resume or chunk_size")
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    run = {"mc": crude_mc, "subset": subset_simulation, "importance": importance_sampling}
    result = run[method](model, value, rng, size, target_cov, max_strikes)
    result["event"] = f"{column}>{value:g}"
    if scene.exposure is not None:
        result["exposure"] = scene.exposure.describe()
        result.update(scene.exposure.rates(result["probability"], result["ci95_low"],
                                           result["ci95_high"]))
    if model.record is not None:
        model.record.finish(result)
    return result


def format_probability(r):
    """The estimate as readable lines."""
    lines = [f"P({r['event']}) = {r['probability']:.4g} (cov {r['cov']:.3g}; 95 % interval "
             f"[{r['ci95_low']:.4g}, {r['ci95_high']:.4g}]) by {r['method']}, "
             f"{r['evaluations']:,} strikes"]
    if "rate_per_hour" in r:
        lines.append(f"  {r['rate_per_hour']:.4g} exceedances per hour; 95 % interval "
                     f"[{r['rate_ci95_low']:.4g}, {r['rate_ci95_high']:.4g}]")
    if "probability_over_exposure" in r:
        lines.append(f"  P(at least one in {r['exposure']['hours']:g} h) = "
                     f"{r['probability_over_exposure']:.4g}; 95 % interval "
                     f"[{r['probability_over_exposure_ci95_low']:.4g}, "
                     f"{r['probability_over_exposure_ci95_high']:.4g}]")
    for i, lv in enumerate(r.get("levels", [])):
        if "conditional_probability" in lv:
            lines.append(f"  level {i}: threshold {lv['threshold']:.6g}, conditional "
                         f"probability {lv['conditional_probability']:.4g}")
        else:
            lines.append(f"  stage {i}: level {lv['threshold']:.6g}")
    return "\n".join(lines)
