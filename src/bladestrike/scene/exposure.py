"""Exposure: how often strikes happen, and what a per-strike probability means per hour.

A scene may give

    [exposure]
    strike_rate = 2.5e-4     # strikes per hour of operation [1/h], > 0
    hours = 1.0e5            # hours of operation considered [h], > 0 (optional)

Strikes are taken to arrive as a Poisson process of rate lambda = strike_rate. If each
strike exceeds a threshold with probability p, independently of the others, the
exceedances are the Poisson process thinned by p (Rényi's thinning theorem), of rate
lambda p: the exceedance frequency [1/h]. Over ``hours`` H the number of exceedances is
Poisson with mean lambda p H, so the probability of at least one is 1 - exp(-lambda p H).
Both are increasing in p, so a confidence interval [p_lo, p_hi] of p maps to one of each.
"""

import math
from dataclasses import dataclass

from .. import validation


@dataclass(frozen=True)
class Exposure:
    """Strike rate [1/h] and, optionally, the hours of operation considered [h]."""

    strike_rate: float
    hours: float = None

    def describe(self):
        return {"strike_rate": self.strike_rate, "hours": self.hours}

    def rates(self, p, low, high):
        """The exceedance frequency per hour and, with ``hours``, the probability of at
        least one exceedance over them, for a per-strike probability ``p`` with the
        interval [``low``, ``high``] (NaN where p's bound is NaN).

        Returns
        -------
        dict
            ``rate_per_hour``, ``rate_ci95_low``, ``rate_ci95_high`` [1/h]; with hours
            also ``probability_over_exposure`` and its ``..._ci95_low``, ``..._ci95_high``.
        """
        out = {"rate_per_hour": self.strike_rate * p, "rate_ci95_low": self.strike_rate * low,
               "rate_ci95_high": self.strike_rate * high}
        if self.hours is not None:
            def at_least_one(q):
                # -expm1(-x) = 1 - exp(-x) without cancellation for small x.
                return -math.expm1(-self.strike_rate * q * self.hours)
            out.update({"probability_over_exposure": at_least_one(p),
                        "probability_over_exposure_ci95_low": at_least_one(low),
                        "probability_over_exposure_ci95_high": at_least_one(high)})
        return out


def parse_exposure(table):
    """Validate a scene's [exposure] table (``strike_rate`` required, ``hours`` optional)."""
    validation.known_keys("[exposure]", table, ("strike_rate", "hours"))
    if "strike_rate" not in table:
        raise ValueError("[exposure].strike_rate is required (strikes per hour, > 0)")
    rate = validation.positive("[exposure].strike_rate", table["strike_rate"], "1/h")
    hours = table.get("hours")
    if hours is not None:
        hours = validation.positive("[exposure].hours", hours, "h")
    return Exposure(rate, hours)
