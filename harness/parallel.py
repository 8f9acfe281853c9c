"""Independent sweeps in parallel: local processes by default, or a Dask cluster.

Every sweep is a pure function of its :class:`~harness.sweep.SweepSpec`
(deterministic integration, no shared state), so the executor only changes
where it runs, never what it computes: serial, process-pool and Dask results
are identical (tested).
"""
from __future__ import annotations

import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from sbg_fmu.model import compile_kernels

from .checkpoint import Checkpoint
from .store import write_sweep
from .sweep import SweepResult, SweepSpec, run_sweep


def sweep_to_folder(spec: SweepSpec, folder, resume: bool = True, progress=None) -> SweepResult:
    """Run ``spec`` with a checkpoint in ``folder/checkpoint``; write ``sweep.h5`` and ``summary.csv``.

    With ``resume=False`` an existing checkpoint is discarded first.
    """
    folder = Path(folder)
    ckpt = Checkpoint(folder / "checkpoint")
    if not resume and ckpt.folder.exists():
        for f in ckpt.folder.iterdir():
            f.unlink()
    result = run_sweep(spec, checkpoint=ckpt, progress=progress)
    write_sweep(result, folder)
    return result


class _PlainLines:
    """A stream for tqdm that writes each refresh as its own line: a log file or a pipe gets one
    line per update instead of a single line of carriage returns."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> None:
        for line in text.replace("\r", "\n").split("\n"):
            if line.strip():
                self._stream.write(line.rstrip() + "\n")

    def flush(self) -> None:
        self._stream.flush()


PLAIN_PROGRESS_INTERVAL = 10.0
"""Least seconds between two progress lines when the output is not a terminal."""


def progress_bar(stream=None, **options):
    """A tqdm progress bar on ``stream`` (default stderr): the usual bar on a terminal, else plain
    lines (ASCII, at most one per :data:`PLAIN_PROGRESS_INTERVAL` seconds, and the final state)."""
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    if getattr(stream, "isatty", lambda: False)():
        return tqdm(file=stream, **options)
    return tqdm(file=_PlainLines(stream), ascii=True, mininterval=PLAIN_PROGRESS_INTERVAL, dynamic_ncols=False,
                ncols=100, **options)


def default_workers() -> int:
    """One worker per available core."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def run_sweeps(jobs, workers: int | None = None, scheduler: str | None = None, resume: bool = True,
               on_done=None) -> list[SweepResult]:
    """Run independent sweeps ``jobs = [(spec, folder), ...]``; results in job order.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (default: one per core; 1 runs serially in this process).
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``) or a
        :class:`distributed.Client`; the sweeps then run on its workers.
    on_done : callable, optional
        ``on_done(index, result)`` as each sweep finishes (progress bars).
    """
    jobs = [(spec, Path(folder)) for spec, folder in jobs]
    results: list = [None] * len(jobs)

    def finish(i, r):
        results[i] = r
        if on_done is not None:
            on_done(i, r)

    if scheduler is not None:
        from distributed import Client
        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futures = {client.submit(sweep_to_folder, s, f, resume, pure=False): i for i, (s, f) in enumerate(jobs)}
            from distributed import as_completed as dask_completed
            for fut in dask_completed(list(futures)):
                finish(futures[fut], fut.result())
        finally:
            if client is not scheduler:
                client.close()
        return results
    workers = default_workers() if workers is None else workers
    if workers <= 1 or len(jobs) == 1:
        for i, (s, f) in enumerate(jobs):
            finish(i, sweep_to_folder(s, f, resume))
        return results
    compile_kernels()  # once here, so that the workers only read numba's cache
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = {pool.submit(sweep_to_folder, s, f, resume): i for i, (s, f) in enumerate(jobs)}
        for fut in as_completed(futures):
            finish(futures[fut], fut.result())
    return results
