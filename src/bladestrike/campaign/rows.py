"""A campaign's rows: the seeded strikes of rows start .. stop - 1 and their outputs.

A row is a strike, or for a sequence scene (:attr:`bladestrike.scene.Scene.sequence`) a
realization: its strikes (one at the row's time, or a flock drawn by
:func:`bladestrike.scene.sampling.draw_flock`) go through the sequence kernel, and a scene with
``strike_table`` also gets the per-strike columns. The rows depend only on the scene, the
seed and their indices (:mod:`bladestrike.scene.sampling`), so chunking, threads, resume and
Dask give the same rows.
"""

import numpy as np

from ..model.rotating import rotating_solution
from ..outputs import COLUMNS, INPUT_COLUMNS, SPEED_COLUMNS, STRIKE_COLUMNS
from ..scene.sampling import draw, draw_flock
from ..strikes.batch import strike_many
from ..strikes.changing_speed import profile_strike_many, speed_columns
from ..strikes.sequence import sequence_many


def _solution(scene, omega):
    return rotating_solution(scene.beam, scene.model.modes, float(omega), scene.model.direction)


def _speed_groups(omega):
    # (speed, row selection) per distinct rotor speed.
    if not omega.size:
        return []
    if np.all(omega == omega[0]):
        return [(omega[0], slice(None))]
    speeds, inverse = np.unique(omega, return_inverse=True)
    return [(w, np.flatnonzero(inverse == g)) for g, w in enumerate(speeds)]


def draw_rows(scene, seed, start, stop):
    """The sampled parameters of rows ``start .. stop - 1`` (:func:`bladestrike.scene.sampling.draw`
    with the scene's distributions and sampler): what :func:`compute_rows` starts from."""
    return draw(scene.distributions, seed, start, stop, scene.sampler)


def compute_rows(scene, seed, start, stop, drawn=None):
    """Columns (dict of arrays) of rows ``start .. stop - 1``: inputs and requested outputs.

    A row is a strike, or for a sequence scene (:attr:`Scene.sequence`) a realization; a
    scene with ``strike_table`` also gets the key ``"_strikes"``: the per-strike columns
    of :data:`bladestrike.outputs.STRIKE_COLUMNS`. ``drawn``: the rows' parameters from
    :func:`draw_rows`, if already drawn (a campaign draws the next chunk's while it
    computes this one's).
    """
    _check_resolved(scene)
    p = draw_rows(scene, seed, start, stop) if drawn is None else dict(drawn)
    if scene.profile is not None:
        p["omega"] = scene.profile.speed(p["time"])[0]
    n = stop - start
    cols = {"strike_id": np.arange(start, stop, dtype=np.int64)}
    cols.update({k: p[k] for k in INPUT_COLUMNS[1:]})
    out = {c: np.empty(n, dtype=COLUMNS[c].dtype) for c in scene.columns}
    if scene.sequence:
        _sequence_rows(scene, seed, start, stop, p, cols, out)
        return cols
    _strike_rows(scene, p, out)
    cols.update(out)
    return cols


def outputs_at(scene, inputs):
    """The requested outputs of rows with the given inputs, for a scene without a flock.

    Parameters
    ----------
    scene : Scene
    inputs : dict of ndarray
        One array per name of :data:`bladestrike.scene.sampling.PARAMETERS`, all of one length.

    Returns
    -------
    dict of ndarray
        One array per column of ``scene.columns``.
    """
    if scene.flock is not None:
        raise ValueError("scene: a [flock] draws a random number of strikes per row, which "
                         "has no fixed set of inputs; remove [flock]")
    _check_resolved(scene)
    n = inputs["location"].size
    out = {c: np.empty(n, dtype=COLUMNS[c].dtype) for c in scene.columns}
    if scene.sequence:
        _sequence_rows(scene, None, 0, n, inputs, {}, out)
    else:
        _strike_rows(scene, inputs, out)
    return out


def _check_resolved(scene):
    if scene.model.auto_modes:
        raise ValueError('the scene\'s [model].modes = "auto" is not resolved yet: pass it '
                         "through bladestrike.campaign.mode_count.resolve_modes first")


def _strike_rows(scene, p, out):
    # Single strikes, per rotor speed (or all together under a speed profile), into the
    # output arrays ``out``.
    extra = [c for c in scene.columns if c in SPEED_COLUMNS]
    if scene.profile is not None:
        r = profile_strike_many(scene.beam, scene.model.modes, scene.profile, p["location"],
                                p["mass"], p["restitution"], scene.particle_velocity,
                                time=p["time"], direction=scene.model.direction,
                                window=scene.window, peaks=scene.peaks, columns=extra,
                                options=scene.model)
        for c in scene.columns:
            out[c][:] = r[c]
        return
    for omega, idx in _speed_groups(p["omega"]):
        r = strike_many(_solution(scene, omega), p["location"][idx], p["mass"][idx],
                        p["restitution"][idx], scene.particle_velocity, time=p["time"][idx],
                        window=scene.window, peaks=scene.peaks, options=scene.model)
        r.update(speed_columns(scene.beam, extra, np.full(r["impulse"].size, omega), 0.0))
        for c in scene.columns:
            out[c][idx] = r[c]


def _sequence_rows(scene, seed, start, stop, p, cols, out):
    # Realizations: their strikes (one at the realization's time, or a flock), the
    # sequence kernel per rotor speed, and the per-strike table when asked for.
    n = stop - start
    if scene.flock is None:
        starts = np.arange(n + 1, dtype=np.int64)
        strikes = {"arrival": np.zeros(n), "location": p["location"], "mass": p["mass"],
                   "restitution": p["restitution"]}
    else:
        starts, strikes = draw_flock(scene.flock, scene.distributions, seed, start, stop,
                                     scene.sampler)
    counts = np.diff(starts)
    if scene.flock is not None:
        # A row's location, mass and restitution are its first strike's (NaN without one).
        struck = counts > 0
        for k in ("location", "mass", "restitution"):
            cols[k] = np.full(n, np.nan)
            cols[k][struck] = strikes[k][starts[:-1][struck]]
    owner = np.repeat(np.arange(n), counts)
    per = {c.name: np.empty(starts[-1], dtype=c.dtype) for c in STRIKE_COLUMNS.values()
           if c.slot is not None}
    for omega, idx in _speed_groups(p["omega"]):
        rows = np.arange(n)[idx]
        sel = np.flatnonzero(np.isin(owner, rows)) if not isinstance(idx, slice) \
            else slice(None)
        sub = np.concatenate([[0], np.cumsum(counts[rows])]).astype(np.int64)
        r = sequence_many(_solution(scene, omega), sub, strikes["arrival"][sel],
                          strikes["location"][sel], strikes["mass"][sel],
                          strikes["restitution"][sel], scene.particle_velocity,
                          time=p["time"][idx], window=scene.window, peaks=scene.peaks,
                          options=scene.model)
        for c in scene.columns:
            out[c][idx] = r[c]
        for k, v in r["per_strike"].items():
            per[k][sel] = v
    cols.update(out)
    if scene.strike_table:
        cols["_strikes"] = {
            "strike_id": (owner + start).astype(np.int64),
            "strike": np.arange(starts[-1], dtype=np.int64) - starts[owner],
            "time": p["time"][owner] + strikes["arrival"],
            "location": strikes["location"], "mass": strikes["mass"],
            "restitution": strikes["restitution"], **per}
