"""A converged number of modes, chosen by doubling (``modes = "auto"``).

The test. The outputs are computed at n = AUTO_MODES[0], 2 n, 4 n, ... (at most
AUTO_MODES[-1]); the count chosen is the first n whose outputs differ from those at 2 n by
at most ``tolerance`` of their scale,

    change(n) = max over outputs c of  max_i |y_ci(n) - y_ci(2 n)| / max_i |y_ci(2 n)|,

the maximum over the strikes i evaluated (a pilot sample of a campaign, or one strike).
Relative to the largest value of each output, so that a strike whose output is nearly 0
does not decide. change(n) estimates the error of n modes; where the changes fall at
least geometrically, by a factor rho < 1 a doubling, it bounds it up to 1 / (1 - rho): the
record keeps every change, so that rho can be read. The rigid restitution impact does not
converge in n (its root moment grows with the modes, docs/impact-models.md) and is refused.
"""

import math

import numpy as np

from .. import validation

#: The value of ``modes`` that asks for a converged count.
AUTO = "auto"
#: The ladder of mode counts tried: each doubles the one before.
AUTO_MODES = (10, 20, 40, 80, 160)
#: Default relative tolerance of ``modes = "auto"``.
DEFAULT_MODE_TOLERANCE = 1e-3
#: The largest tolerance accepted: above it a doubling test says little.
MAX_MODE_TOLERANCE = 0.1


def mode_tolerance(value, name="mode_tolerance"):
    """Return the tolerance of ``modes = "auto"`` as a float in (0, MAX_MODE_TOLERANCE]."""
    try:
        value = validation.in_range(name, value, 0.0, MAX_MODE_TOLERANCE)
        if value > 0.0:
            return value
    except ValueError:
        pass
    raise ValueError(f"{name} must be a number in (0, {MAX_MODE_TOLERANCE:g}], got {value!r}")


def refuse_rigid(impact_kind, name="modes"):
    """Refuse ``modes = "auto"`` for the rigid restitution impact, whose results do not
    converge in the number of modes."""
    if impact_kind == "restitution":
        raise ValueError(
            f'{name} = "auto" needs an impact model whose results converge in the number of '
            f'modes; the rigid restitution impact\'s do not (its root moment grows with n: '
            f'docs/impact-models.md). Use impact = "pulse" (soft bodies) or "contact" (hard '
            f"particles), or give a number of modes")


def _change(low, high):
    # change(n) of the module docstring between the outputs at n (low) and 2 n (high).
    worst = 0.0
    for name, values in high.items():
        scale = float(np.max(np.abs(values)))
        diff = float(np.max(np.abs(np.asarray(low[name]) - values)))
        if scale > 0.0:
            worst = max(worst, diff / scale)
        elif diff > 0.0:
            worst = math.inf
    return worst


def converged_modes(evaluate, tolerance):
    """The smallest n of the ladder at which ``evaluate``'s outputs have converged.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(n)`` -> dict of float arrays (the outputs of the same strikes at n modes).
    tolerance : float
        Relative tolerance (:func:`mode_tolerance`).

    Returns
    -------
    n : int
        The count chosen.
    record : dict
        ``tolerance``, ``chosen``, ``changes`` ({str(n): change(n)} for every n tried, each
        against 2 n) and ``reached`` (change(chosen)).

    Raises
    ------
    ValueError
        When no count of the ladder converges; the message gives the changes.
    """
    changes = {}
    high = evaluate(AUTO_MODES[0])
    for n, twice in zip(AUTO_MODES[:-1], AUTO_MODES[1:]):
        low, high = high, evaluate(twice)
        changes[str(n)] = _change(low, high)
        if changes[str(n)] <= tolerance:
            return n, {"tolerance": tolerance, "chosen": n, "changes": changes,
                       "reached": changes[str(n)]}
    steps = ", ".join(f"{n} -> {2 * int(n)}: {c:.3g}" for n, c in changes.items())
    raise ValueError(
        f'modes = "auto": the outputs did not converge to mode_tolerance = {tolerance:g} '
        f"by {AUTO_MODES[-1]} modes (relative changes {steps}); raise mode_tolerance, or give "
        f"a number of modes")
