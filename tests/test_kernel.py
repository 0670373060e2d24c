"""The closed-form kernel against solve_ivp and against dense oversampled evaluation."""

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.kernels.free import spectrum
from bladestrike.kernels.peak import peak_abs
from bladestrike.modes import mode_shapes
from reference import dense_max_abs, integrate, post_impact_state

#: The kernel's default peak tolerance.
RTOL = 1e-6


def undamped(freq):
    return spectrum(np.asarray(freq, dtype=float), np.zeros(np.size(freq)))


def _harmonic(a, b, freq):
    def f(t):
        t = np.atleast_1d(t)
        return (a[:, None] * np.cos(freq[:, None] * t) + b[:, None] * np.sin(freq[:, None] * t)).sum(0)
    return f


@pytest.mark.parametrize("n,duration", [(1, 3.0), (3, 0.01), (7, 5.0), (20, 2.0), (7, 60.0)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_peak_against_dense_oversampled_evaluation(n, duration, seed):
    # Random harmonic sums with paper-like spectra (Omega_k ~ k^2) and amplitudes ~ 1/Omega_k.
    rng = np.random.default_rng(seed)
    freq = 3.9 * (np.arange(1, n + 1) ** 2) * rng.uniform(0.9, 1.1, n)
    freq.sort()
    a = rng.normal(size=n) / freq
    b = rng.normal(size=n) / freq
    f = _harmonic(a, b, freq)
    # 200 samples per period of the fastest mode, then a bounded refinement.
    samples = int(duration * freq.max() / (2 * np.pi) * 200) + 1001
    ref, tref = dense_max_abs(f, duration, samples)
    peak, tau, _ = peak_abs(a, b, undamped(freq), duration, RTOL)
    assert peak <= ref * (1 + 1e-12)              # never above the true maximum
    assert peak >= ref * (1 - RTOL)               # and within the certified tolerance
    assert abs(f(tau)[0]) == pytest.approx(peak, rel=1e-14)   # the value is attained at tau
    assert 0.0 <= tau <= duration


def test_peak_tolerance_is_not_a_grid_artefact():
    # A coarse grid (12 samples per fastest period) misses this peak by far more than 1e-6;
    # the certified search gets it to 1e-10 when asked.
    freq = np.array([3.9, 24.6, 69.0, 135.0, 223.0, 333.0, 465.0])
    a = np.zeros(7)
    b = 1.0 / freq
    f = _harmonic(a, b, freq)
    ref, _ = dense_max_abs(f, 5.0, 3_000_001)
    grid = np.linspace(0, 5.0, int(5.0 * 465 / (2 * np.pi) * 12))
    assert (ref - np.abs(f(grid)).max()) / ref > 5 * RTOL
    peak, _, _ = peak_abs(a, b, undamped(freq), 5.0, 1e-10)
    assert abs(peak - ref) / ref < 1e-10


def test_peak_at_window_edge_and_degenerate_inputs():
    freq = np.array([1.0, 5.0])
    a = np.array([0.0, 0.0])
    b = np.array([1.0, 0.0])  # sin(t): increasing on [0, 1]
    peak, tau, _ = peak_abs(a, b, undamped(freq), 1.0, RTOL)
    assert tau == 1.0 and peak == pytest.approx(np.sin(1.0), rel=1e-15)
    peak, tau, _ = peak_abs(np.zeros(2), np.zeros(2), undamped(freq), 1.0, RTOL)
    assert peak == 0.0 and tau == 0.0


CASES = [
    # beam, n, omega, direction, location, mass, e, window, pre-impact state scale
    (PAPER_BEAM, 7, 5.0, "chordwise", 5.0, 0.1, 1.0, 5.0, 0.0),
    (PAPER_BEAM, 7, 10.0, "chordwise", 3.0, 1.0, 0.5, 5.0, 0.0),
    (PAPER_BEAM, 20, 1.0, "chordwise", 1.0, 0.01, 0.0, 1.0, 0.0),
    (Beam(length=1.2, E=2e11, I=2e-9, rho=0.9, hub_radius=0.3), 10, 80.0, "flapwise", 1.1,
     0.05, 0.7, 0.3, 0.05),
    (PAPER_BEAM, 5, 5.0, "chordwise", 4.0, 0.2, 0.9, 4.0, 0.1),
]


@pytest.mark.parametrize("case", CASES)
def test_strike_against_solve_ivp(case):
    beam, n, omega, direction, a, m, e, window, scale = case
    sol = rotating_solution(beam, n, omega, direction)
    rng = np.random.default_rng(7)
    q0 = rng.normal(scale=scale * 1e-2, size=n)
    qdot0 = rng.normal(scale=scale, size=n)
    vm = -3.0 if direction == "flapwise" else 0.0
    state = np.array([q0, qdot0]) if scale else None
    r = strike(sol, a, m, e, time=1.0, window=window, particle_velocity=vm, state=state)
    ref = post_impact_state(sol.quad, sol.stiffness, omega, a, m, e, direction, q0, qdot0, vm)
    ivp = integrate(sol.quad, sol.stiffness, ref["q"], ref["qdot"], window)
    ends = mode_shapes(n, np.array([0.0, 1.0]))
    tip_row = ends[0, :, 1]
    root_row = beam.EI / beam.length**2 * ends[2, :, 0]
    tip = lambda t: tip_row @ ivp.sol(t)[:n]  # noqa: E731
    root = lambda t: root_row @ ivp.sol(t)[:n]  # noqa: E731
    samples = int(window * sol.frequencies.max() / (2 * np.pi) * 100) + 2001
    tip_max, tip_t = dense_max_abs(tip, window, samples)
    root_max, root_t = dense_max_abs(root, window, samples)
    # DOP853 at rtol 1e-12 is good to ~1e-9 relative over these windows.
    assert r.max_tip_deflection == pytest.approx(tip_max, rel=RTOL + 1e-8)
    assert r.max_root_moment == pytest.approx(root_max, rel=RTOL + 1e-8)
    assert r.time_of_max == pytest.approx(1.0 + tip_t, abs=1e-4)
    assert r.time_of_max_root_moment == pytest.approx(1.0 + root_t, abs=1e-4)
    t = np.linspace(0.0, window, 57)
    np.testing.assert_allclose(r.tip_deflection(1.0 + t), tip(t), rtol=0,
                               atol=1e-8 * tip_max)
    np.testing.assert_allclose(r.root_moment(1.0 + t), root(t), rtol=0, atol=1e-8 * root_max)
    x = np.linspace(0.0, beam.length, 11)
    shape_row = mode_shapes(n, x / beam.length)[0].T
    np.testing.assert_allclose(r.shape(x, 1.0 + window / 3), shape_row @ ivp.sol(window / 3)[:n],
                               rtol=0, atol=1e-8 * tip_max)
    # Vibration energy after impact: 1/2 qdot+^T M qdot+ + 1/2 q^T K q (numpy, from the reference).
    energy = 0.5 * ref["qdot"] @ sol.quad.M @ ref["qdot"] + 0.5 * ref["q"] @ sol.stiffness @ ref["q"]
    assert r.energy == pytest.approx(energy, rel=1e-10)
    assert r.modal_energy().sum() == pytest.approx(energy, rel=1e-10)


def test_response_zero_before_impact(paper_solution):
    r = strike(paper_solution, 5.0, 0.1, 1.0, time=1.0)
    assert np.all(r.tip_deflection(np.linspace(0.0, 0.999, 50)) == 0.0)


def test_batch_equals_single_strikes_and_is_thread_independent(paper_solution):
    import numba

    rng = np.random.default_rng(11)
    a = rng.uniform(0.5, 5.0, 64)
    m = rng.lognormal(np.log(0.1), 0.5, 64)
    e = rng.uniform(0.0, 1.0, 64)
    batch = strike_many(paper_solution, a, m, e)
    numba.set_num_threads(1)
    try:
        serial = strike_many(paper_solution, a, m, e)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for key in batch:
        assert np.array_equal(batch[key], serial[key])
    for i in (0, 17, 63):
        one = strike(paper_solution, a[i], m[i], e[i])
        assert one.max_tip_deflection == batch["max_tip_deflection"][i]
        assert one.impulse == batch["impulse"][i]


def test_peaks_not_asked_for_are_not_computed(paper_solution):
    r = strike_many(paper_solution, 5.0, 0.1, 1.0, peaks=())
    assert np.isnan(r["max_tip_deflection"][0]) and np.isnan(r["max_root_moment"][0])
    assert r["impulse"][0] > 0


def test_batched_series_equals_dense_numpy_closed_form(paper_solution):
    # The batched, parallel series kernel against a plain numpy evaluation of
    # eta(t) = eta0 cos(Omega t) + etadot0 / Omega sin(Omega t) for 5 strikes.
    from bladestrike.strike import response_series

    rng = np.random.default_rng(5)
    r = strike_many(paper_solution, rng.uniform(0, 5, 5), rng.uniform(0.01, 1, 5),
                    rng.uniform(0, 1, 5), modal=True)
    tau = np.linspace(0.0, 3.0, 301)
    w = paper_solution.frequencies
    x = np.array([0.0, 1.7, 5.0])
    coef = paper_solution.shape_coefficients(x)
    got = response_series(paper_solution, r["modal"], coef, tau)
    for s in range(5):
        eta = (r["modal"][s, 0][:, None] * np.cos(w[:, None] * tau)
               + (r["modal"][s, 1] / w)[:, None] * np.sin(w[:, None] * tau))
        np.testing.assert_allclose(got[s], coef @ eta, rtol=1e-12, atol=1e-15)
    # The tip row equals the tip coefficients (phi(L) V).
    np.testing.assert_allclose(coef[2], paper_solution.tip_coefficients, rtol=1e-12)


def test_long_window_of_ten_thousand_periods_has_no_phasor_drift():
    # 1e4 periods of the slowest mode: the grid phasors are advanced segment by segment
    # (re-anchored every 64 segments). A drift would make the search miss the true maximum
    # or report a value the response does not take; both are checked against a direct
    # numpy evaluation: 16 samples per fastest period, where a sample is within
    # D2 h^2 / 8 = 6.3e-4 of any maximum next to it (D2 = sum R_k Omega_k^2), then Newton
    # from every local maximum within 2e-3 of the best sample.
    freq = np.array([1.0, 6.27, 17.5])
    a = np.array([0.3, -0.05, 0.01])
    b = np.array([0.7, 0.04, -0.02])
    duration = 1e4 * 2 * np.pi / freq[0]
    peak, tau, _ = peak_abs(a, b, undamped(freq), duration, RTOL)
    f = _harmonic(a, b, freq)
    t = np.linspace(0.0, duration, int(duration * freq.max() / (2 * np.pi) * 16) + 1)
    y = np.concatenate([np.abs(f(c)) for c in np.array_split(t, 32)])
    local = np.flatnonzero((y[1:-1] >= y[:-2]) & (y[1:-1] >= y[2:])) + 1
    s = t[local[y[local] >= y.max() * (1 - 2e-3)]]
    for _ in range(30):
        d1 = (freq * (b * np.cos(np.outer(s, freq)) - a * np.sin(np.outer(s, freq)))).sum(1)
        d2 = -(freq**2 * (a * np.cos(np.outer(s, freq)) + b * np.sin(np.outer(s, freq)))).sum(1)
        s = s - d1 / d2
    best = max(y.max(), np.abs(f(s)).max())
    assert peak <= best * (1 + 1e-12)
    assert peak >= best * (1 - RTOL)
    assert abs(f(tau)[0]) == pytest.approx(peak, rel=1e-12)
