"""Variance-based sensitivity: Sobol' first-order and total indices of a campaign output.

For an output Y = f(X_1, ..., X_d) of independent inputs, the first-order index
S_i = Var(E[Y | X_i]) / Var(Y) is the share of the variance that X_i explains alone, the
total index S_Ti = E[Var(Y | X_~i)] / Var(Y) the share it takes part in, interactions
included (Sobol', Math. Comput. Simul. 55 (2001) 271-280).

Estimators (Saltelli et al., Comput. Phys. Commun. 181 (2010) 259-270, Table 2): two
independent n x d matrices A and B of points, and for each input i the matrix AB_i, A with
its column i taken from B; with f_A, f_B, f_ABi the outputs on their rows and
V = Var(f_A, f_B) (both samples pooled, population variance),

    S_i  ~ mean(f_B (f_ABi - f_A)) / V                  (Saltelli 2010, (b))
    S_Ti ~ mean((f_A - f_ABi)^2) / (2 V)                (Jansen 1999, (f))

n (d + 2) evaluations in all. The outputs are first centred by their mean over all the
evaluations: the first-order estimator is not invariant under a shift of Y (its error
grows with |E[Y]| / std(Y)), and centring removes that (SALib standardises the same way). A and B
are the two halves of one scrambled Sobol' point set of
2 d dimensions and n = 2^m points (scipy.stats.qmc.Sobol), mapped to the inputs through
their inverse CDFs (:meth:`bladestrike.scene.distributions.Distribution.ppf`). The 95 %
intervals are bootstrap percentile intervals: the n rows of (A, B, AB_1 .. AB_d) resampled
with replacement, the indices recomputed each time. These are the estimators of SALib's
``sobol.analyze`` without second-order indices, which the tests hold this module to on the
same points.

The scene's random inputs are its distributions among time, location, mass, restitution
and rotor speed (constants are not inputs); a [flock] scene has no fixed set of inputs and
is refused.
"""

import dataclasses

import numpy as np

from .. import validation
from ..outputs import COLUMNS, OUTPUT_COLUMNS
from ..scene.sampling import PARAMETERS, block_generator

#: Default base sample size n (evaluations n (d + 2)) and bootstrap resamples.
DEFAULT_SAMPLES = 4096
DEFAULT_BOOTSTRAP = 1000
#: Largest base sample size accepted (2^22: 4 million rows a matrix).
MAX_SAMPLES = 2**22


def saltelli_matrices(d, n, rng):
    """Matrices A and B (n, d) in [0, 1): the two halves of a scrambled Sobol' set of
    2 d dimensions and n = 2^m points, scrambled by the generator ``rng``."""
    from scipy.stats import qmc

    points = qmc.Sobol(2 * d, scramble=True, rng=rng).random_base2(int(n).bit_length() - 1)
    return points[:, :d], points[:, d:]


def cross_matrices(a, b):
    """The d matrices AB_i: ``a`` with its column i taken from ``b``; shape (d, n, d)."""
    d = a.shape[1]
    ab = np.repeat(a[None], d, axis=0)
    for i in range(d):
        ab[i, :, i] = b[:, i]
    return ab


def centred(f_a, f_b, f_ab):
    """The outputs less their mean over all the evaluations (module docstring)."""
    mean = (f_a.sum() + f_b.sum() + f_ab.sum()) / (f_a.size + f_b.size + f_ab.size)
    return f_a - mean, f_b - mean, f_ab - mean


def sobol_indices(f_a, f_b, f_ab):
    """First-order and total indices (d,) from the outputs f_a, f_b (n,) and f_ab (d, n),
    centred (:func:`centred`; module docstring)."""
    variance = np.var(np.concatenate([f_a, f_b]))
    first = np.mean(f_b * (f_ab - f_a), axis=1) / variance
    total = 0.5 * np.mean((f_a - f_ab) ** 2, axis=1) / variance
    return first, total


def bootstrap_intervals(f_a, f_b, f_ab, resamples, rng, confidence_level=0.95):
    """Percentile intervals (d, 2) of the first-order and total indices: the rows
    resampled with replacement ``resamples`` times."""
    n = f_a.size
    firsts, totals = [], []
    for _ in range(resamples):
        j = rng.integers(0, n, n)
        first, total = sobol_indices(f_a[j], f_b[j], f_ab[:, j])
        firsts.append(first)
        totals.append(total)
    q = [50.0 * (1.0 - confidence_level), 50.0 * (1.0 + confidence_level)]
    return np.percentile(firsts, q, axis=0).T, np.percentile(totals, q, axis=0).T


def random_inputs(scene):
    """The scene's random inputs: its non-constant distributions, in PARAMETERS order."""
    return [name for name in PARAMETERS if not scene.distributions[name].is_constant]


def scene_sensitivity(scene, output, samples=DEFAULT_SAMPLES, seed=None,
                      bootstrap=DEFAULT_BOOTSTRAP):
    """Sobol' indices of ``output`` with respect to every random input of ``scene``.

    Parameters
    ----------
    scene : Scene
        A scene without [flock]; its [outputs] are replaced by ``output``.
    output : str
        An output column (:data:`bladestrike.outputs.OUTPUT_COLUMNS`).
    samples : int
        Base sample size n, a power of two in [64, MAX_SAMPLES]; n (d + 2) evaluations.
    seed : int, optional
        Seed of the points and of the bootstrap (default: the scene's).
    bootstrap : int
        Bootstrap resamples for the intervals, in [100, 100000].

    Returns
    -------
    dict
        ``{"output", "evaluations", "samples", "seed", "inputs": {name: {"first_order",
        "first_order_ci": [lo, hi], "total", "total_ci": [lo, hi]}}}``.
    """
    validation.choice("output", output, OUTPUT_COLUMNS)
    samples = validation.integer("samples", samples, 64, MAX_SAMPLES)
    if samples & (samples - 1):
        raise ValueError(f"samples must be a power of two in [64, {MAX_SAMPLES}] (Sobol' "
                         f"points), got {samples}")
    bootstrap = validation.integer("bootstrap", bootstrap, 100, 100_000)
    seed = scene.seed if seed is None else validation.seed_value("seed", seed)
    names = random_inputs(scene)
    if not names:
        raise ValueError("scene: no random input (every one of time, location, mass, "
                         "restitution and [rotor].omega is a constant)")
    scene = dataclasses.replace(scene, columns=(output,), strike_table=False)
    d = len(names)
    rng = block_generator(seed, 0)
    a, b = saltelli_matrices(d, samples, rng)
    points = np.concatenate([a, b, cross_matrices(a, b).reshape(-1, d)])
    inputs = {}
    for name in PARAMETERS:
        dist = scene.distributions[name]
        inputs[name] = dist.ppf(points[:, names.index(name)]) if name in names \
            else np.full(points.shape[0], dist.p["value"])
    from ..campaign.mode_count import resolve_modes
    from ..campaign.rows import outputs_at

    y = outputs_at(resolve_modes(scene), inputs)[output].astype(float)
    if not np.all(np.isfinite(y)):
        raise ValueError(f"output: {output} is not finite on every point (a sequence "
                         f"output of a row without a strike?)")
    f_a, f_b, f_ab = centred(y[:samples], y[samples:2 * samples],
                             y[2 * samples:].reshape(d, samples))
    first, total = sobol_indices(f_a, f_b, f_ab)
    first_ci, total_ci = bootstrap_intervals(f_a, f_b, f_ab, bootstrap, rng)
    return {"output": output, "evaluations": int(y.size), "samples": samples, "seed": seed,
            "inputs": {name: {"first_order": float(first[i]),
                              "first_order_ci": [float(v) for v in first_ci[i]],
                              "total": float(total[i]),
                              "total_ci": [float(v) for v in total_ci[i]]}
                       for i, name in enumerate(names)}}


def format_sensitivity(s):
    """The indices as a readable table."""
    unit = COLUMNS[s["output"]].unit
    lines = [f"Sobol' indices of {s['output']} [{unit}]: {s['evaluations']:,} evaluations "
             f"({s['samples']:,} base points, seed {s['seed']}); 95 % bootstrap intervals",
             f"{'input':14s}{'first order':>14s}{'interval':>22s}{'total':>10s}{'interval':>22s}"]
    for name, v in s["inputs"].items():
        lines.append(f"{name:14s}{v['first_order']:14.4f}"
                     f"{'[{:.4f}, {:.4f}]'.format(*v['first_order_ci']):>22s}{v['total']:10.4f}"
                     f"{'[{:.4f}, {:.4f}]'.format(*v['total_ci']):>22s}")
    return "\n".join(lines)


def plot_sensitivity(s, path):
    """Bars of the first-order and total indices with their intervals, into a PNG
    (:func:`bladestrike.risk.figures.sensitivity_figure`)."""
    from .figures import save_png, sensitivity_figure

    save_png(sensitivity_figure(s), path)
