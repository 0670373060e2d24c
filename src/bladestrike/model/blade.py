"""A span-varying blade: mass and bending stiffness tabulated at span stations.

:class:`Blade` holds the table of a real blade: stations x_k [m] from the root
(0 = x_1 < x_2 < ... < x_s = L), and at each station the mass per length rho [kg/m], the
bending stiffness EI [N m^2] for chordwise (in the plane of rotation, ElastoDyn's EdgStff)
and flapwise (out of it, FlpStff) bending and, optionally, the extreme-fibre distances c
[m] from the neutral axis in each direction and the Young's modulus E [Pa] of the fibre
there (the bending stress E c u''). Every property is linear between stations.
It is frozen and validated on construction, and is the key under which its modal
quadratures are cached (:func:`bladestrike.model.quadrature.quadratures`), as a
:class:`bladestrike.model.beam.Beam` is.

Readers:

- :func:`read_elastodyn`: an OpenFAST ElastoDyn blade input file (BlFract, BMassDen,
  FlpStff, EdgStff, with AdjBlMs, AdjFlSt, AdjEdSt applied). Structural twist (StrcTwst)
  is not modelled -- the two bending directions stay uncoupled -- and a non-zero twist
  raises :class:`StructuralTwistWarning`.
- :func:`read_table`: a CSV table with a header row (columns of :data:`TABLE_COLUMNS`).
- :func:`blade_from_columns`: the same columns as arrays (a scene's inline [beam] arrays).

Arrays: every station property is a tuple of s floats; :meth:`Blade.stations` returns them
as float64 arrays of shape (s,).
"""

import csv
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import validation

#: Columns of a blade table, and of a scene's inline arrays: exactly one of span [m] and
#: span_fraction [-] (0 at the root, 1 at the tip), then mass [kg/m], EI_chordwise and
#: EI_flapwise [N m^2], optionally extreme_fibre_chordwise and extreme_fibre_flapwise [m]
#: and youngs_modulus [Pa].
SPAN_COLUMNS = ("span", "span_fraction")
REQUIRED_COLUMNS = ("mass", "EI_chordwise", "EI_flapwise")
OPTIONAL_COLUMNS = ("extreme_fibre_chordwise", "extreme_fibre_flapwise", "youngs_modulus")
TABLE_COLUMNS = SPAN_COLUMNS + REQUIRED_COLUMNS + OPTIONAL_COLUMNS

#: Relative distance [in units of L] within which a table's last station counts as the
#: tip: a printed table rounds its span; a larger gap is a table of another blade.
TIP_TOLERANCE = 1e-9

#: Units of the station properties, for messages.
_UNITS = {"rho": "kg/m", "EI_chordwise": "N m^2", "EI_flapwise": "N m^2",
          "extreme_fibre_chordwise": "m", "extreme_fibre_flapwise": "m", "youngs_modulus": "Pa"}
#: Table column (and scene key) of each Blade field that differs from it.
_COLUMN_OF = {"rho": "mass"}


class StructuralTwistWarning(UserWarning):
    """A blade file has structural twist, which the model does not hold (flap-edge coupling)."""


def _station_values(name, values, count=None):
    # A 1-d tuple of finite floats (count of them when given), each > 0; errors name the row.
    column = _COLUMN_OF.get(name, name)
    arr = np.asarray(values, dtype=object)
    if arr.ndim != 1:
        raise ValueError(f"{column} must be a 1-d list of numbers, one per station")
    if count is not None and arr.size != count:
        raise ValueError(f"{column} has {arr.size} values but span has {count} stations: "
                         f"one value per station (row) is required")
    out = []
    for k, v in enumerate(arr.tolist()):
        try:
            out.append(validation.positive(column, v, _UNITS.get(name, "")))
        except ValueError as exc:
            raise ValueError(f"{exc} at row {k + 1} (every station's value must be > 0 and "
                             f"finite)") from None
    return tuple(out)


@dataclass(frozen=True)
class Blade:
    """A cantilever blade with span-varying properties on a rotating hub.

    Parameters
    ----------
    length : float
        Blade length L [m], root to tip, > 0.
    span : sequence of float, shape (s,)
        Stations x_k [m] from the root: s >= 2, x_1 = 0, strictly increasing, x_s = L
        (within TIP_TOLERANCE L; it is then set to L).
    rho : sequence of float, shape (s,)
        Mass per length [kg/m] at each station, > 0 (the table column ``mass``).
    EI_chordwise, EI_flapwise : sequence of float, shape (s,)
        Bending stiffness [N m^2] in the plane of rotation and out of it, > 0.
    hub_radius : float
        Hub radius r [m], |r| <= 1e4 L (as for :class:`bladestrike.model.beam.Beam`).
    extreme_fibre_chordwise, extreme_fibre_flapwise : sequence of float, shape (s,), optional
        Distance c [m] from the neutral axis to the extreme fibre in each direction, > 0.
    youngs_modulus : float or sequence of float, shape (s,), optional
        Young's modulus E [Pa] of the extreme fibre at each station (one number: the same
        at every station), > 0; with c it defines the bending stress E c u''.

    Every property is linear between stations. The scales L, the blade mass m = int rho dx
    and T = sqrt(m L^3 / EI_ref) must lie in [1e-30, 1e30] (SI), as for a Beam
    (:data:`bladestrike.validation.BEAM_SCALE_RANGE`); EI_ref is the span mean of the
    smaller of the two stiffnesses at the stations.
    """

    length: float
    span: tuple
    rho: tuple
    EI_chordwise: tuple
    EI_flapwise: tuple
    hub_radius: float = 0.0
    extreme_fibre_chordwise: tuple = None
    extreme_fibre_flapwise: tuple = None
    youngs_modulus: tuple = None

    def __post_init__(self):
        L = validation.positive("length", self.length, "m")
        object.__setattr__(self, "length", L)
        object.__setattr__(self, "hub_radius",
                           validation.finite("hub_radius", self.hub_radius))
        object.__setattr__(self, "span", _span(self.span, L))
        count = len(self.span)
        if np.ndim(self.youngs_modulus) == 0 and self.youngs_modulus is not None:
            modulus = validation.positive("youngs_modulus", self.youngs_modulus, "Pa")
            object.__setattr__(self, "youngs_modulus", (modulus,) * count)
        for name in ("rho",) + REQUIRED_COLUMNS[1:] + OPTIONAL_COLUMNS:
            value = getattr(self, name)
            if value is not None or name not in OPTIONAL_COLUMNS:
                object.__setattr__(self, name, _station_values(name, value, count))
        validation.beam_scales(L, self.reference_stiffness, self.mass / L, self.hub_radius,
                               stiffness="EI_chordwise and EI_flapwise", mass="mass")

    def stations(self, name):
        """A station property as a float64 array, shape (s,): ``"span"``, ``"rho"``,
        ``"EI_chordwise"``, ``"EI_flapwise"``, ``"extreme_fibre_chordwise"``,
        ``"extreme_fibre_flapwise"`` or ``"youngs_modulus"``."""
        return np.array(getattr(self, name), dtype=float)

    def bending_stiffness(self, direction):
        """EI [N m^2] at the stations for ``direction`` ("chordwise" or "flapwise"), shape (s,)."""
        validation.choice("direction", direction, validation.DIRECTIONS)
        return self.stations(f"EI_{direction}")

    @property
    def mass(self):
        """Blade mass m = int_0^L rho dx [kg] (exact for rho linear between stations)."""
        x, rho = self.stations("span"), self.stations("rho")
        return float(np.sum(0.5 * np.diff(x) * (rho[1:] + rho[:-1])))

    @property
    def reference_stiffness(self):
        """EI_ref [N m^2]: the span mean (trapezoid over the stations) of the smaller of the
        two bending stiffnesses, the stiffness of the time scale T."""
        x = self.stations("span")
        low = np.minimum(self.stations("EI_chordwise"), self.stations("EI_flapwise"))
        return float(np.sum(0.5 * np.diff(x) * (low[1:] + low[:-1])) / self.length)

    @property
    def time_scale(self):
        """T = sqrt(m L^3 / EI_ref) [s]: the uniform beam's sqrt(rho L^4 / EI), the scale of
        the range checks (hub speed, particle speed); not a frequency of the blade."""
        return math.sqrt(self.mass * self.length**3 / self.reference_stiffness)

    def gamma(self, omega):
        """Dimensionless speed gamma = omega T for a hub speed ``omega`` [rad/s]."""
        return omega * self.time_scale


def _span(values, length):
    # Stations [m]: at least two, finite, from 0, strictly increasing, ending at the length.
    arr = np.asarray(values, dtype=object)
    if arr.ndim != 1 or arr.size < 2:
        raise ValueError(f"span must list at least two stations (root and tip), got "
                         f"{arr.size if arr.ndim == 1 else values!r}")
    x = [validation.finite("span", v) for v in arr.tolist()]
    if x[0] != 0.0:
        raise ValueError(f"span must start at 0 (the root) at row 1, got {x[0]!r}")
    for k in range(1, len(x)):
        if not x[k] > x[k - 1]:
            raise ValueError(f"span must increase from row to row: row {k + 1} ({x[k]!r} m) "
                             f"is not above row {k} ({x[k - 1]!r} m)")
    if not abs(x[-1] - length) <= TIP_TOLERANCE * length:
        raise ValueError(f"span must end at the length L = {length!r} m (the tip), within "
                         f"{TIP_TOLERANCE:g} L: row {len(x)} is at {x[-1]!r} m")
    x[-1] = length
    return tuple(x)


def blade_from_columns(columns, length, hub_radius=0.0):
    """A :class:`Blade` from table columns (a dict of equal-length sequences).

    Parameters
    ----------
    columns : dict
        Exactly one of ``span`` [m] and ``span_fraction`` [-] (0 to 1), then ``mass``
        [kg/m], ``EI_chordwise``, ``EI_flapwise`` [N m^2], optionally
        ``extreme_fibre_chordwise``, ``extreme_fibre_flapwise`` [m] and ``youngs_modulus``
        [Pa] (:data:`TABLE_COLUMNS`).
    length : float
        Blade length L [m]: the last span, or the length that span_fraction scales.
    hub_radius : float
        Hub radius [m].
    """
    unknown = sorted(set(columns) - set(TABLE_COLUMNS))
    if unknown:
        raise ValueError(f"unknown column {unknown[0]}; allowed: {', '.join(TABLE_COLUMNS)}")
    given = [c for c in SPAN_COLUMNS if c in columns]
    if len(given) != 1:
        raise ValueError("exactly one of span [m] and span_fraction [-] is required, got "
                         + (" and ".join(given) if given else "neither"))
    for c in REQUIRED_COLUMNS:
        if c not in columns:
            raise ValueError(f"column {c} is required ({', '.join(REQUIRED_COLUMNS)})")
    length = validation.positive("length", length, "m")
    span = columns[given[0]]
    if given[0] == "span_fraction":
        fraction = _span(span, 1.0)
        span = [f * length for f in fraction]
        span[-1] = length
    return Blade(length=length, span=span, rho=columns["mass"],
                 EI_chordwise=columns["EI_chordwise"], EI_flapwise=columns["EI_flapwise"],
                 hub_radius=hub_radius,
                 **{c: columns.get(c) for c in OPTIONAL_COLUMNS})


def _lines(path, what):
    # The lines of a text file; a file that cannot be read is a ValueError naming it.
    try:
        return path.read_text().splitlines()
    except OSError as exc:
        raise ValueError(f"cannot read {what} {path}: {exc.strerror}") from None


def read_table(path, length, hub_radius=0.0):
    """Read a blade table: a CSV file with a header row naming :data:`TABLE_COLUMNS`.

    Lines starting with ``#`` are comments (a source, units). Errors name the file, the
    column and the data row (1 = the first row after the header).

    Parameters
    ----------
    path : str or Path
    length : float
        Blade length L [m].
    hub_radius : float
        Hub radius [m].
    """
    path = Path(path)
    lines = [line for line in _lines(path, "blade table") if line.strip() and
             not line.lstrip().startswith("#")]
    rows = list(csv.reader(lines, skipinitialspace=True))
    try:
        if not rows:
            raise ValueError("no header row (the column names) found")
        header = [h.strip() for h in rows[0]]
        columns = {h: [] for h in header}
        if len(columns) != len(header):
            raise ValueError("a column is named twice in the header")
        for k, row in enumerate(rows[1:], start=1):
            if len(row) != len(header):
                raise ValueError(f"row {k} has {len(row)} fields, the header {len(header)}")
            for h, v in zip(header, row):
                try:
                    columns[h].append(float(v))
                except ValueError:
                    raise ValueError(f"{h} at row {k} is not a number: {v!r}") from None
        return blade_from_columns(columns, length, hub_radius)
    except ValueError as exc:
        raise ValueError(f"blade table {path}: {exc}") from None


#: ElastoDyn blade-file parameters read (value first, name second on their line) and the
#: columns of its DISTRIBUTED BLADE PROPERTIES table.
_ELASTODYN_PARAMETERS = ("NBlInpSt", "AdjBlMs", "AdjFlSt", "AdjEdSt")
_ELASTODYN_COLUMNS = ("BlFract", "StrcTwst", "BMassDen", "FlpStff", "EdgStff")


def read_elastodyn(path, length, hub_radius=0.0):
    """Read an OpenFAST ElastoDyn blade input file.

    The span is BlFract L; rho = AdjBlMs BMassDen; EI_flapwise = AdjFlSt FlpStff;
    EI_chordwise = AdjEdSt EdgStff (ElastoDyn's edgewise bending is in the plane of
    rotation). The file holds no length: L is ElastoDyn's TipRad - HubRad (61.5 m for the
    NREL 5-MW blade).

    Parameters are those of :func:`read_table` (the hub radius is ElastoDyn's HubRad).

    Warns
    -----
    StructuralTwistWarning
        When StrcTwst is not zero: structural twist couples flap and edge bending, which the
        model does not hold (each direction is solved alone, untwisted).
    """
    path = Path(path)
    lines = _lines(path, "ElastoDyn blade file")
    try:
        blade, twist = _parse_elastodyn(lines, length, hub_radius)
    except ValueError as exc:
        raise ValueError(f"ElastoDyn blade file {path}: {exc}") from None
    if twist:
        warnings.warn(f"{path.name}: structural twist StrcTwst up to {twist:g} deg is not "
                      f"modelled: flap and edge bending are taken uncoupled (untwisted)",
                      StructuralTwistWarning, stacklevel=2)
    return blade


def _parse_elastodyn(lines, length, hub_radius):
    # (Blade, largest |StrcTwst| [deg]) of the lines of an ElastoDyn blade file.
    params = {}
    header = None
    for k, line in enumerate(lines):
        tokens = line.split()
        if len(tokens) >= 2 and tokens[1] in _ELASTODYN_PARAMETERS:
            try:
                params[tokens[1]] = float(tokens[0])
            except ValueError:
                raise ValueError(f"{tokens[1]} is not a number: {tokens[0]!r}") from None
        if "BlFract" in tokens and "BMassDen" in tokens:
            header = k
            break
    for name in _ELASTODYN_PARAMETERS:
        if name not in params:
            raise ValueError(f"{name} not found before the distributed properties table")
    if header is None:
        raise ValueError("no DISTRIBUTED BLADE PROPERTIES table (a header naming BlFract and "
                         "BMassDen) found")
    names = lines[header].split()
    missing = [c for c in _ELASTODYN_COLUMNS if c not in names]
    if missing:
        raise ValueError(f"the properties table has no column {missing[0]}")
    if not (params["NBlInpSt"].is_integer() and params["NBlInpSt"] >= 2):
        raise ValueError(f"NBlInpSt must be an integer >= 2 (the number of stations), got "
                         f"{params['NBlInpSt']!r}")
    count = int(params["NBlInpSt"])
    rows = lines[header + 2:header + 2 + count]      # the line after the header holds units
    table = {c: [] for c in _ELASTODYN_COLUMNS}
    for k, line in enumerate(rows, start=1):
        tokens = line.split()
        try:
            values = [float(t) for t in tokens[:len(names)]]
        except ValueError:
            values = []
        if len(values) != len(names):
            raise ValueError(f"row {k} of the properties table is not {len(names)} numbers "
                             f"({', '.join(names)}): {line.strip()!r}")
        for c in _ELASTODYN_COLUMNS:
            table[c].append(values[names.index(c)])
    if len(rows) != count:
        raise ValueError(f"NBlInpSt = {count} but the properties table has {len(rows)} rows")
    for name in ("AdjBlMs", "AdjFlSt", "AdjEdSt"):
        validation.positive(name, params[name])
    scale = {"BMassDen": params["AdjBlMs"], "FlpStff": params["AdjFlSt"],
             "EdgStff": params["AdjEdSt"]}
    columns = {"span_fraction": table["BlFract"],
               "mass": [scale["BMassDen"] * v for v in table["BMassDen"]],
               "EI_flapwise": [scale["FlpStff"] * v for v in table["FlpStff"]],
               "EI_chordwise": [scale["EdgStff"] * v for v in table["EdgStff"]]}
    twist = max(abs(v) for v in table["StrcTwst"])
    return blade_from_columns(columns, length, hub_radius), twist


#: The blade properties (column names) each section output needs besides EI.
SECTION_PROPERTIES = {"strain": ("extreme_fibre_{}",),
                      "stress": ("extreme_fibre_{}", "youngs_modulus")}


def section_check(beam, direction, kind):
    """Refuse a section output (``kind`` "strain" or "stress") for a beam without the
    properties it needs in ``direction`` (:data:`SECTION_PROPERTIES`)."""
    for name in SECTION_PROPERTIES.get(kind, ()):
        column = name.format(direction)
        if not isinstance(beam, Blade) or getattr(beam, column) is None:
            needs = " and ".join(c.format(direction) for c in SECTION_PROPERTIES[kind])
            raise ValueError(
                f"max_bending_{kind} needs a blade table with {needs} (> 0 at every station; "
                f"{column} is missing; a uniform beam has neither)")
