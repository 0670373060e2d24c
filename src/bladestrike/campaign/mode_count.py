"""A scene's converged mode count: ``[model] modes = "auto"``.

The pilot is the campaign's own first PILOT_ROWS rows (drawn from the scene's seed, so the
count depends on the scene alone, not on a run's ``--seed`` or ``--strikes``), computed at
each count of the ladder of :mod:`bladestrike.strikes.mode_count` until the requested
outputs converge to ``[model].mode_tolerance``. The outputs compared are the requested
float columns that vary continuously with a strike: every one but the times of maxima and
the span stations (which jump between peaks and stations). A resolved scene carries its
record (:attr:`bladestrike.scene.Scene.mode_record`), which the Parquet metadata keeps.
"""

import json
import threading
from dataclasses import replace

from ..outputs import COLUMNS
from ..strikes.mode_count import converged_modes
from .rows import compute_rows

#: Rows of the pilot sample.
PILOT_ROWS = 32

#: The counts chosen in this process, per (scene digest, base directory).
_chosen = {}
_lock = threading.Lock()


def compared_columns(scene):
    """The requested columns whose convergence decides the count (module docstring)."""
    return tuple(c for c in scene.columns
                 if COLUMNS[c].dtype == "float64" and COLUMNS[c].unit != "s"
                 and not c.endswith("_location"))


def with_modes(scene, n, record=None):
    """``scene`` with ``n`` modes (its damping ratio for each) and the record of the choice."""
    model = replace(scene.model, modes=n, damping=tuple(scene.model.damping[:1] * n))
    return replace(scene, model=model, mode_record=record)


def _resolved(scene):
    # The pilot's choice (module docstring).
    record_rows = min(PILOT_ROWS, scene.count)
    columns = compared_columns(scene)

    def evaluate(n):
        rows = compute_rows(with_modes(scene, n), scene.seed, 0, record_rows)
        return {c: rows[c] for c in columns}

    n, record = converged_modes(evaluate, scene.model.mode_tolerance)
    return with_modes(scene, n, {**record, "pilot_rows": record_rows,
                                 "columns": list(columns)})


def resolve_modes(scene, record=None):
    """The scene with its mode count: itself unless ``modes = "auto"``, which is chosen once
    per process (cached) or taken from ``record`` (a JSON text of a resolved scene's
    :attr:`~bladestrike.scene.Scene.mode_record`, as a Dask worker gets it)."""
    if not scene.model.auto_modes:
        return scene
    if record is not None:
        record = json.loads(record)
        return with_modes(scene, int(record["chosen"]), record)
    key = (scene.digest, scene.base)
    with _lock:
        if key not in _chosen:
            _chosen[key] = _resolved(scene).mode_record
        record = _chosen[key]
    return with_modes(scene, int(record["chosen"]), record)
