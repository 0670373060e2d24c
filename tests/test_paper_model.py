"""Figure scenes honour every [model] key of a campaign scene (they are parsed by the same
functions, bladestrike.scene.parsing.parse_beam and parse_model): a figure of the contact model is
the contact model's, not the rigid impact's."""

import pytest

from bladestrike import Beam, rotating_solution, strike
from bladestrike.commands.paper import compute_table, load_figure_scene
from bladestrike.model.impact import ImpactModel

FIGURE = """
[figure]
kind = "sweep"

[beam]
length = 4.0
hub_radius = 0.2

[model]
modes = 5
direction = "{direction}"
impact = "{impact}"
contact_stiffness = 2e5
damping = 0.02
peak_rtol = 1e-8

[strike]
time = 0.5
omega = 5.0
location = 4.0
mass = 0.1
window = 1.0

[sweep]
parameter = "restitution"
values = [0.5, 0.9]

[plot]
outputs = ["impulse", "max_tip_deflection"]
"""


def _table(tmp_path, impact, direction="chordwise"):
    path = tmp_path / f"{impact}.toml"
    path.write_text(FIGURE.format(impact=impact, direction=direction))
    scene = load_figure_scene(path)
    return scene, compute_table(scene)


@pytest.mark.parametrize("direction", ["chordwise"])  # flapwise: the beam at rest, no impact
def test_contact_figure_is_the_contact_model(tmp_path, direction):
    scene, table = _table(tmp_path, "contact", direction)
    assert scene.model.impact == ImpactModel("contact", contact_stiffness=2e5)
    assert scene.beam == Beam(length=4.0, hub_radius=0.2)
    _, rigid = _table(tmp_path, "restitution", direction)
    sol = rotating_solution(scene.beam, 5, 5.0, direction)
    for e, row, rigid_row in zip([0.5, 0.9], table.itertuples(), rigid.itertuples()):
        direct = strike(sol, 4.0, 0.1, e, time=0.5, window=1.0, peak_rtol=1e-8, damping=0.02,
                        impact=ImpactModel("contact", contact_stiffness=2e5))
        assert direct.contact_duration > 0.0
        # The same computation: equal to the last bit.
        assert (row.impulse, row.max_tip_deflection, row.energy) == (
            direct.impulse, direct.max_tip_deflection, direct.energy)
        # ... and not the rigid impact's (which a figure used to compute whatever it said).
        assert row.impulse != pytest.approx(rigid_row.impulse, rel=1e-3)


def test_damping_and_tolerance_reach_the_strikes(tmp_path):
    scene, table = _table(tmp_path, "restitution")
    sol = rotating_solution(scene.beam, 5, 5.0)
    damped = strike(sol, 4.0, 0.1, 0.5, time=0.5, window=1.0, peak_rtol=1e-8, damping=0.02)
    undamped = strike(sol, 4.0, 0.1, 0.5, time=0.5, window=1.0, peak_rtol=1e-8)
    assert table["max_tip_deflection"][0] == damped.max_tip_deflection
    assert damped.max_tip_deflection < undamped.max_tip_deflection


@pytest.mark.parametrize("old,new,key", [
    ("contact_stiffness = 2e5", "contact_stiffness = 0", "[model].contact_stiffness"),
    ("damping = 0.02", "damping = { value = 0.01 }", "[model].damping"),
    ("damping = 0.02", "recontact_angle = 0.1", "[model].recontact_angle"),
    ("damping = 0.02", "colour = 1", "[model].colour"),
])
def test_bad_model_keys_are_refused_naming_the_key(tmp_path, old, new, key):
    path = tmp_path / "bad.toml"
    path.write_text(FIGURE.format(impact="contact", direction="chordwise").replace(old, new))
    with pytest.raises(ValueError) as info:
        load_figure_scene(path)
    assert key in str(info.value) and str(path) in str(info.value)
