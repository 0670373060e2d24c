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
phase errors of order a radian after 5 s. It is checked only loosely here.
"""

import math
import warnings

import pytest
from fe_beam import FEBeam
from fe_beam import strike as fe_strike

from bladestrike import Beam, LinearValidityWarning, rotating_solution, strike
from bladestrike.kernels.contact import contact_damping_ratio
from bladestrike.impact_model import ImpactModel


def _modal(direction, hub, location, mass, e, k, vm, window, modes):
    sol = rotating_solution(Beam(hub_radius=hub), modes, 5.0, direction)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LinearValidityWarning)
        return strike(sol, location, mass, e, time=0.0, window=window, particle_velocity=vm,
                      impact=ImpactModel("contact", contact_stiffness=k))


def _fe(direction, hub, location, mass, e, k, vm, window, elements):
    damping = 2 * contact_damping_ratio(e) * math.sqrt(k * mass)
    return fe_strike(FEBeam(hub_radius=hub, n_elements=elements), 5.0, location, mass, k,
                     damping=damping, direction=direction, particle_velocity=vm,
                     window=window)


def _gaps(modal, fe):
    return {key: abs(getattr(fe, key) / getattr(modal, key) - 1)
            for key in ("impulse", "max_tip_deflection", "energy")}


def test_paper_case_against_refined_fe_meshes():
    case = ("chordwise", 0.0, 5.0, 0.1, 1.0, 1e5, 0.0, 5.0)
    modal = _modal(*case, modes=80)
    coarse = _gaps(modal, _fe(*case, elements=40))
    fine_fe = _fe(*case, elements=80)
    fine = _gaps(modal, fine_fe)
    # At 80 elements within 1e-4 (measured <= 3.4e-5); closer than at 40 elements.
    for key in fine:
        assert fine[key] < 1e-4
        assert fine[key] < coarse[key]
    # The contact duration converges more slowly in both models (measured 1.8e-4 apart).
    assert fine_fe.contact_duration == pytest.approx(modal.contact_duration, rel=1e-3)
    assert fine_fe.max_root_moment == pytest.approx(modal.max_root_moment, rel=0.03)


def test_damped_flapwise_strike_on_a_hub_against_fe():
    # e = 0.5 (dashpot on), flapwise, hub radius 0.5 m, a = 3 m, particle approaching at
    # 10 m/s, k_c = 3e5 N/m, 2 s window, 80 modes. FE at 20 / 40 elements: measured
    # gaps 7.7e-4 / 1.5e-4 (impulse), 1.5e-3 / 2.8e-4 (tip), 9.0e-4 / 2.5e-4 (energy).
    case = ("flapwise", 0.5, 3.0, 0.3, 0.5, 3e5, -10.0, 2.0)
    modal = _modal(*case, modes=80)
    coarse = _gaps(modal, _fe(*case, elements=20))
    fine = _gaps(modal, _fe(*case, elements=40))
    for key in fine:
        assert fine[key] < 5e-4
        assert fine[key] < coarse[key]
