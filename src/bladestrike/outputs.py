"""Every output quantity declared once: name, dtype, unit and meaning.

The command line's JSON, its tables and (later) the Parquet schema all read their
names and units from :data:`COLUMNS`.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Column:
    """Declaration of one output quantity."""

    name: str
    dtype: str
    unit: str
    description: str


COLUMNS = {c.name: c for c in (
    Column("strike_id", "int64", "1", "strike number within the campaign"),
    Column("time", "float64", "s", "strike time t_I"),
    Column("location", "float64", "m", "impact location a from the root"),
    Column("mass", "float64", "kg", "particle mass m"),
    Column("restitution", "float64", "1", "coefficient of restitution e"),
    Column("omega", "float64", "rad/s", "hub angular speed"),
    Column("beam_velocity", "float64", "m/s",
           "impact-point velocity before impact, v_b = omega (r + a) + phi(a) . qdot"),
    Column("particle_velocity", "float64", "m/s", "particle velocity after impact"),
    Column("impulse", "float64", "N s", "impulse magnitude J"),
    Column("energy", "float64", "J", "vibration energy of the beam after impact"),
    Column("max_tip_deflection", "float64", "m",
           "maximum of |tip deflection| over the window [t_I, t_I + window]"),
    Column("time_of_max", "float64", "s", "absolute time of max_tip_deflection"),
    Column("max_root_moment", "float64", "N m",
           "maximum of |root bending moment| over the window"),
    Column("time_of_max_root_moment", "float64", "s", "absolute time of max_root_moment"),
    Column("contact_duration", "float64", "s",
           "duration of the contact phase or force pulse (0 for the rigid impact)"),
    Column("linear_validity_exceeded", "bool", "1",
           "max_tip_deflection exceeds the linear-validity limit ([model].linear_limit "
           "times L, default 10 % of L): the small-deflection model is not valid"),
    Column("contacts", "int64", "1",
           "number of contacts of the realization's particles with the beam (re-contacts "
           "included)"),
    Column("strikes", "int64", "1", "number of strikes in the realization"),
    Column("recontact_truncated", "bool", "1",
           "a particle was dropped while it could still meet the beam: at the rotation "
           "angle [model].recontact_angle after its first impact, or at max_contacts"),
)}

#: Columns of a sequence campaign's per-strike table (``_strikes-part-*.parquet``).
STRIKE_COLUMNS = {c.name: c for c in (
    Column("strike_id", "int64", "1", "realization (row) the strike belongs to"),
    Column("strike", "int64", "1", "strike number within its realization, by arrival"),
    Column("time", "float64", "s", "absolute arrival time of the strike"),
    Column("location", "float64", "m", "impact location a from the root"),
    Column("mass", "float64", "kg", "particle mass m"),
    Column("restitution", "float64", "1", "coefficient of restitution e"),
    Column("beam_velocity", "float64", "m/s", "impact-point velocity at the strike's arrival"),
    Column("impulse", "float64", "N s", "total impulse of the strike's contacts"),
    Column("particle_velocity", "float64", "m/s", "particle velocity after its last contact"),
    Column("contacts", "int64", "1", "number of contacts of the strike's particle"),
)}

#: Keys of ``bladestrike strike --json``, in order (DESIGN.md section 4).
STRIKE_JSON_KEYS = ("frequencies_hz", "beam_velocity", "particle_velocity", "impulse", "energy",
                    "max_tip_deflection", "time_of_max", "max_root_moment")
