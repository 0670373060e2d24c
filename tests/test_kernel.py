"""The closed-form kernel against solve_ivp and against dense oversampled evaluation."""

import os

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.kernels.free_response import spectrum
from bladestrike.kernels.peak import peak_abs
from bladestrike.model.modes import mode_shapes
from bounds import EPS, harmonic_rounding, peak_noise
from bounds import PEAK_RTOL as RTOL
from reference import (
    dense_max_abs,
    harmonic_max_abs,
    integrate,
    modal_matrices,
    output_harmonics,
    post_impact_state,
    root_moment_row,
)

#: reference.integrate's relative tolerance (DOP853).
IVP_RTOL = 1e-12


def undamped(freq):
    return spectrum(np.asarray(freq, dtype=float), np.zeros(np.size(freq)))


def _harmonic(a, b, freq):
    def f(t):
        t = np.atleast_1d(t)
        return (a[:, None] * np.cos(freq[:, None] * t) + b[:, None] * np.sin(freq[:, None] *
        t)).sum(0)
    return f


def _slack(a, b, freq, duration):
    # What two double evaluations of |y| at one time may differ by (the phase Omega_k t
    # rounded: ~1e-12 R_k at 1.3e4 rad) plus the search's certified rounding allowance.
    return harmonic_rounding(a, b, freq, duration) + peak_noise(a, b)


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
    # The reference: 64 samples per fastest period, Newton in every interval that can hold
    # the maximum (reference.harmonic_max_abs); a value f takes, at the true maximum.
    ref, _ = harmonic_max_abs(a, b, freq, duration, per_period=64)
    peak, tau, _ = peak_abs(a, b, undamped(freq), duration, RTOL)
    slack = _slack(a, b, freq, duration)
    # The certificate (kernels/peak.py): a value of |y|, so not above the maximum, and
    # M >= max / (1 + rtol) - noise; both up to the phase rounding of the two evaluations.
    assert peak <= ref + slack
    assert peak >= ref / (1 + RTOL) - slack
    assert abs(abs(f(tau)[0]) - peak) <= slack   # the value is attained at tau
    assert 0.0 <= tau <= duration


def test_peak_tolerance_is_not_a_grid_artefact():
    # A coarse grid (12 samples per fastest period) misses this peak by far more than 1e-6;
    # the certified search gets it to 1e-10 when asked.
    freq = np.array([3.9, 24.6, 69.0, 135.0, 223.0, 333.0, 465.0])
    a = np.zeros(7)
    b = 1.0 / freq
    f = _harmonic(a, b, freq)
    ref, _ = harmonic_max_abs(a, b, freq, 5.0, per_period=64)
    grid = np.linspace(0, 5.0, int(5.0 * 465 / (2 * np.pi) * 12))
    assert (ref - np.abs(f(grid)).max()) / ref > 5 * RTOL
    peak, _, _ = peak_abs(a, b, undamped(freq), 5.0, 1e-10)
    slack = _slack(a, b, freq, 5.0)
    assert ref / (1 + 1e-10) - slack <= peak <= ref + slack


def test_peak_at_window_edge_and_degenerate_inputs():
    freq = np.array([1.0, 5.0])
    a = np.array([0.0, 0.0])
    b = np.array([1.0, 0.0])  # sin(t): increasing on [0, 1]
    peak, tau, _ = peak_abs(a, b, undamped(freq), 1.0, RTOL)
    assert tau == 1.0 and abs(peak - np.sin(1.0)) <= _slack(a, b, freq, 1.0)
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
    root_row = root_moment_row(modal_matrices(beam, n), omega, direction, a)[0]
    tip = lambda t: tip_row @ ivp.sol(t)[:n]  # noqa: E731
    root = lambda t: root_row @ ivp.sol(t)[:n]  # noqa: E731
    samples = int(window * sol.frequencies.max() / (2 * np.pi) * 100) + 2001
    tip_max, tip_t = dense_max_abs(tip, window, samples)
    root_max, root_t = dense_max_abs(root, window, samples)
    # DOP853's local error is held below rtol |y| per step; this linear conservative system
    # does not amplify it (its propagator is an isometry in the energy norm), so the global
    # error is at most steps * rtol relative: 4e-9 .. 1.8e-8 here.
    ivp_err = ivp.t.size * IVP_RTOL
    assert r.max_tip_deflection == pytest.approx(tip_max, rel=RTOL + ivp_err)
    assert r.max_root_moment == pytest.approx(root_max, rel=RTOL + ivp_err)
    # Times of isolated maxima: a value within delta of the maximum y* lies within
    # sqrt(2 delta y* / |y''|) of its time; the kernel's value is within RTOL, the
    # reference's interpolant within ivp_err.
    for got, value, at, row in ((r.time_of_max, tip_max, tip_t, tip_row),
                                (r.time_of_max_root_moment, root_max, root_t, root_row)):
        ha, hb, hf = output_harmonics(sol.quad, sol.stiffness, ref["q"], ref["qdot"], row)
        curvature = abs(np.sum(hf**2 * (ha * np.cos(hf * at) + hb * np.sin(hf * at))))
        assert got == pytest.approx(1.0 + at,
                                    abs=np.sqrt(2 * (RTOL + ivp_err) * value / curvature))
    t = np.linspace(0.0, window, 57)
    np.testing.assert_allclose(r.tip_deflection(1.0 + t), tip(t), rtol=0,
                               atol=ivp_err * tip_max)
    np.testing.assert_allclose(r.root_moment(1.0 + t), root(t), rtol=0,
                               atol=ivp_err * root_max)
    x = np.linspace(0.0, beam.length, 11)
    shape_row = mode_shapes(n, x / beam.length)[0].T
    np.testing.assert_allclose(r.shape(x, 1.0 + window / 3), shape_row @ ivp.sol(window / 3)[:n],
                               rtol=0, atol=ivp_err * tip_max)
    # Vibration energy after impact: 1/2 qdot+^T M qdot+ + 1/2 q^T K q (numpy, from the
    # reference). The reference state solves an (n + 2) system of condition kappa to
    # kappa (n + 2) eps, doubled in a quadratic form; the kernel's modal sum departs from
    # the quadratic form by V^T M V - I (3 n eps, bounds.eigenvalue_error_bound), and both
    # sums of n^2 products by n eps each.
    energy = (0.5 * ref["qdot"] @ sol.quad.M @ ref["qdot"]
              + 0.5 * ref["q"] @ sol.stiffness @ ref["q"])
    energy_rtol = (2 * ref["condition"] * (n + 2) + 5 * n) * EPS
    assert r.energy == pytest.approx(energy, rel=energy_rtol)
    assert r.modal_energy().sum() == pytest.approx(energy, rel=energy_rtol)


def test_response_zero_before_impact(paper_solution):
    r = strike(paper_solution, 5.0, 0.1, 1.0, time=1.0)
    assert np.all(r.tip_deflection(np.linspace(0.0, 0.999, 50)) == 0.0)


def test_batch_equals_single_strikes_and_is_thread_independent(paper_solution, monkeypatch):
    # Enough strikes for ranges on two threads (STRIKES_PER_BLOCK strikes a range at least),
    # the ranges recorded: the threaded batch ran in several, the serial one in none.
    import numba

    from bladestrike.kernels.batch import STRIKES_PER_BLOCK
    from bladestrike.strikes import threads

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread on this machine: no threaded batch to compare")
    n = 4 * STRIKES_PER_BLOCK + 5
    rng = np.random.default_rng(11)
    a = rng.uniform(0.5, 5.0, n)
    m = rng.lognormal(np.log(0.1), 0.5, n)
    e = rng.uniform(0.0, 1.0, n)
    ranges, pool = [], threads._pool

    class Recording:
        def __init__(self, workers):
            self.pool = pool(workers)

        def submit(self, kernel, lo, hi, *args):
            ranges.append((lo, hi))
            return self.pool.submit(kernel, lo, hi, *args)

    monkeypatch.setattr(threads, "_pool", Recording)
    batch = strike_many(paper_solution, a, m, e)
    assert len(ranges) >= 2 and sorted(ranges)[0][0] == 0 and max(r[1] for r in ranges) == n
    ranges.clear()
    numba.set_num_threads(1)
    try:
        serial = strike_many(paper_solution, a, m, e)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert ranges == []
    for key in batch:
        assert np.array_equal(batch[key], serial[key])
    for i in (0, 17, n - 1):
        one = strike(paper_solution, a[i], m[i], e[i])
        assert one.max_tip_deflection == batch["max_tip_deflection"][i]
        assert one.impulse == batch["impulse"][i]


def _impulses_in_child(locations):
    # In a forked child: a batch large enough for two threads (kernels.batch
    # STRIKES_PER_BLOCK = 64 strikes a range at least).
    return strike_many(rotating_solution(PAPER_BEAM, 7, 5.0), locations, 0.1, 0.5)["impulse"]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the platform does not fork")
def test_a_forked_child_runs_batches_on_threads_of_its_own(paper_solution):
    # strike_many keeps a thread pool for the process; a child forked after it started
    # has the pool's record but not its threads, and must start its own (a pool without
    # threads would never run a range: the child would hang, caught by the timeout).
    import multiprocessing

    import numba

    if numba.get_num_threads() < 2:
        pytest.skip("one numba thread: no pool")
    a = np.linspace(0.5, 5.0, 512)
    expected = strike_many(paper_solution, a, 0.1, 0.5)["impulse"]     # the pool now exists
    with multiprocessing.get_context("fork").Pool(1) as pool:
        got = pool.apply_async(_impulses_in_child, (a,)).get(timeout=300)
    assert np.array_equal(got, expected)


def test_peaks_not_asked_for_are_not_computed(paper_solution):
    r = strike_many(paper_solution, 5.0, 0.1, 1.0, peaks=())
    assert np.isnan(r["max_tip_deflection"][0]) and np.isnan(r["max_root_moment"][0])
    assert r["impulse"][0] > 0


def test_batched_series_equals_dense_numpy_closed_form(paper_solution):
    # The batched, parallel series kernel against a plain numpy evaluation of
    # eta(t) = eta0 cos(Omega t) + etadot0 / Omega sin(Omega t) for 5 strikes.
    from bladestrike.strikes.free_response import response_series

    rng = np.random.default_rng(5)
    r = strike_many(paper_solution, rng.uniform(0, 5, 5), rng.uniform(0.01, 1, 5),
                    rng.uniform(0, 1, 5), modal=True)
    tau = np.linspace(0.0, 3.0, 301)
    w = paper_solution.frequencies
    x = np.array([0.0, 1.7, 5.0])
    coef = paper_solution.shape_coefficients(x)
    got = response_series(paper_solution, r["modal"], coef, tau)
    for s in range(5):
        eta0, etadot0 = r["modal"][s]
        eta = (eta0[:, None] * np.cos(w[:, None] * tau)
               + (etadot0 / w)[:, None] * np.sin(w[:, None] * tau))
        for p in range(3):
            # Two evaluations of one harmonic sum (bounds.harmonic_rounding).
            bound = harmonic_rounding(coef[p] * eta0, coef[p] * etadot0 / w, w, tau.max())
            assert np.max(np.abs(got[s, p] - coef[p] @ eta)) <= bound
    # The tip row equals the tip coefficients (phi(L) V): the same mode values times V,
    # summed in another order (n eps |phi(L)| |V|).
    tip = paper_solution.tip_coefficients
    ends = mode_shapes(7, np.array([1.0]))[0][:, 0]
    bound = 7 * EPS * (np.abs(ends) @ np.abs(paper_solution.vectors))
    assert np.all(np.abs(coef[2] - tip) <= bound)


def test_long_window_of_ten_thousand_periods_has_no_phasor_drift():
    # 1e4 periods of the slowest mode: the grid phasors are advanced segment by segment
    # (re-anchored every 64 segments). A drift would make the search miss the true maximum
    # or report a value the response does not take; both are checked against a direct
    # numpy evaluation (reference.harmonic_max_abs: 16 samples per fastest period, Newton in
    # every interval that can hold the maximum). Phases reach 1.1e6 rad, so two evaluations
    # of one value may differ by ~eps Omega_k t R_k (bounds.harmonic_rounding: 5e-11 here).
    freq = np.array([1.0, 6.27, 17.5])
    a = np.array([0.3, -0.05, 0.01])
    b = np.array([0.7, 0.04, -0.02])
    duration = 1e4 * 2 * np.pi / freq[0]
    peak, tau, _ = peak_abs(a, b, undamped(freq), duration, RTOL)
    f = _harmonic(a, b, freq)
    best, _ = harmonic_max_abs(a, b, freq, duration)
    slack = _slack(a, b, freq, duration)
    assert peak <= best + slack
    assert peak >= best / (1 + RTOL) - slack
    assert abs(abs(f(tau)[0]) - peak) <= slack


#: Strikes of the paper's beam whose maxima the search is held to against the dense
#: reference: n, omega [rad/s], window [s], location [m], mass [kg], restitution, damping.
#: Ordinary (the benchmark scene's), e = 0 and 1, many modes, long windows (several grid
#: segments), high speed, damping, a tiny particle (amplitudes ~1e-9 of the ordinary).
BEAM_STRIKES = [
    (7, 5.0, 5.0, 4.0, 0.1, 0.5, 0.0),
    (7, 5.0, 5.0, 2.3, 0.3, 0.0, 0.0),
    (7, 5.0, 5.0, 5.0, 0.1, 1.0, 0.0),
    (40, 5.0, 5.0, 3.1, 0.1, 0.5, 0.0),
    (7, 5.0, 50.0, 4.4, 0.1, 0.7, 0.0),
    (20, 10.0, 50.0, 1.7, 0.05, 0.3, 0.0),
    (7, 60.0, 5.0, 3.6, 0.2, 0.8, 0.0),
    (12, 5.0, 5.0, 4.2, 0.1, 0.6, 0.02),
    (7, 5.0, 5.0, 3.3, 1e-9, 0.5, 0.0),
]


def _beam_response(n, omega, location, mass, restitution, zeta):
    # Tip and root-moment amplitudes (a, b) of a strike's free response and its spectrum.
    sol = rotating_solution(PAPER_BEAM, n, omega)
    spec = spectrum(sol.frequencies, np.full(n, zeta))
    eta, etadot = strike_many(sol, location, mass, restitution, modal=True,
                              damping=zeta)["modal"][0]
    coef = np.vstack([sol.tip_coefficients, sol.root_moment_coefficients])
    return spec, coef * eta, coef * (etadot + spec[1] * eta) / spec[2]


def _reference_peak(a, b, spec, duration):
    # Undamped: reference.harmonic_max_abs (every interval that can hold the maximum is
    # searched); damped: dense sampling at 200 per fastest period and a bounded optimiser.
    if np.all(spec[1] == 0.0):
        return harmonic_max_abs(a, b, spec[0], duration)[0]
    f = _damped(a, b, spec)
    return dense_max_abs(f, duration, int(duration * spec[0, -1] / (2 * np.pi) * 200) + 1001)[0]


def _damped(a, b, spec):
    def f(t):
        t = np.atleast_1d(t)
        return (np.exp(-spec[1][:, None] * t) * (a[:, None] * np.cos(spec[2][:, None] * t)
                                                 + b[:, None] * np.sin(spec[2][:, None] * t))
                ).sum(0)
    return f


def _assert_certified(peak, tau, a, b, spec, duration, ref, rtol):
    # The certificate (kernels/peak.py): a value of |y| (up to the rounding of two
    # evaluations, twice the phase rounding with damping: the decays as much again) and
    # M >= max / (1 + rtol) - noise.
    slack = 2 * harmonic_rounding(a, b, spec[0], duration) + peak_noise(a, b)
    assert peak <= ref + slack
    assert peak >= ref / (1 + rtol) - slack
    assert abs(abs(_damped(a, b, spec)(tau)[0]) - peak) <= slack
    assert 0.0 <= tau <= duration


@pytest.mark.parametrize("case", BEAM_STRIKES, ids=lambda c:
"n{}-w{}-T{}-a{}-m{}-e{}-z{}".format(*c))
def test_beam_strike_peaks_against_the_dense_reference(case):
    n, omega, duration, location, mass, restitution, zeta = case
    spec, a, b = _beam_response(n, omega, location, mass, restitution, zeta)
    for row in range(2):            # tip deflection (fast-falling amplitudes), root moment
        ref = _reference_peak(a[row], b[row], spec, duration)
        peak, tau, _ = peak_abs(a[row], b[row], spec, duration, RTOL)
        _assert_certified(peak, tau, a[row], b[row], spec, duration, ref, RTOL)


@pytest.mark.parametrize("case", [BEAM_STRIKES[0], BEAM_STRIKES[4], BEAM_STRIKES[7]],
                         ids=["bench", "long", "damped"])
def test_every_coarse_level_of_the_tables_gives_a_certified_peak(case):
    # The search picks its coarse level by a work estimate; here each level of the
    # window's tables (and none: the fine screen alone) is forced in turn.
    from bladestrike.kernels.peak import _peak_search, peak_tables, workspace

    n, omega, duration, location, mass, restitution, zeta = case
    spec, a, b = _beam_response(n, omega, location, mass, restitution, zeta)
    tables = peak_tables(spec, duration)
    head, levels = tables[0], tables[3]
    count = int(head[1, 3])
    assert count >= 2          # these windows have several coarse levels
    all_levels = levels.copy()
    for row in range(2):
        ref = _reference_peak(a[row], b[row], spec, duration)
        for forced in range(-1, count):
            head[1, 3] = 0 if forced < 0 else 1
            levels[0] = all_levels[max(forced, 0)]
            peak, tau, _ = _peak_search(a[row], b[row], spec, duration, RTOL, tables,
                                        workspace(n, head))
            _assert_certified(peak, tau, a[row], b[row], spec, duration, ref, RTOL)


def test_the_low_mode_screen_samples_a_fraction_of_the_fine_grid():
    # For a tip deflection (amplitudes falling fast with the mode number) the search
    # screens with the slow modes and samples every mode only near the maximum: on
    # average over strikes along the blade, far fewer points than the fine grid holds (2
    # per period of the fastest mode). The root moment's amplitudes do not fall: its
    # screen is mostly the fine grid's.
    from bladestrike.kernels.peak import peak_tables

    cost = np.zeros(2)
    locations = np.linspace(0.5, 5.0, 19)
    for location in locations:
        spec, a, b = _beam_response(7, 5.0, location, 0.1, 0.5, 0.0)
        for row in range(2):
            cost[row] += peak_abs(a[row], b[row], spec, 5.0, RTOL)[2] / locations.size
    fine = int(peak_tables(spec, 5.0)[0][1, 1]) + 1
    assert cost[0] < 0.6 * fine < cost[1]


def test_the_certificates_constants_are_those_the_tests_pin():
    # tests/bounds.py derives the suite's tolerances from these; a change in the package
    # must be made here too, on purpose (tightening one is safe, loosening one is not).
    import bounds
    from bladestrike.kernels.peak import ROUNDOFF_FACTOR
    from bladestrike.kernels.roots import GAP_ROUNDOFF
    from bladestrike.validation import DEFAULT_PEAK_RTOL

    assert ROUNDOFF_FACTOR == bounds.ROUNDOFF_FACTOR
    assert GAP_ROUNDOFF == bounds.GAP_ROUNDOFF
    assert DEFAULT_PEAK_RTOL == bounds.PEAK_RTOL
