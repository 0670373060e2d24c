"""The one place that decides how bladestrike compiles its kernels.

Every kernel is decorated with :func:`kernel` or, for small helpers inlined into their
callers, :func:`inline_kernel`. Both compile in nopython mode, release the GIL and cache the
machine code on disk, so only the first call on a machine pays for compilation. No kernel
uses numba's parallel back end: its parfor wrappers cost seconds of compilation each, so
the Python layer runs serial kernels over ranges of strikes on threads instead.
``fastmath`` stays off on purpose: NaN and inf must survive to be detected, and
the peak search relies on IEEE rounding to bound its own error. Division follows numpy's
error model: a division by zero gives inf or NaN, which the callers detect as they detect
any other, instead of raising; the raise paths of Python's model would also keep numba's
pruning of reference counts from removing the increfs of the helpers called per strike
(measured with perf: a quarter of a strike's time before).
"""

import numba

_OPTIONS = {"nopython": True, "cache": True, "fastmath": False, "nogil": True,
            "error_model": "numpy"}


def kernel(func):
    """Compile ``func`` as a serial nopython kernel with the project policy."""
    return numba.jit(**_OPTIONS)(func)


def inline_kernel(func):
    """Compile a small helper that is inlined into its callers at the Numba IR level.

    Calls between compiled functions pass arrays with reference counting; inlining the
    per-node helpers of the peak search removes that cost from its innermost loop.
    """
    return numba.jit(inline="always", **_OPTIONS)(func)

