"""Window maxima from the location table (kernels/location_table.py) against an independent
reference.

A maximum taken from the table carries the peak search's certificate: it is a value of |y|,
and max |y| <= M (1 + rtol) + noise. Each test holds the table's maxima against a dense
numpy reference (direct sin/cos samples and Newton, written here and in tests/reference.py,
not the package's search) with that allowance, at the edges of the strike space, and
checks that the table is used where it should be and refuses what it cannot bound.
"""

import math

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike_many
from bladestrike.kernels.location_table import table_peak
from bladestrike.kernels.peak import peak_tables, workspace
from bladestrike.strikes import location_table
from bladestrike.strikes.free_response import output_coefficients, solution_spectrum
from bladestrike.strikes.threads import on_threads
from bounds import EPS, peak_noise
from bounds import PEAK_RTOL as RTOL

#: Strikes of a test batch: the fewest that use the table.
COUNT = location_table.MIN_STRIKES


def damped_max_abs(b, spec, duration, per_period=64):
    """max |y| of y = sum_k b_k exp(-sigma_k t) sin(omega_k t) over [0, duration], and its time.

    numpy only. On a grid of step h, |y''| <= C = sum_k |b_k| Omega_k^2 (|s_k| = Omega_k),
    so |y| <= max(|y_j|, |y_j+1|) + C h^2 / 8 on an interval: every interval whose better end
    comes within that of the best sample is searched by Newton on y' = 0 from that end, kept
    inside the interval. The maximum returned is a value y takes.
    """
    freq, sigma, omega = spec
    count = int(math.ceil(duration * freq.max() / (2 * np.pi) * per_period))
    t = np.linspace(0.0, duration, count + 1)
    h = t[1] - t[0]

    def derivatives(s):
        x = np.outer(s, omega)
        g = np.exp(-np.outer(s, sigma))
        sn, cs = g * np.sin(x), g * np.cos(x)
        y = sn @ b
        yp = (cs * omega - sn * sigma) @ b
        ypp = (sn * (sigma**2 - omega**2) - 2.0 * cs * sigma * omega) @ b
        return y, yp, ypp

    y = np.abs(derivatives(t)[0])
    slack = float(np.sum(np.abs(b) * freq**2)) * h * h / 8
    ends = np.maximum(y[:-1], y[1:])
    cols = np.flatnonzero(ends >= y.max() - slack)
    lo = t[cols]
    s = np.where(y[cols] >= y[cols + 1], lo, lo + h)
    for _ in range(30):
        _, yp, ypp = derivatives(s)
        step = np.where(ypp != 0.0, -yp / np.where(ypp != 0.0, ypp, 1.0), 0.0)
        s = np.clip(s + step, lo, lo + h)
    values = np.abs(derivatives(s)[0])
    best = int(np.argmax(values))
    if values[best] >= y.max():
        return float(values[best]), float(s[best])
    return float(y.max()), float(t[int(np.argmax(y))])


def _slack(b, spec, duration):
    # Two evaluations of y at one time differ by the rounding of the phases (eps / 2
    # Omega_k t each) and of sin, cos and the sum (a few eps R_k each): bounds.py's rule.
    R = np.abs(b)
    return EPS * float(np.sum(R * (spec[0] * duration + 2.0)) + 2 * len(R) * np.sum(R))


SCENES = {
    # name: (beam, modes, omega, direction, damping, window)
    "paper": (PAPER_BEAM, 7, 5.0, "chordwise", 0.0, 5.0),
    "flapwise-fast": (PAPER_BEAM, 7, 30.0, "flapwise", 0.0, 0.5),
    "damped": (PAPER_BEAM, 7, 5.0, "chordwise", 0.02, 5.0),
    "stiff-20": (Beam(length=2.0, E=2.0e11, I=4.0e-8, rho=8.0), 20, 10.0, "chordwise", 0.0,
                 0.1),
    "soft-40": (Beam(length=8.0, E=1.0e9, I=1.0e-8, rho=0.5, hub_radius=1.0), 40, 2.0,
                "chordwise", 0.0, 1.0),
}


def _batch(sol, rng, count):
    L = sol.beam.length
    location = rng.uniform(0.0, L, count)
    # The edges: the root and the tip, a node of the table, just beside one, tiny and huge
    # masses (the largest allowed), e = 0 and e = 1.
    edges = np.array([0.0, 1e-9 * L, L, L * 4096 / location_table.INTERVALS,
                      L * (4096 + 1e-9) / location_table.INTERVALS, 0.5 * L, 0.99 * L])
    location[:edges.size] = edges
    mass = np.exp(rng.uniform(np.log(1e-6), np.log(0.5 * sol.beam.mass), count))
    mass[:3] = [1e-9, 5.0 * sol.beam.mass, 1e-3]
    restitution = rng.uniform(0.0, 1.0, count)
    restitution[:4] = [0.0, 1.0, 0.0, 1.0]
    return location, mass, restitution


@pytest.mark.parametrize("name", list(SCENES))
def test_table_maxima_against_dense_reference(name, rng):
    beam, n, omega, direction, zeta, window = SCENES[name]
    sol = rotating_solution(beam, n, omega, direction)
    location, mass, restitution = _batch(sol, rng, COUNT)
    r = strike_many(sol, location, mass, restitution, window=window, damping=zeta,
                    peaks=("tip", "root"), modal=True)
    spec = solution_spectrum(sol, zeta)
    coef = output_coefficients(sol)
    check = np.concatenate([np.arange(12), rng.choice(np.arange(12, COUNT), 12, False)])
    for w, (col, when) in enumerate([("max_tip_deflection", "time_of_max"),
                                     ("max_root_moment", "time_of_max_root_moment")]):
        for i in check:
            b = coef[w] * r["modal"][i, 1] / spec[2]
            ref, _ = damped_max_abs(b, spec, window)
            slack = _slack(b, spec, window) + peak_noise(np.zeros(n), b)
            peak = r[col][i]
            assert peak <= ref + slack, (name, col, i, location[i])
            assert peak >= ref / (1.0 + RTOL) - slack, (name, col, i, location[i])
            assert 0.0 <= r[when][i] <= window


@pytest.mark.parametrize("name", ["paper", "damped"])
def test_table_certifies_most_strikes_and_refuses_what_it_cannot_bound(name, rng):
    # The table is used (nearly every strike of a smooth stretch of span is certified by
    # it), and a strike that is not an impulse times the table's shape is either refused
    # or certified correctly: the bound holds whatever the amplitudes are.
    beam, n, omega, direction, zeta, window = SCENES[name]
    sol = rotating_solution(beam, n, omega, direction)
    L = sol.beam.length
    location = rng.uniform(0.2 * L, L, COUNT)
    r = strike_many(sol, location, 0.05, 0.5, window=window, damping=zeta, peaks=("tip",),
                    modal=True)
    spec = solution_spectrum(sol, zeta)
    coef = output_coefficients(sol)
    xi = location / L
    tables = peak_tables(spec, window)
    loc_table = location_table.location_table(sol, spec, coef, window, RTOL,
                                              np.array([True, False]), xi, tables, on_threads)
    floats = workspace(n, tables[0])[0]
    certified = 0
    for i in range(200):
        b = coef[0] * r["modal"][i, 1] / spec[2]
        found, peak, _ = table_peak(spec, b, xi[i], window, RTOL, loc_table[1][0],
                                    loc_table[2][0], floats)
        certified += found
        # Perturbed amplitudes: a share of every mode's size, up to a tenth of the largest.
        scale = np.abs(b).max() * 10.0 ** rng.uniform(-9, -1)
        bent = b + scale * rng.normal(size=n)
        found, peak, _ = table_peak(spec, bent, xi[i], window, RTOL, loc_table[1][0],
                                    loc_table[2][0], floats)
        if found:
            ref, _ = damped_max_abs(bent, spec, window)
            slack = _slack(bent, spec, window) + peak_noise(np.zeros(n), bent)
            assert ref / (1.0 + RTOL) - slack <= peak <= ref + slack
    assert certified >= 0.95 * 200
    # At the root the table's shape vanishes: nothing to scale, refused.
    found, _, _ = table_peak(spec, np.ones(n), 0.0, window, RTOL, loc_table[1][0],
                             loc_table[2][0], floats)
    assert not found


def test_table_batch_agrees_with_the_full_search(paper_solution, rng, monkeypatch):
    # The same strikes by the full search (a batch below the table's size rule): both are
    # certified, so they agree to the tolerance; the times agree where the two maxima are
    # one peak.
    location, mass, restitution = _batch(paper_solution, rng, COUNT)
    kw = dict(window=5.0, peaks=("tip", "root"))
    tabled = strike_many(paper_solution, location, mass, restitution, **kw)
    monkeypatch.setattr(location_table, "MIN_STRIKES", COUNT + 1)
    full = strike_many(paper_solution, location, mass, restitution, **kw)
    for col, when in [("max_tip_deflection", "time_of_max"),
                      ("max_root_moment", "time_of_max_root_moment")]:
        hit = full[col] > 0.0          # a strike at the root moves nothing
        np.testing.assert_array_equal(tabled[col][~hit], full[col][~hit])
        rel = np.abs(tabled[col] - full[col])[hit] / full[col][hit]
        assert rel.max() <= 2 * RTOL
        same = rel <= 1e-12
        assert np.mean(same) > 0.99
        assert np.allclose(tabled[when][hit][same], full[when][hit][same], rtol=0, atol=1e-6)
    for col in ["impulse", "energy", "particle_velocity", "beam_velocity"]:
        np.testing.assert_array_equal(tabled[col], full[col])


def test_rows_do_not_depend_on_what_the_table_holds(paper_solution, rng, monkeypatch):
    # A batch gives the same rows whether its table is new, partly filled by other strikes
    # or full, and on one thread or two (the rule depends on the batch alone).
    import numba

    location, mass, restitution = _batch(paper_solution, rng, COUNT)
    kw = dict(window=5.0, peaks=("tip", "root"))
    monkeypatch.setattr(location_table, "_tables", type(location_table._tables)())
    first = strike_many(paper_solution, location[::-1], mass, restitution, **kw)
    other = rng.uniform(0.0, 5.0, COUNT)
    strike_many(paper_solution, other, mass, restitution, **kw)
    again = strike_many(paper_solution, location[::-1], mass, restitution, **kw)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        alone = strike_many(paper_solution, location[::-1], mass, restitution, **kw)
    finally:
        numba.set_num_threads(threads)
    for col in first:
        np.testing.assert_array_equal(first[col], again[col])
        np.testing.assert_array_equal(first[col], alone[col])
