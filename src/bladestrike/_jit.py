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

The cache's stamp. numba keeps a cached kernel while its own source file is unchanged, but
a kernel's machine code holds the code of every kernel it calls, from other files too: after
an edit of a callee (a ``git pull`` on an editable install) the caller's stale entry still
loads and runs the old callee, or, where an argument's type changed, crashes the process
(a segmentation fault, seen on 2026-12-24 after a tuple of buffers grew by one array). So
every kernel's cache entry is stamped with :data:`SOURCE_DIGEST`, the digest of all the
kernels' sources (the kernels package and this module, the only numba code, as
tests/test_layers.py enforces): an edit of any of them recompiles all of them.
"""

import hashlib
from pathlib import Path

import numba
from numba.core import caching

_OPTIONS = {"nopython": True, "cache": True, "fastmath": False, "nogil": True,
            "error_model": "numpy"}

#: The package's folder.
_PACKAGE = Path(__file__).resolve().parent


def source_digest(package=_PACKAGE):
    """sha256 [hex] of the kernels' sources under ``package`` (the folder of bladestrike):
    kernels/*.py and _jit.py, names and contents."""
    digest = hashlib.sha256()
    for path in [package / "_jit.py", *sorted((package / "kernels").glob("*.py"))]:
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


#: The stamp of every kernel's cache entry (module docstring).
SOURCE_DIGEST = source_digest()


def _stamped(locator):
    # numba's cache locator ``locator`` for bladestrike's own files, with SOURCE_DIGEST as
    # the stamp in place of the file's own hash; other files are left to numba's locators.
    class Stamped(locator):
        @classmethod
        def from_function(cls, py_func, py_file):
            if not Path(py_file).resolve().is_relative_to(_PACKAGE):
                return None
            return super().from_function(py_func, py_file)

        def get_source_stamp(self):
            return SOURCE_DIGEST

    Stamped.__name__ = Stamped.__qualname__ = "Stamped" + locator.__name__
    Stamped.bladestrike = True
    return Stamped


def _install_stamped_locators():
    # In front of numba's own: NUMBA_CACHE_DIR when set, else next to the source, else the
    # user's cache folder where the package's folder is read-only (as numba chooses).
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    if any(getattr(c, "bladestrike", False) for c in impl._locator_classes):
        return
    names = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    impl._locator_classes[:0] = [
        _stamped(getattr(caching, name, None) or getattr(caching, "_" + name))
        for name in names]


_install_stamped_locators()


def kernel(func):
    """Compile ``func`` as a serial nopython kernel with the project policy."""
    return numba.jit(**_OPTIONS)(func)


def inline_kernel(func):
    """Compile a small helper that is inlined into its callers at the Numba IR level.

    Calls between compiled functions pass arrays with reference counting; inlining the
    per-node helpers of the peak search removes that cost from its innermost loop.
    """
    return numba.jit(inline="always", **_OPTIONS)(func)
