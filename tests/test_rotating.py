"""Rotating frequencies against published tables, the chordwise identity, orthonormality."""

import mpmath
import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution
from bladestrike.model.modes import cantilever_roots
from bounds import EPS, eigenvalue_error_bound

#: Unit beam: sqrt(rho L^4 / EI) = 1 s, so omega [rad/s] is the dimensionless speed gamma
#: and the frequencies [rad/s] are the dimensionless frequencies of the tables.
UNIT = Beam(length=1.0, E=1.0, I=1.0, rho=1.0)

#: Wright, Smith, Thresher & Wang (1982), "Vibration modes of centrifugally stiffened
#: beams", J. Appl. Mech. 49, 197-202: flapwise dimensionless frequencies of a uniform
#: cantilever, hub radius 0, for gamma = 0..12 (first three modes, as transcribed in
#: Bir 2009, NREL/CP-500-44749, Table 3a, analytical column; printed to 3 decimals).
WRIGHT_1982 = {
    0: (3.516, 22.035, 61.697), 1: (3.682, 22.181, 61.842), 2: (4.137, 22.615, 62.273),
    3: (4.797, 23.320, 62.985), 4: (5.585, 24.273, 63.967), 5: (6.450, 25.446, 65.205),
    6: (7.360, 26.809, 66.684), 7: (8.300, 28.334, 68.386), 8: (9.257, 29.995, 70.293),
    9: (10.226, 31.771, 72.387), 10: (11.202, 33.640, 74.649), 11: (12.184, 35.589, 77.064),
    12: (13.170, 37.603, 79.615),
}

#: Hamza-Cherif & Houmat, "Natural frequencies of rotating cantilever flexible beams by
#: using the p-version of the finite element method", 24th ICAS Congress (2004), Table 2:
#: flapwise first frequency, hub radius 0, 4 decimals. The digits are truncated, not
#: rounded: at gamma = 6 the exact value is 7.360373 (shooting, tests/test_fe_beam.py), which
#: a p-version FE (an upper bound) cannot round to 7.3603; truncation fits every entry up to
#: gamma = 10. The gamma = 50 entry lies above the exact value (see the test below).
HAMZA_CHERIF_2004 = {2: 4.1373, 4: 5.5850, 6: 7.3603, 8: 9.2568, 10: 11.2023, 50: 51.0805}

#: Ritz error allowances. Rayleigh-Ritz values decrease monotonically to the exact ones as
#: modes are added (nested spaces), so f(n) - f(200) estimates the error from below; with
#: the algebraic convergence seen here (f(100) - f(150) = 3.6e-6, f(150) - f(200) = 4.4e-7
#: at gamma = 50) the remainder beyond 200 modes is an order smaller.
#: 40 modes, gamma <= 12, modes 1-3: f(40) - f(200) <= 4.3e-6.
RITZ_40 = 1e-5
#: 30 modes, gamma <= 10, mode 1: f(30) - f(200) <= 7.3e-7.
RITZ_30 = 2e-6


@pytest.mark.parametrize("gamma", sorted(WRIGHT_1982))
def test_flapwise_against_wright_1982(gamma):
    f = rotating_solution(UNIT, 40, float(gamma), "flapwise").frequencies[:3]
    # Printed to 3 decimals, rounded twice: the exact 22.034492 (b_2^2) is printed 22.035
    # and 79.614478 (shooting, gamma = 12) 79.615, i.e. via 4 decimals. So half a unit of
    # the 4th decimal plus half of the 3rd, plus the Ritz error at 40 modes.
    np.testing.assert_allclose(f, WRIGHT_1982[gamma], rtol=0, atol=5e-5 + 5e-4 + RITZ_40)


@pytest.mark.parametrize("gamma", [2, 4, 6, 8, 10])
def test_flapwise_fundamental_against_hamza_cherif_2004(gamma):
    f = rotating_solution(UNIT, 30, float(gamma), "flapwise").frequencies[0]
    # Truncated to 4 decimals: the exact value is in [table, table + 1e-4), and the Ritz
    # value is above the exact one by at most RITZ_30.
    assert HAMZA_CHERIF_2004[gamma] <= f < HAMZA_CHERIF_2004[gamma] + 1e-4 + RITZ_30


def test_ritz_values_decrease_with_modes_at_gamma_50():
    # Hamza-Cherif & Houmat print 51.0805 at gamma = 50; our Ritz values, upper bounds of
    # the exact one, fall below it (51.080894 at 30 modes, 51.079858 at 60, 51.079816 at
    # 100): their p-version discretisation is not converged to its last digit there, so
    # the table is no test at this speed. What a Rayleigh-Ritz solution must satisfy is
    # asserted instead: nested spaces give decreasing values, by shrinking amounts.
    f = [rotating_solution(UNIT, n, 50.0, "flapwise").frequencies[0] for n in (30, 60, 120)]
    assert f[0] > f[1] > f[2]
    assert f[1] - f[2] < f[0] - f[1]


def test_zero_speed_gives_cantilever_frequencies():
    b = cantilever_roots(12)
    sol = rotating_solution(UNIT, 12, 0.0)
    # K = KB, diagonal b_i^4 up to its quadrature: Gauss-Legendre to round-off (see
    # quadrature.py), whose diagonal sums of N = 960 positive terms carry <= N eps relative
    # error. Plus the eigen-solve (eigenvalue_error_bound); halved for the square root.
    lam = b**4
    rtol = 0.5 * (eigenvalue_error_bound(lam) / lam + 960 * EPS)
    assert np.all(np.abs(sol.frequencies / b**2 - 1) <= rtol)


@pytest.mark.parametrize("n", [1, 7, 40])
@pytest.mark.parametrize("omega", [0.5, 5.0, 10.0, 40.0])
def test_chordwise_identity(n, omega):
    # K_chord = K_flap - omega^2 M, hence Omega_chord^2 = Omega_flap^2 - omega^2 exactly.
    c = rotating_solution(PAPER_BEAM, n, omega, "chordwise").frequencies
    f = rotating_solution(PAPER_BEAM, n, omega, "flapwise").frequencies
    # Each solve within eigenvalue_error_bound; K_chord = fl(K_flap - omega^2 M) differs
    # from the exact difference by eps |K_chord| entrywise (|d lambda| <= eps lambda_flap).
    eps = EPS
    atol = (eigenvalue_error_bound(c**2) + eigenvalue_error_bound(f**2) + eps * f**2
            + 2 * eps * f**2)              # the squares and the subtraction
    assert np.all(np.abs(c**2 - (f**2 - omega**2)) <= atol)


def test_modes_are_mass_orthonormal_and_solve_the_eigenproblem():
    beam = Beam(length=2.0, E=2e11, I=5e-8, rho=3.0, hub_radius=0.7)
    sol = rotating_solution(beam, 15, 60.0)
    M = sol.quad.M
    V = sol.vectors
    eps = EPS
    # The derivations of test_low_frequencies_of_many_modes_to_round_off_against_mpmath,
    # normwise: M-orthonormal to 3 n eps || |V|^T |M| |V| ||, and each mode's residual
    # within 3 n eps (|| |K| || + lambda_i || |M| ||) ||v_i||, the backward error of the
    # block it was last solved in.
    n = 15
    gram = np.linalg.norm(np.abs(V).T @ np.abs(M) @ np.abs(V), 2)
    assert np.max(np.abs(V.T @ M @ V - np.eye(n))) <= 3 * n * eps * gram
    lam = sol.frequencies**2
    residual = np.linalg.norm(sol.stiffness @ V - M @ V * lam, axis=0)
    scale = (np.linalg.norm(np.abs(sol.stiffness), 2)
             + lam * np.linalg.norm(np.abs(M), 2)) * np.linalg.norm(V, axis=0)
    assert np.all(residual <= 3 * n * eps * scale)
    assert np.all(np.diff(sol.frequencies) > 0)


def test_stiffening_raises_frequencies():
    f = [rotating_solution(PAPER_BEAM, 7, w).frequencies for w in (0.0, 1.0, 5.0, 10.0)]
    assert all(np.all(b > a) for a, b in zip(f, f[1:]))


def test_hub_radius_stiffens():
    # At gamma = 1 a hub radius delta = r/L > 0 adds r omega^2 KG1: frequencies rise.
    f0 = rotating_solution(UNIT, 10, 1.0, "flapwise").frequencies
    f1 = rotating_solution(Beam(1.0, 1.0, 1.0, 1.0, hub_radius=1.0), 10, 1.0,
                           "flapwise").frequencies
    assert np.all(f1 > f0)


def test_unstable_stiffness_is_refused():
    beam = Beam(length=1.0, E=1.0, I=1.0, rho=1.0, hub_radius=-30.0)
    with pytest.raises(ValueError, match="not positive definite"):
        rotating_solution(beam, 5, 3.0)


def test_solution_is_cached():
    a = rotating_solution(PAPER_BEAM, 7, 5.0)
    assert rotating_solution(PAPER_BEAM, 7, 5.0) is a


def test_low_frequencies_of_many_modes_to_round_off_against_mpmath():
    # The same K(omega) and M solved in mpmath at 30 digits (Cholesky reduction, Jacobi
    # eigsy): the exact eigenvalues of the double-precision matrices the engine was given.
    # Bound (derived, not measured; bounds.eigenvalue_error_bound): mode i is last
    # re-solved in the span of the lowest m vectors, |d lambda_i| <= 3 n eps lambda_m. The
    # frequency's relative error is half the eigenvalue's, plus 2 ulp for the square root
    # and the rounding of the mpmath value:
    #     |Omega_i / ref_i - 1| <= eps (3 n / 2 lambda_m / lambda_i + 2).
    # A single eigh of the full pencil has lambda_m = lambda_n (~5e5 lambda_2 here) and
    # misses this bound on modes 2..4 by 10x-50x (measured 37,000 ulp on mode 2).
    n = 40
    sol = rotating_solution(PAPER_BEAM, n, 5.0)
    with mpmath.workdps(30):
        K = mpmath.matrix(sol.stiffness.tolist())
        M = mpmath.matrix(sol.quad.M.tolist())
        Li = mpmath.cholesky(M) ** -1
        A = Li * K * Li.T
        ref = np.sort([float(mpmath.sqrt(x)) for x in mpmath.eigsy((A + A.T) / 2,
                                                                   eigvals_only=True)])
    eps = EPS
    lam = ref**2
    bound = 0.5 * eigenvalue_error_bound(lam) / lam + 2 * eps
    err = np.abs(sol.frequencies / ref - 1.0)
    assert np.all(err <= bound), (err / bound).max()
    V = sol.vectors
    # V^T M V - I: each block's vectors are W Y with Y orthonormal for the reduced pencil
    # to ~ m eps and W^T M W formed with 2n-term sums, so the departure is at most
    # ~ (2n + m) eps |V|^T |M| |V| <= 3 n eps (|V|^T |M| |V| = 1.05 in norm here).
    assert np.max(np.abs(V.T @ sol.quad.M @ V - np.eye(n))) < 3 * n * eps
