"""The impact model of a strike: which one, and its parameters, validated once.

Three models (docs/impact-models.md):

``restitution``
    The paper's rigid impact with a coefficient of restitution (eqs. 10-16). Its results
    depend on the number of modes (docs/impact-models.md).
``contact``
    A contact spring k_c and a dashpot set from e (:mod:`bladestrike.kernels.contact`); converges
    in the number of modes.
``pulse``
    A prescribed soft-body force pulse of impulse m (1 + e) v (:mod:`bladestrike.kernels.pulse`);
    converges in the number of modes.
"""

from dataclasses import dataclass

import numpy as np

from .. import validation
from ..kernels import layouts
from ..validation import BIRD_ASPECT, BIRD_DENSITY, CONTACT_MIN_RESTITUTION

KINDS = validation.IMPACT_MODELS
PULSE_SHAPES = validation.PULSE_SHAPES

#: Kernel codes of the impact models and pulse shapes.
_IMPACT_CODES = {"restitution": layouts.CODE_RESTITUTION, "contact": layouts.CODE_CONTACT,
                 "pulse": layouts.CODE_PULSE}
_PULSE_CODES = {"rect": layouts.PULSE_RECT, "half-sine": layouts.PULSE_HALF_SINE}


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

    @property
    def max_mass_ratio(self):
        """Largest particle mass the model accepts, in beam masses rho L
        (:data:`bladestrike.validation.MAX_MASS_RATIO`)."""
        return validation.CONTACT_MAX_MASS_RATIO if self.kind == "contact" \
            else validation.MAX_MASS_RATIO

    def contact_array(self):
        """The contact parameters as a kernel array (:mod:`bladestrike.kernels.layouts`)."""
        arr = np.empty(layouts.CONTACT_SIZE)
        arr[layouts.CONTACT_STIFFNESS] = self.contact_stiffness
        return arr

    def pulse_array(self):
        """The pulse parameters as a kernel array (:mod:`bladestrike.kernels.layouts`)."""
        arr = np.empty(layouts.PULSE_SIZE)
        arr[layouts.PULSE_SHAPE] = _PULSE_CODES[self.pulse_shape]
        arr[layouts.PULSE_DURATION] = 0.0 if self.pulse_duration is None else self.pulse_duration
        arr[layouts.PULSE_DENSITY] = self.projectile_density
        arr[layouts.PULSE_ASPECT] = self.projectile_aspect
        return arr

    def stage_array(self):
        """The parameters of this kind's strike-batch stage (:mod:`bladestrike.kernels.batch`):
        the contact or pulse array, or an empty array for the restitution model."""
        if self.kind == "contact":
            return self.contact_array()
        if self.kind == "pulse":
            return self.pulse_array()
        return np.empty(0)

    def array(self):
        """The model as the sequence kernel's ``impact`` array: its code, then the contact
        and the pulse fields (:mod:`bladestrike.kernels.layouts`)."""
        arr = np.empty(layouts.IMPACT_SIZE)
        arr[layouts.IMPACT_CODE] = _IMPACT_CODES[self.kind]
        arr[layouts.IMPACT_CONTACT_FIELDS:][:layouts.CONTACT_SIZE] = self.contact_array()
        arr[layouts.IMPACT_PULSE_FIELDS:][:layouts.PULSE_SIZE] = self.pulse_array()
        return arr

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


#: Defaults of :class:`Recontact` (:mod:`bladestrike.validation`).
DEFAULT_RECONTACT_ANGLE = validation.DEFAULT_RECONTACT_ANGLE
DEFAULT_MAX_CONTACTS = validation.DEFAULT_MAX_CONTACTS


@dataclass(frozen=True)
class Recontact:
    """Following the particle after an impact (:mod:`bladestrike.strikes.sequence`).

    Parameters
    ----------
    angle : float
        Rotation angle of the hub [rad], in (0, pi/2], for which the particle is followed
        after its first impact; beyond it the assumption that the particle stays at the
        radius of its impact point no longer holds (default 0.2 rad: a radial drift of 2 %).
    max_contacts : int
        Contacts of one particle followed, in [1, 100000] (default 100).
    """

    angle: float = DEFAULT_RECONTACT_ANGLE
    max_contacts: int = DEFAULT_MAX_CONTACTS

    def __post_init__(self):
        validation.recontact_angle(self.angle)
        validation.max_contacts(self.max_contacts)

    @classmethod
    def of(cls, value):
        """None (off) for False or None, defaults for True, or the Recontact given."""
        if value is None or value is False:
            return None
        if value is True:
            return cls()
        if isinstance(value, cls):
            return value
        raise ValueError(f"recontact must be True, False or a Recontact, got {value!r}")

    @staticmethod
    def array(value):
        """The kernel's ``follow`` array (:mod:`bladestrike.kernels.layouts`) for a Recontact
        or None (off)."""
        arr = np.empty(layouts.FOLLOW_SIZE)
        arr[layouts.FOLLOW_ON] = 0.0 if value is None else 1.0
        arr[layouts.FOLLOW_ANGLE] = DEFAULT_RECONTACT_ANGLE if value is None else value.angle
        arr[layouts.FOLLOW_MAX_CONTACTS] = 1.0 if value is None else value.max_contacts
        return arr
