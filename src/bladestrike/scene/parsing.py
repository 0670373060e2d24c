"""A campaign scene: beam, model, rotor speed, window, strike distributions, outputs.

TOML schema (every key optional unless marked; unknown keys are refused):

    [beam]     length, E, I, rho, hub_radius, EA    default: the paper's Table 1 (EA [N]:
                                                    only for the tip_stretch column)
               or a span-varying blade (:mod:`bladestrike.model.blade`): length (required),
               hub_radius, and one of elastodyn = "FILE" (an OpenFAST ElastoDyn blade
               file), table = "FILE.csv", or inline arrays span [m] | span_fraction [-],
               mass [kg/m], EI_chordwise, EI_flapwise [N m^2], optional
               extreme_fibre_chordwise, extreme_fibre_flapwise [m], youngs_modulus
               [Pa] (an array, or one number for every station of any source); FILE
               paths are relative to the scene file
    [model]    modes (7; or "auto", the smallest of 10, 20, 40, 80 modes at which the
               outputs converge to mode_tolerance (1e-3): :mod:`bladestrike.strikes.
               mode_count`, not for the rigid impact), direction ("chordwise"),
               impact ("restitution" | "contact" |
               "pulse"), contact_stiffness (1e5 N/m), pulse_shape ("rect" | "half-sine"),
               pulse_duration [s] (default: projectile length / approach speed),
               projectile_density (950 kg/m^3), projectile_aspect (2), peak_rtol (1e-6),
               linear_limit (0.1: fraction of L above which a strike is flagged),
               damping (0: one modal damping ratio, or a list of one per mode),
               recontact (false: follow the particle after its impacts),
               recontact_angle (0.2 rad), max_contacts (100), step_tol (1e-5: the
               changing-speed integrator's, :mod:`bladestrike.kernels.changing_speed`)
    [rotor]    omega                                 number [rad/s], a distribution, or a
                                                     speed profile (required):
               { profile = "spin-up", final, duration } | { profile = "ramp", t, omega } |
               { profile = "table", t, omega } (:mod:`bladestrike.model.speed_profiles`); under a
               profile the beam starts at rest at t = 0 and each strike's speed is
               omega(t_I) (the rows' omega column); restitution impact, undamped, single
               strikes, tip and root maxima only
    [window]   duration                              [s] observed after each strike (required)
    [strikes]  count (required), seed (required),
               sampler ("random", "sobol" or "lhs": how the random inputs are placed),
               time, location, mass, restitution     numbers or distributions (required),
               particle_velocity                     number [m/s] (0)
    [flock]    count (strikes per realization: an integer, { dist = "poisson", mean },
               or { dist = "empirical", values, weights }), arrival (a distribution of
               each strike's time after the realization's start [s], inside the window):
               optional; each row is then a realization, its location, mass and
               restitution those of its first strike
    [outputs]  columns                               list of output names (required),
               strike_table (false: also write every strike of a sequence campaign)
    [exposure] strike_rate [strikes per hour], hours [h] (optional): summaries then give
               exceedance frequencies per hour and over the hours
               (:mod:`bladestrike.scene.exposure`)

The scene's text is kept verbatim: it goes into the Parquet metadata of every chunk (a
blade's table enters the scene's digest, so that a resumed run notices a changed table).
"""

import hashlib
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from .. import validation
from ..model.beam import Beam
from ..model.blade import (
    TABLE_COLUMNS,
    blade_from_columns,
    read_elastodyn,
    read_table,
    section_check,
)
from ..model.impact import ImpactModel, Recontact
from ..model.rotating import check_speed_range, rotating_solution
from ..model.speed_profiles import SpeedProfile, check_profile, parse_profile
from ..model.stretch import tip_stretch
from ..outputs import COLUMNS, OUTPUT_COLUMNS, SPAN_SEARCHES, SPEED_COLUMNS, searches
from ..strikes.mode_count import (
    AUTO,
    AUTO_MODES,
    DEFAULT_MODE_TOLERANCE,
    mode_tolerance,
    refuse_rigid,
)
from ..strikes.options import StrikeOptions
from .distributions import parse_distribution
from .exposure import Exposure, parse_exposure
from .sampling import Flock, parse_flock

#: [beam] keys of a uniform beam, and the sources of a span-varying blade's table.
_UNIFORM_KEYS = ("E", "I", "rho", "EA")
_BLADE_FILES = {"elastodyn": read_elastodyn, "table": read_table}

_SECTIONS = {
    "beam": ("length", "hub_radius") + _UNIFORM_KEYS + tuple(_BLADE_FILES) + TABLE_COLUMNS,
    "model": ("modes", "direction", "impact", "contact_stiffness", "pulse_shape",
              "pulse_duration", "projectile_density", "projectile_aspect", "peak_rtol",
              "linear_limit", "damping", "recontact", "recontact_angle", "max_contacts",
              "step_tol", "mode_tolerance"),
    "rotor": ("omega",),
    "window": ("duration",),
    "strikes": ("count", "seed", "sampler", "time", "location", "mass", "restitution",
                "particle_velocity"),
    "flock": ("count", "arrival"),
    "outputs": ("columns", "strike_table"),
    "exposure": ("strike_rate", "hours"),
}

#: [model] keys of the impact model and the ImpactModel fields they set.
_IMPACT_KEYS = {"impact": "kind", "contact_stiffness": "contact_stiffness",
                "pulse_shape": "pulse_shape", "pulse_duration": "pulse_duration",
                "projectile_density": "projectile_density",
                "projectile_aspect": "projectile_aspect"}

#: Largest campaign accepted, and the checks of a strike count and a seed (validation).
MAX_STRIKES = validation.MAX_STRIKES
strike_count = validation.strike_count
seed_value = validation.seed_value


@dataclass(frozen=True, kw_only=True)
class Model(StrikeOptions):
    """The validated [model] table of a scene: the mode count, the bending direction and
    every strike option (it is the :class:`~bladestrike.strikes.options.StrikeOptions` that
    the strike APIs take as ``options=``), shared by campaign scenes and the paper's figure
    scenes."""

    modes: object
    direction: str
    mode_tolerance: float = None

    @property
    def auto_modes(self):
        """Whether the count is still to be chosen (``modes = "auto"``): then ``modes`` is
        "auto", and :func:`bladestrike.campaign.mode_count.resolve_modes` gives the scene
        with its converged count."""
        return self.modes == AUTO

    @property
    def largest_modes(self):
        """The count that the scene's checks use: ``modes``, or with "auto" the largest it
        may choose (the strictest for the window and the speed range)."""
        return AUTO_MODES[-1] if self.auto_modes else self.modes


def parse_beam(table, base=None):
    """The beam of a scene's [beam] table: a uniform :class:`Beam` (default: the paper's
    Table 1) or, given a table source, a span-varying :class:`~bladestrike.model.blade.Blade`.

    Parameters
    ----------
    table : dict
        The [beam] table (module docstring).
    base : str or Path, optional
        Directory that relative file paths (elastodyn, table) are read from: the scene
        file's (default: the working directory).
    """
    validation.known_keys("[beam]", table, _SECTIONS["beam"])
    table = dict(table)
    # One number for the modulus applies to every station of any blade source.
    modulus = table.pop("youngs_modulus") if not isinstance(
        table.get("youngs_modulus", []), list) else None
    sources = [k for k in _BLADE_FILES if k in table] + (
        ["inline arrays"] if any(k in table for k in TABLE_COLUMNS) else [])
    if modulus is not None and not sources:
        raise ValueError("[beam].youngs_modulus is a blade's key (with elastodyn, table or "
                         "inline arrays); a uniform beam's modulus is [beam].E")
    if not sources:
        with validation.section("[beam]"):
            return Beam(**table)
    if len(sources) > 1:
        raise ValueError(f"[beam] takes one blade table: {' and '.join(sources)} are given "
                         f"(elastodyn, table, or inline arrays)")
    uniform = [k for k in _UNIFORM_KEYS if k in table]
    if uniform:
        raise ValueError(f"[beam].{uniform[0]} is a uniform beam's key; a blade's properties "
                         f"come from its {sources[0]} alone")
    if "length" not in table:
        raise ValueError("[beam].length is required with a blade table (root to tip [m])")
    length, hub = table["length"], table.get("hub_radius", 0.0)
    source = sources[0]
    if source == "inline arrays":
        with validation.section("[beam]"):
            blade = blade_from_columns(
                {k: v for k, v in table.items() if k in TABLE_COLUMNS}, length, hub)
    else:
        if not isinstance(table[source], str):
            raise ValueError(f"[beam].{source} must be a file path (a string), got "
                             f"{table[source]!r}")
        path = Path(base if base is not None else ".") / table[source]
        try:
            blade = _BLADE_FILES[source](path, length, hub)
        except ValueError as exc:
            raise ValueError(f"[beam].{source}: {exc}") from None
    if modulus is None:
        return blade
    if blade.youngs_modulus is not None:
        raise ValueError(f"[beam].youngs_modulus is given twice: as a number and as a column "
                         f"of the {source}")
    with validation.section("[beam]"):
        return replace(blade, youngs_modulus=modulus)


def parse_model(table):
    """The :class:`Model` of a scene's [model] table; errors name ``[model].key``."""
    validation.known_keys("[model]", table, _SECTIONS["model"])
    with validation.section("[model]"):
        impact = ImpactModel(**{_IMPACT_KEYS[k]: v for k, v in table.items()
                                if k in _IMPACT_KEYS})
        modes, tolerance, checked = _mode_count(table, impact)
        direction = validation.choice("direction", table.get(
            "direction", validation.DEFAULT_DIRECTION), validation.DIRECTIONS)
        damping = validation.damping(table.get("damping", validation.DEFAULT_DAMPING), checked)
        follow = validation.flag("recontact", table.get("recontact", False))
        validation.recontact(follow, impact.kind,
                             "recontact_angle" in table or "max_contacts" in table)
        recontact = Recontact(table.get("recontact_angle", Recontact.angle),
                              table.get("max_contacts", Recontact.max_contacts)) \
            if follow else None
        # peak_rtol, linear_limit and step_tol are checked by Model (a StrikeOptions).
        return Model(modes=modes, mode_tolerance=tolerance, direction=direction, impact=impact,
                     peak_rtol=table.get("peak_rtol", validation.DEFAULT_PEAK_RTOL),
                     linear_limit=table.get("linear_limit", validation.DEFAULT_LINEAR_LIMIT),
                     damping=tuple(damping.tolist()), recontact=recontact,
                     step_tol=table.get("step_tol", validation.DEFAULT_STEP_TOL))


def _mode_count(table, impact):
    # (modes, mode_tolerance, the count the parse checks use): an integer, or "auto" with
    # its tolerance, checked at the ladder's largest count (the strictest).
    modes = table.get("modes", validation.DEFAULT_MODES)
    if modes != AUTO:
        if "mode_tolerance" in table:
            raise ValueError('mode_tolerance applies to modes = "auto" only')
        modes = validation.mode_count(modes) if not isinstance(modes, str) else \
            _refuse_word(modes)
        return modes, None, modes
    refuse_rigid(impact.kind)
    if isinstance(table.get("damping"), list):
        raise ValueError('damping must be one ratio with modes = "auto" (a list has one per '
                         'mode, and the count is not known yet)')
    tolerance = mode_tolerance(table.get("mode_tolerance", DEFAULT_MODE_TOLERANCE))
    return AUTO, tolerance, AUTO_MODES[-1]


def _refuse_word(modes):
    raise ValueError(f'modes must be an integer in [1, {validation.MAX_MODES}] or "auto", '
                     f"got {modes!r}")


@dataclass(frozen=True)
class Scene:
    """A validated campaign scene (see the module docstring): the beam, the strike options
    of its [model] (:class:`Model`), and what the campaign draws and writes."""

    text: str
    beam: object
    model: Model
    window: float
    count: int
    seed: int
    particle_velocity: float
    distributions: dict
    columns: tuple
    flock: Flock = None
    strike_table: bool = False
    base: str = None
    sampler: str = validation.DEFAULT_SAMPLER
    exposure: Exposure = None
    profile: SpeedProfile = None
    #: With ``[model] modes = "auto"``, once resolved
    #: (:func:`bladestrike.campaign.mode_count.resolve_modes`): how the count was chosen.
    mode_record: dict = None

    @property
    def sequence(self):
        """Whether the campaign runs impact sequences (re-contact, flock, or their outputs):
        then a row is a realization (:mod:`bladestrike.strikes.sequence`)."""
        return (self.model.recontact is not None or self.flock is not None or self.strike_table
                or any(COLUMNS[c].sequence for c in self.columns))

    @property
    def peaks(self):
        """Peak searches the requested outputs need (``"tip"``, ``"root"``)."""
        return searches(self.columns)

    @property
    def digest(self):
        """SHA-256 of the scene text (and, for a blade, of its table's values)."""
        text = self.text if isinstance(self.beam, Beam) else f"{self.text}\n{self.beam!r}"
        return hashlib.sha256(text.encode()).hexdigest()


def parse_scene(text, base=None):
    """Validate the TOML text of a scene and return a :class:`Scene`.

    ``base`` is the directory that the scene's relative file paths are read from (the
    scene file's; default: the working directory)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"not valid TOML: {exc}") from None
    validation.known_keys("scene", doc, _SECTIONS)
    sec = {name: validation.known_keys(f"[{name}]", doc.get(name, {}), keys)
           for name, keys in _SECTIONS.items()}
    beam = parse_beam(sec["beam"], base)
    model = parse_model(sec["model"])
    for sec_name, key in (("rotor", "omega"), ("window", "duration"), ("strikes", "count"),
                          ("strikes", "seed"), ("outputs", "columns")):
        if key not in sec[sec_name]:
            raise ValueError(f"[{sec_name}].{key} is required")
    window = validation.positive("[window].duration", sec["window"]["duration"], "s")
    st = sec["strikes"]
    dists = _strike_distributions(st, beam, model.impact)
    profile = _rotor(sec["rotor"]["omega"], beam, model, dists, window)
    speed = validation.particle_velocity_bound(beam)
    particle_velocity = validation.in_range(
        "[strikes].particle_velocity",
        st.get("particle_velocity", validation.DEFAULT_PARTICLE_VELOCITY), -speed, speed, "m/s")
    scene = Scene(
        text=text, beam=beam, model=model, window=window,
        count=strike_count("[strikes].count", st["count"]),
        seed=seed_value("[strikes].seed", st["seed"]),
        particle_velocity=particle_velocity, distributions=dists,
        columns=_output_columns(sec["outputs"]["columns"]),
        flock=parse_flock(sec["flock"], window) if "flock" in doc else None,
        strike_table=validation.flag("[outputs].strike_table",
                                     sec["outputs"].get("strike_table", False)),
        base=None if base is None else str(Path(base).resolve()),
        sampler=validation.choice("[strikes].sampler",
                                  st.get("sampler", validation.DEFAULT_SAMPLER),
                                  validation.SAMPLERS),
        exposure=parse_exposure(sec["exposure"]) if "exposure" in doc else None,
        profile=profile)
    _check_speed_outputs(scene)
    _check_spanwise_outputs(scene)
    return scene


def _strike_distributions(st, beam, impact):
    # The distributions of [strikes] time, location, mass and restitution, each checked
    # against its physical range.
    for key in ("time", "location", "mass", "restitution"):
        if key not in st:
            raise ValueError(f"[strikes].{key} is required")
    inf = float("inf")
    # Masses have no physical upper bound, only the arithmetic's (validation).
    top_mass = impact.max_mass_ratio * beam.mass
    return {
        "time": parse_distribution("[strikes].time", st["time"], 0.0, inf),
        "location": parse_distribution("[strikes].location", st["location"], 0.0,
                                       beam.length),
        "mass": parse_distribution("[strikes].mass", st["mass"], 0.0, inf, low_open=True,
                                   cap=top_mass, why=f" ({impact.max_mass_ratio:g} beam "
                                                     f"masses rho L)"),
        "restitution": parse_distribution("[strikes].restitution", st["restitution"],
                                          impact.min_restitution, 1.0),
    }


def _rotor(rotor, beam, model, dists, window):
    # The [rotor].omega of a scene: adds the omega distribution to ``dists`` and returns
    # the speed profile (None at a constant or randomly drawn speed), after checking the
    # speeds the strikes meet and the window against the fastest mode.
    profile = parse_profile("[rotor].omega", rotor) \
        if isinstance(rotor, dict) and "profile" in rotor else None
    if profile is not None and profile.is_constant:
        # A profile that never changes is a constant speed, bit for bit.
        rotor, profile = profile.final, None
    if profile is not None:
        # The speed is the profile's at each strike time; the omega stream stays constant.
        rotor = profile.final
    # Speeds have no physical upper bound, only the arithmetic's (validation).
    top_speed = validation.MAX_GAMMA / beam.time_scale
    dists["omega"] = parse_distribution("[rotor].omega", rotor, 0.0, float("inf"),
                                        cap=top_speed,
                                        why=f" (gamma = omega T <= {validation.MAX_GAMMA:g})")
    if profile is None:
        speeds = dists["omega"].draws()
        with validation.section("[rotor].omega"):
            check_speed_range(beam, model.largest_modes, model.direction, *speeds)
    else:
        end = dists["time"].draws()[1] + window
        check_profile(beam, model.largest_modes, model.direction, profile, end, "[rotor].omega")
        speeds = profile.speed_range(end)
    # The fastest mode's frequency is convex in omega^2 (the largest eigenvalue of
    # K = KB + omega^2 G): over the speeds it is largest at one of the two ends.
    fastest = max(rotating_solution(beam, model.largest_modes, w, model.direction).frequencies[-1]
                  for w in speeds)
    validation.window(window, float(fastest), model.largest_modes, "[window].duration")
    return profile


def _output_columns(cols):
    # The validated [outputs].columns, as a tuple.
    if not isinstance(cols, list) or not cols:
        raise ValueError("[outputs].columns must be a non-empty list of output names")
    for c in cols:
        validation.choice("[outputs].columns", c, OUTPUT_COLUMNS)
    if len(set(cols)) != len(cols):
        raise ValueError("[outputs].columns lists a column twice")
    return tuple(cols)


def _check_spanwise_outputs(scene):
    # Spanwise outputs are of single strikes, and the strain and stress need a blade's
    # section properties.
    spanwise = [c for c in scene.columns if COLUMNS[c].search in SPAN_SEARCHES]
    if spanwise and scene.sequence:
        raise ValueError(f"[outputs].columns: {spanwise[0]} is an output of single strikes "
                         f"(one free response); a sequence scene (recontact, flock or "
                         f"sequence outputs) cannot ask for it")
    for kind in scene.peaks:
        try:
            section_check(scene.beam, scene.model.direction, kind)
        except ValueError as exc:
            raise ValueError(f"[outputs].columns: {exc}") from None


def _check_speed_outputs(scene):
    # The rules of a speed profile and of the columns of the speed at impact.
    asked = [c for c in scene.columns if c in SPEED_COLUMNS]
    if asked and scene.sequence:
        raise ValueError(f"[outputs].columns: {asked[0]} is an output of single strikes; a "
                         f"sequence scene (recontact, flock or sequence outputs) cannot ask "
                         f"for it")
    if "tip_stretch" in asked:
        try:
            tip_stretch(scene.beam, scene.profile.speed_range(
                scene.distributions["time"].draws()[1] + scene.window)[1]
                if scene.profile is not None else scene.distributions["omega"].draws()[1])
        except ValueError as exc:
            raise ValueError(f"[outputs].columns: {exc}") from None
    if scene.profile is None:
        return
    why = ("a [rotor].omega profile is followed by the changing-speed integrator, which "
           "implements")
    if scene.sequence:
        raise ValueError(f"[rotor].omega: {why} single strikes only (no recontact, flock or "
                         f"sequence outputs)")
    if scene.model.impact.kind != "restitution":
        raise ValueError(f"[model].impact must be 'restitution' with a [rotor].omega profile: "
                         f"{why} the rigid impact only")
    if any(scene.model.damping):
        raise ValueError(f"[model].damping must be 0 with a [rotor].omega profile: {why} the "
                         f"undamped beam only")
    spanwise = [c for c in scene.columns if COLUMNS[c].search in SPAN_SEARCHES]
    if spanwise:
        raise ValueError(f"[outputs].columns: {spanwise[0]} is not computed under a "
                         f"[rotor].omega profile (tip and root maxima only)")


def load_beam(path):
    """The beam ([beam]: a Beam or a Blade) and the :class:`Model` ([model]) of a scene file,
    campaign or figure scene; its other sections are not read. Errors name the file."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read scene {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    try:
        return parse_beam(doc.get("beam", {}), path.parent), parse_model(doc.get("model", {}))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def load_scene(path):
    """Read and validate a scene file; errors name the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"cannot read scene {path}: {exc.strerror}") from None
    try:
        return parse_scene(text, path.parent)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
