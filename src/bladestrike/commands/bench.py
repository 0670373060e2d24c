"""Error against run time: the tables of ``bladestrike bench``.

Every table is measured on strikes drawn from one scene (default: the standard benchmark
scene, ``campaigns/bench.toml``) at its constant hub speed, with the beam at rest before
impact. Errors are measured against :func:`reference_peaks`, an independent numpy
computation of the same n-mode closed form: direct sin/cos on a grid of 64 samples per
period of the fastest mode, then Newton on y' = 0 in every grid interval that could hold
the maximum. Times are wall-clock seconds of warm code (numba kernels compiled or loaded
from the cache first; the cold first call is reported on its own) divided by the strikes.

Tables:

``tolerance``
    The kernel's peak-search tolerance from 1e-2 to 1e-10: microseconds per strike (both
    peaks, tip and root) on all numba threads and on one, and the maximum error of
    max_tip_deflection, time_of_max and max_root_moment.
``numpy``
    A plain numpy baseline (impact in numpy, the response sampled at 4, 12 or 48 points
    per fastest period, parabolic refinement of the best sample): time and error.
``modes``
    1 to 40 modes: time per strike and the median relative change of the impulse and the
    two maxima from the previous row. The restitution model does not converge in modes
    (docs/impact-models.md): the changes do not shrink.
``converging``
    The contact and pulse impact models at 5 to 40 modes: time per strike and the largest
    relative difference of impulse and maxima from the 80-mode result (their convergence
    error, which the mode count trades against run time).
``solve_ivp``
    scipy's RK45, DOP853 and Radau on the same equations M q'' + K q = 0 from the same
    post-impact state, maxima from their dense output: time and error.
``speed_profile``
    A strike during a run-up (the paper's beam, 7 modes, spin-up to 5 rad/s in 4 s,
    t_I = 2 s, a = 5 m, m = 0.1 kg, e = 1, window 1 s): the changing-speed integrator's
    step tolerance from 1e-3 to 1e-8 against scipy solve_ivp DOP853 at rtol 1e-12 on the
    same n-mode equations (:func:`profile_reference`): time per strike, accepted steps
    and the relative errors of tip_before_impact, impulse and max_tip_deflection; and the
    cost of a constant profile (the constant-speed path) against strike_many.
"""

import math
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._version import __version__
from ..model.impact import ImpactModel
from ..model.modes import mode_shapes
from ..model.rotating import rotating_solution
from ..scene.shipped import shipped_scene
from ..strikes.batch import strike_many
from ..validation import CONTACT_MIN_RESTITUTION, DEFAULT_PEAK_RTOL

#: The standard benchmark scene, shipped with the package (campaigns/bench.toml in a checkout).
BENCH_SCENE = shipped_scene("bench.toml")
TOLERANCES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
MODE_COUNTS = (1, 2, 3, 5, 7, 10, 20, 40)
NUMPY_SAMPLES = (4, 12, 48)
IVP_RUNS = (("RK45", 1e-3), ("RK45", 1e-6), ("RK45", 1e-9), ("DOP853", 1e-3), ("DOP853", 1e-6),
            ("DOP853", 1e-9), ("DOP853", 1e-12), ("Radau", 1e-3), ("Radau", 1e-6))
#: Reference grid: samples per period of the fastest mode.
REFERENCE_SAMPLES = 64

#: Sizes of a full run and of ``--quick`` (a check that everything works, in seconds).
SIZES = {"full": {"strikes": 50_000, "reference": 2000, "numpy": 5000, "modes": 5000,
                  "converging": 50,
                  "ivp": 3, "repeats": 3},
         "quick": {"strikes": 2000, "reference": 200, "numpy": 500, "modes": 300, "ivp": 1,
                   "converging": 5,
                   "repeats": 1}}
QUICK_TOLERANCES = (1e-2, 1e-4, 1e-6, 1e-8)
QUICK_MODE_COUNTS = (1, 3, 7)
#: Mode counts of the converging impact models, and the count they are measured against.
CONVERGING_COUNTS = (5, 10, 20, 40)
QUICK_CONVERGING_COUNTS = (5, 10)
CONVERGENCE_REFERENCE = 80
#: Strikes with e at least this have a lightly damped contact (damping ratio < 0.26),
#: for which the contact model converges in modes; heavier dashpots end the contact
#: early on the high modes' motion and do not converge (docs/impact-models.md).
LIGHT_DAMPING_RESTITUTION = 0.5
QUICK_IVP_RUNS = (("RK45", 1e-6), ("DOP853", 1e-9), ("Radau", 1e-3))
#: Step tolerances of the changing-speed integrator's table, and the strike it times.
STEP_TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
QUICK_STEP_TOLERANCES = (1e-3, 1e-5)
PROFILE_STRIKE = {"final": 5.0, "duration": 4.0, "time": 2.0, "window": 1.0, "location": 5.0,
                  "mass": 0.1, "restitution": 1.0}
#: Samples of the reference's dense output over the window for its maximum (then refined
#: by a parabola through the best three).
PROFILE_SAMPLES = 200_001


def _sin_cos(freq, t):
    phase = np.outer(freq, t)
    return np.cos(phase), np.sin(phase)


def reference_peaks(a, b, freq, duration, samples_per_period=REFERENCE_SAMPLES, block=128):
    """max |y| over [0, duration] of y = sum_k a_k cos(Omega_k t) + b_k sin(Omega_k t).

    Independent of the kernel: numpy, direct sin/cos. On a grid of step h the curvature
    bound C = sum_k hypot(a_k, b_k) Omega_k^2 gives, on every grid interval,
    |y| <= max(|y_j|, |y_j+1|) + C h^2 / 8, so every interval whose end values come within
    C h^2 / 8 of the best sample is searched: Newton on y' = 0 from the better end, kept
    inside the interval, and the value there counts if it is higher.

    Parameters
    ----------
    a, b : ndarray, shape (N, n)
        Cosine and sine amplitudes per strike [output unit].
    freq : ndarray, shape (n,)
        Angular frequencies [rad/s].
    duration : float
        Window [s].

    Returns
    -------
    peak, tau : ndarray, shape (N,)
        The maximum and its time since the window start [s].
    """
    count = int(math.ceil(duration * freq.max() / (2 * math.pi) * samples_per_period))
    t = np.linspace(0.0, duration, count + 1)
    h = t[1] - t[0]
    cos, sin = _sin_cos(freq, t)
    peak = np.empty(a.shape[0])
    tau = np.empty(a.shape[0])
    for s in range(0, a.shape[0], block):
        ab, bb = a[s:s + block], b[s:s + block]
        y = np.abs(ab @ cos + bb @ sin)
        best = y.max(axis=1)
        slack = (np.hypot(ab, bb) * freq**2).sum(axis=1) * h * h / 8
        ends = np.maximum(y[:, :-1], y[:, 1:])
        rows, cols = np.nonzero(ends >= (best - slack)[:, None])
        lo = t[cols]
        x = np.where(y[rows, cols] >= y[rows, cols + 1], lo, lo + h)
        ar, br = ab[rows], bb[rows]
        for _ in range(12):
            c, sn = np.cos(np.outer(x, freq)), np.sin(np.outer(x, freq))
            d1 = (freq * (br * c - ar * sn)).sum(axis=1)
            d2 = -(freq**2 * (ar * c + br * sn)).sum(axis=1)
            step = np.where(d2 != 0.0, -d1 / np.where(d2 != 0.0, d2, 1.0), 0.0)
            x = np.clip(x + step, lo, lo + h)
        val = np.abs((ar * np.cos(np.outer(x, freq)) + br * np.sin(np.outer(x, freq))).sum(1))
        j = np.argmax(y, axis=1)
        peak[s:s + block] = y[np.arange(len(j)), j]
        tau[s:s + block] = t[j]
        # The highest polished value of each strike: sort by (strike, value), take the last.
        order = np.lexsort((val, rows))
        r, v, xo = rows[order], val[order], x[order]
        last = np.flatnonzero(np.append(r[1:] != r[:-1], True))
        r, v, xo = r[last], v[last], xo[last]
        take = v > peak[s + r]
        peak[s + r[take]] = v[take]
        tau[s + r[take]] = xo[take]
    return peak, tau


def numpy_impact(sol, location, mass, restitution):
    """The restitution impact (eqs. 10, 14, 15 for a beam at rest) in numpy.

    Returns
    -------
    ndarray, shape (N, n)
        Modal velocities just after impact, etadot0 [m/s].
    """
    phi = mode_shapes(sol.n, np.asarray(location) / sol.beam.length)[0].T
    p = phi @ sol.vectors
    g = (p * p).sum(axis=1)
    v = sol.omega * (sol.beam.hub_radius + np.asarray(location)) if \
        sol.direction == "chordwise" else np.zeros(len(g))
    impulse = (1 + np.asarray(restitution)) * v / (1 / np.asarray(mass) + g)
    return -impulse[:, None] * p


def parabolic_max(y):
    """max |y| along rows of samples, refined by a parabola through the best sample."""
    ay = np.abs(y)
    k = np.clip(np.argmax(ay, axis=1), 1, y.shape[1] - 2)
    rows = np.arange(y.shape[0])
    y0, y1, y2 = ay[rows, k - 1], ay[rows, k], ay[rows, k + 1]
    den = y0 - 2 * y1 + y2
    shift = np.where(den != 0, 0.5 * (y0 - y2) / np.where(den != 0, den, 1), 0.0)
    peak = y1 - 0.25 * (y0 - y2) * shift
    return np.maximum(np.maximum(peak, y1), np.max(ay[:, [0, -1]], axis=1))


def numpy_baseline(sol, location, mass, restitution, window, samples_per_period,
                   outputs=("tip", "root"), block=500):
    """Impact and maxima in plain numpy on a sampled grid (a baseline, not certified).

    Parameters
    ----------
    outputs : sequence of {"tip", "root"}
        The maxima to compute.

    Returns
    -------
    list of ndarray, shape (N,)
        One per output: max |tip deflection| [m], max |root moment| [N m].
    """
    etadot = numpy_impact(sol, location, mass, restitution)
    w = sol.frequencies
    count = int(math.ceil(window * w.max() / (2 * math.pi) * samples_per_period))
    t = np.linspace(0.0, window, count + 1)
    basis = np.sin(np.outer(w, t)) / w[:, None]                  # beam at rest: sines only
    coefs = [{"tip": sol.tip_coefficients, "root": sol.root_moment_coefficients}[o]
             for o in outputs]
    maxima = [np.empty(len(etadot)) for _ in coefs]
    for s in range(0, len(etadot), block):
        e = etadot[s:s + block]
        for peak, coef in zip(maxima, coefs):
            peak[s:s + block] = parabolic_max((e * coef) @ basis)
    return maxima


def ivp_peaks(sol, etadot, window, method, rtol):
    """Both maxima of one strike by scipy solve_ivp on M q'' + K q = 0.

    The state after impact is q = 0, qdot = V etadot0. The maxima are taken from the
    dense output: sampled at 64 points per fastest period, then each of the 4 best local
    maxima refined by a bounded scalar search.
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize_scalar

    n = sol.n
    a = np.linalg.solve(sol.quad.M, sol.stiffness)
    qdot0 = sol.vectors @ etadot
    y0 = np.concatenate([np.zeros(n), qdot0])
    atol = rtol * 1e-3 * np.abs(qdot0).max() / sol.frequencies[0]

    def rhs(_, y):
        return np.concatenate([y[n:], -a @ y[:n]])

    def jac(_, y):
        return np.block([[np.zeros((n, n)), np.eye(n)], [-a, np.zeros((n, n))]])

    extra = {"jac": jac} if method == "Radau" else {}
    res = solve_ivp(rhs, (0.0, window), y0, method=method, rtol=rtol, atol=atol,
                    dense_output=True, **extra)
    # The tip deflection phi(L) . q and the root moment by force summation in q
    # (eta = V^T M q): the outputs whose maxima the search certifies.
    rows = (mode_shapes(n, np.array([1.0]))[0, :, 0],
            sol.root_moment_coefficients @ sol.vectors.T @ sol.quad.M)
    count = int(math.ceil(window * sol.frequencies.max() / (2 * math.pi) * REFERENCE_SAMPLES))
    t = np.linspace(0.0, window, count + 1)
    q = res.sol(t)[:n]
    out = []
    for row in rows:
        y = np.abs(row @ q)
        best = max(y[0], y[-1])
        inner = np.flatnonzero((y[1:-1] >= y[:-2]) & (y[1:-1] >= y[2:])) + 1
        for j in inner[np.argsort(y[inner])[-4:]]:
            r = minimize_scalar(lambda s, row=row: -abs(row @ res.sol(s)[:n]),
                                bounds=(t[j - 1], t[j + 1]), method="bounded",
                                options={"xatol": 1e-12 * window})
            best = max(best, y[j], -r.fun)
        out.append(best)
    return out[0], out[1], res.nfev


def machine():
    """What the figures were measured on."""
    import numba

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"date": time.strftime("%Y-%m-%d"), "cpu": cpu, "cores": os.cpu_count(),
            "numba_threads": numba.get_num_threads(), "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__,
            "bladestrike": __version__, "platform": platform.platform()}


_FIRST_STRIKE = """
from bladestrike import Beam, rotating_solution, strike_many
sol = rotating_solution(Beam(), 7, 5.0)
strike_many(sol, [5.0], [0.1], [1.0])
"""


def first_strike_seconds(cold):
    """Wall time of a new Python process that imports bladestrike and runs one strike [s].

    ``cold=True`` points numba at an empty cache directory, so that every kernel compiles;
    otherwise the kernels load from the user's cache (filled by an untimed run first).
    """
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ)
        if cold:
            env["NUMBA_CACHE_DIR"] = cache
        else:
            subprocess.run([sys.executable, "-c", _FIRST_STRIKE], check=True, env=env)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", _FIRST_STRIKE], check=True, env=env)
        return time.perf_counter() - t0


def _timed(fn, repeats):
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - t0)
    return best, value


def _rel_err(x, ref):
    return float(np.max(np.abs(x - ref) / ref))


@dataclass(frozen=True)
class _Setup:
    # What every table of a bench run shares: the scene's strikes at its speed.
    scene: object
    size: dict
    solution: object
    location: np.ndarray
    mass: np.ndarray
    restitution: np.ndarray
    omega: float

    def kernel(self, rtol, m=None, solution=None, peaks=("tip", "root")):
        # The strike kernel on the first m strikes (default: all timed strikes).
        m = self.size["strikes"] if m is None else m
        return strike_many(solution or self.solution, self.location[:m], self.mass[:m],
                           self.restitution[:m], self.scene.particle_velocity,
                           window=self.scene.window, peak_rtol=rtol, peaks=peaks, modal=True)


def run_bench(scene, quick=False, strikes=None, progress=None):
    """Measure every table (see the module docstring).

    Parameters
    ----------
    scene : Scene
        A campaign scene with a constant hub speed.
    quick : bool
        Small sizes and fewer rows: a check that everything runs, not a measurement.
    strikes : int, optional
        Strikes timed per kernel row (default 50,000; quick 2,000).
    progress : callable, optional
        Called with a short text before each table.

    Returns
    -------
    dict
        ``machine, scene, sizes, startup, tolerance, numpy, modes, converging, solve_ivp,
        notes``.
    """
    from ..scene.sampling import draw
    from ..validation import MAX_MODES

    if not scene.distributions["omega"].is_constant:
        raise ValueError("bench needs a scene with a constant [rotor].omega")
    say = progress or (lambda text: None)
    size = dict(SIZES["quick" if quick else "full"])
    if strikes is not None:
        size["strikes"] = strikes
    size["reference"] = min(size["reference"], size["strikes"])
    mode_counts = QUICK_MODE_COUNTS if quick else MODE_COUNTS
    assert max(mode_counts) <= MAX_MODES
    p = draw(scene.distributions, scene.seed, 0, size["strikes"], scene.sampler)
    omega = float(p["omega"][0])
    setup = _Setup(scene, size, rotating_solution(scene.beam, scene.model.modes, omega,
                                                  scene.model.direction),
                   p["location"], p["mass"], p["restitution"], omega)

    say("start-up: a new process, kernels from the cache" + ("" if quick else
                                                              ", then compiled afresh"))
    startup = {"warm_seconds": first_strike_seconds(cold=False),
               "cold_seconds": None if quick else first_strike_seconds(cold=True)}
    setup.kernel(DEFAULT_PEAK_RTOL, m=10)
    say("reference maxima (numpy, oversampled + Newton)")
    modal, refs, ratios = _references(setup)
    say("peak-search tolerance")
    tolerance = _tolerance_table(setup, refs, QUICK_TOLERANCES if quick else TOLERANCES)
    say("numpy baseline")
    numpy_rows = _numpy_table(setup, refs)
    say("number of modes")
    modes = _modes_table(setup, mode_counts)
    say("converging impact models")
    converging = _converging_table(setup, QUICK_CONVERGING_COUNTS if quick
                                   else CONVERGING_COUNTS)
    say("scipy solve_ivp")
    ivp = _ivp_table(setup, modal, refs, QUICK_IVP_RUNS if quick else IVP_RUNS)
    say("changing hub speed: step tolerance against solve_ivp")
    speed = _profile_table(QUICK_STEP_TOLERANCES if quick else STEP_TOLERANCES,
                           size["repeats"])
    return {"machine": machine(), "scene": scene.text, "modes_of_scene": scene.model.modes,
            "omega": omega, "window": scene.window, "sizes": size, "startup": startup,
            "fastest": float(setup.solution.frequencies.max()), "amplitude_ratio": ratios,
            "tolerance": tolerance, "numpy": numpy_rows, "modes": modes,
            "converging": converging, "solve_ivp": ivp, "speed_profile": speed,
            "notes": NOTES}


def profile_reference(beam, n, profile, t_strike, window, location, mass, restitution):
    """The strike of the ``speed_profile`` table by scipy solve_ivp (DOP853, rtol 1e-12,
    atol 1e-15) on M q'' + K(omega(t)) q = -omega_dot (r int rho phi + int rho x phi),
    restarted at the profile's breakpoints. Returns (tip before impact [m], impulse [N s],
    max |tip| over the window [m], seconds)."""
    from scipy.integrate import solve_ivp

    from ..model.quadrature import quadratures
    from ..model.rotating import stiffness_matrix

    t0 = time.perf_counter()
    quad = quadratures(beam, n)
    G = stiffness_matrix(quad, 1.0, "chordwise") - quad.KB
    load = beam.hub_radius * quad.rho_phi + quad.rho_x_phi
    minv = np.linalg.inv(quad.M)
    ends = mode_shapes(n, np.array([location / beam.length, 1.0]))[0]
    phi_a, tip = ends[:, 0], ends[:, 1]

    def rhs(t, y):
        w, wd = profile.speed(t)
        return np.concatenate([y[n:], minv @ (-(quad.KB + w * w * G) @ y[:n] - wd * load)])

    def run(y, a, b, dense=False):
        cuts = [a] + [c for c in profile.breakpoints if a < c < b] + [b]
        sols = []
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            sol = solve_ivp(rhs, (lo, hi), y, method="DOP853", rtol=1e-12, atol=1e-15,
                            dense_output=dense)
            sols.append((lo, hi, sol.sol))
            y = sol.y[:, -1]
        return y, sols

    y, _ = run(np.zeros(2 * n), 0.0, t_strike)
    vb = profile.speed(t_strike)[0] * (beam.hub_radius + location) + phi_a @ y[n:]
    impulse = mass * (1 + restitution) * vb / (1 + mass * phi_a @ minv @ phi_a)
    after = y.copy()
    after[n:] -= impulse * minv @ phi_a
    _, sols = run(after, t_strike, t_strike + window, dense=True)
    t = np.linspace(t_strike, t_strike + window, PROFILE_SAMPLES)
    values = np.empty(t.size)
    for lo, hi, sol in sols:
        sel = (t >= lo) & (t <= hi)
        values[sel] = tip @ sol(t[sel])[:n]
    return float(tip @ y[:n]), float(impulse), float(parabolic_max(values[None])[0]), \
        time.perf_counter() - t0


def _profile_table(tolerances, repeats):
    # The ``speed_profile`` table (module docstring).
    from ..kernels.changing_speed import march
    from ..model.beam import PAPER_BEAM
    from ..model.speed_profiles import ramp, spin_up
    from ..strikes.changing_speed import profile_strike_many, system_arrays

    c = PROFILE_STRIKE
    profile = spin_up(c["final"], c["duration"])
    args = (PAPER_BEAM, 7, profile, c["location"], c["mass"], c["restitution"])
    ref_before, ref_impulse, ref_max, ref_seconds = profile_reference(
        PAPER_BEAM, 7, profile, c["time"], c["window"], c["location"], c["mass"],
        c["restitution"])
    rows = []
    system, static = system_arrays(PAPER_BEAM, 7, "chordwise")
    for tol in tolerances:
        def one(tol=tol):
            return profile_strike_many(*args, time=c["time"], window=c["window"],
                                       step_tol=tol, peak_rtol=1e-9, peaks=("tip",),
                                       columns=("tip_before_impact",))
        one()
        seconds, r = _timed(one, repeats)
        control = np.array([tol, profile.max_rate() * static, 1e-9, 1e6, 0.0])
        steps = march(*system[:3], profile.header, profile.pieces, 0.0, c["time"],
                      np.zeros((2, 7)), control, np.empty(0), np.empty((0, 2, 7)),
                      np.zeros(2, dtype=np.bool_), np.empty((2, 2)))[1]
        rows.append({"step_tol": tol, "ms_per_strike": 1e3 * seconds, "steps_to_strike": steps,
                     "err_tip_before_impact": abs(r["tip_before_impact"][0] / ref_before - 1),
                     "err_impulse": abs(r["impulse"][0] / ref_impulse - 1),
                     "err_max_tip_deflection": abs(r["max_tip_deflection"][0] / ref_max - 1)})
    held = ramp([0.0, 1.0], [c["final"], c["final"]])
    count = 2000
    rng = np.random.default_rng(15)
    loc = rng.uniform(0.5, 5.0, count)
    sol = rotating_solution(PAPER_BEAM, 7, c["final"])
    strike_many(sol, loc, c["mass"], c["restitution"], time=1.0)
    base, _ = _timed(lambda: strike_many(sol, loc, c["mass"], c["restitution"], time=1.0),
                     repeats)
    const, _ = _timed(lambda: profile_strike_many(PAPER_BEAM, 7, held, loc, c["mass"],
                                                  c["restitution"], time=1.0), repeats)
    return {"rows": rows, "reference_seconds": ref_seconds, "strike": c,
            "constant_us_per_strike": 1e6 * const / count,
            "strike_many_us_per_strike": 1e6 * base / count}


def _references(setup):
    # The modal initial conditions of the reference strikes and their reference maxima
    # (value, time) of the tip deflection and the root moment.
    sol = setup.solution
    modal = setup.kernel(DEFAULT_PEAK_RTOL, m=setup.size["reference"])["modal"]
    w = sol.frequencies
    outputs = (("tip", sol.tip_coefficients), ("root", sol.root_moment_coefficients))
    refs = {name: reference_peaks(modal[:, 0] * coef, modal[:, 1] * coef / w, w,
                                  setup.scene.window)
            for name, coef in outputs}
    # The largest sum_k R_k / M over the strikes, per output: the peak search's rounding
    # allowance, ROUNDOFF_FACTOR n eps sum_k R_k, relative to a maximum is this times
    # ROUNDOFF_FACTOR n eps (tests/test_bench.py derives its slack from it).
    ratios = {name: float(np.max(np.hypot(modal[:, 0] * coef, modal[:, 1] * coef / w).sum(1)
                                 / refs[name][0]))
              for name, coef in outputs}
    return modal, refs, ratios


def _tolerance_table(setup, refs, tolerances):
    # Time per strike (all threads and one) and error against the references, per peak_rtol.
    import numba

    size = setup.size
    nref = size["reference"]
    rows = []
    threads = numba.get_num_threads()
    for rtol in tolerances:
        t_all, r = _timed(lambda rtol=rtol: setup.kernel(rtol), size["repeats"])
        numba.set_num_threads(1)
        try:
            t_one, _ = _timed(lambda rtol=rtol: setup.kernel(rtol), size["repeats"])
        finally:
            numba.set_num_threads(threads)
        rows.append({
            "peak_rtol": rtol, "us_per_strike": 1e6 * t_all / size["strikes"],
            "us_per_strike_1_thread": 1e6 * t_one / size["strikes"],
            "err_max_tip_deflection": _rel_err(r["max_tip_deflection"][:nref], refs["tip"][0]),
            "err_time_of_max": float(np.max(np.abs(r["time_of_max"][:nref]
                                                   - refs["tip"][1]))),
            "err_time_of_max_median": float(np.median(np.abs(r["time_of_max"][:nref]
                                                             - refs["tip"][1]))),
            "err_max_root_moment": _rel_err(r["max_root_moment"][:nref], refs["root"][0])})
    return rows


def _numpy_table(setup, refs):
    # The plain numpy baseline per grid density: time per strike and error.
    size = setup.size
    m = size["numpy"]
    nref = size["reference"]
    rows = []
    for k in NUMPY_SAMPLES:
        t_np, (tip, root) = _timed(lambda k=k: numpy_baseline(
            setup.solution, setup.location[:m], setup.mass[:m], setup.restitution[:m],
            setup.scene.window, k), size["repeats"])
        rows.append({"samples_per_period": k, "us_per_strike": 1e6 * t_np / m,
                     "err_max_tip_deflection": _rel_err(tip[:nref], refs["tip"][0][:m]),
                     "err_max_root_moment": _rel_err(root[:nref], refs["root"][0][:m])})
    return rows


def _modes_table(setup, mode_counts):
    # The restitution model against the mode count: time per strike and the drift of the
    # medians from one count to the next (it does not converge: NOTES).
    scene = setup.scene
    m = setup.size["modes"]
    rows = []
    prev = None
    for n in mode_counts:
        s_n = rotating_solution(scene.beam, n, setup.omega, scene.model.direction)
        setup.kernel(scene.model.peak_rtol, m=10, solution=s_n)     # tables for this n are new
        t_n, r = _timed(lambda s_n=s_n: setup.kernel(scene.model.peak_rtol, m=m, solution=s_n),
                        setup.size["repeats"])
        row = {"modes": n, "impact": "restitution", "us_per_strike": 1e6 * t_n / m,
               "fastest_hz": float(s_n.frequencies_hz[-1])}
        for key in ("impulse", "max_tip_deflection", "max_root_moment"):
            row[f"median_{key}"] = float(np.median(r[key]))
            row[f"change_{key}"] = (None if prev is None else float(np.median(
                np.abs(r[key] - prev[key]) / np.abs(prev[key]))))
        rows.append(row)
        prev = r
    return rows


def _converging_table(setup, counts):
    # The contact and pulse models against the mode count: time per strike and error
    # against CONVERGENCE_REFERENCE modes (all strikes, and the lightly damped ones).
    scene = setup.scene
    m = setup.size["converging"]
    e_c = np.maximum(setup.restitution[:m], CONTACT_MIN_RESTITUTION)
    light = e_c >= LIGHT_DAMPING_RESTITUTION
    rows = []
    for kind in ("contact", "pulse"):
        model = ImpactModel(kind)
        runs = {}
        for n in counts + (CONVERGENCE_REFERENCE,):
            s_n = rotating_solution(scene.beam, n, setup.omega, scene.model.direction)
            runs[n] = _timed(lambda s_n=s_n, model=model: strike_many(
                s_n, setup.location[:m], setup.mass[:m], e_c, scene.particle_velocity,
                window=scene.window, peak_rtol=scene.model.peak_rtol, impact=model), 1)
        ref = runs[CONVERGENCE_REFERENCE][1]
        for n, (t_n, r) in runs.items():
            row = {"impact": kind, "modes": n, "us_per_strike": 1e6 * t_n / m}
            last = n == CONVERGENCE_REFERENCE
            for key in ("impulse", "max_tip_deflection", "max_root_moment"):
                err = np.abs(r[key] - ref[key]) / np.abs(ref[key])
                row[f"err_{key}"] = None if last else float(err.max())
                row[f"err_{key}_light"] = None if last or not light.any() else float(
                    err[light].max())
                row[f"median_{key}"] = float(np.median(r[key]))
            rows.append(row)
    return rows


def _ivp_table(setup, modal, refs, runs):
    # scipy solve_ivp on the same modal equations: time per strike and error.
    m = min(setup.size["ivp"], setup.size["reference"])
    rows = []
    for method, rtol in runs:
        t0 = time.perf_counter()
        got = [ivp_peaks(setup.solution, modal[i, 1], setup.scene.window, method, rtol)
               for i in range(m)]
        t_ivp = time.perf_counter() - t0
        tip = np.array([g[0] for g in got])
        root = np.array([g[1] for g in got])
        rows.append({"method": method, "rtol": rtol, "us_per_strike": 1e6 * t_ivp / m,
                     "rhs_evaluations": float(np.mean([g[2] for g in got])),
                     "err_max_tip_deflection": _rel_err(tip, refs["tip"][0][:m]),
                     "err_max_root_moment": _rel_err(root, refs["root"][0][:m])})
    return rows


#: The notes printed under the tables.
NOTES = [
    "errors are maxima over the reference strikes: relative for the maxima, absolute [s] "
    "for time_of_max (a loose tolerance may return another, nearly equal, peak: its time "
    "error is then the distance between the peaks)",
    "the restitution model does not converge in the number of modes "
    "(docs/impact-models.md): the point inverse mass grows with n, so impulse and maxima keep "
    "falling; the 'change' columns measure that drift, not a convergence error",
    "numpy and solve_ivp run on one thread (numpy's BLAS may use more); compare them "
    "with the kernel's 1-thread column",
    "the contact model converges in modes for lightly damped contacts (e >= 0.5 here); "
    "a heavy dashpot (e below about 0.2) transmits the high modes' motion of the struck "
    "point, the force touches zero early, and the impulse keeps drifting with n",
]


def format_tables(result):
    """The tables of :func:`run_bench` as Markdown."""
    sections = (_markdown_header_and_tolerance_table, _markdown_numpy_table,
                _markdown_modes_table, _markdown_converging_table, _markdown_solve_ivp_table,
                _markdown_speed_profile_table)
    return "\n".join(line for section in sections for line in section(result))


def _markdown_header_and_tolerance_table(result):
    # The machine, the scene and the peak-search tolerance rows.
    mc = result["machine"]
    size = result["sizes"]
    lines = [f"Measured {mc['date']} on {mc['cpu']} ({mc['cores']} cores, "
             f"{mc['numba_threads']} numba threads), Python {mc['python']}, numpy "
             f"{mc['numpy']}, numba {mc['numba']}, bladestrike {mc['bladestrike']}.",
             f"Scene: {result['modes_of_scene']} modes, omega = {result['omega']:g} rad/s, "
             f"window {result['window']:g} s; {size['strikes']:,} strikes timed per kernel "
             f"row (best of {size['repeats']}), errors over {size['reference']:,} strikes "
             f"against the numpy reference (64 samples per fastest period + Newton). "
             f"A new process that imports bladestrike and runs one strike: "
             f"{result['startup']['warm_seconds']:.2f} s with the kernels in numba's cache"
             + ("" if result["startup"]["cold_seconds"] is None else
                f", {result['startup']['cold_seconds']:.1f} s when they compile") + ".", "",
             "**Peak-search tolerance** (both peaks per strike)", "",
             "| peak_rtol | µs/strike | µs/strike, 1 thread | max_tip_deflection error | "
             "time_of_max error, max (median) [s] | max_root_moment error |",
             "|---:|---:|---:|---:|---:|---:|"]
    for r in result["tolerance"]:
        lines.append(f"| {r['peak_rtol']:.0e} | {r['us_per_strike']:.2f} | "
                     f"{r['us_per_strike_1_thread']:.2f} | {r['err_max_tip_deflection']:.1e} | "
                     f"{r['err_time_of_max']:.1e} ({r['err_time_of_max_median']:.1e}) | "
                     f"{r['err_max_root_moment']:.1e} |")
    return lines


def _markdown_numpy_table(result):
    # The plain numpy baseline rows.
    lines = ["", "**Plain numpy baseline** (sampled grid + parabola, both peaks, not "
              "certified)", "", "| samples per fastest period | µs/strike | "
              "max_tip_deflection error | max_root_moment error |", "|---:|---:|---:|---:|"]
    for r in result["numpy"]:
        lines.append(f"| {r['samples_per_period']} | {r['us_per_strike']:.2f} | "
                     f"{r['err_max_tip_deflection']:.1e} | {r['err_max_root_moment']:.1e} |")
    return lines


def _markdown_modes_table(result):
    # The rows of the mode count.
    lines = ["", "**Number of modes** (restitution model; median over strikes; change = "
              "median relative change from the previous row)", "",
              "| modes | fastest [Hz] | µs/strike | impulse [N s] | change | max tip [m] | "
              "change | max root moment [N m] | change |",
              "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def ch(v):
        return "—" if v is None else f"{v:.3f}"

    for r in result["modes"]:
        lines.append(f"| {r['modes']} | {r['fastest_hz']:.4g} | {r['us_per_strike']:.2f} | "
                     f"{r['median_impulse']:.4g} | {ch(r['change_impulse'])} | "
                     f"{r['median_max_tip_deflection']:.4g} | "
                     f"{ch(r['change_max_tip_deflection'])} | "
                     f"{r['median_max_root_moment']:.4g} | {ch(r['change_max_root_moment'])} |")
    return lines


def _markdown_converging_table(result):
    # The converging impact models' rows.
    size = result["sizes"]
    lines = ["", "The restitution model does not converge in the number of modes "
              "(docs/impact-models.md): its changes measure a drift, not a convergence "
              "error.", "",
              f"**Converging impact models** (defaults: contact k_c = 1e5 N/m, half-sine "
              f"pulse of the substitute bird's duration; e raised to 1e-3 where the scene "
              f"draws less, for the contact model; {size['converging']} strikes; error = "
              f"largest relative difference from {CONVERGENCE_REFERENCE} modes)", "",
              "| impact | modes | µs/strike | impulse error | max_tip_deflection error | "
              "max_root_moment error | the same three, strikes with e >= "
              f"{LIGHT_DAMPING_RESTITUTION:g} |", "|---|---:|---:|---:|---:|---:|---|"]

    def err(v):
        return "(reference)" if v is None else f"{v:.1e}"

    for r in result["converging"]:
        light = " / ".join(err(r[f"err_{key}_light"]) for key in
                           ("impulse", "max_tip_deflection", "max_root_moment"))
        lines.append(f"| {r['impact']} | {r['modes']} | {r['us_per_strike']:,.0f} | "
                     f"{err(r['err_impulse'])} | {err(r['err_max_tip_deflection'])} | "
                     f"{err(r['err_max_root_moment'])} | {light} |")
    return lines


def _markdown_solve_ivp_table(result):
    # The solve_ivp baseline rows.
    lines = ["",
              "**scipy solve_ivp** on M q'' + K q = 0 (maxima from the dense output)", "",
              "| method | rtol | µs/strike | rhs evaluations | max_tip_deflection error | "
              "max_root_moment error |", "|---|---:|---:|---:|---:|---:|"]
    for r in result["solve_ivp"]:
        lines.append(f"| {r['method']} | {r['rtol']:.0e} | {r['us_per_strike']:,.0f} | "
                     f"{r['rhs_evaluations']:,.0f} | {r['err_max_tip_deflection']:.1e} | "
                     f"{r['err_max_root_moment']:.1e} |")
    return lines


def _markdown_speed_profile_table(result):
    # The changing-speed rows.
    sp = result["speed_profile"]
    c = sp["strike"]
    lines = ["", f"**Changing hub speed** (spin-up to {c['final']:g} rad/s in "
              f"{c['duration']:g} s, strike at t_I = {c['time']:g} s, a = {c['location']:g} m, "
              f"m = {c['mass']:g} kg, e = {c['restitution']:g}, window {c['window']:g} s, "
              f"7 modes; errors against solve_ivp DOP853 rtol 1e-12 on the same equations, "
              f"{sp['reference_seconds']:.1f} s)", "",
              "| step_tol | ms/strike | steps to t_I | tip_before_impact error | impulse "
              "error | max_tip_deflection error |", "|---:|---:|---:|---:|---:|---:|"]
    for r in sp["rows"]:
        lines.append(f"| {r['step_tol']:.0e} | {r['ms_per_strike']:,.1f} | "
                     f"{r['steps_to_strike']:,} | {r['err_tip_before_impact']:.1e} | "
                     f"{r['err_impulse']:.1e} | {r['err_max_tip_deflection']:.1e} |")
    lines += ["", f"A constant profile takes the constant-speed path: "
              f"{sp['constant_us_per_strike']:.2f} µs/strike against strike_many's "
              f"{sp['strike_many_us_per_strike']:.2f} µs/strike (2,000 strikes, both peaks)."]
    return lines


#: Smallest error drawn on the log axis (an exact result would be at 0).
ERROR_FLOOR = 1e-16


def plot_bench(result, path):
    """Log-log picture of error against time per strike, one panel per maximum."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..atomic import atomic_path

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    for ax, key, label in ((axes[0], "err_max_tip_deflection", "max_tip_deflection"),
                           (axes[1], "err_max_root_moment", "max_root_moment")):
        tol = result["tolerance"]
        ax.loglog([r["us_per_strike_1_thread"] for r in tol],
                  [max(r[key], ERROR_FLOOR) for r in tol], "o-", color="C0",
                  label="kernel, peak_rtol 1e-2 .. 1e-10 (1 thread)")
        ax.loglog([r["us_per_strike"] for r in tol], [max(r[key], ERROR_FLOOR) for r in tol],
                  "o--", color="C0", alpha=0.5, label="kernel, all threads")
        ax.loglog([r["us_per_strike"] for r in result["numpy"]],
                  [max(r[key], ERROR_FLOOR) for r in result["numpy"]], "s-", color="C1",
                  label="numpy, 4 / 12 / 48 samples per period")
        for j, method in enumerate(("RK45", "DOP853", "Radau")):
            rows = [r for r in result["solve_ivp"] if r["method"] == method]
            if rows:
                ax.loglog([r["us_per_strike"] for r in rows],
                          [max(r[key], ERROR_FLOOR) for r in rows], "^-", color=f"C{2 + j}",
                          label=f"solve_ivp {method}")
        ax.set_xlabel("time per strike [µs]")
        ax.set_ylabel(f"max relative error of {label}")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    ax = axes[2]
    # The contact model's errors over its lightly damped strikes: heavily damped contacts
    # do not converge in modes (see the notes).
    for j, (kind, suffix, label) in enumerate((
            ("contact", "_light", f"contact (e >= {LIGHT_DAMPING_RESTITUTION:g})"),
            ("pulse", "", "pulse"))):
        rows = [r for r in result["converging"] if r["impact"] == kind and
                r[f"err_impulse{suffix}"] is not None]
        for key, style in (("max_tip_deflection", "o-"), ("max_root_moment", "s--")):
            ax.loglog([r["us_per_strike"] for r in rows],
                      [max(r[f"err_{key}{suffix}"], ERROR_FLOOR) for r in rows], style,
                      color=f"C{5 + j}", label=f"{label}: {key}")
        for r in rows:
            ax.annotate(f"{r['modes']}", (r["us_per_strike"], max(
                r[f"err_max_tip_deflection{suffix}"], ERROR_FLOOR)), fontsize=7,
                textcoords="offset points", xytext=(3, 3))
    ax.set_xlabel("time per strike [µs] (all threads)")
    ax.set_ylabel(f"relative difference from {CONVERGENCE_REFERENCE} modes")
    ax.set_title("converging impact models: modes against run time", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    mc = result["machine"]
    fig.suptitle(f"error against run time: {result['modes_of_scene']} modes, omega = "
                 f"{result['omega']:g} rad/s, {result['window']:g} s window ({mc['date']}, "
                 f"{mc['cores']} cores)", fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def write_bench(result, out_dir):
    """Write ``bench.json``, ``bench.md`` and ``error_vs_time.png`` atomically to out_dir."""
    import json

    from ..atomic import atomic_path

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    for name, text in (("bench.json", json.dumps(result, indent=2) + "\n"),
                       ("bench.md", format_tables(result) + "\n")):
        with atomic_path(out_dir / name) as tmp:
            tmp.write_text(text)
        files.append(out_dir / name)
    plot_bench(result, out_dir / "error_vs_time.png")
    files.append(out_dir / "error_vs_time.png")
    return files
