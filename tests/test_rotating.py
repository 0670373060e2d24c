"""Rotating frequencies against published tables, the chordwise identity, orthonormality."""

import mpmath
import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution
from bladestrike.modes import cantilever_roots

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
#: flapwise first frequency, hub radius 0, to 4 decimals (the fundamental's values at
#: gamma = 2..10 agree with Wright et al. to the digits both print).
HAMZA_CHERIF_2004 = {2: 4.1373, 4: 5.5850, 6: 7.3603, 8: 9.2568, 10: 11.2023, 50: 51.0805}


@pytest.mark.parametrize("gamma", sorted(WRIGHT_1982))
def test_flapwise_against_wright_1982(gamma):
    f = rotating_solution(UNIT, 20, float(gamma), "flapwise").frequencies[:3]
    # The table prints 3 decimals: half a unit of the last digit, plus Ritz convergence.
    np.testing.assert_allclose(f, WRIGHT_1982[gamma], rtol=0, atol=6e-4)


@pytest.mark.parametrize("gamma", sorted(HAMZA_CHERIF_2004))
def test_flapwise_fundamental_against_hamza_cherif_2004(gamma):
    f = rotating_solution(UNIT, 30, float(gamma), "flapwise").frequencies[0]
    # One unit of the table's last digit (their own p-version discretisation and rounding).
    assert f == pytest.approx(HAMZA_CHERIF_2004[gamma], abs=1e-3 if gamma == 50 else 1e-4)


def test_zero_speed_gives_cantilever_frequencies():
    b = cantilever_roots(12)
    sol = rotating_solution(UNIT, 12, 0.0)
    np.testing.assert_allclose(sol.frequencies, b**2, rtol=1e-12)


@pytest.mark.parametrize("n", [1, 7, 40])
@pytest.mark.parametrize("omega", [0.5, 5.0, 10.0, 40.0])
def test_chordwise_identity(n, omega):
    # K_chord = K_flap - omega^2 M, hence Omega_chord^2 = Omega_flap^2 - omega^2 exactly.
    c = rotating_solution(PAPER_BEAM, n, omega, "chordwise").frequencies
    f = rotating_solution(PAPER_BEAM, n, omega, "flapwise").frequencies
    # eigh is backward stable: each eigenvalue is exact to about eps * (largest eigenvalue).
    atol = 100 * np.finfo(float).eps * f[-1] ** 2
    np.testing.assert_allclose(c**2, f**2 - omega**2, rtol=1e-12, atol=atol)


def test_modes_are_mass_orthonormal_and_solve_the_eigenproblem():
    beam = Beam(length=2.0, E=2e11, I=5e-8, rho=3.0, hub_radius=0.7)
    sol = rotating_solution(beam, 15, 60.0)
    M = sol.quad.M
    V = sol.vectors
    np.testing.assert_allclose(V.T @ M @ V, np.eye(15), atol=1e-12)
    lhs = sol.stiffness @ V
    rhs = M @ V * sol.frequencies**2
    assert np.max(np.abs(lhs - rhs)) < 1e-11 * np.max(np.abs(sol.stiffness))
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
    # eigsy). A single double-precision eigh is off by ~eps lambda_max / lambda_k on the low
    # modes (measured 8e-12 on mode 2 here); the engine re-solves them in the span of the
    # lowest vectors, which brings every mode to a few ulp.
    n = 40
    sol = rotating_solution(PAPER_BEAM, n, 5.0)
    with mpmath.workdps(30):
        K = mpmath.matrix(sol.stiffness.tolist())
        M = mpmath.matrix(sol.quad.M.tolist())
        Li = mpmath.cholesky(M) ** -1
        A = Li * K * Li.T
        ref = np.sort([float(mpmath.sqrt(x)) for x in mpmath.eigsy((A + A.T) / 2,
                                                                   eigvals_only=True)])
    assert np.max(np.abs(sol.frequencies / ref - 1.0)) < 8 * np.finfo(float).eps
    V = sol.vectors
    assert np.max(np.abs(V.T @ sol.quad.M @ V - np.eye(n))) < 1e-13
