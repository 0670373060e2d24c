"""Scenes: what a campaign asks for, read from TOML, and the seeded strikes it draws.

    parsing        Scene and Model: a scene file's validation (beam, model, rotor, window,
                   strikes, flock, outputs, exposure)
    distributions  the distributions of the strike parameters: one class each, one table
    sampling       seeded, block-reproducible streams; random, Sobol' and LHS samplers;
                   flocks
    exposure       strike rate and hours: exceedance frequencies per hour and over hours
    shipped        the scene files that ship with the package
"""

from .parsing import Model, Scene, load_beam, load_scene, parse_scene

__all__ = ["Scene", "Model", "load_scene", "load_beam", "parse_scene"]
