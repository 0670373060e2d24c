"""Statistics of a campaign's columns: exceedance probabilities and their intervals,
the complete blocks of a quasi-random campaign, and the parsing of thresholds.

Exceedance of a threshold v by column X: p = k / N with k = #{X > v}; its Monte Carlo
standard error sqrt(p (1 - p) / N); and the 95 % Wilson score interval
(Wilson, J. Am. Stat. Assoc. 22 (1927) 209-212; scipy.stats.binomtest's ``"wilson"``
method, without continuity correction), which stays inside [0, 1] and is not degenerate
at k = 0 or k = N.

Under a quasi-random sampler (``[strikes].sampler = "sobol"`` or ``"lhs"``) the rows are not
independent, and the binomial intervals do not apply. Each complete block of
:data:`bladestrike.scene.sampling.BLOCK` rows is an independent scramble (randomised QMC,
:mod:`bladestrike.scene.sampling`), so its estimate p_b is an independent unbiased estimate of
p: the summary gives their mean, its standard error s / sqrt(R) over the R complete blocks,
and the Student t interval with R - 1 degrees of freedom (scipy.stats.t; L'Ecuyer & Lemieux,
"Recent advances in randomized quasi-Monte Carlo methods", 2002). Rows past the last
complete block do not enter these figures; with fewer than two complete blocks there is no
interval (NaN).
"""

import math

import numpy as np

from ..outputs import INPUT_COLUMNS
from ..scene.sampling import BLOCK


def wilson_bounds(k, n, confidence_level=0.95):
    """Wilson score intervals of binomial proportions k / n, elementwise (arrays k, n >= 1).

    Newcombe's (1998) closed form, term for term as scipy.stats.binomtest's
    ``proportion_ci(method="wilson")`` computes it (the same floats), for many k at once.
    """
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    from scipy.special import ndtri  # here: see rqmc_interval

    z = ndtri(0.5 + 0.5 * confidence_level)
    p = k / n
    denom = 2 * (n + z**2)
    center = (2 * n * p + z**2) / denom
    delta = z / denom * np.sqrt(4 * n * p * (1 - p) + z**2)
    return np.where(k == 0, 0.0, center - delta), np.where(k == n, 1.0, center + delta)


def wilson_interval(k, n, confidence_level=0.95):
    """Wilson score interval of a binomial proportion k / n (NaN for n = 0)."""
    if n == 0:
        return (math.nan, math.nan)
    lo, hi = wilson_bounds(k, n, confidence_level)
    return (float(lo), float(hi))


def normal_interval(p, cov, confidence_level=0.95):
    """The normal interval of an estimate p with coefficient of variation cov:
    p (1 -+ z cov), z the two-sided normal quantile, the lower end kept >= 0."""
    from scipy.special import ndtri  # here: see rqmc_interval

    z = ndtri(0.5 + 0.5 * confidence_level)
    return max(0.0, p * (1.0 - z * cov)), p * (1.0 + z * cov)


def rqmc_interval(estimates, confidence_level=0.95):
    """Mean, standard error and Student t interval of independent randomised-QMC
    estimates (NaN error and interval for fewer than two)."""
    x = np.asarray(estimates, dtype=float)
    if x.size < 2:
        return (float(x[0]) if x.size else math.nan), math.nan, (math.nan, math.nan)
    mean = float(x.mean())
    se = float(x.std(ddof=1)) / math.sqrt(x.size)
    # scipy.stats (and scipy.special) are imported where they are used: at the top they
    # cost 1-3 s of start-up that every command would pay (the command line imports this
    # module to build its parser).
    from scipy.stats import t as student_t

    half = float(student_t.ppf(0.5 + confidence_level / 2.0, x.size - 1)) * se
    return mean, se, (mean - half, mean + half)


def exceedance(k, n, block_k=None):
    """P(X > v) from the counts k = #{X > v} of each threshold v, with its standard error
    and 95 % interval.

    One function for the summary's thresholds, its boolean columns and the bands of the
    exceedance curves (:func:`bladestrike.risk.figures.campaign_figure`); the counts come
    from :func:`bladestrike.risk.scan.scan`.

    Parameters
    ----------
    k : array_like of int, shape (M,)
        Rows above each threshold, of ``n`` rows.
    n : int
        Rows counted.
    block_k : ndarray, shape (R, M), optional
        The counts in each complete block of BLOCK rows of a quasi-random campaign (the R
        independent scrambles); None for independent rows.

    Returns
    -------
    dict of ndarray, shape (M,)
        ``exceedances`` (k), ``probability``, ``std_error``, ``ci95_low``, ``ci95_high``:
        binomial k / n with Wilson intervals for independent rows; the mean of the blocks'
        estimates k_b / BLOCK with the Student t interval over them (clipped to [0, 1])
        under a quasi-random sampler (module docstring).
    """
    k = np.asarray(k, dtype=np.int64)
    if block_k is None:
        if n == 0:
            nan = np.full(k.shape, math.nan)
            return {"exceedances": k, "probability": nan, "std_error": nan, "ci95_low": nan,
                    "ci95_high": nan}
        p = k / n
        lo, hi = wilson_bounds(k, n)
        return {"exceedances": k, "probability": p, "std_error": np.sqrt(p * (1 - p) / n),
                "ci95_low": lo, "ci95_high": hi}
    est = np.asarray(block_k, dtype=float).reshape(-1, k.size) / BLOCK
    out = [rqmc_interval(est[:, j]) for j in range(k.size)]
    return {"exceedances": k, "probability": np.array([o[0] for o in out]),
            "std_error": np.array([o[1] for o in out]),
            "ci95_low": np.array([max(o[2][0], 0.0) for o in out]),
            "ci95_high": np.array([min(o[2][1], 1.0) for o in out])}


def proportion(k, n, block_k=None):
    """(k, p, std_error, ci95_low, ci95_high) of one count k of n rows, as Python numbers
    (:func:`exceedance`)."""
    e = exceedance([k], n, None if block_k is None else np.reshape(block_k, (-1, 1)))
    return (int(e["exceedances"][0]), *(float(e[key][0]) for key in
                                        ("probability", "std_error", "ci95_low", "ci95_high")))


def parse_condition(text, sep, columns, what):
    """``COLUMN<sep>VALUE`` -> (column, value): COLUMN one of ``columns``, VALUE a finite
    number; messages name ``what`` (``--threshold``, ``event``)."""
    name, found, value = text.partition(sep)
    name, value = name.strip(), value.strip()
    if not found:
        raise ValueError(f"{what} must be COLUMN{sep}VALUE, got {text!r}")
    if name not in columns:
        raise ValueError(f"{what} column must be one of {', '.join(columns)}; got {name!r}")
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"{what} value must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{what} value must be finite, got {value!r}")
    return name, v


def parse_threshold(text, columns):
    """``COLUMN=VALUE`` -> (column, value); the column must be an output of the campaign."""
    return parse_condition(text, "=", columns, "--threshold")


def output_columns(names):
    """The output columns among the column ``names`` (a DataFrame or a mapping gives its
    column names), in their order: the campaign's inputs left out."""
    return [c for c in names if c not in INPUT_COLUMNS]
