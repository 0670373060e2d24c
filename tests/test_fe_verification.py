"""The modal contact model against an independent finite-element model (tests/fe_beam.py).

The FE model discretises the same rotating beam with Hermite cubic elements (consistent
mass, centrifugal geometric stiffness), integrates the contact phase directly (DOP853 with
a terminal event on the contact force) and shares no code with the engine. As the mesh is
refined, its impulse, maximum tip deflection and post-contact energy approach the modal
result. Measured for the paper's case (omega = 5 rad/s, a = 5 m, m = 0.1 kg, e = 1,
k_c = 1e5 N/m; modal 80 modes): FE 20 / 40 / 80 elements differ by 1.2e-3 / 6.6e-5 / 3.4e-5
in impulse, 7.8e-3 / 1.1e-4 / 1.7e-5 in max tip deflection, 4.0e-4 / 2.3e-5 / 1.2e-5 in energy.

The maximum root moment over 5 s is not a mesh-converged quantity of the FE model (436,
545, 468, 463, 473 N m at 10 to 160 elements): it is set by near-coincident peaks of modes
up to ~3e3 rad/s, whose FE frequencies carry relative errors ~(beta h)^4 / 1440 that become
phase errors of order a radian after 5 s. It is not asserted; the root moment over the
first 0.1 s, which converges, is.
"""

import math
import warnings

from bladestrike import Beam, LinearValidityWarning, rotating_solution, strike
from bladestrike.model.impact import ImpactModel
from fe_beam import FEBeam
from fe_beam import strike as fe_strike
from reference import wall_damping_ratio


def _modal(direction, hub, location, mass, e, k, vm, window, modes):
    sol = rotating_solution(Beam(hub_radius=hub), modes, 5.0, direction)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LinearValidityWarning)
        return strike(sol, location, mass, e, time=0.0, window=window, particle_velocity=vm,
                      impact=ImpactModel("contact", contact_stiffness=k))


def _fe(direction, hub, location, mass, e, k, vm, window, elements):
    # The dashpot from the reference's rigid-wall oscillator, not from the engine's map.
    damping = 2 * wall_damping_ratio(e) * math.sqrt(k * mass)
    return fe_strike(FEBeam(hub_radius=hub, n_elements=elements), 5.0, location, mass, k,
                     damping=damping, direction=direction, particle_velocity=vm,
                     window=window)


KEYS = ("impulse", "max_tip_deflection", "energy", "contact_duration", "max_root_moment")


def _gaps(modal, fe, keys=KEYS[:3]):
    return {key: abs(getattr(fe, key) / getattr(modal, key) - 1) for key in keys}


def _allowance(modal_fine, modal_coarse, fe_fine, fe_coarse, key):
    # Both models converge (FE in h: test_fe_beam; modal in n: test_contact), each at least
    # halving its error per refinement here, so the error of each finer result is at most
    # its change from the coarser one: |FE - modal| <= |dFE| + |dmodal| (relative).
    ref = getattr(modal_fine, key)
    return (abs(getattr(fe_fine, key) - getattr(fe_coarse, key))
            + abs(getattr(modal_fine, key) - getattr(modal_coarse, key))) / abs(ref)


def test_paper_case_against_refined_fe_meshes():
    case = ("chordwise", 0.0, 5.0, 0.1, 1.0, 1e5, 0.0, 5.0)
    modal, modal_40 = _modal(*case, modes=80), _modal(*case, modes=40)
    coarse_fe = _fe(*case, elements=40)
    fine_fe = _fe(*case, elements=80)
    fine = _gaps(modal, fine_fe, KEYS[:4])
    coarse = _gaps(modal, coarse_fe)
    # Measured at 80 elements: <= 3.4e-5 in impulse, tip and energy, 1.8e-4 in the contact
    # duration (which converges more slowly in both models).
    for key in KEYS[:4]:
        assert fine[key] <= _allowance(modal, modal_40, fine_fe, coarse_fe, key), key
    for key in coarse:
        assert fine[key] < coarse[key]
    # The 5-s root moment is no converged quantity (module docstring: its FE values do
    # not settle, 436 .. 473 N m), so nothing is asserted on it. Over the first 0.1 s the
    # FE root moment converges (test_fe_beam: 4 % -> 1.2 %), and the same allowance holds.
    early = case[:-1] + (0.1,)
    modal, modal_40 = _modal(*early, modes=80), _modal(*early, modes=40)
    coarse_fe, fine_fe = _fe(*early, elements=40), _fe(*early, elements=80)
    gap = _gaps(modal, fine_fe, ("max_root_moment",))["max_root_moment"]
    assert gap <= _allowance(modal, modal_40, fine_fe, coarse_fe, "max_root_moment")


def test_damped_flapwise_strike_on_a_hub_against_fe():
    # e = 0.5 (dashpot on), flapwise, hub radius 0.5 m, a = 3 m, particle approaching at
    # 10 m/s, k_c = 3e5 N/m, 2 s window, 80 modes. FE at 20 / 40 elements: measured
    # gaps 7.7e-4 / 1.5e-4 (impulse), 1.5e-3 / 2.8e-4 (tip), 9.0e-4 / 2.5e-4 (energy).
    case = ("flapwise", 0.5, 3.0, 0.3, 0.5, 3e5, -10.0, 2.0)
    modal, modal_40 = _modal(*case, modes=80), _modal(*case, modes=40)
    coarse_fe = _fe(*case, elements=20)
    fine_fe = _fe(*case, elements=40)
    coarse = _gaps(modal, coarse_fe)
    fine = _gaps(modal, fine_fe)
    for key in fine:
        assert fine[key] <= _allowance(modal, modal_40, fine_fe, coarse_fe, key), key
        assert fine[key] < coarse[key]
