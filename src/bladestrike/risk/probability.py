"""Rare exceedance probabilities: crude Monte Carlo, subset simulation, importance sampling.

The event is ``COLUMN > VALUE`` for an output of a scene, per strike, or a union of such
conditions, ``"A>a|B>b"`` (a series system: either output past its value). Its random inputs
(the scene's distributions among time, location, mass, restitution and rotor speed) are
written as independent standard normal variables z: input i is F_i^-1(Phi(z_i)) (inverse CDF
of its distribution, :meth:`bladestrike.scene.distributions.Distribution.ppf`), so every
method works in the standard normal space, where the density is known and smooth. A union's
limit state is g = max_i (y_i - v_i) / s_i, s_i = |v_i| (1 where v_i = 0), and the event
g > 0. One seeded generator (``PCG64(SeedSequence(seed))``) drives a run: the same scene,
event, method and options give the same answer.

Methods, each sized to a coefficient of variation ``target_cov`` within ``max_strikes``
strikes:

* ``mc``: batches of independent points until the cov is reached; P = k / N,
  cov = sqrt((1 - P) / (N P)), and the 95 % Wilson interval.
* ``subset``: subset simulation with adaptive conditional sampling, independent runs
  replicated in two stages for a Student-t interval (:mod:`bladestrike.risk.subset`).
* ``importance``: cross-entropy importance sampling with a defensive mixture of up to two
  normals, the estimate sized from its first batch (:mod:`bladestrike.risk.importance`).

The result says which interval it is (``interval``: ``replicate-t``, ``per-level``,
``normal`` or ``wilson``) and how many independent replicates stand behind it
(``replicates``: subset runs; importance or crude points).

With ``out``, every strike a method evaluates is written to Parquet with its level and run
(:mod:`bladestrike.campaign.evaluations`), and a killed run resumes to the same rows and
result: the model is called with the level and run of its points, for that record only.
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
#: Points per subset level, and per importance-sampling stage or batch and crude batch.
#: Subset simulation with adaptive conditional sampling and 2000 points a level: on
#: docs/risk.md's P ~ 5e-7 case a run's estimate scatters by 0.39 (cov) for 12,800 strikes,
#: which 15 runs bring to 0.1, the strikes that one run of 10,000 a level with
#: component-wise chains took for 0.12; 1000 a level came out 5 % low there (the bias of
#: subset simulation falls as 1 / N), 2000 and 4000 agree with importance sampling.
DEFAULT_LEVEL_SIZE = {"subset": 2000, "importance": 10000, "mc": 10000}
#: Most conditions of a union (subset simulation runs 2^K - 1 intersections a replicate).
MAX_CONDITIONS = 4
#: Independent subset runs of the first stage (degrees of freedom + 1 of the interval).
DEFAULT_PILOT_RUNS = 8


#: What each kind of interval is, for the text output and the report.
INTERVALS = {
    "replicate-t": "Student t over independent subset runs, their number fixed by a pilot "
                   "(Stein's two stages)",
    "per-level": "normal, from Au & Beck's per-level cov (fewer than two runs finished)",
    "normal": "normal, from the sample variance of the importance-sampling terms",
    "wilson": "Wilson score interval of the crude count",
}


def parse_event(text):
    """``"COLUMN>VALUE"``, or conditions joined by ``|`` (a union) -> tuple of
    (column, value); each column an output column."""
    parts = text.split("|")
    if len(parts) > MAX_CONDITIONS:
        raise ValueError(f"event: a union of at most {MAX_CONDITIONS} conditions, got "
                         f"{len(parts)} in {text!r}")
    conditions = tuple(parse_condition(part, ">", OUTPUT_COLUMNS, "event") for part in parts)
    columns = [c for c, _ in conditions]
    if len(set(columns)) < len(columns):
        raise ValueError(f"event: a union names each column once, got {text!r}")
    return conditions


def event_text(conditions):
    """The event as ``--event`` spells it."""
    return "|".join(f"{c}>{v:g}" for c, v in conditions)


class _Model:
    # The event's limit state as a function of standard normal points z (N, d): the column
    # itself for one condition, g of the module docstring for a union (``value`` is the
    # event's side: the condition's value, or 0).
    def __init__(self, scene, conditions):
        from ..campaign.rows import outputs_at

        self.names = random_inputs(scene)
        if not self.names:
            raise ValueError("scene: no random input (every one of time, location, mass, "
                             "restitution and [rotor].omega is a constant)")
        self.conditions = tuple(conditions)
        self.columns = tuple(c for c, _ in self.conditions)
        #: Conditions of a union (1: one condition), and their margins (parts, N) at the
        #: last call's points (a union's: (y_i - v_i) / s_i).
        self.parts = len(self.conditions)
        self.margins = None
        self.value = self.conditions[0][1] if self.parts == 1 else 0.0
        self.scene = dataclasses.replace(scene, columns=self.columns, strike_table=False)
        self.evaluations = 0
        self.record = None
        self._outputs_at = outputs_at

    @property
    def d(self):
        return len(self.names)

    def inputs(self, z):
        """The physical inputs at the points z (N, d): one array (N,) per parameter."""
        from scipy.special import ndtr  # here: see summary.rqmc_interval

        u = ndtr(z)
        return {name: self.scene.distributions[name].ppf(u[:, self.names.index(name)])
                if name in self.names
                else np.full(z.shape[0], self.scene.distributions[name].p["value"])
                for name in PARAMETERS}

    def __call__(self, z, level=0, run=0):
        # ``level`` and ``run`` label the points in the record (module docstring).
        inputs = self.inputs(z)
        self.evaluations += z.shape[0]

        def compute():
            out = self._outputs_at(self.scene, inputs)
            return {c: out[c] for c in self.columns}

        ys = compute() if self.record is None else self.record(z, inputs, level, run, compute)
        for c in self.columns:
            if not np.all(np.isfinite(ys[c])):
                raise ValueError(f"event: {c} is not finite on every strike")
        if self.parts == 1:
            return np.asarray(ys[self.columns[0]], dtype=float)
        self.margins = np.array([(np.asarray(ys[c], dtype=float) - v) / (abs(v) or 1.0)
                                 for c, v in self.conditions])
        return self.margins.max(axis=0)


def crude_mc(model, value, rng, size, target_cov, max_strikes):
    """Crude Monte Carlo in batches of ``size`` (module docstring): the result dict's
    method-specific part."""
    k = n = 0
    while True:
        m = min(size, max_strikes - n)
        k += int((model(rng.standard_normal((m, model.d))) > value).sum())
        n += m
        p = k / n
        cov = math.sqrt((1.0 - p) / (n * p)) if k else math.inf
        if cov <= target_cov or n >= max_strikes:
            lo, hi = wilson_interval(k, n)
            return {"probability": p, "cov": cov, "lo": lo, "hi": hi, "interval": "wilson",
                    "replicates": n, "target_reached": bool(cov <= target_cov)}


def scene_probability(scene, event, method=DEFAULT_METHOD, target_cov=DEFAULT_TARGET_COV,
                      max_strikes=DEFAULT_MAX_STRIKES, seed=None, size=None, out=None,
                      resume=False, chunk_size=None, pilot_runs=DEFAULT_PILOT_RUNS):
    """P(event) per strike of a scene (module docstring).

    Parameters
    ----------
    scene : Scene
        A scene without [flock].
    event : str
        ``"COLUMN>VALUE"``, COLUMN an output column, or such conditions joined by ``|``
        (their union).
    method : str
        One of :data:`METHODS`.
    target_cov : float
        Coefficient of variation to reach, in [1e-4, 1].
    max_strikes : int
        Most strikes evaluated, in [100, 10^9].
    seed : int, optional
        Seed (default: the scene's).
    size : int, optional
        Points per subset level / importance stage or batch / crude batch, in [100, 10^7]
        (default :data:`DEFAULT_LEVEL_SIZE` of the method).
    out : path or URL, optional
        Write every evaluated strike, with its level, to this directory, and the result
        (:mod:`bladestrike.campaign.evaluations`; read it back with
        :func:`bladestrike.campaign.read_probability`).
    resume : bool
        Continue the run in ``out`` (same scene, event, method, seed, target cov, most
        strikes, level size, pilot runs and chunk size): the result and the rows are those
        of an uninterrupted run.
    chunk_size : int, optional
        Least strikes per chunk file of ``out`` (default 65536, or the run's on resume).
    pilot_runs : int
        Subset simulation: independent runs of the first stage, in [2, 1000].

    Returns
    -------
    dict
        ``probability``, ``cov``, ``ci95_low``, ``ci95_high``, ``interval`` (its kind),
        ``replicates`` (subset: runs; importance, mc: points of the estimate),
        ``target_reached``, ``evaluations``, ``method``, ``event``; subset also
        ``pilot_replicates``, ``runs`` (each run's ``probability``, Au & Beck ``cov`` and
        ``finished``; a union's also ``terms``) and, but for a union, ``levels`` (the last
        run's thresholds and conditional probabilities); importance ``levels`` (each
        stage's level and density) and ``density`` (the estimate's); with the scene's
        [exposure] also its rates (:meth:`bladestrike.scene.exposure.Exposure.rates`).
    """
    from ..campaign.mode_count import resolve_modes
    from .importance import importance_sampling
    from .subset import subset_simulation

    scene = resolve_modes(scene)
    conditions = parse_event(event)
    method = validation.choice("method", method, METHODS)
    target_cov = validation.in_range("target_cov", target_cov, 1e-4, 1.0)
    max_strikes = validation.integer("max_strikes", max_strikes, 100, 10**9)
    size = validation.integer("size", DEFAULT_LEVEL_SIZE[method] if size is None else size,
                              100, 10**7)
    pilot_runs = validation.integer("pilot_runs", pilot_runs, 2, 1000)
    seed = scene.seed if seed is None else validation.seed_value("seed", seed)
    model = _Model(scene, conditions)
    if out is not None:
        from ..campaign.evaluations import Evaluations

        identity = {"event": "|".join(f"{c}>{v!r}" for c, v in conditions), "method": method,
                    "seed": seed, "target_cov": target_cov, "max_strikes": max_strikes,
                    "level_size": size, "pilot_runs": pilot_runs}
        model.record = Evaluations(out, scene, model.names, model.columns, identity, resume,
                                   chunk_size)
    elif resume or chunk_size is not None:
        raise ValueError("out is required with resume or chunk_size")
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    args = (model, model.value, rng, size, target_cov, max_strikes)
    if method == "subset":
        found = subset_simulation(*args, pilot_runs)
    else:
        found = (importance_sampling if method == "importance" else crude_mc)(*args)
    result = {"probability": float(found.pop("probability")), "cov": float(found.pop("cov")),
              "ci95_low": float(found.pop("lo")), "ci95_high": float(found.pop("hi")),
              "interval": found.pop("interval"), "replicates": int(found.pop("replicates")),
              "target_reached": found.pop("target_reached"),
              "evaluations": int(model.evaluations), "method": method, **found,
              "event": event_text(conditions)}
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
             f"{r['evaluations']:,} strikes",
             f"  interval: {INTERVALS[r['interval']]} ({r['replicates']:,} "
             f"{'runs' if r['method'] == 'subset' else 'points'})"
             + ("" if r["target_reached"] else "; the target cov was not reached within "
                "the most strikes")]
    if "rate_per_hour" in r:
        lines.append(f"  {r['rate_per_hour']:.4g} exceedances per hour; 95 % interval "
                     f"[{r['rate_ci95_low']:.4g}, {r['rate_ci95_high']:.4g}]")
    if "probability_over_exposure" in r:
        lines.append(f"  P(at least one in {r['exposure']['hours']:g} h) = "
                     f"{r['probability_over_exposure']:.4g}; 95 % interval "
                     f"[{r['probability_over_exposure_ci95_low']:.4g}, "
                     f"{r['probability_over_exposure_ci95_high']:.4g}]")
    if r.get("runs") and "terms" in r["runs"][-1]:
        lines.append("  last replicate, by inclusion-exclusion: " + " ".join(
            f"{'+' if t['sign'] > 0 else '-'} P({' and '.join(str(c) for c in t['conditions'])})"
            f" = {t['probability']:.4g}" for t in r["runs"][-1]["terms"])
            + " (conditions numbered from 0 as in the event)")
    for i, lv in enumerate(r.get("levels", [])):
        if "conditional_probability" in lv:
            lines.append(f"  level {i}: threshold {lv['threshold']:.6g}, conditional "
                         f"probability {lv['conditional_probability']:.4g}")
        else:
            lines.append(f"  stage {i}: level {lv['threshold']:.6g}")
    return "\n".join(lines)
