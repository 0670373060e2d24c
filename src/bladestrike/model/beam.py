"""The beam: a uniform cantilever clamped to a rigid hub.

:class:`Beam` is frozen and validated on construction; it is the key under which the
modal quadratures are cached. ``PAPER_BEAM`` is Table 1 of the reference paper
(Yoo & co-authors, "Impact analysis of a rotating beam due to particle mass
collision", J. Sound Vib., 2007).
"""

import math
from dataclasses import dataclass

from .. import validation


@dataclass(frozen=True)
class Beam:
    """A uniform Euler-Bernoulli cantilever on a rotating hub.

    Parameters
    ----------
    length : float
        Beam length L [m], > 0.
    E : float
        Young's modulus [Pa], > 0.
    I : float
        Area moment of the cross-section about the bending axis [m^4], > 0.
    rho : float
        Mass per unit length [kg/m], > 0.
    hub_radius : float
        Hub radius r [m], |r| <= 1e4 L. A negative value puts the root inside the axis;
        the rotating solution refuses speeds at which that makes the beam unstable.
    EA : float, optional
        Axial stiffness [N], > 0: needed only by the axial tip stretch
        (:func:`bladestrike.model.stretch.tip_stretch`); None (the default) leaves it unknown.

    The scales L, rho L and T = sqrt(rho L^4 / EI) must each lie in [1e-30, 1e30] (SI),
    so that the model's arithmetic stays in the floating-point range
    (:data:`bladestrike.validation.BEAM_SCALE_RANGE`).
    """

    length: float = 5.0
    E: float = 7.0e10
    I: float = 1.333e-8
    rho: float = 1.2
    hub_radius: float = 0.0
    EA: float = None

    def __post_init__(self):
        object.__setattr__(self, "length", validation.positive("length", self.length, "m"))
        object.__setattr__(self, "E", validation.positive("E", self.E, "Pa"))
        object.__setattr__(self, "I", validation.positive("I", self.I, "m^4"))
        object.__setattr__(self, "rho", validation.positive("rho", self.rho, "kg/m"))
        object.__setattr__(self, "hub_radius", validation.finite("hub_radius", self.hub_radius))
        validation.beam_scales(self.length, self.E * self.I, self.rho, self.hub_radius)
        if self.EA is not None:
            object.__setattr__(self, "EA", validation.positive("EA", self.EA, "N"))

    @property
    def EI(self):
        """Bending stiffness EI [N m^2]."""
        return self.E * self.I

    @property
    def mass(self):
        """Beam mass rho L [kg]."""
        return self.rho * self.length

    @property
    def time_scale(self):
        """T = sqrt(rho L^4 / EI) [s]; natural frequencies scale as 1/T."""
        return math.sqrt(self.rho * self.length**4 / self.EI)

    def gamma(self, omega):
        """Dimensionless speed gamma = omega T for a hub speed ``omega`` [rad/s]."""
        return omega * self.time_scale


#: Table 1 of the reference paper: L = 5 m, I = 1.333e-8 m^4, rho = 1.2 kg/m, E = 7e10 Pa, r = 0.
PAPER_BEAM = Beam()
