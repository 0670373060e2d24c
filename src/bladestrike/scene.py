"""A campaign scene: beam, model, rotor speed, window, strike distributions, outputs.

TOML schema (every key optional unless marked; unknown keys are refused):

    [beam]     length, E, I, rho, hub_radius        default: the paper's Table 1
    [model]    modes (7), direction ("chordwise"), impact ("restitution" | "contact" |
               "pulse"), contact_stiffness (1e5 N/m), pulse_shape ("rect" | "half-sine"),
               pulse_duration [s] (default: projectile length / approach speed),
               projectile_density (950 kg/m^3), projectile_aspect (2), peak_rtol (1e-6),
               linear_limit (0.1: fraction of L above which a strike is flagged),
               damping (0: one modal damping ratio, or a list of one per mode),
               recontact (false: follow the particle after its impacts),
               recontact_angle (0.2 rad), max_contacts (100)
    [rotor]    omega                                 number [rad/s] or a distribution (required)
    [window]   duration                              [s] observed after each strike (required)
    [strikes]  count (required), seed (required),
               time, location, mass, restitution     numbers or distributions (required),
               particle_velocity                     number [m/s] (0)
    [flock]    count (strikes per realization: an integer, { dist = "poisson", mean },
               or { dist = "empirical", values, weights }), arrival (a distribution of
               each strike's time after the realization's start [s], inside the window):
               optional; each row is then a realization, its location, mass and
               restitution those of its first strike
    [outputs]  columns                               list of output names (required),
               strike_table (false: also write every strike of a sequence campaign)

The scene's text is kept verbatim: it goes into the Parquet metadata of every chunk.
"""

import hashlib
import tomllib
from dataclasses import dataclass
from pathlib import Path

from . import validation
from .beam import Beam
from .impact_model import ImpactModel, Recontact
from .outputs import COLUMNS, OUTPUT_COLUMNS, searches
from .rotating import check_speed_range
from .sampling import Flock, parse_distribution, parse_flock

_SECTIONS = {
    "beam": ("length", "E", "I", "rho", "hub_radius"),
    "model": ("modes", "direction", "impact", "contact_stiffness", "pulse_shape",
              "pulse_duration", "projectile_density", "projectile_aspect", "peak_rtol",
              "linear_limit", "damping", "recontact", "recontact_angle", "max_contacts"),
    "rotor": ("omega",),
    "window": ("duration",),
    "strikes": ("count", "seed", "time", "location", "mass", "restitution", "particle_velocity"),
    "flock": ("count", "arrival"),
    "outputs": ("columns", "strike_table"),
}

#: [model] keys of the impact model and the ImpactModel fields they set.
_IMPACT_KEYS = {"impact": "kind", "contact_stiffness": "contact_stiffness",
                "pulse_shape": "pulse_shape", "pulse_duration": "pulse_duration",
                "projectile_density": "projectile_density",
                "projectile_aspect": "projectile_aspect"}

#: Largest campaign accepted (strike ids are int64; this keeps memory per chunk sane).
MAX_STRIKES = 10**12


@dataclass(frozen=True)
class Scene:
    """A validated campaign scene (see the module docstring)."""

    text: str
    beam: Beam
    modes: int
    direction: str
    impact: ImpactModel
    peak_rtol: float
    linear_limit: float
    window: float
    count: int
    seed: int
    particle_velocity: float
    distributions: dict
    columns: tuple
    damping: tuple = (0.0,)
    recontact: Recontact = None
    flock: Flock = None
    strike_table: bool = False

    @property
    def sequence(self):
        """Whether the campaign runs impact sequences (re-contact, flock, or their outputs):
        then a row is a realization (:mod:`bladestrike.sequence`)."""
        return (self.recontact is not None or self.flock is not None or self.strike_table
                or any(COLUMNS[c].sequence for c in self.columns))

    @property
    def peaks(self):
        """Peak searches the requested outputs need (``"tip"``, ``"root"``)."""
        return searches(self.columns)

    @property
    def digest(self):
        """SHA-256 of the scene text."""
        return hashlib.sha256(self.text.encode()).hexdigest()


def strike_count(name, value):
    """Validate a strike count (int in [1, MAX_STRIKES])."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_STRIKES:
        raise ValueError(f"{name} must be an integer in [1, {MAX_STRIKES}], got {value!r}")
    return value


def seed_value(name, value):
    """Validate a seed (int in [0, 2**63 - 1])."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**63:
        raise ValueError(f"{name} must be an integer in [0, 2^63 - 1], got {value!r}")
    return value


def parse_scene(text):
    """Validate the TOML text of a scene and return a :class:`Scene`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"not valid TOML: {exc}") from None
    validation.known_keys("scene", doc, _SECTIONS)
    sec = {name: validation.known_keys(f"[{name}]", doc.get(name, {}), keys)
           for name, keys in _SECTIONS.items()}
    with validation.section("[beam]"):
        beam = Beam(**sec["beam"])
    model = sec["model"]
    with validation.section("[model]"):
        modes = validation.mode_count(model.get("modes", 7))
        peak_rtol = validation.peak_rtol(model.get("peak_rtol", 1e-6))
        linear_limit = validation.linear_limit(
            model.get("linear_limit", validation.DEFAULT_LINEAR_LIMIT))
    direction = validation.choice("[model].direction", model.get("direction", "chordwise"),
                                  validation.DIRECTIONS)
    with validation.section("[model]"):
        impact = ImpactModel(**{_IMPACT_KEYS[k]: v for k, v in model.items()
                                if k in _IMPACT_KEYS})
        damping = validation.damping(model.get("damping", 0.0), modes)
        follow = model.get("recontact", False)
        if not isinstance(follow, bool):
            raise ValueError(f"recontact must be true or false, got {follow!r}")
        recontact = Recontact(model.get("recontact_angle", Recontact.angle),
                              model.get("max_contacts", Recontact.max_contacts)) \
            if follow else None
        if not follow and ("recontact_angle" in model or "max_contacts" in model):
            raise ValueError("recontact_angle and max_contacts need recontact = true")
        if recontact is not None and impact.kind == "pulse":
            raise ValueError("recontact must be false with impact = 'pulse' (the soft body "
                             "is consumed by its squash-up)")
    for sec_name, key in (("rotor", "omega"), ("window", "duration"), ("strikes", "count"),
                          ("strikes", "seed"), ("outputs", "columns")):
        if key not in sec[sec_name]:
            raise ValueError(f"[{sec_name}].{key} is required")
    window = validation.positive("[window].duration", sec["window"]["duration"], "s")
    st = sec["strikes"]
    count = strike_count("[strikes].count", st["count"])
    seed = seed_value("[strikes].seed", st["seed"])
    for key in ("time", "location", "mass", "restitution"):
        if key not in st:
            raise ValueError(f"[strikes].{key} is required")
    L = beam.length
    inf = float("inf")
    dists = {
        "time": parse_distribution("[strikes].time", st["time"], 0.0, inf),
        "location": parse_distribution("[strikes].location", st["location"], 0.0, L),
        "mass": parse_distribution("[strikes].mass", st["mass"], 0.0, inf, low_open=True),
        "restitution": parse_distribution("[strikes].restitution", st["restitution"],
                                          impact.min_restitution, 1.0),
        "omega": parse_distribution("[rotor].omega", sec["rotor"]["omega"], 0.0, inf),
    }
    with validation.section("[rotor].omega"):
        check_speed_range(beam, modes, direction, *dists["omega"].support())
    particle_velocity = validation.finite("[strikes].particle_velocity",
                                          st.get("particle_velocity", 0.0))
    cols = sec["outputs"]["columns"]
    if not isinstance(cols, list) or not cols:
        raise ValueError("[outputs].columns must be a non-empty list of output names")
    for c in cols:
        validation.choice("[outputs].columns", c, OUTPUT_COLUMNS)
    if len(set(cols)) != len(cols):
        raise ValueError("[outputs].columns lists a column twice")
    strike_table = sec["outputs"].get("strike_table", False)
    if not isinstance(strike_table, bool):
        raise ValueError(f"[outputs].strike_table must be true or false, got {strike_table!r}")
    flock = parse_flock(sec["flock"], window) if "flock" in doc else None
    return Scene(text, beam, modes, direction, impact, peak_rtol, linear_limit,
                 window, count, seed,
                 particle_velocity, dists, tuple(cols), tuple(damping.tolist()), recontact,
                 flock, strike_table)


def load_scene(path):
    """Read and validate a scene file; errors name the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"cannot read scene {path}: {exc.strerror}") from None
    try:
        return parse_scene(text)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
