"""bladestrike: impact analysis of rotating beams struck by a particle.

One folder a layer, data flowing one way (each imports only those above it in this list):

    _version, _jit, validation, atomic
                  the version; the one jit policy; legal values, ranges and defaults of
                  every option; atomic file output
    kernels/      numba only: arrays and scalars in, arrays out
    outputs       the output registry: every column declared once (its kernel row too)
    model/        beam, blade, modes, modal integrals, the rotating solution, impact
                  models, speed profiles
    strikes/      the validated Python API over the kernels: strike, strike_many,
                  sequence_many, profile_strike_many
    scene/        scene files, distributions, seeded sampling, exposure
    campaign/     the campaign driver: rows, Parquet files, runner, Dask, stores
    risk/         statistics, summaries, probabilities, sensitivities, the report
    commands/     the command line, the paper's figures, benchmarks, precompilation

docs/python.md lists every module. The names below are the public API; those of the
campaign, scene and risk layers load on first use, so that ``import bladestrike`` stays
light.
"""

import importlib

from ._version import __version__
from .model.beam import PAPER_BEAM, Beam
from .model.blade import Blade
from .model.rotating import RotatingSolution, rotating_solution
from .strikes.batch import strike_many
from .strikes.free_response import response_series
from .strikes.result import LinearValidityWarning, StrikeResult
from .strikes.sequence import sequence_many
from .strikes.single import strike

#: Public names loaded on first use: name -> module.
_LAZY = {
    "ImpactModel": ".model.impact", "Recontact": ".model.impact",
    "StructuralTwistWarning": ".model.blade", "read_elastodyn": ".model.blade",
    "read_table": ".model.blade",
    "SpeedProfile": ".model.speed_profiles", "spin_up": ".model.speed_profiles",
    "ramp": ".model.speed_profiles",
    "profile_strike_many": ".strikes.changing_speed", "StrikeOptions": ".strikes.options",
    "Scene": ".scene.parsing", "load_scene": ".scene.parsing", "parse_scene": ".scene.parsing",
    "run_campaign": ".campaign.run", "read_campaign": ".campaign.parquet",
    "read_strikes": ".campaign.parquet", "read_probability": ".campaign.evaluations",
    "campaign_summary": ".risk.summary", "campaign_report": ".risk.report",
    "scene_sensitivity": ".risk.sensitivity",
}

__all__ = ["Beam", "Blade", "PAPER_BEAM", "RotatingSolution", "rotating_solution",
           "StrikeResult", "LinearValidityWarning", "strike", "strike_many", "sequence_many",
           "response_series", "__version__", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
