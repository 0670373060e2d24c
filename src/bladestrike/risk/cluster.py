"""Campaign scans on a Dask cluster (``summary --scheduler``, ``report --scheduler``).

The passes of :func:`bladestrike.risk.scan.scan` run as tasks, each over a group of the
campaign's chunk files (four groups a worker), which the workers read themselves: a shared
path or a URL of a file system pyarrow opens (:mod:`bladestrike.campaign.store`). A task
returns its sums (per column: 2^20 counts, the largest values, per-batch moments), and the
client merges them in file order: the numbers are those of a scan in one process, bit for
bit (tests/test_scan.py).
"""

import contextlib

#: Groups of files per worker: tasks small enough to spread, few enough to merge cheaply.
GROUPS_PER_WORKER = 4


class _ClientMap:
    # ``map`` over a Dask client: the results in the order of the parts.
    def __init__(self, client, groups):
        self.client, self.groups = client, groups

    def __call__(self, function, parts):
        return self.client.gather(self.client.map(function, list(parts), pure=False))


@contextlib.contextmanager
def mapper_for(scheduler):
    """The ``mapper`` of :func:`bladestrike.risk.scan.scan` for a scheduler address
    (``local``, ``local:N`` or ``tcp://host:port``, as ``run --scheduler`` takes), or the
    built-in :func:`map` for None; the client (and a local cluster) close on exit."""
    if scheduler is None:
        yield map
        return
    from ..campaign.distributed import connect

    client, cluster = connect(scheduler)
    try:
        workers = max(1, len(client.scheduler_info()["workers"]))
        yield _ClientMap(client, GROUPS_PER_WORKER * workers)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
