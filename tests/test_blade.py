"""The span-varying blade: its readers (ElastoDyn, CSV, arrays) and their refusals."""

import numpy as np
import pytest

from bladestrike.model.blade import (
    TIP_TOLERANCE,
    Blade,
    StructuralTwistWarning,
    blade_from_columns,
    read_elastodyn,
    read_table,
)
from bladestrike.scene.shipped import shipped_scene
from bounds import EPS

#: The NREL 5-MW blade's ElastoDyn file as shipped (campaigns/blades/), and its length
#: TipRad - HubRad = 63 - 1.5 m and hub radius HubRad (Jonkman et al. 2009, NREL/TP-500-38060,
#: Table 2-1; the main ElastoDyn file of OpenFAST's r-test 5MW_Baseline).
NREL5MW = shipped_scene("blades", "NRELOffshrBsline5MW_Blade.dat")
NREL5MW_LENGTH, NREL5MW_HUB = 61.5, 1.5


def nrel5mw():
    """The NREL 5-MW blade (its structural-twist warning checked and silenced)."""
    with pytest.warns(StructuralTwistWarning, match="StrcTwst up to 13.308 deg"):
        return read_elastodyn(NREL5MW, NREL5MW_LENGTH, NREL5MW_HUB)


def _columns(**changes):
    cols = {"span": [0.0, 1.0, 3.0], "mass": [2.0, 1.5, 1.0],
            "EI_chordwise": [300.0, 200.0, 100.0], "EI_flapwise": [30.0, 20.0, 10.0]}
    cols.update(changes)
    return cols


def test_elastodyn_file_read_with_its_adjustment_factors():
    blade = nrel5mw()
    # Row 1 and row 49 of the file, times AdjBlMs = 1.04536 (AdjFlSt = AdjEdSt = 1), and the
    # span from BlFract: values typed from the file, not from the reader.
    assert len(blade.span) == 49
    assert blade.span[0] == 0.0 and blade.span[-1] == NREL5MW_LENGTH
    assert blade.span[2] == pytest.approx(1.951e-2 * NREL5MW_LENGTH, rel=1e-15)
    assert blade.rho[0] == pytest.approx(678.935 * 1.04536, rel=1e-15)
    assert blade.rho[-1] == pytest.approx(10.319 * 1.04536, rel=1e-15)
    assert blade.EI_flapwise[0] == 1.811e10 and blade.EI_chordwise[0] == 1.81136e10
    assert blade.EI_flapwise[-1] == 1.7e5 and blade.EI_chordwise[-1] == 5.01e6
    assert blade.hub_radius == NREL5MW_HUB
    assert blade.extreme_fibre_chordwise is None


def test_elastodyn_adjustment_factors_and_zero_twist(tmp_path):
    # A two-station file with AdjBlMs = 2, AdjFlSt = 3, AdjEdSt = 5 and no twist: the
    # factors multiply the columns, and no warning is raised (warnings are errors here).
    text = NREL5MW.read_text()
    head, rest = text.split("---------------------- DISTRIBUTED BLADE PROPERTIES")
    head = head.replace("1.04536   AdjBlMs", "2   AdjBlMs").replace(
        "1   AdjFlSt", "3   AdjFlSt").replace("1   AdjEdSt", "5   AdjEdSt").replace(
        "49   NBlInpSt", "2   NBlInpSt")
    lines = rest.splitlines()
    table = ["---------------------- DISTRIBUTED BLADE PROPERTIES" + lines[0], lines[1],
             lines[2], "0.0 0.0 10.0 100.0 1000.0", "1.0 0.0 20.0 200.0 2000.0"]
    path = tmp_path / "blade.dat"
    path.write_text(head + "\n".join(table) + "\n")
    blade = read_elastodyn(path, 4.0)
    assert blade.span == (0.0, 4.0)
    assert blade.rho == (20.0, 40.0)
    assert blade.EI_flapwise == (300.0, 600.0)
    assert blade.EI_chordwise == (5000.0, 10000.0)


def test_csv_table_in_metres_and_in_fractions(tmp_path):
    path = tmp_path / "blade.csv"
    path.write_text("# a comment\nspan, mass, EI_chordwise, EI_flapwise, extreme_fibre_flapwise\n"
                    "0, 2, 300, 30, 0.2\n1, 1.5, 200, 20, 0.15\n3, 1, 100, 10, 0.1\n")
    blade = read_table(path, 3.0, hub_radius=0.5)
    assert blade == Blade(3.0, (0.0, 1.0, 3.0), (2.0, 1.5, 1.0), (300.0, 200.0, 100.0),
                          (30.0, 20.0, 10.0), 0.5, None, (0.2, 0.15, 0.1))
    path.write_text("span_fraction,mass,EI_chordwise,EI_flapwise\n0,2,300,30\n0.5,1,200,20\n"
                    "1,1,100,10\n")
    assert read_table(path, 3.0).span == (0.0, 1.5, 3.0)


def test_uniform_properties_of_a_blade():
    blade = blade_from_columns(_columns(), 3.0)
    # Trapezoids of the linear mass: (2 + 1.5) / 2 * 1 + (1.5 + 1) / 2 * 2 = 4.25 kg.
    assert blade.mass == pytest.approx(4.25, rel=1e-15)
    # The smaller stiffness (flapwise) averaged: (30 + 20) / 2 + (20 + 10) = 55 / 3 N m^2.
    assert blade.reference_stiffness == pytest.approx(55.0 / 3.0, rel=1e-15)
    assert blade.time_scale == pytest.approx(np.sqrt(4.25 * 27.0 / (55.0 / 3.0)), rel=1e-15)
    np.testing.assert_array_equal(blade.bending_stiffness("chordwise"), [300.0, 200.0, 100.0])


@pytest.mark.parametrize("changes,match", [
    ({"span": [0.0, 3.0, 3.0]}, r"span must increase from row to row: row 3"),
    ({"span": [0.0, 2.0, 1.0]}, r"row 3 \(1.0 m\) is not above row 2"),
    ({"span": [0.5, 1.0, 3.0]}, r"span must start at 0 \(the root\) at row 1"),
    ({"span": [0.0, 1.0, 2.9]}, r"span must end at the length L = 3.0 m \(the tip\).*row 3"),
    ({"span": [0.0], "mass": [1.0], "EI_chordwise": [1.0], "EI_flapwise": [1.0]},
     r"span must list at least two stations"),
    ({"mass": [2.0, 0.0, 1.0]}, r"mass must be > 0 \[kg/m\].*at row 2"),
    ({"EI_flapwise": [30.0, 20.0, -1.0]}, r"EI_flapwise must be > 0 \[N m\^2\].*at row 3"),
    ({"EI_chordwise": [300.0, float("nan"), 100.0]}, r"EI_chordwise must be finite.*at row 2"),
    ({"EI_chordwise": [300.0, 100.0]}, r"EI_chordwise has 2 values but span has 3 stations"),
    ({"extreme_fibre_chordwise": [0.1, 0.0, 0.1]}, r"extreme_fibre_chordwise must be > 0.*row 2"),
    ({"span_fraction": [0.0, 0.5, 1.0]}, r"exactly one of span \[m\] and span_fraction"),
    ({"chord": [1.0, 1.0, 1.0]}, r"unknown column chord"),
])
def test_bad_tables_refused_naming_the_row_and_the_rule(changes, match):
    with pytest.raises(ValueError, match=match):
        blade_from_columns(_columns(**changes), 3.0)


def test_span_within_the_tip_tolerance_ends_at_the_length():
    blade = blade_from_columns(_columns(span=[0.0, 1.0, 3.0 * (1 + TIP_TOLERANCE / 2)]), 3.0)
    assert blade.span[-1] == 3.0


def test_missing_columns_refused():
    cols = _columns()
    del cols["EI_flapwise"]
    with pytest.raises(ValueError, match="column EI_flapwise is required"):
        blade_from_columns(cols, 3.0)


def test_bad_csv_refused_naming_file_row_and_column(tmp_path):
    path = tmp_path / "blade.csv"
    path.write_text("span,mass,EI_chordwise,EI_flapwise\n0,2,300,30\n1,x,200,20\n3,1,100,10\n")
    with pytest.raises(ValueError, match=r"blade table .*blade.csv: mass at row 2 is not a "
                                         r"number: 'x'"):
        read_table(path, 3.0)
    path.write_text("span,mass,EI_chordwise,EI_flapwise\n0,2,300,30\n1,2,200\n")
    with pytest.raises(ValueError, match=r"row 2 has 3 fields, the header 4"):
        read_table(path, 3.0)
    with pytest.raises(ValueError, match=r"cannot read blade table"):
        read_table(tmp_path / "absent.csv", 3.0)


def test_bad_elastodyn_file_refused(tmp_path):
    text = NREL5MW.read_text()
    path = tmp_path / "blade.dat"
    path.write_text(text.replace("1.04536   AdjBlMs", "-1   AdjBlMs"))
    with pytest.raises(ValueError, match=r"ElastoDyn blade file .*AdjBlMs must be > 0"):
        read_elastodyn(path, 61.5)
    path.write_text(text.replace("49   NBlInpSt", "50   NBlInpSt"))
    with pytest.raises(ValueError, match=r"row 50 of the properties table is not 5 numbers"):
        read_elastodyn(path, 61.5)
    path.write_text(text.replace("AdjEdSt", "AdjXxSt"))
    with pytest.raises(ValueError, match=r"AdjEdSt not found"):
        read_elastodyn(path, 61.5)


def test_blade_scales_checked_as_a_beams():
    with pytest.raises(ValueError, match=r"hub_radius must be in \[-30000, 30000\]"):
        blade_from_columns(_columns(), 3.0, hub_radius=1e5)
    with pytest.raises(ValueError, match=r"EI_chordwise and EI_flapwise must give a bending "
                                         r"stiffness"):
        blade_from_columns(_columns(EI_flapwise=[1e-70, 1e-70, 1e-70]), 3.0)



# --- modal integrals ---------------------------------------------------------------------
def _scales(blade, n, direction, refine=1):
    # Sums of |terms| of every entry: sum_k |f_i f_j| |weight| on the nodes of the rule (the
    # scale against which the rounding of a Gauss sum is bounded), in the order of
    # tabulated_integrals' outputs.
    from bladestrike.model.modes import mode_shapes
    from bladestrike.model.quadrature import outboard_loads, span_nodes

    span, rho = blade.stations("span"), blade.stations("rho")
    L = blade.length
    x, w, interval = span_nodes(span, n, refine)
    f = np.abs(mode_shapes(n, x / L))
    f[1] /= L
    f[2] /= L**2
    r = np.interp(x, span, rho)
    ei = np.interp(x, span, blade.bending_stiffness(direction))
    a, b = outboard_loads(span, rho, x, interval)
    return ((f[0] * w * r) @ f[0].T, (f[2] * w * ei) @ f[2].T, (f[1] * w * a) @ f[1].T,
            (f[1] * w * b) @ f[1].T, f[0] @ (w * r), f[0] @ (w * r * x)), x.size


def _rounding_bound(scale, nodes, n):
    # A Gauss sum of N products rounds by <= N eps sum |terms|; each mode value is within
    # 4 eps b of exact per derivative (test_modes), 8 eps b_max allowed per product.
    from bladestrike.model.modes import cantilever_roots

    return (nodes + 8 * cantilever_roots(n).max()) * EPS * scale


def test_uniform_blade_through_the_table_equals_the_uniform_beam():
    from bladestrike import Beam
    from bladestrike.model.quadrature import quadratures

    beam = Beam(length=2.5, E=2e11, I=3e-7, rho=7.8, hub_radius=0.4)
    blade = Blade(2.5, (0.0, 2.5), (7.8, 7.8), (beam.EI, beam.EI), (beam.EI, beam.EI), 0.4)
    n = 12
    for direction in ("chordwise", "flapwise"):
        q_beam, q_blade = quadratures(beam, n, direction), quadratures(blade, n, direction)
        assert q_blade.root_stiffness == beam.EI
        scales, nodes = _scales(blade, n, direction)
        got = (q_blade.M, q_blade.KB, q_blade.KG1, q_blade.KG2, q_blade.rho_phi,
               q_blade.rho_x_phi)
        want = (q_beam.M, q_beam.KB, q_beam.KG1, q_beam.KG2, q_beam.rho_phi, q_beam.rho_x_phi)
        # Two round-off-level rules of the same panels (the beam's on xi, the blade's on x)
        # and, for the loads, the beam's closed forms 2 sigma / b and 2 / b^2: each within
        # the rounding bound of its sum; the beam's scaling adds a few eps.
        for g, w, s in zip(got, want, scales):
            assert np.all(np.abs(g - w) <= 2 * _rounding_bound(s, nodes, n) + 4 * EPS * np.abs(w))


@pytest.mark.parametrize("taper", [0.5, 0.95])
def test_blade_integrals_unchanged_when_the_panels_are_doubled(taper):
    from bladestrike.model.quadrature import tabulated_integrals

    # A linear taper of mass and stiffness (to 1 - taper at the tip) on 3 uneven intervals,
    # and the NREL 5-MW blade's 48: the stated rule against twice its panels. Both are at
    # round-off, so they differ by the two sums' rounding (bound of the finer rule, twice).
    span = np.array([0.0, 0.7, 1.9, 4.0])
    shape = 1.0 - taper * span / 4.0
    blades = [Blade(4.0, span, 3.0 * shape, 5e3 * shape, 2e3 * shape, 0.3)]
    if taper == 0.5:
        blades.append(nrel5mw())
    for blade in blades:
        for n in (7, 30):
            coarse = tabulated_integrals(blade, n, "flapwise")
            fine = tabulated_integrals(blade, n, "flapwise", refine=2)
            scales, nodes = _scales(blade, n, "flapwise", refine=2)
            for c, f, s in zip(coarse, fine, scales):
                assert np.all(np.abs(c - f) <= 2 * _rounding_bound(s, nodes, n))


def test_outboard_loads_exact_for_a_linear_mass():
    from bladestrike.model.quadrature import outboard_loads

    # rho = 2 - x / 2 on [0, 3] with stations at 0, 1, 3: A(x) = int_x^3 rho and
    # B(x) = int_x^3 rho s ds in closed form, at points in both intervals.
    span = np.array([0.0, 1.0, 3.0])
    rho = 2.0 - span / 2.0
    x = np.array([0.0, 0.3, 1.0, 2.2, 2.9])
    interval = np.array([0, 0, 1, 1, 1])
    a, b = outboard_loads(span, rho, x, interval)

    def prim_a(s):
        return 2 * s - s**2 / 4

    def prim_b(s):
        return s**2 - s**3 / 6

    np.testing.assert_allclose(a, prim_a(3.0) - prim_a(x), rtol=8 * EPS, atol=8 * EPS)
    np.testing.assert_allclose(b, prim_b(3.0) - prim_b(x), rtol=8 * EPS, atol=8 * EPS)


def test_strikes_on_a_uniform_blade_match_those_on_the_beam():
    from bladestrike import Beam, rotating_solution, strike_many

    # The kernels see modal data only: the same strikes on a uniform beam and on the same
    # beam as a two-station table agree to the modal data's round-off (above, ~1e-13 of
    # their scale) amplified by the eigen-solution and the peak search's certified
    # tolerance peak_rtol = 1e-9 of the maxima.
    beam = Beam(length=5.0, E=7e10, I=1.333e-8, rho=1.2, hub_radius=0.5)
    EI = (beam.EI, beam.EI)
    blade = Blade(5.0, (0.0, 5.0), (1.2, 1.2), EI, EI, 0.5)
    location = np.array([1.0, 3.0, 5.0])
    for direction in ("chordwise", "flapwise"):
        on_beam, on_blade = (strike_many(rotating_solution(b, 9, 4.0, direction), location,
                                         0.05, 0.5, window=2.0, peak_rtol=1e-9)
                             for b in (beam, blade))
        for key in ("impulse", "energy", "max_tip_deflection", "max_root_moment"):
            np.testing.assert_allclose(on_blade[key], on_beam[key], rtol=4e-9)


# --- scenes ----------------------------------------------------------------------------
def _blade_scene(beam):
    """tests/test_scene.py's base scene with ``beam`` (key -> TOML literal) as its [beam],
    struck at 2 m (inside the 3 m blades here)."""
    from test_scene import BASE, scene_text

    changes = {f"beam.{k}": None for k in BASE["beam"]}
    changes.update({f"beam.{k}": v for k, v in beam.items() if v is not None})
    changes["strikes.location"] = "2.0"
    return scene_text(changes)


_INLINE = {"length": "3.0", "hub_radius": "0.5", "span": "[0.0, 1.0, 3.0]",
           "mass": "[2.0, 1.5, 1.0]", "EI_chordwise": "[300.0, 200.0, 100.0]",
           "EI_flapwise": "[30.0, 20.0, 10.0]"}


def test_scene_with_inline_arrays_and_with_a_table_file(tmp_path):
    from bladestrike.scene.parsing import load_scene, parse_scene

    inline = parse_scene(_blade_scene(_INLINE))
    assert inline.beam == blade_from_columns(_columns(), 3.0, 0.5)
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "b.csv").write_text(
        "span,mass,EI_chordwise,EI_flapwise\n0,2,300,30\n1,1.5,200,20\n3,1,100,10\n")
    path = tmp_path / "scene.toml"
    path.write_text(_blade_scene({"length": "3.0", "hub_radius": "0.5",
                                  "table": '"tables/b.csv"'}))
    from_file = load_scene(path)
    assert from_file.beam == inline.beam
    # The table's values enter the digest: a changed table is a changed scene.
    (tmp_path / "tables" / "b.csv").write_text(
        "span,mass,EI_chordwise,EI_flapwise\n0,2,300,30\n1,1.5,200,20\n3,1,100,11\n")
    assert load_scene(path).digest != from_file.digest


def test_shipped_blade_scene_reads_its_elastodyn_file():
    from bladestrike.scene.parsing import load_scene

    with pytest.warns(StructuralTwistWarning):
        scene = load_scene(shipped_scene("blades", "nrel5mw.toml"))
    assert scene.beam == nrel5mw()


@pytest.mark.parametrize("beam,match", [
    ({"length": "3.0", "table": '"b.csv"', "span": "[0.0, 3.0]"},
     r"one blade table: table and inline"),
    ({"length": "3.0", "table": '"b.csv"', "rho": "1.0"}, r"\[beam\].rho is a uniform beam's key"),
    ({"table": '"b.csv"'}, r"\[beam\].length is required with a blade table"),
    ({"length": "3.0", "table": "3"}, r"\[beam\].table must be a file path"),
    ({"length": "3.0", "table": '"absent.csv"'}, r"\[beam\].table: cannot read blade table"),
    (dict(_INLINE, mass="[1.0, -1.0, 1.0]"), r"\[beam\].mass must be > 0 \[kg/m\].*at row 2"),
    (dict(_INLINE, EI_flapwise=None), r"\[beam\].column EI_flapwise is required"),
    ({"length": "3.0", "elastodyn": '"absent.dat"'}, r"\[beam\].elastodyn: cannot read"),
])
def test_bad_blade_scenes_refused_naming_the_key(beam, match, tmp_path):
    from bladestrike.scene.parsing import parse_scene

    with pytest.raises(ValueError, match=match):
        parse_scene(_blade_scene(beam), tmp_path)


# --- command line ------------------------------------------------------------------------
def _run(capsys, *argv):
    from bladestrike.commands.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_modes_command_on_a_blade_file_and_a_scene(capsys, tmp_path):
    import json

    from bladestrike import rotating_solution

    blade = nrel5mw()
    code, out, err = _run(capsys, "modes", "--elastodyn", str(NREL5MW), "--length", "61.5",
                          "--hub-radius", "1.5", "--omega", "0", "1.2671", "--modes", "5",
                          "--direction", "flapwise", "--json")
    assert code == 0 and "StrcTwst" in err and err.startswith("bladestrike: warning:")
    doc = json.loads(out)
    for w, got in zip((0.0, 1.2671), doc["frequencies_hz"]):
        assert got == rotating_solution(blade, 5, w, "flapwise").frequencies_hz.tolist()
    # The shipped scene: its [model] modes (20) and direction (chordwise); a Campbell PNG.
    picture = tmp_path / "campbell.png"
    code, out, _ = _run(capsys, "modes", "--scene", str(shipped_scene("blades", "nrel5mw.toml")),
                        "--omega", "1.2671", "--json", "--plot", str(picture))
    assert code == 0
    assert json.loads(out)["frequencies_hz"][0] == rotating_solution(
        blade, 20, 1.2671, "chordwise").frequencies_hz.tolist()
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv,flag", [
    (["--elastodyn", str(NREL5MW)], "--length"),
    (["--elastodyn", str(NREL5MW), "--length", "61.5", "--E", "1e9"], "--E"),
    (["--elastodyn", str(NREL5MW), "--table", "b.csv", "--length", "1"], "--elastodyn"),
    (["--scene", str(shipped_scene("blades", "nrel5mw.toml")), "--length", "3"], "--length"),
    (["--elastodyn", str(NREL5MW), "--length", "-1"], "--length must be > 0"),
    (["--table", "absent.csv", "--length", "3"], "cannot read blade table"),
    (["--scene", "absent.toml"], "cannot read scene"),
])
def test_modes_command_refuses_bad_blades_naming_the_flag(capsys, argv, flag):
    code, _, err = _run(capsys, "modes", *argv, "--omega", "1")
    assert code == 2
    error = [line for line in err.splitlines() if line.startswith("bladestrike: error:")]
    assert len(error) == 1 and flag in error[0] and "Traceback" not in err


def test_modes_plot_needs_a_positive_speed(capsys, tmp_path):
    code, _, err = _run(capsys, "modes", "--omega", "0", "--plot", str(tmp_path / "c.png"))
    assert code == 2 and "--omega" in err and "--plot" in err
    assert not (tmp_path / "c.png").exists()
