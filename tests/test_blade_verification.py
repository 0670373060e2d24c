"""Span-varying blades against independent references: the finite-element model of
tests/fe_beam.py with per-element properties, published frequencies of tapered beams, and
pyBModes on the NREL 5-MW blade.

Tolerances of a comparison between two discretisations come from their convergence: the
engine's Rayleigh-Ritz frequencies and the Hermite elements' are both upper bounds that
decrease monotonically as modes (elements) are added, at least at first order, so the error
of each is at most its change over the last halving (engine: n / 2 -> n modes; FE:
ne / 2 -> ne elements, which converge as h^4, 1/15 of that change). Their difference is
then bounded by the sum of the two changes.
"""

import math
from importlib.resources import files

import numpy as np
import pytest

from bladestrike import Blade, rotating_solution
from bladestrike.model.blade import StructuralTwistWarning, read_elastodyn
from fe_beam import FEBeam
from test_blade import NREL5MW_HUB, NREL5MW_LENGTH, nrel5mw

RPM = 2.0 * math.pi / 60.0


def linear_taper(mass_taper, stiffness_taper, hub_radius=0.0):
    """A unit blade (L = 1 m, root rho = 1 kg/m, root EI = 1 N m^2 in both directions) whose
    mass and stiffness fall linearly to 1 - taper at the tip: frequencies in rad/s are then
    the usual parameters omega L^2 sqrt(rho_0 / EI_0), speeds gamma = Omega L^2
    sqrt(rho_0 / EI_0)."""
    stiffness = (1.0, 1.0 - stiffness_taper)
    return Blade(1.0, (0.0, 1.0), (1.0, 1.0 - mass_taper), stiffness, stiffness, hub_radius)


def fe_frequencies(blade, direction, omega, elements, modes):
    """Lowest ``modes`` frequencies [rad/s] of the FE model of ``blade`` with at most
    L / elements per element (and a node at every station)."""
    table = (blade.stations("span"), blade.stations("rho"), blade.bending_stiffness(direction))
    fe = FEBeam(table=table, hub_radius=blade.hub_radius, n_elements=elements)
    return fe.frequencies(omega, direction, modes)


def engine_frequencies(blade, direction, omega, n, modes):
    return rotating_solution(blade, n, omega, direction).frequencies[:modes]


def assert_converged_agreement(blade, direction, omega, n, elements, modes):
    engine = engine_frequencies(blade, direction, omega, n, modes)
    engine_half = engine_frequencies(blade, direction, omega, n // 2, modes)
    fe = fe_frequencies(blade, direction, omega, elements, modes)
    fe_half = fe_frequencies(blade, direction, omega, elements // 2, modes)
    bound = np.abs(engine_half - engine) + np.abs(fe_half - fe)     # module docstring
    assert np.all(np.abs(engine - fe) <= bound), (engine, fe, bound)
    return engine, fe


def test_fe_model_with_a_uniform_table_is_the_uniform_fe_model():
    # The table path of the FE model (per-element properties, outboard loads by Gauss) with
    # two equal stations against its uniform path: the same mesh and integrals up to the
    # rounding of the assembled sums (each entry a few products of size rho h ~ EI / h^3).
    uniform = FEBeam(n_elements=20, hub_radius=0.3)
    table = FEBeam(table=((0.0, 5.0), (1.2, 1.2), (uniform.EI, uniform.EI)), hub_radius=0.3,
                   n_elements=20)
    for a, b in ((uniform.M, table.M), (uniform.KB, table.KB), (uniform.KG1, table.KG1),
                 (uniform.KG2, table.KG2)):
        np.testing.assert_allclose(b, a, rtol=0, atol=64 * np.finfo(float).eps * np.abs(a).max())


@pytest.mark.parametrize("tapers", [(0.5, 0.5), (0.8, 0.95)])
@pytest.mark.parametrize("direction", ["flapwise", "chordwise"])
@pytest.mark.parametrize("gamma,hub", [(0.0, 0.0), (12.0, 0.0), (6.0, 0.5)])
def test_linearly_tapered_blades_against_the_fe_model(tapers, direction, gamma, hub):
    # Linear tapers of mass and stiffness: exactly the engine's and the FE model's property
    # model (two stations). (0.8, 0.95) is Wang & Wereley's severely tapered beam (mass
    # 1 - 0.8 x, stiffness 1 - 0.95 x: the tip keeps 5 % of the root's stiffness).
    blade = linear_taper(*tapers, hub_radius=hub)
    assert_converged_agreement(blade, direction, gamma, n=20, elements=80, modes=4)


@pytest.mark.parametrize("rpm", [0.0, 12.1, 30.0])
def test_nrel5mw_blade_against_the_fe_model(rpm):
    blade = nrel5mw()
    for direction, modes in (("flapwise", 3), ("chordwise", 2)):
        assert_converged_agreement(blade, direction, rpm * RPM, n=40, elements=100,
                                   modes=modes)


def test_published_frequencies_of_a_linearly_tapered_cantilever():
    # Hodges & Pierce, Introduction to Structural Dynamics and Aeroelasticity (Cambridge
    # University Press), Table 3.14: a cantilever with rho A = rho A_0 (1 - x / (2 L)) and
    # EI = EI_0 (1 - x / (2 L)), omega L^2 sqrt(rho A_0 / EI_0) = 4.31517, 23.5193, 63.1992
    # (values as quoted by AeroBeams.jl, test/examples/eigenStructural/taperedBeamEigen.jl;
    # the book itself was not at hand). Tolerance: half a unit of the last printed digit,
    # plus the engine's (FE model's) truncation bound, its change from n / 2 (ne / 2).
    published = np.array([4.31517, 23.5193, 63.1992])
    printed = np.array([5e-6, 5e-5, 5e-5])
    blade = linear_taper(0.5, 0.5)
    engine = engine_frequencies(blade, "flapwise", 0.0, 20, 3)
    change = np.abs(engine_frequencies(blade, "flapwise", 0.0, 10, 3) - engine)
    assert np.all(np.abs(engine - published) <= printed + change)
    fe = fe_frequencies(blade, "flapwise", 0.0, 80, 3)
    fe_change = np.abs(fe_frequencies(blade, "flapwise", 0.0, 40, 3) - fe)
    assert np.all(np.abs(fe - published) <= printed + fe_change)


#: Flapwise frequency parameters omega L^2 sqrt(rho A_0 / EI_0) of stationary double-tapered
#: cantilevers, breadth b_0 (1 - tau_b x / L) and height h_0 (1 - tau_h x / L), so rho A ~
#: (1 - tau_b x/L)(1 - tau_h x/L) and EI ~ (1 - tau_b x/L)(1 - tau_h x/L)^3, from the
#: open-access article "Flapwise bending vibration analysis of functionally graded rotating
#: double-tapered beams", Int. J. Mech. Mater. Eng. (2015), doi:10.1186/s40712-015-0040-0,
#: Table 1 (homogeneous beam, delta = 0; read on the journal's page of that table): per
#: (tau_h, tau_b), its Rayleigh-Ritz values ("present") and the differential-transform
#: values of Ozdemir Ozgumus & Kaya that it quotes (marked a).
DOUBLE_TAPER_TABLE = {
    (0.0, 0.4): ((4.09697, 23.1186, 62.7763), (4.09698, 23.1186, 62.7763)),
    (0.4, 0.0): ((3.73707, 19.1138, 50.3537), (3.73708, 19.1138, 50.3537)),
    (0.2, 0.6): ((4.67815, 22.4774, 58.1467), (4.67816, 22.4774, 58.1466)),
    (0.6, 0.2): ((4.18234, 17.8557, 44.4180), (4.18235, 17.8557, 44.4175)),
}


@pytest.mark.parametrize("tapers", DOUBLE_TAPER_TABLE)
def test_published_frequencies_of_double_tapered_cantilevers(tapers):
    # The cubic height law is tabulated at s stations and interpolated linearly (the
    # blade's property model); the engine's value at (1000 stations, 40 modes) is bounded
    # by its change over halving both. It must agree with the differential-transform
    # values (an exact series solution) to half a unit of their last printed digit plus
    # that change, and, Rayleigh-Ritz being an upper bound, lie below the article's own
    # Rayleigh-Ritz values plus that change and one unit of their last digit (they read
    # as truncated: 4.09697 for 4.0969764): at the larger tapers those are the higher
    # ones, by up to 5e-4 in the third mode.
    tau_h, tau_b = tapers
    present, series = (np.array(v) for v in DOUBLE_TAPER_TABLE[tapers])

    def frequencies(stations, n):
        x = np.linspace(0.0, 1.0, stations)
        area, second = (1 - tau_b * x) * (1 - tau_h * x), (1 - tau_b * x) * (1 - tau_h * x) ** 3
        return engine_frequencies(Blade(1.0, x, area, second, second), "flapwise", 0.0, n, 3)

    value = frequencies(1000, 40)
    digit = np.where(series < 10, 1e-5, 1e-4)
    change = np.abs(frequencies(500, 20) - value)
    assert np.all(np.abs(value - series) <= digit / 2 + change), (value, series)
    assert np.all(value <= present + digit + change), (value, present)


def test_published_frequency_of_a_rotating_tapered_cantilever():
    # Banerjee, Su & Jackson, "Free vibration of rotating tapered beams using the dynamic
    # stiffness method", J. Sound Vib. 298 (2006): a beam with rho A = rho A_0 (1 - c x / L)^2
    # and EI = EI_0 (1 - c x / L)^4 (n = 2), c = 0.8, no hub, flapwise at the speed
    # parameter Omega L^2 sqrt(rho A_0 / EI_0) = 10: third frequency parameter 50.4956 (the
    # dynamic stiffness method's value as quoted in the supplementary code of P. Sri
    # Harikrishna & G. Sudheer, "Modal reorganization of rotating tapered beams under
    # centrifugal stiffening", their Table 9 script; the paper's own table was not at hand).
    # The quadratic and quartic laws are tabulated at s stations and interpolated linearly
    # (the blade's property model): the interpolation error falls as 1 / s^2 and the
    # engine's as modes are added, each bounded by its change over the last halving, plus
    # half a unit of the printed digit.
    def blade(stations):
        x = np.linspace(0.0, 1.0, stations)
        return Blade(1.0, x, (1 - 0.8 * x) ** 2, (1 - 0.8 * x) ** 4, (1 - 0.8 * x) ** 4)

    def third(stations, n):
        return engine_frequencies(blade(stations), "flapwise", 10.0, n, 3)[2]

    value = third(1000, 40)
    bound = 5e-5 + abs(third(1000, 20) - value) + abs(third(500, 40) - value)
    assert abs(value - 50.4956) <= bound


def _pybmodes_blade_frequencies(rpm, nodes):
    # pyBModes' ElastoDyn-compatible (untwisted, offset-free) NREL 5-MW blade from its own
    # reference deck, precone set to 0, at ``rpm``: (flap, edge) frequencies [Hz], each
    # mode sorted by whether its flap or its lag displacement is the larger.
    import warnings

    from pybmodes.models import RotatingBlade

    deck = files("pybmodes") / "_examples" / "reference_decks" / "nrel5mw_land"
    with warnings.catch_warnings():
        # pyBModes warns of the stiffness jumps near the tip and of its re-gridding.
        warnings.simplefilter("ignore", UserWarning)
        model = RotatingBlade.from_elastodyn(deck / "NRELOffshrBsline5MW_Onshore_ElastoDyn.dat",
                                             n_nodes=nodes)
        model._bmi.precone = 0.0
        model._bmi.rot_rpm = rpm
        shapes = model.run(n_modes=6).shapes
    flap = [s.freq_hz for s in shapes if np.abs(s.flap_disp).max() > np.abs(s.lag_disp).max()]
    edge = [s.freq_hz for s in shapes if np.abs(s.flap_disp).max() < np.abs(s.lag_disp).max()]
    return np.array(flap), np.array(edge)


@pytest.mark.parametrize("rpm", [0.0, 12.1, 30.0])
def test_nrel5mw_blade_against_pybmodes(rpm):
    pytest.importorskip("pybmodes")
    deck = files("pybmodes") / "_examples" / "reference_decks" / "nrel5mw_land"
    # Their blade file is ours (campaigns/blades/README.md): the same table.
    with pytest.warns(StructuralTwistWarning):
        theirs = read_elastodyn(deck / "NRELOffshrBsline5MW_Blade.dat", NREL5MW_LENGTH,
                                NREL5MW_HUB)
    blade = nrel5mw()
    assert theirs == blade
    # pyBModes takes each element's section properties at its midpoint (constant over the
    # element): on the deck's own 48 elements (one per table interval) that is 1.0e-3 low
    # in the first flap frequency, on 200 nodes within 7e-4, on 400 within 1.2e-4 of the
    # engine, converging to the linear-between-stations blade of the engine and the FE model
    # (docs/blades.md). Held here to 1e-3 on 200 nodes (the bound).
    flap, edge = _pybmodes_blade_frequencies(rpm, 200)
    ours_flap = rotating_solution(blade, 40, rpm * RPM, "flapwise").frequencies_hz
    ours_edge = rotating_solution(blade, 40, rpm * RPM, "chordwise").frequencies_hz
    assert flap.size >= 3 and edge.size >= 2
    np.testing.assert_allclose(ours_flap[:3], flap[:3], rtol=1e-3)
    np.testing.assert_allclose(ours_edge[:2], edge[:2], rtol=1e-3)
