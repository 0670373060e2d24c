"""The impact model of a strike: which one, and its parameters, validated once.

Three models (README, "Impact models"):

``restitution``
    The paper's rigid impact with a coefficient of restitution (eqs. 10-16). Its results
    depend on the number of modes (DESIGN.md section 2).
``contact``
    A contact spring k_c and a dashpot set from e (:mod:`bladestrike.contact`); converges
    in the number of modes.
``pulse``
    A prescribed soft-body force pulse of impulse m (1 + e) v (:mod:`bladestrike.pulse`);
    converges in the number of modes.
"""

from dataclasses import dataclass

import numpy as np

from . import validation
from .impact import CONTACT_MIN_RESTITUTION
from .pulse import BIRD_ASPECT, BIRD_DENSITY

KINDS = validation.IMPACT_MODELS
PULSE_SHAPES = validation.PULSE_SHAPES


@dataclass(frozen=True)
class ImpactModel:
    """An impact model and its parameters.

    Parameters
    ----------
    kind : {"restitution", "contact", "pulse"}
    contact_stiffness : float
        Contact spring k_c [N/m], > 0 (contact; default 1e5).
    pulse_shape : {"rect", "half-sine"}
        Force pulse shape (pulse; default half-sine).
    pulse_duration : float or None
        Pulse duration [s], > 0; None (default): the projectile's length over the
        approach speed, the projectile a substitute bird of density projectile_density
        and length/diameter projectile_aspect.
    projectile_density : float
        [kg/m^3], > 0 (default 950).
    projectile_aspect : float
        Length over diameter, > 0 (default 2).
    """

    kind: str = "restitution"
    contact_stiffness: float = validation.DEFAULT_CONTACT_STIFFNESS
    pulse_shape: str = validation.DEFAULT_PULSE_SHAPE
    pulse_duration: float = None
    projectile_density: float = BIRD_DENSITY
    projectile_aspect: float = BIRD_ASPECT

    def __post_init__(self):
        validation.choice("impact", self.kind, KINDS)
        validation.positive("contact_stiffness", self.contact_stiffness, "N/m")
        validation.choice("pulse_shape", self.pulse_shape, PULSE_SHAPES)
        if self.pulse_duration is not None:
            validation.positive("pulse_duration", self.pulse_duration, "s")
        validation.positive("projectile_density", self.projectile_density, "kg/m^3")
        validation.positive("projectile_aspect", self.projectile_aspect)

    @classmethod
    def of(cls, value):
        """An ImpactModel from itself or from a model name (with default parameters)."""
        if isinstance(value, cls):
            return value
        return cls(kind=value)

    @property
    def min_restitution(self):
        """Smallest e the model accepts (the contact dashpot cannot give e = 0)."""
        return CONTACT_MIN_RESTITUTION if self.kind == "contact" else 0.0

    def array(self):
        """The parameters as the kernel's ``impact`` argument (see strike_batch)."""
        return np.array([KINDS.index(self.kind), float(self.contact_stiffness),
                         PULSE_SHAPES.index(self.pulse_shape),
                         0.0 if self.pulse_duration is None else float(self.pulse_duration),
                         float(self.projectile_density), float(self.projectile_aspect)])

    def describe(self):
        """The parameters that matter for this kind, as a dict (for metadata and output)."""
        if self.kind == "contact":
            return {"impact": "contact", "contact_stiffness": self.contact_stiffness}
        if self.kind == "pulse":
            return {"impact": "pulse", "pulse_shape": self.pulse_shape,
                    "pulse_duration": self.pulse_duration,
                    "projectile_density": self.projectile_density,
                    "projectile_aspect": self.projectile_aspect}
        return {"impact": "restitution"}
