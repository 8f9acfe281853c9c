"""Running an atlas: chunks of rows on this process, local worker processes or a Dask cluster.

Every row is a pure function of ``(grid, options, row)`` (deterministic
integration, seeds per point, lanes that never read each other), so where a
chunk runs and how rows are grouped never change a result: a resumed, a
parallel and a Dask run equal a serial one exactly (tested).
"""
from __future__ import annotations

import shutil
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import xarray as xr

from . import engine, fmu_rows, store
from .grid import AtlasGrid, AtlasOptions, Axis, run_key


class AtlasInterrupted(RuntimeError):
    """Raised by an ``on_row`` hook to abandon a run (the finished rows stay on disk)."""


def chunk_rows(rows: list[int], size: int) -> list[list[int]]:
    """Consecutive groups of at most ``size`` rows."""
    return [rows[i:i + size] for i in range(0, len(rows), size)]


def run_rows(grid: AtlasGrid, options: AtlasOptions, rows: list[int], progress=None) -> list[dict]:
    """Rows ``rows``: through ``options.fmu`` (:func:`harness.atlas.fmu_rows.run_rows`) if set, else
    the batch kernel (:func:`harness.atlas.engine.run_rows`)."""
    return (fmu_rows if options.fmu is not None else engine).run_rows(grid, options, rows, progress)


def compute_chunk(grid: AtlasGrid, options: AtlasOptions, rows: list[int]) -> list[xr.Dataset]:
    """Rows ``rows`` as row datasets (the task a worker runs)."""
    return [store.row_dataset(grid, options, res) for res in run_rows(grid, options, rows)]


def _compile(lle: bool) -> None:
    """Compile (or load from numba's cache) every kernel a chunk uses, in this process: a one-point row
    (batch kernel, and with ``lle`` the grid tangent stepper). Done before local workers start, since
    numba's cache is not safe against several processes writing the same entry at once."""
    from sbg_fmu.model import compile_kernels
    compile_kernels()
    tiny = AtlasGrid(Axis("omega_ratio", 2.0, 2.0, 1), Axis("torque", 179.04, 179.04, 1))
    run_rows(tiny, AtlasOptions(transient=1, record=3, keep_poincare=1, lle=lle, lle_periods=10), [0])


def _executor(scheduler, workers: int, lle: bool):
    """``(submit, completed, close)`` for a Dask scheduler, a process pool, or None (serial)."""
    if scheduler is not None:
        from distributed import Client, as_completed as dask_completed
        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        close = (lambda: None) if client is scheduler else client.close
        return (lambda *a: client.submit(compute_chunk, *a, pure=False)), dask_completed, close
    if workers > 1:
        _compile(lle)
        pool = ProcessPoolExecutor(max_workers=workers)
        return (lambda *a: pool.submit(compute_chunk, *a)), as_completed, pool.shutdown
    return None


def run_atlas(grid: AtlasGrid, options: AtlasOptions | None = None, out=None, resume: bool = False,
              scheduler=None, workers: int = 1, progress: bool = False, on_row=None) -> xr.Dataset:
    """Compute the atlas of ``grid``; return it as an :class:`xarray.Dataset`.

    Parameters
    ----------
    grid : AtlasGrid
    options : AtlasOptions, optional
    out : path, optional
        Folder for the row files and ``atlas.nc`` (see :mod:`harness.atlas.store`); without it
        nothing is written.
    resume : bool
        Keep the finished rows in ``out/rows`` (they must belong to this grid and these options);
        otherwise they are removed first.
    scheduler : str or distributed.Client, optional
        Dask scheduler address (``tcp://host:8786``) or client: chunks of rows run on its workers.
    workers : int
        Local worker processes when no scheduler is given (1: this process).
    progress : bool
        A tqdm bar in points, with points per second (plain lines when stderr is not a terminal:
        :func:`harness.parallel.progress_bar`).
    on_row : callable, optional
        ``on_row(row)`` after each row is finished (and written); raising
        :class:`AtlasInterrupted` stops the run.
    """
    options = options or AtlasOptions()
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"`workers` must be an integer >= 1, got {workers!r}")
    key = run_key(grid, options)
    done: dict[int, xr.Dataset] = {}
    if out is not None:
        out = Path(out)
        if resume:
            done = store.finished_rows(out, key)
        elif (out / "rows").exists():
            shutil.rmtree(out / "rows")
        (out / "rows").mkdir(parents=True, exist_ok=True)
    todo = [r for r in range(grid.y.count) if r not in done]
    nx = grid.x.count
    bar = None
    if progress:
        from harness.parallel import progress_bar
        bar = progress_bar(total=grid.y.count * nx, initial=len(done) * nx, unit="pt", desc="atlas", smoothing=0.1)

    def finish(datasets):
        for ds in datasets:
            row = int(ds.attrs["row"])
            done[row] = ds
            if out is not None:
                store.atomic_write(ds, store.row_path(out, row))
            if on_row is not None:
                on_row(row)

    chunks = chunk_rows(todo, options.rows_per_chunk)
    started = time.perf_counter()
    try:
        ex = _executor(scheduler, workers, options.lle)
        if ex is None:
            for rows in chunks:
                step = (lambda n: bar.update(n)) if bar is not None else None
                finish([store.row_dataset(grid, options, res) for res in run_rows(grid, options, rows, step)])
        else:
            submit, completed, close = ex
            try:
                futures = {submit(grid, options, rows): rows for rows in chunks}
                for fut in completed(list(futures)):
                    finish(fut.result())
                    if bar is not None:
                        bar.update(len(futures[fut]) * nx)
            finally:
                close()
    finally:
        if bar is not None:
            bar.set_postfix_str(f"{time.perf_counter() - started:.1f} s")
            bar.close()
    ds = store.assemble(grid, options, done)
    if out is not None:
        store.atomic_write(ds, out / "atlas.nc")
    return ds
