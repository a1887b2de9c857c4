"""Independent jobs run in parallel, on this machine's cores or on a Ray cluster: the campaign's
runs and the training of several seeds. Each job is one call of a module-level function
(`fn(job, *args)`, picklable), one CPU each; results come back as they finish.

Pointing at a cluster: start Ray on each node (`ray start --head` on one, `ray start --address
HEAD:6379` on the others), install geoskill on every node, and pass `--ray auto` on a node of
the cluster (or `--ray HEAD:6379`). Whatever a job writes to disk must be on a file system every
node shares.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from typing import Any


def _init_worker() -> None:
    """One BLAS/OpenMP thread per worker: the jobs fill the cores, not the threads."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def run_local(fn: Callable[..., Any], jobs: Iterable[Any], workers: int, *args: Any
              ) -> Generator[Any, None, None]:  # fmt: skip
    """`fn(job, *args)` for each job, `workers` at a time in fresh processes (spawned: no forked
    locks of the parent's threads); results as they finish. Closed early, it cancels the jobs
    not yet started and waits for those running."""
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"),
                               initializer=_init_worker)  # fmt: skip
    try:
        futures = [pool.submit(fn, j, *args) for j in jobs]
        for f in as_completed(futures):
            yield f.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_ray(fn: Callable[..., Any], jobs: Iterable[Any], address: str, *args: Any,
            num_cpus: int | None = None) -> Generator[Any, None, None]:  # fmt: skip
    """`fn(job, *args)` for each job, each a Ray task of one CPU on the cluster at `address`
    (`auto`: the one this machine belongs to; `local`: a new one on this machine, of `num_cpus`
    CPUs); results as they finish."""
    import ray

    if address == "local":
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(fn)
        pending = [task.remote(j, *args) for j in jobs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        ray.shutdown()


def run_jobs(fn: Callable[..., Any], jobs: list[Any], *args: Any, workers: int = 2,
             ray_address: str | None = None) -> Generator[Any, None, None]:  # fmt: skip
    """run_ray on `ray_address` if given, else run_local with `workers` processes."""
    if ray_address:
        return run_ray(fn, jobs, ray_address, *args)
    return run_local(fn, jobs, workers, *args)
