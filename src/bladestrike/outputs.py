"""The output registry: every column of a campaign, a strike and the per-strike table,
declared once.

Each :class:`Column` holds its name, dtype, unit and meaning, the row of the kernels'
result array that holds it (:mod:`bladestrike.kernels.layouts`), the peak search it needs,
and whether it is a time that the strike's own time makes absolute. Everything else reads
from here: the columns returned by :func:`bladestrike.strikes.batch.strike_many` and
``sequence_many`` (:func:`kernel_columns`), the outputs a scene may ask for and the searches
they need (:func:`bladestrike.scene.parse_scene`), the Parquet schema, the keys of
``bladestrike strike --json`` (:data:`STRIKE_JSON_KEYS`), the per-strike table, the rows of
a probability run (:data:`PROBABILITY_COLUMNS`), and the column tables of docs/campaigns.md
and docs/risk.md (:func:`markdown_table`, tested equal).
"""

from dataclasses import dataclass

import numpy as np

from .kernels import layouts

#: Peak searches of the strike kernels a column can need: the tip deflection's and the
#: root moment's.
SEARCHES = ("tip", "root")
#: Spanwise searches (:mod:`bladestrike.strikes.spanwise`), run after the strike kernels on the
#: free response: the bending moment, strain and stress over the span's stations, and the
#: root shear force.
SPAN_SEARCHES = ("moment", "strain", "stress", "shear")
#: Columns of the speed at impact, computed only when asked for.
SPEED_COLUMNS = ("omega_at_impact", "tip_before_impact", "tip_stretch")


@dataclass(frozen=True)
class Column:
    """Declaration of one column.

    Attributes
    ----------
    name, dtype, unit, description : str
    input : bool
        A sampled input (every campaign row has it), not a computed output.
    slot : int or None
        Row of the kernels' ``out`` (outputs) or ``per`` (per-strike table) array that holds
        it; None when it is not a kernel row (inputs, and outputs derived from others).
    search : {"tip", "root", "moment", "strain", "stress", "shear"} or None
        The peak search the column needs (:data:`SEARCHES`, :data:`SPAN_SEARCHES`); a scene
        that asks for no column of a search does not run it.
    time : bool
        A time since the strike in the kernel's row, made absolute by adding the strike's
        time [s].
    sequence : bool
        Computed only by the sequence kernel (a campaign row is then a realization).
    strike_json : bool
        A key of ``bladestrike strike --json`` (docs/cli.md), after frequencies_hz.
    """

    name: str
    dtype: str
    unit: str
    description: str
    input: bool = False
    slot: int = None
    search: str = None
    time: bool = False
    sequence: bool = False
    strike_json: bool = False


def _input(name, dtype, unit, description):
    return Column(name, dtype, unit, description, input=True)


def _spanwise(search, name, unit, description):
    # A spanwise maximum max_<name>, its station <name>_location and time_of_max_<name>.
    return (Column(f"max_{name}", "float64", unit, description, search=search),
            Column(f"{name}_location", "float64", "m",
                   f"span station x of max_{name}, from the root", search=search),
            Column(f"time_of_max_{name}", "float64", "s", f"absolute time of max_{name}",
                   search=search))


#: Every column of a campaign's rows, inputs first, in table order.
COLUMNS = {c.name: c for c in (
    _input("strike_id", "int64", "1", "strike number within the campaign"),
    _input("time", "float64", "s", "strike time t_I"),
    _input("location", "float64", "m", "impact location a from the root"),
    _input("mass", "float64", "kg", "particle mass m"),
    _input("restitution", "float64", "1", "coefficient of restitution e"),
    _input("omega", "float64", "rad/s", "hub angular speed"),
    Column("beam_velocity", "float64", "m/s",
           "impact-point velocity before impact, v_b = omega (r + a) + phi(a) . qdot",
           slot=layouts.OUT_BEAM_VELOCITY, strike_json=True),
    Column("particle_velocity", "float64", "m/s", "particle velocity after impact",
           slot=layouts.OUT_PARTICLE_VELOCITY, strike_json=True),
    Column("impulse", "float64", "N s", "impulse magnitude J",
           slot=layouts.OUT_IMPULSE, strike_json=True),
    Column("energy", "float64", "J", "vibration energy of the beam after impact",
           slot=layouts.OUT_ENERGY, strike_json=True),
    Column("max_tip_deflection", "float64", "m",
           "maximum of |tip deflection| over the window [t_I, t_I + window]",
           slot=layouts.OUT_MAX_TIP, search="tip", strike_json=True),
    Column("time_of_max", "float64", "s", "absolute time of max_tip_deflection",
           slot=layouts.OUT_TIME_TIP, search="tip", time=True, strike_json=True),
    Column("max_root_moment", "float64", "N m",
           "maximum of |root bending moment| over the window",
           slot=layouts.OUT_MAX_ROOT, search="root", strike_json=True),
    Column("time_of_max_root_moment", "float64", "s", "absolute time of max_root_moment",
           slot=layouts.OUT_TIME_ROOT, search="root", time=True),
    Column("contact_duration", "float64", "s",
           "duration of the contact phase or force pulse (0 for the rigid impact)",
           slot=layouts.OUT_CONTACT_DURATION),
    Column("linear_validity_exceeded", "bool", "1",
           "max_tip_deflection exceeds the linear-validity limit ([model].linear_limit "
           "times L, default 10 % of L): the small-deflection model is not valid",
           search="tip"),
    Column("omega_at_impact", "float64", "rad/s",
           "hub speed at the strike time, omega(t_I) (a [rotor].omega profile; else omega)"),
    Column("tip_before_impact", "float64", "m",
           "tip deflection at t_I caused by the speed profile alone (the beam at rest in the "
           "rotating frame at t = 0; 0 at a constant speed)"),
    Column("tip_stretch", "float64", "m",
           "axial tip displacement under the centrifugal load at t_I, quasi-static "
           "(bladestrike.model.stretch; needs [beam].EA)"),
    Column("contacts", "int64", "1",
           "number of contacts of the realization's particles with the beam (re-contacts "
           "included)", slot=layouts.OUT_CONTACTS, sequence=True),
    Column("strikes", "int64", "1", "number of strikes in the realization",
           slot=layouts.OUT_STRIKES, sequence=True),
    Column("recontact_truncated", "bool", "1",
           "a particle was dropped while it could still meet the beam: at the rotation "
           "angle [model].recontact_angle after its first impact, or at max_contacts",
           slot=layouts.OUT_TRUNCATED, sequence=True),
    *_spanwise("moment", "bending_moment", "N m",
               "maximum of |EI(x) u''(x, t)| over the span's stations and the free response "
               "in the window (bladestrike.strikes.spanwise)"),
    *_spanwise("strain", "bending_strain", "1",
               "maximum of the extreme-fibre bending strain |c(x) u''(x, t)| over the span's "
               "stations and the free response in the window (a blade with extreme-fibre "
               "distances)"),
    *_spanwise("stress", "bending_stress", "Pa",
               "maximum of the extreme-fibre bending stress |E(x) c(x) u''(x, t)| over the "
               "span's stations and the free response in the window (a blade with "
               "extreme-fibre distances and youngs_modulus)"),
    Column("max_root_shear", "float64", "N",
           "maximum of |root shear force (EI u'')'(0, t)| over the free response in the "
           "window", search="shear"),
    Column("time_of_max_root_shear", "float64", "s", "absolute time of max_root_shear",
           search="shear"),
)}

#: The sampled inputs, in table order.
INPUT_COLUMNS = tuple(c.name for c in COLUMNS.values() if c.input)
#: The outputs a scene may ask for, in table order.
OUTPUT_COLUMNS = tuple(c.name for c in COLUMNS.values() if not c.input)


def _per_strike(name, description, slot=None):
    # A per-strike column: dtype and unit are those of the campaign column of that name.
    base = COLUMNS.get(name)
    dtype, unit = (base.dtype, base.unit) if base else ("int64", "1")
    return Column(name, dtype, unit, description, input=slot is None, slot=slot)


#: Columns of a sequence campaign's per-strike table (``_strikes-part-*.parquet``).
STRIKE_COLUMNS = {c.name: c for c in (
    _per_strike("strike_id", "realization (row) the strike belongs to"),
    _per_strike("strike", "strike number within its realization, by arrival"),
    _per_strike("time", "absolute arrival time of the strike"),
    _per_strike("location", "impact location a from the root"),
    _per_strike("mass", "particle mass m"),
    _per_strike("restitution", "coefficient of restitution e"),
    _per_strike("beam_velocity", "impact-point velocity at the strike's arrival",
                layouts.PER_BEAM_VELOCITY),
    _per_strike("impulse", "total impulse of the strike's contacts", layouts.PER_IMPULSE),
    _per_strike("particle_velocity", "particle velocity after its last contact",
                layouts.PER_PARTICLE_VELOCITY),
    _per_strike("contacts", "number of contacts of the strike's particle",
                layouts.PER_CONTACTS),
)}

#: Columns of the strikes a probability run evaluates (``bladestrike probability --out``,
#: :mod:`bladestrike.campaign.evaluations`), before the event's output column, which is
#: named and declared as in :data:`COLUMNS`. ``z_NAME`` is there for the scene's random
#: inputs only.
PROBABILITY_COLUMNS = {c.name: c for c in (
    Column("strike_id", "int64", "1",
           "evaluation number within the run, in the order the method evaluated the strikes",
           input=True),
    Column("run", "int64", "1",
           "subset: the independent subset-simulation run (0, 1, ...; of a union of K "
           "conditions, replicate r's intersection t is run r (2^K - 1) + t); importance, mc: 0",
           input=True),
    Column("level", "int64", "1",
           "subset: the level (0: the run's standard normal points; j >= 1: Markov-chain "
           "candidates conditional on the threshold of level j - 1); importance: the "
           "cross-entropy stage that drew the points (0 .. m - 1), m for the points of the "
           "estimate (drawn from stage m - 1's density); mc: 0", input=True),
    *(Column(name, COLUMNS[name].dtype, COLUMNS[name].unit, COLUMNS[name].description,
             input=True) for name in INPUT_COLUMNS[1:]),
    *(Column(f"z_{name}", "float64", "1",
             f"standard normal coordinate of {name}: {name} = F^-1(Phi(z_{name})), F its "
             f"distribution", input=True) for name in INPUT_COLUMNS[1:]),
)}

#: Keys of ``bladestrike strike --json``, in order (docs/cli.md).
STRIKE_JSON_KEYS = ("frequencies_hz",) + tuple(c.name for c in COLUMNS.values()
                                               if c.strike_json)


def searches(names):
    """The peak searches (subset of SEARCHES + SPAN_SEARCHES, in that order) that columns
    ``names`` need."""
    wanted = {COLUMNS[c].search for c in names}
    return tuple(s for s in SEARCHES + SPAN_SEARCHES if s in wanted)


def _typed(column, row):
    if column.dtype == "bool":
        return row > 0.0
    if column.dtype == "int64":
        return row.astype(np.int64)
    return row


def kernel_columns(out, time=0.0, registry=COLUMNS):
    """The named columns of a kernel result array.

    Parameters
    ----------
    out : ndarray, shape (R, N)
        Rows written by a kernel (layouts.OUT_* or, with ``registry=STRIKE_COLUMNS``,
        layouts.PER_*); every column whose slot is below R is returned.
    time : float or ndarray, shape (N,)
        Absolute time of each strike [s], added to the columns that are times.
    registry : dict of Column

    Returns
    -------
    dict of ndarray, shape (N,)
    """
    result = {}
    for c in registry.values():
        if c.slot is not None and c.slot < out.shape[0]:
            result[c.name] = time + out[c.slot] if c.time else _typed(c, out[c.slot])
    return result


def markdown_table(registry):
    """The registry as the markdown table of docs/campaigns.md."""
    lines = ["| column | dtype | unit | description |", "|---|---|---|---|"]
    lines += [f"| `{c.name}` | {c.dtype} | {c.unit} | {c.description.replace('|', chr(92) + '|')} |"
              for c in registry.values()]
    return "\n".join(lines)
