"""The threads of a strike batch: serial kernels over ranges of strikes on a kept pool.

The kernels release the GIL, so ranges of strikes run on numba's number of threads; each
strike is computed alone, so the values do not depend on the threads or the ranges.
"""

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numba

from ..kernels.batch import STRIKES_PER_BLOCK

#: Ranges of strikes per thread of a batch: enough to even out the strikes' unequal costs.
_RANGES_PER_THREAD = 8


#: Thread pools of on_threads, by their number of workers (a forked child starts its own:
#: the parent's workers do not exist there).
_pools = {}


_pools_lock = threading.Lock()


if hasattr(os, "register_at_fork"):      # not on Windows, which does not fork
    os.register_at_fork(after_in_child=_pools.clear)


def on_threads(count, kernel, *args):
    """Run ``kernel(lo, hi, *args)`` over the strikes 0 .. count - 1, in ranges on numba's
    number of threads (the kernels release the GIL). Each strike is computed alone, so
    the values do not depend on the threads or the ranges. ``kernel`` may be a Python
    function that calls kernels; it must not call on_threads itself."""
    threads = min(numba.get_num_threads(), -(-count // STRIKES_PER_BLOCK))
    if threads <= 1:
        kernel(0, count, *args)
        return
    step = max(STRIKES_PER_BLOCK, -(-count // (_RANGES_PER_THREAD * threads)))
    pool = _pool(threads)
    for done in [pool.submit(kernel, lo, min(count, lo + step), *args)
                 for lo in range(0, count, step)]:
        done.result()


def _pool(threads):
    # The process's thread pool of ``threads`` workers, started on first use and kept:
    # starting threads for every call cost more than a small batch's strikes.
    with _pools_lock:
        pool = _pools.get(threads)
        if pool is None:
            pool = _pools[threads] = ThreadPoolExecutor(max_workers=threads,
                                                       thread_name_prefix="bladestrike")
        return pool
