"""Legal values of every option and the range checks applied before any kernel runs.

A refused value raises :class:`ValueError` whose message names the parameter and its
allowed range; the command line turns that into exit status 2.
"""

import contextlib
import math
import numbers

import numpy as np

#: Bending directions: ``chordwise`` is in the plane of rotation (the paper's case),
#: ``flapwise`` is out of it and has no ``-omega^2 M`` softening term.
DIRECTIONS = ("chordwise", "flapwise")
DEFAULT_DIRECTION = "chordwise"

#: Default number of modes: the paper's 7 (part of its model: the restitution impact does
#: not converge in the number of modes, docs/impact-models.md).
DEFAULT_MODES = 7

#: Default strike time t_I [s] and observation window after it [s] (docs/cli.md).
DEFAULT_TIME = 1.0
DEFAULT_WINDOW = 5.0

#: Default modal damping ratio: the paper's undamped beam.
DEFAULT_DAMPING = 0.0

#: Default particle velocity before impact along the bending direction [m/s] (the paper's 0).
DEFAULT_PARTICLE_VELOCITY = 0.0

#: Impact models (:mod:`bladestrike.model.impact`): the paper's rigid restitution impact,
#: a contact spring and dashpot, a soft-body force pulse.
IMPACT_MODELS = ("restitution", "contact", "pulse")
DEFAULT_IMPACT = "restitution"

#: How a campaign places its random inputs (:mod:`bladestrike.scene.sampling`): independent
#: pseudo-random draws, scrambled Sobol' points, or a Latin hypercube, each block of
#: strikes mapped through the distributions' inverse CDFs.
SAMPLERS = ("random", "sobol", "lhs")
DEFAULT_SAMPLER = "random"

#: Force-pulse shapes of the pulse model. The default is
#: the half-sine: a smooth pulse's force spectrum falls like 1/Omega^2 and the rectangle's
#: only like 1/Omega, so the root moment (which weighs high modes most) of a rectangular
#: pulse converges slowly in the number of modes (docs/impact-models.md).
PULSE_SHAPES = ("rect", "half-sine")
DEFAULT_PULSE_SHAPE = "half-sine"

#: Smallest coefficient of restitution the contact model accepts: a dashpot ending its
#: contact when the force vanishes reaches e -> 0 only as the damping ratio -> infinity
#: (e ~ 1 / (4 zeta^2)); e = 1e-3 needs zeta ~ 16.
CONTACT_MIN_RESTITUTION = 1e-3

#: Default substitute-bird density [kg/m^3] and length-to-diameter ratio of the pulse
#: model's projectile (gelatine with 10 % porosity, a cylinder twice as long as it is wide,
#: as reviewed by Heimbs, Computers & Structures 89 (2011) 2093-2112).
BIRD_DENSITY = 950.0
BIRD_ASPECT = 2.0

#: Default contact stiffness k_c [N/m] of the contact model: a 0.1 kg particle then stays
#: in contact for about 2.6 ms at the paper's tip (e = 1), and 40 and 80 modes agree to
#: 3e-4 in impulse and maxima (docs/impact-models.md).
DEFAULT_CONTACT_STIFFNESS = 1e5

#: Largest number of modes accepted. The eigenfunctions stay accurate far beyond it;
#: the cap keeps quadrature and peak-search cost bounded.
MAX_MODES = 200

#: Peak-search relative tolerance range. Below 1e-12 the bound is dominated by the
#: rounding of the modal sum itself and cannot be certified.
PEAK_RTOL_RANGE = (1e-12, 1e-1)
#: Default peak-search relative tolerance (see :mod:`bladestrike.kernels.peak`).
DEFAULT_PEAK_RTOL = 1e-6

#: Relative step tolerance of the changing-speed integrator
# (:mod:`bladestrike.kernels.changing_speed`):
#: the local errors of a segment sum to at most tol times its energy-norm scale. Below
#: 1e-10 the step count grows past 10^5 per second of a typical window (h ~ tol^(1/2)); above
#: 1e-2 the error is no longer small.
STEP_TOL_RANGE = (1e-10, 1e-2)
DEFAULT_STEP_TOL = 1e-5

#: Default linear-validity limit: a strike whose maximum tip deflection exceeds this
#: fraction of L is flagged. (The paper, discussing its Fig. 2, warns that the tip
#: deflection at omega = 10 rad/s may exceed the valid limit of the linear model; the
#: 10 % figure is this project's choice.)
DEFAULT_LINEAR_LIMIT = 0.1
#: Samples per period of the fastest included mode in a strike's time series
#: (:meth:`bladestrike.strikes.result.StrikeResult.series`, ``strike --series``).
SERIES_SAMPLES_PER_PERIOD = 20


def _is_real(value):
    # A real number: not a bool, a string, a table or an array (numpy scalars included).
    return not isinstance(value, (bool, np.bool_)) and isinstance(
        value, (numbers.Real, np.floating, np.integer))


def _to_float(value):
    # float(value) of a real number; an integer beyond the float range becomes inf.
    try:
        return float(value)
    except OverflowError:
        return math.inf


def _as_float(name, value):
    if not _is_real(value):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = _to_float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def finite(name, value):
    """Return ``value`` as float; refuse NaN and inf."""
    return _as_float(name, value)


def positive(name, value, unit=""):
    """Return ``value`` as float; it must be finite and > 0."""
    value = _as_float(name, value)
    if not value > 0.0:
        raise ValueError(f"{name} must be > 0{_unit(unit)} (finite), got {value!r}")
    return value


def non_negative(name, value, unit=""):
    """Return ``value`` as float; it must be finite and >= 0."""
    value = _as_float(name, value)
    if not value >= 0.0:
        raise ValueError(f"{name} must be >= 0{_unit(unit)} (finite), got {value!r}")
    return value


def in_range(name, value, low, high, unit=""):
    """Return ``value`` as float; it must lie in the closed interval [low, high]."""
    value = _as_float(name, value)
    if not low <= value <= high:
        raise ValueError(f"{name} must be in [{low:g}, {high:g}]{_unit(unit)}, got {value!r}")
    return value


def integer(name, value, low, high=None):
    """Return ``value`` as int; it must be an integer (not a bool, not a float) in
    [low, high] (no upper bound for ``high`` None)."""
    ok = not isinstance(value, (bool, np.bool_)) and isinstance(value, (numbers.Integral,
                                                                        np.integer))
    if not ok or not low <= value or (high is not None and not value <= high):
        span = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be an integer {'in ' if high is not None else ''}"
                         f"{span}, got {value!r}")
    return int(value)


def mode_count(value, name="modes"):
    """Return the number of modes as int in [1, MAX_MODES]."""
    return integer(name, value, 1, MAX_MODES)


#: Largest campaign accepted (strike ids are int64; this keeps memory per chunk sane).
MAX_STRIKES = 10**12


def strike_count(name, value):
    """Validate a strike count (int in [1, MAX_STRIKES])."""
    return integer(name, value, 1, MAX_STRIKES)


def seed_value(name, value):
    """Validate a seed (int in [0, 2**63 - 1])."""
    if isinstance(value, (numbers.Integral, np.integer)) and not isinstance(
            value, (bool, np.bool_)) and 0 <= value < 2**63:
        return int(value)
    raise ValueError(f"{name} must be an integer in [0, 2^63 - 1], got {value!r}")


def flag(name, value):
    """Return ``value`` if it is a bool (a scene's true or false)."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return value


def choice(name, value, legal):
    """Return ``value`` if it is one of ``legal``."""
    if not isinstance(value, str) or value not in legal:
        raise ValueError(f"{name} must be one of {', '.join(legal)}; got {value!r}")
    return value


def peak_rtol(value):
    """Return the peak-search relative tolerance, within PEAK_RTOL_RANGE."""
    return in_range("peak_rtol", value, *PEAK_RTOL_RANGE)


def step_tol(value):
    """Return the changing-speed integrator's step tolerance, within STEP_TOL_RANGE."""
    return in_range("step_tol", value, *STEP_TOL_RANGE)


def linear_limit(value):
    """Return the linear-validity limit, a fraction of L in (0, 1]."""
    try:
        number = _as_float("linear_limit", value)
    except ValueError:
        number = math.nan
    if not 0.0 < number <= 1.0:
        raise ValueError(f"linear_limit must be in (0, 1] (a fraction of the beam length), "
                         f"got {value!r}")
    return number


def _unit(unit):
    return f" [{unit}]" if unit else ""


def known_keys(section, table, allowed):
    """Refuse keys of a scene-file table that are not in ``allowed``.

    Parameters
    ----------
    section : str
        Name of the table, used in the message (e.g. ``"[beam]"``).
    table : dict
    allowed : iterable of str
    """
    if not isinstance(table, dict):
        raise ValueError(f"{section} must be a table, got {type(table).__name__}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ValueError(f"unknown key {section}.{unknown[0]}; allowed keys: "
                         f"{', '.join(sorted(allowed))}")
    return table


@contextlib.contextmanager
def section(name):
    """Re-raise a ValueError from the block with the scene section prefixed to its key.

    The range checks start their messages with the parameter name (``length must be ...``);
    inside ``with section("[beam]")`` that becomes ``[beam].length must be ...``.
    """
    try:
        yield
    except ValueError as exc:
        text = str(exc)
        raise ValueError(text if text.startswith("[") else f"{name}.{text}") from None


#: Largest modal damping ratio accepted: the closed forms are those of underdamped modes.
MAX_DAMPING = 0.99


def damping(value, n):
    """Modal damping ratios zeta_k as an array of shape (n,), each in [0, MAX_DAMPING].

    ``value`` is one ratio for every mode or a sequence of n ratios (mode 1 first).
    """
    if isinstance(value, np.ndarray):
        value = value.tolist()             # a number for a 0-d array, else a (nested) list
    one = not isinstance(value, (list, tuple))
    ratios = [value] if one else list(value)
    if not (one or len(ratios) == n) or not all(map(_is_real, ratios)):
        raise ValueError(f"damping must be one ratio or a list of {n} ratios (one per mode), "
                         f"each in [0, {MAX_DAMPING:g}], got {value!r}")
    arr = np.array([_to_float(x) for x in ratios] * (n if one else 1))
    bad = ~(np.isfinite(arr) & (arr >= 0.0) & (arr <= MAX_DAMPING))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"damping of mode {k + 1} must be in [0, {MAX_DAMPING:g}] (a modal "
                         f"damping ratio), got {float(arr[k])!r}")
    return arr


#: Default hub rotation [rad] for which a particle is followed after its first impact:
#: flying straight from radius R it drifts R (1 / cos(angle) - 1), 2 % of R at 0.2 rad.
DEFAULT_RECONTACT_ANGLE = 0.2
#: Default cap on the contacts of one particle, and the largest cap accepted.
DEFAULT_MAX_CONTACTS = 100
MAX_CONTACTS = 100000


def recontact_angle(value):
    """Return the re-contact angle [rad], in (0, pi/2]: beyond a quarter turn the particle
    no longer stays at the radius of its impact point."""
    angle = _as_float("recontact_angle", value)
    if not 0.0 < angle <= math.pi / 2:
        raise ValueError(f"recontact_angle must be in (0, pi/2] [rad], got {value!r}")
    return angle


def max_contacts(value):
    """Return the cap on one particle's contacts, an integer in [1, MAX_CONTACTS]."""
    return integer("max_contacts", value, 1, MAX_CONTACTS)


def recontact(on, impact, options=False):
    """The rules that combine the re-contact options.

    Parameters
    ----------
    on : bool
        Whether the particle is followed after its impacts.
    impact : str
        The impact model's name: re-contact is not modelled for the force pulse (the soft
        body is consumed by its squash-up).
    options : bool
        Whether ``recontact_angle`` or ``max_contacts`` were given: with re-contact off
        they are refused (they would be silently ignored).
    """
    if not on and options:
        raise ValueError("recontact_angle and max_contacts are only used with recontact "
                         "on; recontact is off")
    if on and impact == "pulse":
        raise ValueError("recontact must be false with impact = 'pulse': the soft body is "
                         "consumed by its squash-up (use impact 'restitution' or 'contact')")


#: Range of each scale of a beam: its length L [m], its mass rho L [kg] and its time scale
#: T = sqrt(rho L^4 / EI) [s] (bending stiffness EI = rho L^3 / T^2 follows). Every output
#: is one of these scales or a product of a few of them -- frequencies (b_k L)^2 / T (up to
#: 4e5 / T at MAX_MODES), speeds L / T, impulses rho L^2 / T, energies rho L (L / T)^2,
#: moments EI / L^2 times a deflection -- times a dimensionless factor bounded by the limits
#: below (MAX_GAMMA, MAX_HUB_RATIO, MAX_SPEED_RATIO): with every scale in [1e-30, 1e30]
#: those products stay far inside the normal floating-point range (2.2e-308 .. 1.8e308),
#: and 60 decades hold any physical beam. (Before this bound a 1e-300 m beam divided by
#: zero and a 1e308 m one overflowed.)
BEAM_SCALE_RANGE = (1e-30, 1e30)

#: Largest hub radius, in beam lengths: |r| <= 1e4 L (the centrifugal stiffening r KG1 then
#: stays within 1e4 of the beam's own, KG2).
MAX_HUB_RATIO = 1e4

#: Largest dimensionless hub speed gamma = omega T. The chordwise fundamental is a difference
#: of terms of size gamma^2 (Omega_1^2 T^2 ~ 2 gamma near the string limit): at gamma = 1e4
#: that cancellation costs about 4 of the 16 digits. Beyond, the rotating frequencies and
#: with them the peak search's grid grow without bound (omega = 1e100 rad/s never ended;
#: 1e200 failed in the eigensolver).
MAX_GAMMA = 1e4

#: Largest particle speed before impact, in units of L / T: the rim speed of the fastest
#: hub accepted, omega (r + L) <= MAX_GAMMA (MAX_HUB_RATIO + 1) L / T ~ 1e8 L / T.
MAX_SPEED_RATIO = 1e8


def beam_scales(length, EI, rho, hub_radius, stiffness="E and I", mass="rho"):
    """Refuse beam dimensions whose arithmetic would leave the floating-point range.

    The arguments are finite and positive (``hub_radius`` finite): the length L [m], the
    bending stiffness EI [N m^2] and the mass per length rho [kg/m] (for a span-varying
    blade, its mean). Their scales L, rho L and T = sqrt(rho L^4 / EI) must each lie in
    BEAM_SCALE_RANGE, and |hub_radius| <= MAX_HUB_RATIO L. Messages name the parameter
    (``stiffness`` and ``mass`` name those of EI and rho) and the range it must lie in.
    """
    lo, hi = BEAM_SCALE_RANGE
    if not lo <= length <= hi:
        raise ValueError(f"length must be in [{lo:g}, {hi:g}] [m] (the range of a beam's "
                         f"scales), got {length!r}")
    total = rho * length
    if not lo <= total <= hi:
        raise ValueError(f"{mass} must be in [{lo / length:.6g}, {hi / length:.6g}] [kg/m] for "
                         f"length = {length:g} m (a beam mass rho L in [{lo:g}, {hi:g}] kg), "
                         f"got {rho!r}")
    # T^2 = rho L^4 / EI = rho L L^3 / EI in [lo^2, hi^2]: EI in [m L^3 / hi^2, m L^3 / lo^2].
    low, high = total * length**3 / hi**2, total * length**3 / lo**2
    if not low <= EI <= high:
        raise ValueError(f"{stiffness} must give a bending stiffness EI in [{low:.6g}, "
                         f"{high:.6g}] [N m^2] for rho = {rho:g} kg/m and length = {length:g} m "
                         f"(a time scale T = sqrt(rho L^4 / EI) in [{lo:g}, {hi:g}] s), got "
                         f"EI = {EI:.6g}")
    if not abs(hub_radius) <= MAX_HUB_RATIO * length:
        raise ValueError(f"hub_radius must be in [{-MAX_HUB_RATIO * length:g}, "
                         f"{MAX_HUB_RATIO * length:g}] [m] ({MAX_HUB_RATIO:g} beam lengths), "
                         f"got {hub_radius!r}")


def hub_speed(value, time_scale, name="omega"):
    """Return a hub speed [rad/s] in [0, MAX_GAMMA / T] (T: the beam's time scale [s])."""
    high = MAX_GAMMA / time_scale
    value = _as_float(name, value)
    if not 0.0 <= value <= high:
        raise ValueError(f"{name} must be in [0, {high:.6g}] [rad/s] (a dimensionless speed "
                         f"gamma = omega T <= {MAX_GAMMA:g}, T = {time_scale:.6g} s), "
                         f"got {value!r}")
    return value


def particle_velocity_bound(beam):
    """Largest |particle velocity| before impact accepted for ``beam`` [m/s]."""
    return MAX_SPEED_RATIO * beam.length / beam.time_scale


#: Largest particle mass, in beam masses rho L: keeps impulses m (1 + e) v and the pulse
#: model's force finite (a 1e307 kg pulse overflowed to inf; the restitution impact reaches
#: its m -> inf limit, eq. 18, to round-off long before).
MAX_MASS_RATIO = 1e30
#: The contact model's: its contact phase costs more as m grows (about sqrt(m): 0.14 s a
#: strike at 1e6 rho L, 2.8 s at 1e8 rho L on the paper's beam with 7 modes, where its
#: impulse is within 1e-5 of the m -> inf limit); at 2e11 rho L it returned a quarter of
#: the impulse, and at 2e12 rho L it did not end.
CONTACT_MAX_MASS_RATIO = 1e8


def mass(name, value, beam, ratio=MAX_MASS_RATIO):
    """Return a particle mass [kg] in (0, ratio rho L] for ``beam``."""
    value = _as_float(name, value)
    high = ratio * beam.mass
    if not 0.0 < value <= high:
        raise ValueError(f"{name} must be in (0, {high:.6g}] [kg] (at most {ratio:g} beam "
                         f"masses rho L), got {value!r}")
    return value


#: Most work of a peak search's grid screen, in modes x grid intervals. The screen evaluates
#: every mode on a grid of kernels.peak.GRID_PER_PERIOD = 2 intervals per period of the
#: fastest mode, at about 3.4 ns a mode and interval (a 1e7 s window on the paper's beam
#: with 7 modes, 1.5e9 intervals, took 36 s): 1e9 of them are a few seconds a strike. For
#: that beam at omega = 5 rad/s this allows 9.6e5 s at 7 modes (6.8e5 periods of mode 1;
#: 2.6 s measured on one thread) and 36 s at 200 modes (1.3 s); a window of 1e12 s would
#: have taken days.
MAX_WINDOW_WORK = 1e9
#: The grid's intervals per period of the fastest mode (kernels.peak.GRID_PER_PERIOD;
#: a test holds the two equal, so that this module needs no kernel import).
GRID_PER_PERIOD = 2


def window(value, fastest, modes, name="window"):
    """Return an observation window [s] in (0, limit], the limit being the window whose
    peak search screens MAX_WINDOW_WORK modes x grid intervals; ``fastest`` is the highest
    rotating frequency [rad/s] and ``modes`` the number of modes."""
    value = positive(name, value, "s")
    periods = MAX_WINDOW_WORK / (GRID_PER_PERIOD * modes)
    limit = periods * 2.0 * math.pi / fastest
    if not value <= limit:
        raise ValueError(f"{name} must be in (0, {limit:.6g}] [s]: at most {periods:.6g} "
                         f"periods of the fastest mode ({fastest / (2.0 * math.pi):.6g} Hz) "
                         f"with {modes} modes, which bounds the peak search's grid at "
                         f"{MAX_WINDOW_WORK:g} modes x intervals; got {value!r}")
    return value
