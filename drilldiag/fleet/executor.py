"""One executor for every fleet run: tasks on a Dask distributed cluster, results as they finish.

``--scheduler tcp://host:port`` connects to a running cluster (its workers must have drilldiag
installed); otherwise a local cluster of ``workers`` processes, one thread each (default: the machine's
cores) is started and stopped around the run. Results come back to this process, which writes every
file itself: the workers need no shared folder with the client.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from drilldiag.errors import ConfigError

#: Worker processes use one BLAS / OpenMP thread each: N single-threaded processes fill N cores.
_SINGLE_THREADED = dict.fromkeys(("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"), "1")


@dataclass(frozen=True)
class ClusterChoice:
    """Where tasks run: a scheduler address, or a local cluster of ``workers`` processes."""

    scheduler: str | None = None
    workers: int | None = None

    def __post_init__(self) -> None:
        if self.scheduler is not None and self.workers is not None:
            raise ConfigError("give either --scheduler or --workers, not both")
        if self.workers is not None and self.workers < 1:
            raise ConfigError(f"--workers must be at least 1, got {self.workers}")

    @property
    def local_workers(self) -> int:
        return self.workers or os.cpu_count() or 1

    def describe(self) -> str:
        if self.scheduler is not None:
            return f"Dask scheduler {self.scheduler}"
        return f"local Dask cluster of {self.local_workers} worker processes"


def _probe(address: str) -> None:
    """Refuse at once a ``tcp://`` scheduler that nothing listens on.

    Dask's client retries a refused connection until its 20 s timeout; a closed port answers a plain
    TCP connect immediately, so a mistyped address is named without the wait. Other schemes (tls://,
    ws://) and a port that does not answer at all are left to the client and its timeout.
    """
    scheme, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme != "tcp" or not host or not port.isdigit():
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=5).close()
    except ConnectionRefusedError:
        raise ConnectionRefusedError("connection refused, nothing listens there") from None
    except OSError:
        return


class FleetExecutor:
    """``with FleetExecutor(choice) as ex: for i, result in ex.map(fn, items): ...``

    ``fn`` must be picklable (a module-level function or a functools.partial of one). A task that raises
    re-raises here when its result is taken; a batch that must go on past failures catches them inside
    ``fn`` (see :func:`drilldiag.fleet.batch.diagnose_entry`).
    """

    def __init__(self, choice: ClusterChoice) -> None:
        self.choice = choice
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> FleetExecutor:
        from dask.distributed import Client, LocalCluster  # heavy: only when a fleet run starts

        try:
            if self.choice.scheduler is not None:
                _probe(self.choice.scheduler)
                self._client = Client(self.choice.scheduler, timeout="20s")
            else:
                self._cluster = LocalCluster(
                    n_workers=self.choice.local_workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    env=_SINGLE_THREADED,
                )
                self._client = Client(self._cluster)
        except (OSError, TimeoutError) as exc:
            self.__exit__(None, None, None)
            raise ConfigError(f"cannot reach the {self.choice.describe()}: {exc}") from None
        return self

    def __exit__(self, *exc_info: object) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """(index into ``items``, fn(item)) for every item, in the order the tasks finish."""
        from dask.distributed import as_completed

        if not items:
            return
        futures = self._client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            yield index[future.key], future.result()
            future.release()
