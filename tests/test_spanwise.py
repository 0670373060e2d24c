"""Spanwise outputs (bladestrike.strikes.spanwise): bending moment, strain and stress along the
span, root shear, held to dense x-t evaluations of the modal sum with the reference's force
summation (tests/reference.py: its own quadrature of the textbook eigenfunctions, mpmath;
with the engine's Ritz matrices M, K(omega), whose response the strikes give) and numpy
sin/cos, and to the inertial form of the shear."""

import numpy as np
import pytest

from bladestrike import Beam, rotating_solution, strike_many
from bladestrike.model.blade import Blade
from bladestrike.strikes.spanwise import span_stations, station_coefficients
from reference import harmonic_max_abs, station_rows, textbook_modes

#: Certified tolerance asked of the engine: far below every reference error below.
RTOL = 1e-10
#: A linearly tapered blade with extreme-fibre distances and a fibre modulus (its own
#: units, SI): a kink of every property at 4 m, a station that is not on the uniform grid.
TAPER = Blade(10.0, (0.0, 4.0, 10.0), (30.0, 20.0, 8.0), (4e6, 2e6, 3e5), (2e6, 1e6, 1e5),
              1.0, extreme_fibre_chordwise=(0.4, 0.3, 0.1),
              extreme_fibre_flapwise=(0.2, 0.15, 0.05), youngs_modulus=(7e10, 4e10, 2e10))
#: A blade whose extreme fibre grows outboard faster than the curvature falls: its largest
#: strain lies between stations, near the tip.
OUTBOARD = Blade(10.0, (0.0, 10.0), (30.0, 8.0), (4e6, 3e5), (2e6, 1e5), 1.0,
                 extreme_fibre_chordwise=(0.01, 1.0), extreme_fibre_flapwise=(0.01, 1.0))
UNIFORM = Beam(length=5.0, E=7e10, I=1.333e-8, rho=1.2, hub_radius=0.5)
#: Seeded strikes (location [m] as a fraction of L, mass [kg], restitution).
STRIKES = np.array([[0.35, 1.0, 0.5], [0.8, 3.0, 0.2], [1.0, 0.5, 0.9]])
#: Particle velocity before impact [m/s].
PARTICLE_VELOCITY = -5.0


def _moment_rows(solution, x):
    # The bending moment per unit rotating modal coordinate at x [m] (reference force
    # summation): (len(x), n).
    rows, _ = station_rows(solution.beam, solution.n, solution.omega, solution.direction, x,
                           solution.quad.M, solution.stiffness)
    return rows @ solution.vectors


def _section(beam, names, direction, x):
    # The product of station properties (Blade field names) over EI, each interpolated
    # linearly: the strain (c / EI) or stress (E c / EI) per unit moment; 1 for no names.
    if not names:
        return np.ones(x.shape)
    props = [np.interp(x, beam.stations("span"), beam.stations(name)) for name in names]
    return np.prod(props, axis=0) / np.interp(x, beam.stations("span"),
                                              beam.stations(f"EI_{direction}"))


def _reference_maxima(solution, rows, modal, window):
    # (max over rows of the harmonic search's window max, row index, time) of one strike.
    freq = solution.frequencies
    best = (-1.0, -1, 0.0)
    for j, c in enumerate(rows):
        peak, t = harmonic_max_abs(c * modal[0], c * modal[1] / freq, freq, window)
        if peak > best[0]:
            best = (peak, j, t)
    return best


def _strikes(solution, peaks, window, impact="restitution"):
    # The particles move at PARTICLE_VELOCITY: a flapwise beam at rest has no speed of its
    # own along the bending direction.
    L = solution.beam.length
    return strike_many(solution, STRIKES[:, 0] * L, STRIKES[:, 1] * solution.beam.mass / 50,
                       STRIKES[:, 2], PARTICLE_VELOCITY, window=window, peak_rtol=RTOL,
                       peaks=peaks, modal=True, impact=impact)


@pytest.mark.parametrize("beam, direction", [(TAPER, "chordwise"), (TAPER, "flapwise"),
                                             (UNIFORM, "chordwise")])
def test_station_maxima_match_a_dense_time_search_at_every_station(beam, direction):
    # At the stations themselves the engine's maxima are certified to RTOL; the reference's
    # (samples, then Newton) are exact to round-off: they agree to ~RTOL, the location is
    # the same station and the time the same instant.
    sol = rotating_solution(beam, 8, 2.0, direction)
    window = 1.5
    r = _strikes(sol, ("moment", "strain", "stress") if beam is TAPER else ("moment",),
                 window)
    x = span_stations(beam, sol.n)
    moment = _moment_rows(sol, x)
    fibre = f"extreme_fibre_{direction}"
    kinds = [((), "bending_moment")]
    if beam is TAPER:
        kinds += [((fibre,), "bending_strain"), ((fibre, "youngs_modulus"), "bending_stress")]
    for names, output in kinds:
        peak, where, when = f"max_{output}", f"{output}_location", f"time_of_max_{output}"
        rows = _section(beam, names, direction, x)[:, None] * moment
        assert np.all(r["impulse"] > 0.0)
        for s in range(len(STRIKES)):
            ref, j, t = _reference_maxima(sol, rows, r["modal"][s], window)
            assert abs(r[peak][s] - ref) <= 4 * RTOL * ref, (peak, s, r[peak][s], ref)
            assert r[where][s] == x[j]
            assert abs(r[when][s] - t) <= 1e-6


def test_span_resolution_against_a_dense_span_grid():
    # Between stations the maximum is not searched. On a grid 8 times finer (holding the
    # stations), the dense maximum D >= the engine's E, and D - E is bounded by the
    # curvature in x of |eps| at the dense maximizer x*, t*: where x* is interior to a
    # station interval of width h, d eps / dx = 0 there, so D - E <= max|eps_xx| (h / 2)^2
    # / 2 (+ RTOL); eps_xx is bounded by the dense grid's second differences on that
    # interval, doubled for their own error. OUTBOARD's maxima are interior (near 8.8 m):
    # the bound is exercised, not met trivially at a station.
    sol = rotating_solution(OUTBOARD, 8, 2.0, "chordwise")
    window = 1.5
    r = _strikes(sol, ("strain",), window)
    x = span_stations(OUTBOARD, sol.n)
    dense = np.union1d(x, np.linspace(0.0, OUTBOARD.length, 8 * (len(x) - 1) + 1))
    rows = _section(OUTBOARD, ("extreme_fibre_chordwise",), "chordwise", dense)[:, None] * \
        _moment_rows(sol, dense)
    freq = sol.frequencies
    gaps = []
    for s in range(len(STRIKES)):
        ref, j, t = _reference_maxima(sol, rows, r["modal"][s], window)
        e = r["max_bending_strain"][s]
        assert 0.0 < r["bending_strain_location"][s] < OUTBOARD.length
        assert e <= ref * (1 + 4 * RTOL)
        modal = r["modal"][s]
        values = rows @ (modal[0] * np.cos(freq * t) + modal[1] / freq * np.sin(freq * t))
        k = np.searchsorted(x, dense[j], side="right")
        lo, hi = x[max(k - 1, 0)], x[min(k, len(x) - 1)]
        inside = (dense >= lo) & (dense <= hi)
        v, xs = values[inside], dense[inside]
        second = np.abs(np.diff(v, 2)) / np.diff(xs)[:-1] ** 2
        bound = 2 * second.max() * ((hi - lo) / 2) ** 2 / 2
        assert ref - e <= bound + 4 * RTOL * ref, (s, ref, e, bound)
        gaps.append((ref - e) / ref)
    assert max(gaps) > 1e-6          # the stations do miss the maximum: a real check


def test_root_shear_is_the_inertial_load_of_the_stationary_uniform_beam():
    # Stationary uniform beam: EI phi'''' = rho Omega^2 phi mode by mode, so the direct
    # form (EI u'')'(0) equals int rho u_tt dx = -sum_k Omega_k^2 eta_k int rho psi_k dx
    # (psi_k = phi . V_k). The integral by Gauss-Legendre of the textbook modes.
    sol = rotating_solution(UNIFORM, 10, 0.0, "chordwise")
    L = UNIFORM.length
    xg, wg = np.polynomial.legendre.leggauss(60)
    edges = np.linspace(0.0, 1.0, 11)
    xi = (0.5 * (edges[:-1, None] + edges[1:, None]) +
          0.5 * np.diff(edges)[:, None] * xg).ravel()
    w = (0.5 * np.diff(edges)[:, None] * wg).ravel()
    phi = textbook_modes(sol.n, tuple(xi))[0]
    inertial = -sol.frequencies**2 * (UNIFORM.rho * L * (phi @ w) @ sol.vectors)
    _, coef = station_coefficients(sol, "shear")
    np.testing.assert_allclose(coef[0], inertial, rtol=1e-9,
                               atol=1e-12 * np.abs(inertial).max())
    r = _strikes(sol, ("shear",), 1.0)
    freq = sol.frequencies
    for s in range(len(STRIKES)):
        m = r["modal"][s]
        ref, t = harmonic_max_abs(inertial * m[0], inertial * m[1] / freq, freq, 1.0)
        assert abs(r["max_root_shear"][s] - ref) <= 1e-8 * ref
        assert abs(r["time_of_max_root_shear"][s] - t) <= 1e-6


@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
def test_root_shear_of_a_rotating_taper_is_its_inertial_load(direction):
    # (EI u'')'(0) = -int rho (u_tt - s omega^2 u) dx at the clamp: the engine's weights
    # against the reference's own quadrature of the taper's load (to its round-off).
    sol = rotating_solution(TAPER, 6, 3.0, direction)
    _, shear = station_rows(TAPER, sol.n, sol.omega, direction, np.zeros(1), sol.quad.M,
                            sol.stiffness)
    _, coef = station_coefficients(sol, "shear")
    ref = shear @ sol.vectors
    np.testing.assert_allclose(coef[0], ref, rtol=0, atol=1e-11 * np.abs(ref).max())


def test_spanwise_maxima_hold_the_root_moment_and_the_pulse_phase_is_left_out():
    # The root is a station: max_bending_moment >= max_root_moment (both certified), equal
    # when the maximum is at the root. For the pulse model the free response from the
    # pulse's end is searched: the times are at or after contact_duration.
    sol = rotating_solution(TAPER, 8, 2.0, "chordwise")
    r = _strikes(sol, ("root", "moment"), 1.0, impact="pulse")
    assert np.all(r["max_bending_moment"] >= r["max_root_moment"] * (1 - 4 * RTOL))
    at_root = r["bending_moment_location"] == 0.0
    np.testing.assert_allclose(r["max_bending_moment"][at_root],
                               r["max_root_moment"][at_root], rtol=4 * RTOL)
    assert np.all(r["time_of_max_bending_moment"] >= r["contact_duration"])


def test_spanwise_outputs_cost_nothing_unless_asked(monkeypatch):
    from bladestrike.strikes import batch as strike_module

    def refuse(*args):
        raise AssertionError("the spanwise kernel ran without being asked")

    monkeypatch.setattr(strike_module, "station_peaks", refuse)
    r = strike_many(rotating_solution(TAPER, 6, 1.0), 5.0, 0.5, 0.5, window=0.5)
    assert not {"max_bending_moment", "max_root_shear", "max_bending_strain"} & set(r)


def test_bad_spanwise_requests_are_refused():
    from bladestrike.strikes.sequence import sequence_many

    with pytest.raises(ValueError, match="max_bending_strain needs .*extreme_fibre_chordwise"):
        strike_many(rotating_solution(UNIFORM, 4, 1.0), 2.0, 0.1, 0.5, peaks=("strain",))
    bare = Blade(10.0, (0.0, 10.0), (3.0, 1.0), (4e6, 1e6), (2e6, 5e5))
    with pytest.raises(ValueError, match="extreme_fibre_flapwise"):
        strike_many(rotating_solution(bare, 4, 1.0, "flapwise"), 2.0, 0.1, 0.5,
                    peaks=("strain",))
    fibre_only = Blade(10.0, (0.0, 10.0), (3.0, 1.0), (4e6, 1e6), (2e6, 5e5),
                       extreme_fibre_chordwise=(0.2, 0.1))
    with pytest.raises(ValueError, match="max_bending_stress needs .*youngs_modulus is missing"):
        strike_many(rotating_solution(fibre_only, 4, 1.0), 2.0, 0.1, 0.5, peaks=("stress",))
    with pytest.raises(ValueError, match="max_bending_stress needs"):
        strike_many(rotating_solution(UNIFORM, 4, 1.0), 2.0, 0.1, 0.5, peaks=("stress",))
    with pytest.raises(ValueError, match="youngs_modulus must be > 0"):
        Blade(10.0, (0.0, 10.0), (3.0, 1.0), (4e6, 1e6), (2e6, 5e5), youngs_modulus=0.0)
    with pytest.raises(ValueError, match="peaks must be one of tip, root"):
        sequence_many(rotating_solution(UNIFORM, 4, 1.0), [0, 1], 0.0, 2.0, 0.1, 0.5,
                      peaks=("moment",))


def test_scenes_ask_for_spanwise_columns():
    from bladestrike.scene.parsing import parse_scene
    from test_scene import scene_text

    cols = '["max_bending_moment", "bending_moment_location", "max_root_shear"]'
    scene = parse_scene(scene_text({"outputs.columns": cols}))
    assert scene.peaks == ("moment", "shear")
    with pytest.raises(ValueError, match=r"\[outputs\].columns: max_bending_strain needs"):
        parse_scene(scene_text({"outputs.columns": '["max_bending_strain"]'}))
    with pytest.raises(ValueError, match="max_bending_moment is an output of single strikes"):
        parse_scene(scene_text({"outputs.columns": '["max_bending_moment", "contacts"]'}))


def test_one_modulus_for_a_table_blade_gives_the_stress_as_modulus_times_strain(tmp_path):
    # [beam].youngs_modulus = E (one number) with a CSV table: every station's fibre has
    # modulus E, so the stress is E times the strain at the same station and time (both
    # certified to RTOL); given twice (number and column) or for a uniform beam, refused.
    from bladestrike.scene.parsing import parse_beam

    csv = tmp_path / "blade.csv"
    csv.write_text("span,mass,EI_chordwise,EI_flapwise,extreme_fibre_chordwise\n"
                   "0,30,4e6,2e6,0.4\n4,20,2e6,1e6,0.3\n10,8,3e5,1e5,0.1\n")
    E = 6.5e10
    blade = parse_beam({"length": 10.0, "hub_radius": 1.0, "table": "blade.csv",
                        "youngs_modulus": E}, base=tmp_path)
    assert blade.youngs_modulus == (E, E, E)
    r = _strikes(rotating_solution(blade, 6, 2.0), ("strain", "stress"), 1.0)
    np.testing.assert_allclose(r["max_bending_stress"], E * r["max_bending_strain"],
                               rtol=4 * RTOL)
    np.testing.assert_array_equal(r["bending_stress_location"], r["bending_strain_location"])
    np.testing.assert_allclose(r["time_of_max_bending_stress"],
                               r["time_of_max_bending_strain"], atol=1e-6)
    csv.write_text(csv.read_text().replace("chordwise\n", "chordwise,youngs_modulus\n")
                   .replace("0.4\n", "0.4,7e10\n").replace("0.3\n", "0.3,7e10\n")
                   .replace("0.1\n", "0.1,7e10\n"))
    with pytest.raises(ValueError, match="youngs_modulus is given twice"):
        parse_beam({"length": 10.0, "table": "blade.csv", "youngs_modulus": E}, base=tmp_path)
    assert parse_beam({"length": 10.0, "table": "blade.csv"}, base=tmp_path).youngs_modulus \
        == (7e10, 7e10, 7e10)
    with pytest.raises(ValueError, match=r"\[beam\].youngs_modulus is a blade's key"):
        parse_beam({"youngs_modulus": E})


def test_shipped_nrel5mw_birdstrike_scene():
    # campaigns/nrel5mw_birdstrike.toml: the regulation's bird masses (14 CFR 33.76,
    # CS-E 800) on the NREL 5-MW blade at 12.1 rpm, with the spanwise moment and shear.
    import warnings

    from bladestrike.model.blade import StructuralTwistWarning
    from bladestrike.scene.parsing import load_scene
    from bladestrike.scene.shipped import shipped_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StructuralTwistWarning)
        scene = load_scene(shipped_scene("nrel5mw_birdstrike.toml"))
    assert scene.beam.length == 61.5 and scene.model.direction == "chordwise"
    assert scene.model.impact.kind == "pulse"
    assert abs(scene.distributions["omega"].p["value"] - 12.1 * 2 * np.pi / 60) < 1e-4
    np.testing.assert_array_equal(scene.distributions["mass"].p["values"],
                                  [0.085, 0.35, 0.70, 1.15, 1.85, 2.75, 3.65])
    assert scene.peaks == ("tip", "root", "moment", "shear")
    # Its mode count and damping (docs/blades.md#mode-count-and-damping): the blade file's
    # structural damping, BldFlDmp = BldEdDmp = 0.477465 % of critical.
    assert scene.model.modes == 80
    assert scene.model.damping == (0.00477465,) * 80
