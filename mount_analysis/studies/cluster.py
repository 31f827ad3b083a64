"""
Run a tolerance study on a dask cluster (optional: ``pip install mount_analysis[dask]``).

The study is split into batched chunks; each chunk is one task that calls
:func:`mount_analysis.studies.tolerance.evaluate_chunk` on a worker. Samples depend only on the
seed and their index (see :mod:`mount_analysis.studies.tolerance`), so the statistics equal those
of the in-process run whatever the chunk size, the scheduler or the order in which chunks finish.
The workers of a remote cluster need mount_analysis (and numpy, scipy) installed; the study
plan is sent to them once (scattered), each task returns the per-design results of its chunk.

"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Iterator

from mount_analysis.studies.results import DesignResults
from mount_analysis.studies.tolerance import DEFAULT_CHUNK_SIZE, evaluate_chunk
from mount_analysis.studies.tolerance import progress_bar, StudyPlan

LOCAL = 'local'


def _distributed():
    try:
        import distributed
    except ImportError as error:
        raise RuntimeError('dask is not installed: pip install "dask[distributed]" '
                           '(the mount_analysis[dask] extra)') from error
    return distributed


@contextmanager
def connect(scheduler: Any) -> Iterator[Any]:
    """
    Yield a dask ``Client`` for a scheduler.

    Parameters
    ----------
    scheduler : str or distributed.Client
        A scheduler address ('tcp://host:8786'), 'local' for an in-process cluster (threads
        of this process, no extra processes), or an existing client (left open).

    """
    distributed = _distributed()
    if isinstance(scheduler, distributed.Client):
        yield scheduler
        return
    if scheduler == LOCAL:
        with distributed.LocalCluster(processes=False, dashboard_address=None) as cluster:
            with distributed.Client(cluster) as client:
                yield client
        return
    with distributed.Client(scheduler) as client:
        yield client


def run_study_dask(plan: StudyPlan, scheduler: Any, chunk_size: int = DEFAULT_CHUNK_SIZE,
                   progress: bool = False) -> DesignResults:
    """
    Evaluate a study on a dask cluster, one task per chunk.

    Parameters
    ----------
    plan : StudyPlan
        The study.
    scheduler : str or distributed.Client
        See :func:`connect`.
    chunk_size, progress
        Designs per task, and the progress bar, as in
        :func:`mount_analysis.studies.tolerance.run_study`, which returns the same results.

    """
    distributed = _distributed()
    chunks = plan.chunks(chunk_size)
    with connect(scheduler) as client:
        shared = client.scatter(plan, broadcast=True)
        futures = [client.submit(evaluate_chunk, shared, start, stop, pure=False)
                   for start, stop in chunks]
        sizes = {future.key: stop - start for future, (start, stop) in zip(futures, chunks)}
        with progress_bar(plan.samples, progress) as bar:
            for future in distributed.as_completed(futures):
                bar.update(sizes[future.key])
        parts = client.gather(futures)
    return DesignResults.concatenate(parts)
