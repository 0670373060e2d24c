"""The scene files shipped with bladestrike, found the same way in a source checkout, an
editable install and a wheel.

They are the repository's ``campaigns/`` folder (``bench.toml``, ``birdstrike.toml``,
``paper/fig*.toml``, and the blade tables ``blades/``: the NREL 5-MW blade's ElastoDyn file,
sources in ``blades/README.md``); ``src/bladestrike/scenes`` is a link to it, so the wheel
carries them as package data ``bladestrike/scenes/`` (pyproject.toml) and
importlib.resources finds them there.
"""

from importlib.resources import files
from pathlib import Path


def shipped_scene(*parts):
    """Path of a shipped scene file or folder, e.g. ``shipped_scene("paper")`` or
    ``shipped_scene("bench.toml")``."""
    return Path(files("bladestrike").joinpath("scenes", *parts))
