"""How strikes are computed, apart from the strikes themselves: one validated object.

:class:`StrikeOptions` groups the peak tolerance, the linear-validity limit, the impact model,
the modal damping, re-contact and the changing-speed step tolerance. The strike APIs take
it as ``options=`` (a scene's :class:`~bladestrike.scene.parsing.Model` is one) or build it
from their keywords (:meth:`StrikeOptions.merged`), and hand it on as one object.
"""

from dataclasses import dataclass, fields, replace

import numpy as np

from .. import validation
from ..model.impact import ImpactModel, Recontact


@dataclass(frozen=True)
class StrikeOptions:
    """The options of a strike computation, validated when built.

    Attributes
    ----------
    peak_rtol : float
        Relative tolerance of the maxima, in
        :data:`bladestrike.validation.PEAK_RTOL_RANGE` (default 1e-6).
    linear_limit : float
        Linear-validity limit as a fraction of L, in (0, 1] (default 0.1).
    impact : ImpactModel
        The impact model (a name is taken as its defaults; default the rigid impact).
    damping : float or tuple of float
        Modal damping ratio of every rotating mode, or one per mode, in [0, 0.99]
        (default 0); checked against the mode count where it is used
        (:meth:`damping_ratios`).
    recontact : Recontact or None
        Follow the particle after its impacts (True: the defaults), or not (None, False).
    step_tol : float
        Relative step tolerance of the changing-speed integrator (default 1e-5).
    """

    peak_rtol: float = validation.DEFAULT_PEAK_RTOL
    linear_limit: float = validation.DEFAULT_LINEAR_LIMIT
    impact: ImpactModel = ImpactModel()
    damping: object = validation.DEFAULT_DAMPING
    recontact: Recontact = None
    step_tol: float = validation.DEFAULT_STEP_TOL

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "peak_rtol", validation.peak_rtol(self.peak_rtol))
        set_(self, "linear_limit", validation.linear_limit(self.linear_limit))
        set_(self, "impact", ImpactModel.of(self.impact))
        damping = self.damping.tolist() if isinstance(self.damping, np.ndarray) \
            else self.damping
        set_(self, "damping", tuple(damping) if isinstance(damping, list) else damping)
        set_(self, "recontact", Recontact.of(self.recontact))
        set_(self, "step_tol", validation.step_tol(self.step_tol))

    def damping_ratios(self, n):
        """The damping ratios of ``n`` modes, shape (n,) (validated)."""
        return validation.damping(self.damping, n)

    @classmethod
    def merged(cls, options=None, **given):
        """``options`` (default: every option's default) with the options ``given`` that are
        not None put in."""
        base = cls() if options is None else options
        if not isinstance(base, StrikeOptions):
            raise ValueError(f"options must be a StrikeOptions, got {type(base).__name__}")
        names = {f.name for f in fields(StrikeOptions)}
        unknown = set(given) - names
        if unknown:
            raise ValueError(f"unknown strike options {sorted(unknown)}; the options are "
                             f"{sorted(names)}")
        given = {k: v for k, v in given.items() if v is not None}
        return replace(base, **given) if given else base
