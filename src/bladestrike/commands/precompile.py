"""Compile the kernels ahead of time into numba's on-disk cache.

Every kernel compiles on its first call and is cached on disk (``cache=True``, in
NUMBA_CACHE_DIR or numba's default location beside the package), so a scene compiles only
what it uses. For a cluster image or a CI machine, :func:`compile_kernels` (the command
``bladestrike compile``) runs each entry point once on a small problem, with the argument
types that strikes, campaigns and the figures use, so that later processes load every
kernel from the cache. The cache is tied to the CPU model and the numba version: build it
on the machine kind that will use it.
"""

import time
import warnings

import numpy as np

from ..model.beam import PAPER_BEAM
from ..model.rotating import rotating_solution
from ..validation import IMPACT_MODELS

#: What can be compiled: each impact model's strike batch, the sequence kernel (with the
#: impact models that it follows), the time histories of a strike, the spanwise
#: outputs' station search, and the column sweeps of summary and report.
PARTS = IMPACT_MODELS + ("sequence", "series", "spanwise", "summary")


def _strike(model):
    from ..strikes.batch import strike_many
    from ..strikes.location_table import MIN_STRIKES
    from ..strikes.single import strike

    sol = rotating_solution(PAPER_BEAM, 3, 5.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = strike(sol, 4.0, 0.1, 0.5, window=0.1, impact=model)
        if model == "restitution":
            # A campaign's chunk: its maxima come from a location table, whose kernels
            # compile with the first such batch.
            strike_many(sol, np.linspace(0.0, sol.beam.length, MIN_STRIKES), 0.1, 0.5,
                        window=0.1)
    return r


def _sequence():
    from ..strikes.sequence import sequence_many

    sol = rotating_solution(PAPER_BEAM, 3, 5.0)
    # e = 0 makes the restitution model's particle stick (the sticking phase).
    for model, e in (("restitution", [0.0, 0.5]), ("contact", [0.2, 0.5])):
        sequence_many(sol, [0, 2], [0.0, 0.01], 4.0, 0.1, e, window=0.05, recontact=True,
                      impact=model, contact_times=1, final_state=True)
    sequence_many(sol, [0, 1], 0.0, 4.0, 0.1, 0.5, window=0.05, recontact=False,
                  impact="pulse")


def _series():
    from ..strikes.free_response import response_series

    for model in IMPACT_MODELS:
        r = _strike(model)
        r.tip_deflection(np.array([r.time, r.time + 0.05]))
        r.shape(np.array([0.5, 1.0]), r.time + 0.01)
    sol = rotating_solution(PAPER_BEAM, 3, 5.0)
    response_series(sol, np.zeros((1, 2, 3)), sol.tip_coefficients[None], np.array([0.0]))


def _spanwise():
    from ..strikes.batch import strike_many

    strike_many(rotating_solution(PAPER_BEAM, 3, 5.0), 4.0, 0.1, 0.5, window=0.1,
                peaks=("moment",))


def _summary():
    import pandas as pd

    from ..risk.scan import FrameSource, ScanSpec, scan

    x = np.linspace(0.0, 1.0, 100)
    scan(FrameSource(pd.DataFrame({"strike_id": np.arange(x.size), "a": x})),
         ScanSpec(kinds={"a": "f"}, thresholds={"a": (0.5,)}, quantiles=(0.5,),
                  curve_ranks=lambda n: np.arange(n), plotted=("a",)))


def compile_kernels(parts=PARTS, progress=None):
    """Compile (or load from the cache) the kernels of ``parts``.

    Parameters
    ----------
    parts : sequence of str
        Entries of :data:`PARTS`.
    progress : callable, optional
        Called with (part, seconds) after each part.

    Returns
    -------
    dict
        Seconds per part [s].
    """
    from ..validation import choice

    for part in parts:
        choice("parts", part, PARTS)
    times = {}
    for part in parts:
        start = time.perf_counter()
        if part == "sequence":
            _sequence()
        elif part == "series":
            _series()
        elif part == "spanwise":
            _spanwise()
        elif part == "summary":
            _summary()
        else:
            _strike(part)
        times[part] = time.perf_counter() - start
        if progress is not None:
            progress(part, times[part])
    return times
