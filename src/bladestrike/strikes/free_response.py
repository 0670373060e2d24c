"""The free response of a rotating solution as the kernels read it: the output
coefficients, the modal spectrum, the kernels' ``model`` array, and time series of many free
responses (:mod:`bladestrike.kernels.free_response`)."""

import numpy as np

from .. import validation
from ..kernels import layouts
from ..kernels.free_response import evaluate_series, spectrum
from ..model.force_summation import root_static_weights
from ..validation import DEFAULT_DAMPING
from .threads import on_threads


def output_coefficients(solution):
    """Kernel output coefficients, shape (2, n): tip deflection, root moment."""
    return np.ascontiguousarray(np.vstack([solution.tip_coefficients,
                                           solution.root_moment_coefficients]))


def output_statics(solution):
    """Static weights of the kernel outputs, shape (2, n + 1)
    (:func:`bladestrike.kernels.batch.static_shares`): none for the tip deflection, whose
    modes converge fast; for the root moment the force summation's w and the lever arm
    (:func:`bladestrike.model.force_summation.root_static_weights`)."""
    statics = np.zeros((2, solution.n + 1))
    statics[1, :-1] = root_static_weights(solution)
    statics[1, -1] = 1.0
    return statics


def solution_spectrum(solution, damping=DEFAULT_DAMPING):
    """Kernel modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`) of a rotating
    solution; ``damping`` is validated (one ratio or one per mode, in [0, 0.99])."""
    return spectrum(solution.frequencies, validation.damping(damping, solution.n))


def model_array(solution):
    # The kernels' ``model`` array (kernels.layouts).
    model = np.empty(layouts.MODEL_SIZE)
    model[layouts.MODEL_OMEGA] = solution.omega
    model[layouts.MODEL_HUB_RADIUS] = solution.beam.hub_radius
    model[layouts.MODEL_LENGTH] = solution.beam.length
    model[layouts.MODEL_RIGID] = 1.0 if solution.direction == "chordwise" else 0.0
    return model


def response_series(solution, modal, coef, tau, damping=DEFAULT_DAMPING):
    """Linear outputs of many free responses at given times (strikes shared among threads).

    Parameters
    ----------
    solution : RotatingSolution
    modal : ndarray, shape (N, 2, n)
        Modal initial conditions after impact, as returned by
        ``strike_many(..., modal=True)["modal"]``.
    coef : ndarray, shape (p, n)
        Output coefficients, e.g. ``solution.tip_coefficients[None]``,
        ``solution.root_moment_coefficients[None]`` or ``solution.shape_coefficients(x)``.
    tau : array_like, shape (m,)
        Times since impact [s], >= 0.
    damping : float or array_like
        Modal damping ratios (as in :func:`strike_many`).

    Returns
    -------
    ndarray, shape (N, p, m)
    """
    tau = np.ascontiguousarray(tau, dtype=float)
    if tau.ndim != 1 or not np.all(np.isfinite(tau)) or np.any(tau < 0.0):
        raise ValueError("tau must be a 1-d array of finite times since impact >= 0 [s]")
    if tau.size and tau.max() > 0.0:         # as far as a window may reach
        validation.window(float(tau.max()), float(solution.frequencies[-1]), solution.n,
                          "tau")
    modal = np.ascontiguousarray(modal, dtype=float)
    coef = np.array(coef, dtype=float)      # a writable copy: one compiled signature
    out = np.empty((modal.shape[0], coef.shape[0], tau.size))
    on_threads(modal.shape[0], evaluate_series, coef, modal,
                solution_spectrum(solution, damping), tau, out)
    return out
