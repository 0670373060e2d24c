"""Cantilever roots and eigenfunctions against mpmath at 40-60 digits."""

import math

import mpmath
import numpy as np
import pytest

from bladestrike.kernels.modes import eval_phi_at
from bladestrike.model.modes import cantilever_roots, mode_shapes, mode_table
from bladestrike.model.quadrature import dimensionless_integrals
from reference import cantilever_root_mp, textbook_mode, textbook_mode_double

ULP = np.finfo(float).eps


def test_roots_full_double_precision_to_100_modes():
    roots = cantilever_roots(100)
    with mpmath.workdps(50):
        for i, b in enumerate(roots, start=1):
            exact = cantilever_root_mp(i)
            # Within one unit in the last place of the correctly rounded root.
            assert abs(b - float(exact)) <= math.ulp(float(exact)), i


def test_first_roots_match_published_values():
    # Blevins, Formulas for Natural Frequency and Mode Shape, Table 8-1 (clamped-free):
    # lambda_i = 1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839.
    np.testing.assert_allclose(cantilever_roots(5),
                               [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839],
                               rtol=0, atol=5e-9)   # printed to 8 decimals


@pytest.mark.parametrize("i", [1, 2, 5, 12, 20, 50, 100])
@pytest.mark.parametrize("xi", [0.0, 0.013, 0.37, 0.5, 0.91, 1.0])
def test_eigenfunctions_match_high_precision_textbook_form(i, xi):
    _, phi, d1, d2 = textbook_mode(i, xi)
    ours = mode_shapes(i, np.array([xi]))[:, i - 1, 0]
    b = cantilever_roots(i)[-1]
    # Absolute errors scaled by the size of each function (1, b, b^2): the root is good to
    # 1 ulp (eps b) and b xi to 1/2 ulp more, and each of the ~8 terms (of slope <= 2 + |A|
    # + |sigma| <= 4 in its argument) rounds too: 64 eps b.
    tol = 64 * ULP * b
    assert abs(ours[0] - phi) <= tol
    assert abs(ours[1] - d1) <= tol * b
    assert abs(ours[2] - d2) <= tol * b * b


def test_values_at_a_point_match_the_table_evaluated_exactly():
    # eval_phi_at (a strike's impulse direction) takes modes i >= 1 from powers of
    # exp(-h) and exp(i h), h = HALF_PI xi (kernels/modes.py). Its error against the same
    # table evaluated in 40 digits, mode i (0-based): rounding h is amplified (2 i + 1)
    # times (<= (2 i + 1) pi / 4 u), each of the i + 1 complex multiplications of the
    # powers and of the step exp(2 i h) adds <= sqrt(2) 2 u, so the powers are within
    # about 7.2 (i + 1) u relative; the Taylor factors and the five terms of the stable
    # form add a few u more, each term no larger than its magnitude m_k:
    # |error| <= (8 (i + 1) + 16) u sum_k m_k.
    n = 200
    table = mode_table(n)
    xs = np.concatenate([[0.0, 1e-300, 1e-12, 1e-6, 0.25, 0.5, 1.0 - 2.0**-53, 1.0],
                         np.random.default_rng(7).uniform(0.0, 1.0, 20)])
    out = np.empty(n)
    with mpmath.workdps(40):
        for x in xs:
            eval_phi_at(table, x, out)
            if x == 0.0:
                assert np.all(out == 0.0)            # every bracket vanishes exactly
            X = mpmath.mpf(float(x))
            for i in range(n):
                b, sigma, a, e = (mpmath.mpf(float(v)) for v in table[:4, i])
                terms = (a * e * mpmath.exp(b * X), a * e * mpmath.exp(-b * X),
                         mpmath.exp(-b * X), mpmath.cos(b * X), sigma * mpmath.sin(b * X))
                exact = terms[0] - terms[1] + terms[2] - terms[3] + terms[4]
                size = float(sum(abs(t) for t in terms))
                error = abs(float(out[i] - exact))
                assert error <= (8 * (i + 1) + 16) * ULP / 2 * size, (x, i, error)


def test_boundary_values():
    n = 100
    s = mode_shapes(n, np.array([0.0, 1.0]))
    b = cantilever_roots(n)
    sign = (-1.0) ** np.arange(n)
    # phi(0) = 0 exactly (every bracket of the stable form vanishes there, see modes.py),
    # phi'(0) / b up to a few roundings of O(1) terms; the values at the free end, which the
    # root b enters through trig terms of slope <= 4, within 4 eps b of theirs (the root's
    # 1 ulp is eps b: 126 eps measured on phi(1) at mode 100).
    tol = 4 * ULP * b
    assert np.all(s[0, :, 0] == 0.0)                                   # phi(0) = 0
    np.testing.assert_allclose(s[1, :, 0] / b, 0.0, atol=8 * ULP)      # phi'(0) = 0
    assert np.all(np.abs(s[0, :, 1] / (2.0 * sign) - 1) <= tol)         # phi(1) = 2 (-1)^(i+1)
    assert np.all(np.abs(s[2, :, 1] / b**2) <= tol)                     # free end: phi''(1) = 0
    np.testing.assert_allclose(s[2, :, 0] / b**2, 2.0, rtol=8 * ULP)   # phi''(0) = 2 b^2


def test_mass_matrix_identity_at_100_modes():
    m, kb, _, _ = dimensionless_integrals(100)
    b = cantilever_roots(100)
    # Gauss-Legendre to round-off (quadrature.py: N = 20 points x 400 panels): each entry
    # is a sum of N products with sum |f_i f_j| w <= 1 (Cauchy-Schwarz, scaled by b_i^2
    # b_j^2 for kb), so N eps, plus the values' own 4 eps b each (test_boundary_values).
    tol = (20 * 400 + 8 * b.max()) * ULP
    assert np.max(np.abs(m - np.eye(100))) <= tol
    np.testing.assert_allclose(np.diag(kb), b**4, rtol=tol)
    assert np.max(np.abs(kb - np.diag(np.diag(kb))) / b[:, None] ** 2 / b[None, :] ** 2) <= tol


def test_textbook_form_fails_where_ours_does_not():
    # The textbook form in double precision: its error grows like eps * exp(b) and is
    # already above 1e-3 by mode 12 (b = 36.9, exp(b) ~ 1e16). The stable form stays
    # at round-off.
    xi = np.linspace(0.0, 1.0, 201)
    errors = {}
    for i in (5, 12, 14):
        b = cantilever_roots(i)[-1]
        exact = np.array([textbook_mode(i, x, dps=40)[1] for x in xi])
        naive = np.array([textbook_mode_double(b, x) for x in xi])
        ours = mode_shapes(i, xi)[0, i - 1]
        errors[i] = np.max(np.abs(naive - exact))
        assert np.max(np.abs(ours - exact)) <= 64 * ULP * b   # as above
    # The naive form's cancellation error is ~ eps exp(b) / 2 (b = 14.1, 36.9, 43.2).
    assert errors[5] < 1e-8                 # eps exp(14.1) / 2 = 1.5e-10
    assert errors[12] > 1e-3                # eps exp(36.9) / 2 = 1.2e0 in size
    assert errors[14] > 1e-1
