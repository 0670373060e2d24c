"""The certified first zero of y0 + v s - Re sum C exp(r s), against dense sampling + brentq."""

import numpy as np
import pytest

from bladestrike.kernels.roots import FOUND, GAVE_UP, NONE, first_root, stack_buffer
from bounds import EPS, GAP_ROUNDOFF, root_tolerance
from reference import exp_sum_gap as _g
from reference import first_sign_change as _reference


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("damped", [False, True])
def test_first_zero_against_dense_sampling(seed, damped):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 12))
    w = np.sort(4.0 * np.arange(1, n + 1) ** 2 * rng.uniform(0.9, 1.1, n))
    sigma = (rng.uniform(0.0, 0.1, n) * w) if damped else np.zeros(n)
    rates = -sigma + 1j * w
    amps = (rng.normal(size=n) + 1j * rng.normal(size=n)) / w
    u0 = amps.real.sum()
    y0 = u0 + abs(rng.normal()) * 0.05 * np.abs(amps).sum()
    v = rng.normal() * 0.5 * np.abs(amps * rates).sum()
    horizon = 3.0
    g = _g(amps, rates, y0, v)
    status, s = first_root(amps, rates, y0, v, horizon, stack_buffer())
    ref = _reference(g, horizon, int(horizon * w.max() * 400) + 20001)
    if ref is None:
        assert status == NONE
        # Certified: nothing below the kernel's round-off allowance on an even denser grid.
        scale = abs(y0) + abs(v) * horizon + np.abs(amps).sum()
        floor = -(GAP_ROUNDOFF * n + 4) * EPS * scale      # the kernel's tol0, and ours
        assert g(np.linspace(0, horizon, 400001)).min() > floor
    else:
        assert status == FOUND
        assert s == pytest.approx(ref, abs=root_tolerance(amps, rates, y0, v, ref, horizon))


def test_touch_start_cases():
    # g = 0 at the start and opening (g' > 0), closing (g' < 0), or opening like s^3.
    w = np.array([3.0, 17.0])
    rates = 1j * w
    amps = np.array([0.4 + 0.1j, -0.05 + 0.02j])
    u0 = amps.real.sum()
    u1 = (amps * rates).real.sum()
    status, s = first_root(amps, rates, u0, u1 - 0.3, 2.0, stack_buffer())   # closing at once
    assert (status, s) == (FOUND, 0.0)
    status, s = first_root(amps, rates, u0, u1 + 0.3, 2.0, stack_buffer())   # opening
    g = _g(amps, rates, u0, u1 + 0.3)
    ref = _reference(g, 2.0, 400001)
    assert status == FOUND
    assert s == pytest.approx(ref, abs=root_tolerance(amps, rates, u0, u1 + 0.3, ref, 2.0))
    assert s > 0.0


def test_triple_zero_at_start_opens():
    # g = s^3-like start: g(0) = g'(0) = g''(0) = 0, g''' > 0 (a carried particle leaving).
    w = np.array([2.0, 5.0])
    rates = 1j * w
    # u(s) = A1 cos(2 s) + A2 cos(5 s) + B1 sin(2 s) + B2 sin(5 s): choose u''(0) = 0 and
    # u'''(0) < 0 with y0 = u(0), v = u'(0).
    a1, a2 = 1.0, -4.0 / 25.0          # u''(0) = -4 a1 - 25 a2 = 0
    b1, b2 = -0.3, 0.05                # u'''(0) = -8 b1 - 125 b2 < 0, u'(0) < 0
    amps = np.array([a1 - 1j * b1, a2 - 1j * b2])
    y0 = a1 + a2
    v = 2 * b1 + 5 * b2
    g = _g(amps, rates, y0, v)
    status, s = first_root(amps, rates, y0, v, 3.0, stack_buffer())
    ref = _reference(g, 3.0, 600001)
    # The zero found is the simple crossing after the triple start.
    assert status == FOUND
    assert s == pytest.approx(ref, abs=root_tolerance(amps, rates, y0, v, ref, 3.0))
    assert s > 0.1


def test_negative_start_waits_for_the_gap_to_open():
    rates = np.array([10j])
    amps = np.array([1.0 + 0j])
    # g = -0.5 + 0 s - cos(10 s) ... shifted: starts negative, opens, closes again.
    y0 = 0.5
    g = _g(amps, rates, y0, 0.0)
    assert g(0.0)[0] < 0
    status, s = first_root(amps, rates, y0, 0.0, 2.0, stack_buffer())
    ref = _reference(g, 2.0, 200001)
    assert status == FOUND
    assert s == pytest.approx(ref, abs=root_tolerance(amps, rates, y0, 0.0, ref, 2.0))


def test_separated_for_good_stops_early():
    rates = np.array([3j, 40j])
    amps = np.array([0.01 + 0j, 0.002j])
    status, _ = first_root(amps, rates, 1.0, 2.0, 1e6, stack_buffer())
    assert status == NONE


def test_grazes_are_not_contacts():
    # g = 1 - cos(s) touches 0 at s = 2 pi k without crossing it: no zero may be reported
    # (at most the search gives up, saying so).
    rates = np.array([1j])
    amps = np.array([1.0 + 0j])
    status, s = first_root(amps, rates, 1.0, 0.0, 20.0, stack_buffer())
    assert status in (NONE, GAVE_UP)
    # Lowered by 1e-9 it crosses: the first crossing, just before 2 pi, is found.
    status, s = first_root(amps, rates, 1.0 - 1e-9, 0.0, 20.0, stack_buffer())
    assert status == FOUND
    # g ~ (s - 2 pi)^2 / 2 - 1e-9 there (the next term, x^4 / 24, moves the zero by 1e-19).
    exact = 2 * np.pi - np.sqrt(2e-9)
    assert s == pytest.approx(exact, abs=root_tolerance(amps, rates, 1.0 - 1e-9, 0.0, exact, 20.0))
