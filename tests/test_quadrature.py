"""Modal integrals: closed forms, an independent quadrature, symmetry, and caching."""

import mpmath
import numpy as np
import pytest
from scipy.integrate import quad as scipy_quad

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike_many
from bladestrike.model.modes import cantilever_roots
from bladestrike.model.quadrature import dimensionless_integrals, quadratures
from bounds import EPS
from reference import cantilever_root_mp, textbook_mode


def _textbook(i):
    # Double-precision textbook form, fine below mode 6 (error < 1e-10 there).
    b = float(cantilever_roots(i)[-1])
    s = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
    d1 = lambda x: b * (np.sinh(b * x) + np.sin(b * x) - s * (np.cosh(b * x) - np.cos(b * x)))  # noqa
    return d1


@pytest.mark.parametrize("i,j", [(0, 0), (0, 1), (1, 1), (2, 4), (4, 4)])
def test_centrifugal_integrals_against_adaptive_quadrature(i, j):
    _, _, kg1, kg2 = dimensionless_integrals(7)
    di, dj = _textbook(i + 1), _textbook(j + 1)
    ref1 = scipy_quad(lambda x: (1 - x) * di(x) * dj(x), 0, 1, epsabs=1e-13, epsrel=1e-13,
                      limit=200)[0]
    ref2 = scipy_quad(lambda x: 0.5 * (1 - x * x) * di(x) * dj(x), 0, 1, epsabs=1e-13,
                      epsrel=1e-13, limit=200)[0]
    # The double-precision textbook form loses ~eps exp(b) (b_5 = 14.1: 3e-10) to
    # cancellation, which bounds the reference (QUADPACK to 1e-13 on top): 1e-9.
    assert kg1[i, j] == pytest.approx(ref1, rel=1e-9, abs=1e-9)
    assert kg2[i, j] == pytest.approx(ref2, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("i,j", [(14, 19), (19, 19)])
def test_centrifugal_integrals_of_high_modes_in_mpmath(i, j):
    # Modes 15 and 20, where the textbook form is useless in double precision: the
    # integrals evaluated from the textbook form at 40 digits with mpmath's quadrature.
    _, _, kg1, kg2 = dimensionless_integrals(20)
    with mpmath.workdps(70):
        def mode_d1(k):
            b = cantilever_root_mp(k)
            s = (mpmath.cosh(b) + mpmath.cos(b)) / (mpmath.sinh(b) + mpmath.sin(b))
            return lambda x: b * (mpmath.sinh(b * x) + mpmath.sin(b * x)
                                  - s * (mpmath.cosh(b * x) - mpmath.cos(b * x)))
        di, dj = mode_d1(i + 1), mode_d1(j + 1)
        pts = mpmath.linspace(0, 1, 41)
        ref1 = mpmath.quad(lambda x: (1 - x) * di(x) * dj(x), pts)
        ref2 = mpmath.quad(lambda x: (1 - x * x) / 2 * di(x) * dj(x), pts)
    # The engine's Gauss sums: N = 20 x 80 products of |phi_i' phi_j'| <= ~ b_i b_j, each
    # value within 4 eps b of the root's ulp (test_modes): (N + 8 b_max) eps b_i b_j.
    b = cantilever_roots(20)
    scale = float(b[i] * b[j])
    tol = (20 * 80 + 8 * b.max()) * EPS * scale
    assert abs(kg1[i, j] - float(ref1)) <= tol
    assert abs(kg2[i, j] - float(ref2)) <= tol


def test_matrices_symmetric_and_scaled():
    beam = Beam(length=2.5, E=2e11, I=3e-7, rho=7.8, hub_radius=0.4)
    q = quadratures(beam, 12)
    for mat in (q.M, q.KB, q.KG1, q.KG2):
        assert np.array_equal(mat, mat.T)
    b = cantilever_roots(12)
    # Gauss sums of N = 20 x 48 products and the values' 4 eps b (test_modes), times the
    # scaling's few roundings.
    tol = (20 * 48 + 8 * b.max() + 4) * EPS
    np.testing.assert_allclose(q.M, beam.rho * beam.length * np.eye(12), rtol=0,
                               atol=tol * beam.rho * beam.length)
    np.testing.assert_allclose(np.diag(q.KB), beam.EI * b**4 / beam.length**3, rtol=tol)


def test_quadratures_computed_once_per_beam_and_mode_count(monkeypatch):
    import bladestrike.model.quadrature as qmod

    calls = []
    real = qmod.mode_shapes
    monkeypatch.setattr(qmod, "mode_shapes", lambda n, xi: calls.append(n) or real(n, xi))
    qmod.dimensionless_integrals.cache_clear()
    qmod.uniform_quadratures.cache_clear()
    beam = Beam(length=3.0, E=1e10, I=1e-8, rho=2.0)
    for omega in np.linspace(0.0, 20.0, 15):
        sol = rotating_solution(beam, 9, omega)
        strike_many(sol, np.linspace(0.5, 3.0, 20), 0.1, 0.5)
        rotating_solution(beam, 9, omega, "flapwise")
    # Another beam with the same n reuses the dimensionless integrals too.
    rotating_solution(PAPER_BEAM, 9, 3.0)
    assert calls == [9]
    assert qmod.dimensionless_integrals.cache_info().misses == 1
    assert qmod.uniform_quadratures.cache_info().misses == 2


def test_mode_table_independent_values():
    # Spot check against mpmath at a strike location used throughout the tests.
    b, phi, _, _ = textbook_mode(3, 0.7)
    from bladestrike.model.modes import mode_shapes
    # Within 64 eps b of the mpmath value (the bound of test_modes).
    assert mode_shapes(3, np.array([0.7]))[0, 2, 0] == pytest.approx(phi, abs=64 * EPS * b)


@pytest.mark.parametrize("n", [7, 12])
def test_matrices_against_the_reference_quadrature(n):
    # tests/reference.py integrates the textbook eigenfunctions (mpmath values) on its own
    # Gauss-Legendre panels; the references of the sequence, contact and pulse tests use
    # those matrices. Both rules are exact to round-off for these integrands (see their
    # docstrings), so they differ by the rounding of two sums of N products (N_engine
    # + N_ref) eps sum |f_i f_j| w, plus the double-precision values of the engine's
    # stable form (a few eps of each term, 8 eps allowed per product).
    from reference import _reference_nodes, dimensionless_matrices, textbook_modes

    xi, w = _reference_nodes(n)
    f = np.abs(textbook_modes(n, tuple(xi)))
    weights = (w, w, w * (1 - xi), w * (1 - xi**2) / 2)
    rows = (0, 2, 1, 1)
    n_engine = 20 * max(16, 4 * n)          # quadrature.py: 20 points, max(16, 4 n) panels
    for got, ref, k, wk in zip(dimensionless_integrals(n), dimensionless_matrices(n), rows,
                               weights):
        scale = (f[k] * wk) @ f[k].T
        assert np.all(np.abs(got - ref) <= (n_engine + len(xi) + 8) * EPS * scale)
