"""Strike-parameter distributions and seeded block streams (bladestrike.scene.sampling).

Every sample is drawn through :func:`draw` (the campaign's only path to random numbers) and
compared with the target distribution from scipy.stats or a closed form. Seeds are stated;
a KS p-value below 1e-3 or a frequency off by more than 5 sigma fails.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from bladestrike.scene.distributions import parse_distribution
from bladestrike.scene.sampling import BLOCK, PARAMETERS, draw

INF = math.inf
N = 30000  # spans four random blocks of 8192


def dist(value, low=-INF, high=INF, low_open=False):
    return parse_distribution("[test]", value, low, high, low_open)


def with_target(name, target):
    """A full set of distributions: ``target`` for ``name``, the others non-constant too,
    so that the target's stream position within each block is not trivially the first."""
    d = {
        "time": dist({"dist": "uniform", "low": 0.0, "high": 10.0}, 0.0),
        "location": dist({"dist": "uniform", "low": 0.5, "high": 5.0}, 0.0, 5.0),
        "mass": dist({"dist": "lognormal", "median": 0.1, "sigma": 0.5}, 0.0, INF, True),
        "restitution": dist({"dist": "uniform", "low": 0.0, "high": 1.0}, 0.0, 1.0),
        "omega": dist(5.0, 0.0),
    }
    d[name] = target
    return d


def sample(target, seed, name="mass", n=N):
    x = draw(with_target(name, target), seed, 0, n)[name]
    assert x.shape == (n,) and np.isfinite(x).all()
    return x


# ---------------------------------------------------------------- each distribution

def test_constant():
    x = sample(dist(0.25), seed=1)
    assert np.all(x == 0.25)


def test_uniform_ks():
    x = sample(dist({"dist": "uniform", "low": 0.5, "high": 4.5}), seed=101)
    assert x.min() >= 0.5 and x.max() < 4.5
    assert stats.kstest(x, stats.uniform(loc=0.5, scale=4.0).cdf).pvalue > 1e-3


def test_normal_ks():
    x = sample(dist({"dist": "normal", "mean": -1.5, "std": 2.5}), seed=102, name="time")
    assert stats.kstest(x, stats.norm(loc=-1.5, scale=2.5).cdf).pvalue > 1e-3


def _truncnorm_cdf(mean, std, low, high):
    # Closed form of a normal conditioned on [low, high], written with survival functions
    # so that it stays accurate in a far tail: F(x) = (Q(l) - Q(x)) / (Q(l) - Q(h)).
    ql, qh = stats.norm.sf((low - mean) / std), stats.norm.sf((high - mean) / std)

    def cdf(x):
        return (ql - stats.norm.sf((np.asarray(x) - mean) / std)) / (ql - qh)
    return cdf


@pytest.mark.parametrize("mean,std,low,high,seed", [
    (0.3, 0.4, 0.0, 1.0, 103),      # both bounds active
    (2.0, 1.0, 0.5, 9.0, 104),      # mostly the lower bound
    (0.0, 1.0, 5.0, 6.0, 105),      # a far tail: 5 to 6 sigma
])
def test_truncnormal_ks_and_bounds(mean, std, low, high, seed):
    d = dist({"dist": "truncnormal", "mean": mean, "std": std, "low": low, "high": high})
    x = sample(d, seed=seed, name="time")
    assert x.min() >= low and x.max() <= high
    assert stats.kstest(x, _truncnorm_cdf(mean, std, low, high)).pvalue > 1e-3


def test_lognormal_ks_and_median():
    median, sigma = 0.1, 0.5
    x = sample(dist({"dist": "lognormal", "median": median, "sigma": sigma}), seed=106)
    assert x.min() > 0.0
    assert stats.kstest(x, stats.lognorm(s=sigma, scale=median).cdf).pvalue > 1e-3
    # log X ~ N(log median, sigma^2); the sample median of n normals has standard deviation
    # sqrt(pi / 2) sigma / sqrt(n).
    sd = math.sqrt(math.pi / 2) * sigma / math.sqrt(x.size)
    assert abs(math.log(np.median(x)) - math.log(median)) < 5 * sd


@pytest.mark.parametrize("value,ref,seed", [
    ({"dist": "beta", "a": 2.0, "b": 5.0, "low": 0.5, "high": 4.5},
     stats.beta(2.0, 5.0, loc=0.5, scale=4.0), 107),
    ({"dist": "beta", "a": 0.7, "b": 0.9}, stats.beta(0.7, 0.9), 108),  # default [0, 1]
])
def test_beta_ks(value, ref, seed):
    x = sample(dist(value), seed=seed, name="restitution")
    lo, hi = ref.support()
    assert x.min() >= lo and x.max() <= hi
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3


@pytest.mark.parametrize("weights,seed", [([1.0, 2.0, 7.0, 0.0], 109), (None, 110)])
def test_empirical_frequencies(weights, seed):
    values = [0.01, 0.1, 1.0, 3.0]
    spec = {"dist": "empirical", "values": values}
    if weights is not None:
        spec["weights"] = weights
    x = sample(dist(spec), seed=seed)
    w = np.ones(len(values)) if weights is None else np.asarray(weights)
    p = w / w.sum()
    counts = np.array([(x == v).sum() for v in values])
    assert counts.sum() == x.size  # nothing outside the listed values
    sigma = np.sqrt(x.size * p * (1 - p))
    assert np.all(np.abs(counts - x.size * p) <= 5 * sigma + 1e-12)
    keep = p > 0
    assert stats.chisquare(counts[keep], x.size * p[keep]).pvalue > 1e-3


# ---------------------------------------------------------------- block streams

def all_random():
    return with_target("omega", dist({"dist": "truncnormal", "mean": 5.0, "std": 1.0,
                                      "low": 3.0, "high": 7.0}, 0.0))


@pytest.mark.parametrize("start,stop", [
    (12345, 23456), (0, 1), (8191, 8193), (BLOCK, 2 * BLOCK), (16383, 24577), (29999, 30000),
    (5, 5),
])
def test_subrange_equals_slice_of_longer_draw(start, stop):
    dists, seed = all_random(), 20261213
    full = draw(dists, seed, 0, 30000)
    part = draw(dists, seed, start, stop)
    for name in PARAMETERS:
        assert part[name].shape == (stop - start,)
        np.testing.assert_array_equal(part[name], full[name][start:stop])


def test_same_seed_same_values_different_seed_different_values():
    dists = all_random()
    a, b, c = (draw(dists, s, 100, 9000) for s in (7, 7, 8))
    for name in PARAMETERS:
        np.testing.assert_array_equal(a[name], b[name])
        assert not np.any(a[name] == c[name])


def test_blocks_are_not_copies_of_each_other():
    x = draw(all_random(), 3, 0, 3 * BLOCK)["location"].reshape(3, BLOCK)
    for i in range(3):
        for j in range(i + 1, 3):
            assert not np.any(x[i] == x[j])


def test_documented_stream_layout():
    # Module contract: block b uses PCG64(SeedSequence(seed, spawn_key=(b,))) and draws a
    # full block of every random parameter in PARAMETERS order (constants draw nothing).
    seed, b = 424242, 2
    dists = with_target("omega", dist(5.0, 0.0))
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(b,))))
    ref = {"time": rng.uniform(0.0, 10.0, BLOCK), "location": rng.uniform(0.5, 5.0, BLOCK),
           "mass": rng.lognormal(math.log(0.1), 0.5, BLOCK),
           "restitution": rng.uniform(0.0, 1.0, BLOCK)}
    got = draw(dists, seed, b * BLOCK + 10, (b + 1) * BLOCK)
    for name, values in ref.items():
        np.testing.assert_array_equal(got[name], values[10:])
    assert np.all(got["omega"] == 5.0)


# ---------------------------------------------------------------- quasi-random samplers
# A scrambled Sobol' point set of 2^m points is a net: each one-dimensional projection holds
# exactly one point in each interval [j / 2^m, (j + 1) / 2^m) (Owen's scrambling keeps the
# net property); a Latin hypercube holds one per interval by construction. Two exact
# consequences over one block of N = BLOCK points, checked below against scipy.stats' CDFs
# (independent of the inverse CDFs the sampler maps through):
# * the empirical CDF of a continuous parameter is within 1/N of its CDF everywhere: the
#   Kolmogorov-Smirnov distance is <= 1/N (independent draws give ~ 1/sqrt(N), 90x more);
# * a value of a discrete parameter whose probability is w is drawn N w +- 2 times (the
#   cells partly covered by its interval of u, one at each end, hold one point or none).
QUASI = ("sobol", "lhs")
KS_NET = 1.0 / BLOCK + 1e-12        # + the rounding of cdf(ppf(u)) ~ 1e-16


def quasi_sample(target, sampler, seed=5, name="mass", blocks=1):
    x = draw(with_target(name, target), seed, 0, blocks * BLOCK, sampler)[name]
    assert np.isfinite(x).all()
    return x


@pytest.mark.parametrize("sampler", QUASI)
@pytest.mark.parametrize("value, cdf", [
    ({"dist": "uniform", "low": 0.5, "high": 5.0}, stats.uniform(0.5, 4.5).cdf),
    ({"dist": "normal", "mean": 1.0, "std": 0.3}, stats.norm(1.0, 0.3).cdf),
    ({"dist": "truncnormal", "mean": 1.0, "std": 0.5, "low": 0.8, "high": 2.0},
     stats.truncnorm(-0.4, 2.0, loc=1.0, scale=0.5).cdf),
    ({"dist": "lognormal", "median": 0.1, "sigma": 0.5}, stats.lognorm(0.5, scale=0.1).cdf),
    ({"dist": "beta", "a": 2.0, "b": 5.0, "low": 0.1, "high": 0.9},
     stats.beta(2.0, 5.0, loc=0.1, scale=0.8).cdf),
])
def test_quasi_random_block_is_stratified_in_every_distribution(sampler, value, cdf):
    for block in range(2):
        x = quasi_sample(dist(value), sampler, blocks=2)[block * BLOCK:(block + 1) * BLOCK]
        assert stats.kstest(x, cdf).statistic <= KS_NET


@pytest.mark.parametrize("sampler", QUASI)
def test_quasi_random_uniform_input_has_one_point_per_cell(sampler):
    x = quasi_sample(dist({"dist": "uniform", "low": 0.5, "high": 5.0}), sampler,
                     name="location")
    cells = np.floor((x - 0.5) / 4.5 * BLOCK).astype(int)
    assert np.array_equal(np.sort(cells), np.arange(BLOCK))


@pytest.mark.parametrize("sampler", QUASI)
def test_quasi_random_empirical_frequencies_within_two_of_expected(sampler):
    values, weights = [0.05, 0.1, 0.4, 1.0], [1.0, 2.5, 0.5, 3.0]
    x = quasi_sample(dist({"dist": "empirical", "values": values, "weights": weights}, 0.0),
                     sampler)
    expected = BLOCK * np.array(weights) / sum(weights)
    counts = np.array([(x == v).sum() for v in values])
    assert counts.sum() == BLOCK and np.all(np.abs(counts - expected) <= 2)


@pytest.mark.parametrize("sampler", QUASI)
def test_quasi_random_poisson_flock_counts_within_two_of_expected(sampler):
    from bladestrike.scene.sampling import parse_flock

    flock = parse_flock({"count": {"dist": "poisson", "mean": 3.0},
                         "arrival": {"dist": "uniform", "low": 0.0, "high": 0.1}}, 1.0)
    n = flock.sample_counts(np.random.default_rng(2), BLOCK, sampler)
    for k in range(12):
        assert abs((n == k).sum() - BLOCK * stats.poisson.pmf(k, 3.0)) <= 2, k


@pytest.mark.parametrize("sampler", QUASI)
@pytest.mark.parametrize("start, stop", [(0, 100), (8000, 8400), (100, 3 * BLOCK - 7)])
def test_quasi_random_subrange_equals_slice_of_longer_draw(sampler, start, stop):
    d = with_target("mass", dist({"dist": "lognormal", "median": 0.1, "sigma": 0.5}, 0.0))
    whole = draw(d, 11, 0, 3 * BLOCK, sampler)
    part = draw(d, 11, start, stop, sampler)
    for name in PARAMETERS:
        assert np.array_equal(part[name], whole[name][start:stop]), name


@pytest.mark.parametrize("sampler", QUASI)
def test_quasi_random_blocks_are_independent_scrambles(sampler):
    d = with_target("mass", dist({"dist": "lognormal", "median": 0.1, "sigma": 0.5}, 0.0))
    x = draw(d, 11, 0, 2 * BLOCK, sampler)["mass"]
    assert not np.array_equal(np.sort(x[:BLOCK]), np.sort(x[BLOCK:]))
    assert not np.array_equal(x, draw(d, 12, 0, 2 * BLOCK, sampler)["mass"])


def test_unknown_sampler_is_refused_naming_the_key():
    from bladestrike.scene.parsing import parse_scene

    text = (Path(__file__).resolve().parents[1] / "campaigns" / "bench.toml").read_text()
    text = text.replace("seed = 20261213", 'seed = 20261213\nsampler = "halton"')
    with pytest.raises(ValueError, match=r"\[strikes\]\.sampler must be one of random, sobol, lhs"):
        parse_scene(text)
