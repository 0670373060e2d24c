"""Impact sequences: re-contacts, sticking and flocks (bladestrike.sequence).

The independent reference is tests/ivp_sequence.py: the n-mode equations in the
stationary modes integrated by DOP853 with event detection for every contact, separation
and sticking phase (it uses none of the kernels).
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.model.impact import ImpactModel, Recontact
from bladestrike.strikes.sequence import sequence_many
from bounds import EPS
from bounds import PEAK_RTOL as RTOL
from ivp_sequence import simulate
from limits import SUBPROCESS_TIMEOUT

#: Agreement asked of a sequence with the reference (impulses, velocities, energy; maxima
#: add the certified RTOL). Not derived from a bound: the reference's pieces are each good
#: to steps x rtol (DOP853, rtol 1e-12: <= 1e-8), but an error in an event time reaches
#: the states after it through the jump there, with an amplification over a chain of
#: re-contacts that is not bounded here. 1e-6 is the accuracy docs/verification.md states
#: for these tests; measured agreement over this file: <= 2e-12 relative in impulse,
#: energy and maxima, <= 4.1e-9 s in contact times.
SEQUENCE_RTOL = 1e-6
#: Contact times [s], absolute, on the same footing (docs/verification.md: 1e-7 s).
SEQUENCE_TIME_TOL = 1e-7


@pytest.mark.parametrize("impact,damping", [("restitution", 0.0), ("restitution", 0.03),
                                            ("contact", 0.0), ("contact", 0.03),
                                            ("pulse", 0.0), ("pulse", 0.03)])
def test_one_strike_without_recontact_is_the_single_strike_kernel(paper_solution, impact,
                                                                  damping):
    # The paper's single impact is unchanged when re-contact is off.
    rng = np.random.default_rng(3)
    a = rng.uniform(0.5, 5.0, 40)
    m = rng.lognormal(np.log(0.1), 0.7, 40)
    e = rng.uniform(0.05, 1.0, 40)
    one = strike_many(paper_solution, a, m, e, impact=impact, damping=damping)
    seq = sequence_many(paper_solution, np.arange(41), 0.0, a, m, e, recontact=False,
                        impact=impact, damping=damping)
    for k in ("beam_velocity", "particle_velocity", "impulse", "energy", "max_tip_deflection",
              "time_of_max", "max_root_moment", "time_of_max_root_moment", "contact_duration"):
        # The first impact runs the single-strike stages (kernels/batch.py): equal bit for
        # bit today; rtol 1e-12 (~4500 eps) leaves room for a reordered sum, not for a
        # changed model.
        np.testing.assert_allclose(seq[k], one[k], rtol=1e-12, atol=1e-14, err_msg=k)
    assert np.all(seq["contacts"] == 1) and np.all(seq["strikes"] == 1)
    assert not seq["recontact_truncated"].any()


def _compare(r, ref, rtol_t=SEQUENCE_TIME_TOL, rtol=SEQUENCE_RTOL):
    # Kernel result (one realization of sequence_many) against the reference dict.
    times = r["contact_times"][0]
    times = times[np.isfinite(times)]
    assert len(times) == len(ref["contact_times"])
    np.testing.assert_allclose(times, ref["contact_times"], rtol=0,
                               atol=rtol_t * max(1.0, max(ref["contact_times"], default=1)))
    assert r["impulse"][0] == pytest.approx(ref["impulse"], rel=rtol)
    np.testing.assert_allclose(r["per_strike"]["impulse"], ref["per_strike_impulse"], rtol=rtol)
    np.testing.assert_array_equal(r["per_strike"]["contacts"], ref["per_strike_contacts"])
    # Velocities near 0 in both are compared absolutely: 1e-9 m/s, rtol of 1 mm/s.
    np.testing.assert_allclose(r["per_strike"]["particle_velocity"], ref["particle_velocity"],
                               rtol=rtol, atol=1e-9)
    assert r["max_tip_deflection"][0] == pytest.approx(ref["max_tip_deflection"], rel=rtol + RTOL)
    assert r["max_root_moment"][0] == pytest.approx(ref["max_root_moment"], rel=rtol + RTOL)
    assert r["energy"][0] == pytest.approx(ref["energy"], rel=rtol)
    assert r["contact_duration"][0] == pytest.approx(ref["contact_duration"], rel=rtol,
                                                     abs=rtol_t / 100)


RECONTACT_CASES = [
    # location, mass, restitution, window, damping
    (5.0, 0.5, 0.5, 0.1, 0.0),       # bounces, then dropped at 0.2 rad
    (5.0, 2.0, 1.0, 0.1, 0.0),       # heavy, elastic
    (5.0, 2.0, 0.0, 0.1, 0.0),       # plastic: carried, then leaves
    (3.0, 1.0, 0.2, 0.1, 0.02),      # small e, damped
    (5.0, 0.05, 1.0, 0.1, 0.0),      # light: leaves for good after one impact
    (2.0, 0.8, 0.7, 0.1, 0.05),
]


@pytest.mark.parametrize("case", RECONTACT_CASES)
def test_recontact_sequence_against_solve_ivp_with_events(paper_solution, case):
    a, m, e, window, zeta = case
    r = sequence_many(paper_solution, [0, 1], 0.0, a, m, e, window=window, contact_times=200,
                      damping=zeta)
    ref = simulate(PAPER_BEAM, 7, 5.0, [{"time": 0.0, "location": a, "mass": m,
                                         "restitution": e}], window,
                   zeta=np.full(7, zeta))
    _compare(r, ref)


def test_contact_model_recontact_against_solve_ivp(paper_solution):
    model = ImpactModel("contact", contact_stiffness=1e5)
    # (5, 0.5, 0.5): the dashpot ends contacts with the spring compressed, and the beam,
    # still pressing, engages the particle again before the gap opens.
    for a, m, e in ((5.0, 1.0, 0.8), (4.0, 0.5, 0.3), (5.0, 5.0, 1.0), (5.0, 0.5, 0.5)):
        r = sequence_many(paper_solution, [0, 1], 0.0, a, m, e, window=0.1, contact_times=200,
                          impact=model)
        ref = simulate(PAPER_BEAM, 7, 5.0, [{"time": 0.0, "location": a, "mass": m,
                                             "restitution": e}], 0.1, model="contact",
                       contact_stiffness=1e5)
        _compare(r, ref)
        assert r["contacts"][0] >= 2


def test_flock_superposition_against_solve_ivp():
    # Three strikes at three times on a stiffer, faster beam; each impulse uses the beam's
    # state at its arrival (eq. 16's phi(a) . qdot term), re-contact off and on.
    beam = Beam(length=1.0, E=7e10, I=2e-9, rho=1.5, hub_radius=0.3)
    sol = rotating_solution(beam, 9, 60.0)
    strikes = [{"time": 0.0, "location": 1.0, "mass": 0.02, "restitution": 0.6},
               {"time": 0.013, "location": 0.6, "mass": 0.05, "restitution": 0.2,
                "particle_velocity": 5.0},
               {"time": 0.0301, "location": 0.85, "mass": 0.01, "restitution": 1.0}]
    arrays = {k: np.array([s.get(k, 0.0) for s in strikes])
              for k in ("time", "location", "mass", "restitution", "particle_velocity")}
    for follow in (False, True):
        r = sequence_many(sol, [0, 3], arrays["time"], arrays["location"], arrays["mass"],
                          arrays["restitution"], arrays["particle_velocity"], window=0.06,
                          recontact=follow, contact_times=300, damping=0.01)
        ref = simulate(beam, 9, 60.0, strikes, 0.06, zeta=np.full(9, 0.01), recontact=follow)
        _compare(r, ref)
        assert r["strikes"][0] == 3


def test_flapwise_moving_particle_recontact(paper_solution):
    sol = rotating_solution(PAPER_BEAM, 7, 3.0, "flapwise")
    r = sequence_many(sol, [0, 1], 0.0, 4.0, 1.5, 0.4, -20.0, window=0.2, contact_times=200)
    ref = simulate(PAPER_BEAM, 7, 3.0, [{"time": 0.0, "location": 4.0, "mass": 1.5,
                                         "restitution": 0.4, "particle_velocity": -20.0}],
                   0.2, direction="flapwise")
    _compare(r, ref)


def test_sticking_releases_the_particle_at_the_points_velocity(paper_solution):
    # e = 0: one plastic contact, the beam carries the particle and it leaves at the
    # point's velocity, with the force on it vanishing: the particle's final velocity is
    # the point's velocity at release (checked through the reference's own sticking).
    r = strike(paper_solution, 5.0, 2.0, 0.0, time=0.0, window=0.1, recontact=True)
    assert r.contacts >= 1
    assert r.contact_duration > 0.0
    # The history equals the re-run state, continuous across the release.
    t = np.linspace(0.0, 0.1, 11)[1:]
    tip = r.tip_deflection(t)
    ref = simulate(PAPER_BEAM, 7, 5.0, [{"time": 0.0, "location": 5.0, "mass": 2.0,
                                         "restitution": 0.0}], 0.1)
    assert r.max_tip_deflection >= np.abs(tip).max() / (1 + RTOL)
    assert r.impulse == pytest.approx(ref["impulse"], rel=SEQUENCE_RTOL)
    # One plastic contact, then carried: released at t_r = contact_duration with the
    # velocity of its point, omega a + d(tip)/dt (a = L), here from the engine's own
    # history by central differences (error estimated by Richardson from h and h / 2,
    # plus the rounding 2 eps max|tip| / h), and the same velocity as the reference's.
    assert r.contacts == 1
    t_r = r.contact_duration
    rate = [(r.tip_deflection(t_r + h) - r.tip_deflection(t_r - h))[0] / (2 * h)
            for h in (1e-5, 5e-6)]
    allowance = abs(rate[0] - rate[1]) + 2 * EPS * np.abs(tip).max() / 5e-6
    assert r.particle_velocity == pytest.approx(5.0 * 5.0 + rate[1], abs=allowance)
    assert r.particle_velocity == pytest.approx(ref["particle_velocity"][0], rel=SEQUENCE_RTOL)


@pytest.mark.parametrize("impact,a,m,e,zeta", [("restitution", 5.0, 0.5, 0.5, 0.0),
                                                 ("restitution", 3.0, 1.0, 0.2, 0.02),
                                                 ("restitution", 5.0, 2.0, 0.0, 0.0),
                                                 ("contact", 5.0, 0.5, 0.5, 0.0)])
def test_sequence_time_history_against_solve_ivp(paper_solution, impact, a, m, e, zeta):
    # The tip deflection and root moment of a whole sequence (bounces, sticking, the
    # contact model's re-engagement) at 41 times, against the reference's dense outputs;
    # held to SEQUENCE_RTOL of each output's maximum, as the sequence's other outputs.
    model = ImpactModel("contact", contact_stiffness=1e5) if impact == "contact" else None
    kw = {"impact": model} if model else {}
    r = strike(paper_solution, a, m, e, time=0.0, window=0.1, recontact=True, damping=zeta,
               **kw)
    t = np.linspace(0.0, 0.1, 41)
    ref = simulate(PAPER_BEAM, 7, 5.0, [{"time": 0.0, "location": a, "mass": m,
                                         "restitution": e}], 0.1, zeta=np.full(7, zeta),
                   model=impact, contact_stiffness=1e5, history_times=t)
    np.testing.assert_allclose(r.tip_deflection(t), ref["tip_history"], rtol=0,
                               atol=SEQUENCE_RTOL * ref["max_tip_deflection"])
    # A sequence's history is the modal sum: during a contact it leaves out the static
    # share of the modes left out (StrikeResult.root_moment), which its maxima include.
    np.testing.assert_allclose(r.root_moment(t), ref["root_modal_history"], rtol=0,
                               atol=SEQUENCE_RTOL * ref["max_root_moment"])
    free = np.isclose(ref["root_history"], ref["root_modal_history"], rtol=1e-12, atol=0)
    assert free.any()
    if impact == "contact" or e == 0.0:          # a contact or sticking lasts: sampled too
        assert not free.all()


def test_geometric_limit_and_contact_cap_are_flagged(paper_solution):
    # A heavy particle is caught again and again: 0.2 rad at 5 rad/s is 40 ms.
    r = strike(paper_solution, 5.0, 0.5, 0.5, time=0.0, window=1.0, recontact=True)
    assert r.recontact_truncated
    assert max(r.contact_times) < 0.2 / 5.0
    r = strike(paper_solution, 5.0, 0.5, 0.5, time=0.0, window=1.0,
               recontact=Recontact(angle=0.2, max_contacts=2))
    assert r.contacts == 2 and r.recontact_truncated
    # A light particle leaves for good: not flagged.
    r = strike(paper_solution, 5.0, 0.05, 1.0, time=0.0, window=1.0, recontact=True)
    assert r.contacts == 1 and not r.recontact_truncated


def test_time_history_of_a_sequence_is_continuous_and_matches_the_maxima(paper_solution):
    r = strike(paper_solution, 5.0, 0.5, 0.5, time=1.0, window=0.3, recontact=True)
    t = np.linspace(1.0, 1.3, 301)
    tip = r.tip_deflection(t)
    assert tip[0] == 0.0
    # Certified: max|tip| <= M (1 + RTOL) + noise (noise ~1e-13 relative, inside RTOL).
    assert np.abs(tip).max() <= r.max_tip_deflection * (1 + 2 * RTOL)
    # 301 samples (1 ms apart) fall below the maximum by at most max|y''| h^2 / 8: 2 %
    # allows a peak carried by modes up to Omega = 0.4 / h = 400 rad/s (mode 5 is 226).
    assert np.abs(tip).max() >= 0.98 * r.max_tip_deflection
    assert np.all(np.isfinite(r.root_moment(t[::30])))


@pytest.mark.parametrize("bad,match", [
    (dict(starts=[0, 2], arrival=[0.2, 0.1]), "non-decreasing"),
    (dict(starts=[0, 2], arrival=[0.0, 5.0]), "arrival"),
    (dict(starts=[1, 2], arrival=[0.0, 0.1]), "starts"),
    (dict(starts=[0, 3], arrival=[0.0, 0.1]), "starts ends at 3"),
    (dict(starts=[0, 2], arrival=[0.0, 0.1], impact="pulse"), "recontact"),
    (dict(starts=[0, 2], arrival=[0.0, 0.1], recontact={"angle": 2.0}), "recontact_angle"),
    (dict(starts=[0, 2], arrival=[0.0, 0.1], recontact={"max_contacts": 0}), "max_contacts"),
    (dict(starts=[0, 2], arrival=[0.0, 0.1], damping=[0.1, 0.2]), "damping"),
])
def test_sequence_input_errors_name_the_parameter(paper_solution, bad, match):
    kw = dict(bad)
    starts = kw.pop("starts")
    arrival = kw.pop("arrival")
    with pytest.raises(ValueError, match=match):
        if isinstance(kw.get("recontact"), dict):
            kw["recontact"] = Recontact(**kw["recontact"])
        sequence_many(paper_solution, starts, arrival, [5.0, 4.0], [0.1, 0.2], [0.5, 0.5],
                      **kw)


def test_cli_strike_recontact_json():
    out = subprocess.run([sys.executable, "-m", "bladestrike", "strike", "--omega", "5",
                          "--location", "5", "--mass", "0.5", "--restitution", "0.5",
                          "--recontact", "--json"], capture_output=True, text=True, check=True,
                         timeout=SUBPROCESS_TIMEOUT)
    values = json.loads(out.stdout)
    assert values["contacts"] == len(values["contact_times"]) >= 2
    assert values["contact_times"][0] == 1.0          # absolute: t_I = 1 s
    assert all(b > a for a, b in zip(values["contact_times"], values["contact_times"][1:]))
    bad = subprocess.run([sys.executable, "-m", "bladestrike", "strike", "--omega", "5",
                          "--location", "5", "--mass", "0.5", "--restitution", "0.5",
                          "--recontact", "--impact", "pulse"], capture_output=True, text=True,
                         timeout=SUBPROCESS_TIMEOUT)
    assert bad.returncode == 2 and "recontact" in bad.stderr
    bad = subprocess.run([sys.executable, "-m", "bladestrike", "strike", "--omega", "5",
                          "--location", "5", "--mass", "0.5", "--restitution", "0.5",
                          "--max-contacts", "3"], capture_output=True, text=True,
                         timeout=SUBPROCESS_TIMEOUT)
    assert bad.returncode == 2 and "--recontact" in bad.stderr
