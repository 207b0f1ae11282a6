"""Parameter sweeps: the batched simulator over a grid of scenario keys.

A sweep is the cartesian product of ``KEY=V1,V2,...`` grids (dotted scenario keys, values
parsed as YAML, as ``flexarm simulate --set``); each grid point is one batched run of the
scenario over its payloads x noise seeds, and yields one row per run with the point's
values, the payload, the seed index and every metric of :mod:`flexarm_core.metrics`.

Points run in this process, or on a dask.distributed cluster (``scheduler``: the address
of a running ``dask scheduler`` with its ``dask worker`` processes), one task per point; the
rows are gathered in the grid's order, so both give the same table.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from flexarm_core.errors import ConfigError
from flexarm_core.metrics import METRIC_KEYS

Row = dict[str, Any]


def require_distributed() -> Any:
    """The ``distributed`` module (dask.distributed), or a clear error when it is missing.

    dask.distributed is optional (the ``sweep`` extra): only the scheduler paths of
    ``flexarm sweep`` and ``flexarm compare`` need it.
    """
    try:
        import distributed
    except ImportError:
        raise ConfigError('--scheduler needs dask.distributed, an optional dependency: pip '
                          "install 'flexarm_ros[sweep]' (or the distributed package)",
                          key='scheduler') from None
    return distributed


def parse_grid(items: list[str]) -> dict[str, list[str]]:
    """``['controller.mu=0.5,0.6', ...]`` -> ``{'controller.mu': ['0.5', '0.6']}``."""
    grid: dict[str, list[str]] = {}
    for item in items:
        key, sep, values = item.partition('=')
        if not sep or not key or not values:
            raise ConfigError(f'expected KEY=V1,V2,..., got {item!r}', key='--grid')
        if key in grid:
            raise ConfigError(f'{key} given twice', key='--grid')
        grid[key] = [v for v in values.split(',') if v != '']
        if not grid[key]:
            raise ConfigError(f'{key}: no values', key='--grid')
    return grid


def grid_points(grid: dict[str, list[str]]) -> list[dict[str, str]]:
    """The cartesian product, the last key varying fastest."""
    keys = list(grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def _point_scenario(scenario: str, point: dict[str, str], payloads: list[float] | None,
                    seeds: int) -> Any:
    from flexarm_core.scenario import load_scenario, scenario_from_dict
    base = load_scenario(scenario)                     # resolves names, validates the file
    data = dict(base.data)
    if payloads:
        data['payloads'] = [float(m) for m in payloads]
    data['batch'] = int(seeds)
    overrides = [f'{k}={v}' for k, v in point.items()]
    return scenario_from_dict(data, base.source, overrides)


def check_points(scenario: str, grid: dict[str, list[str]], payloads: list[float] | None = None,
                 seeds: int = 1) -> None:
    """Build every grid point's scenario and controller before anything runs.

    Raises
    ------
    ConfigError
        Naming the point (``KEY=VALUE, ...``) and why it cannot run: a value of the wrong
        type (``controller.mu=abc``), out of its bound, or a design that fails.
    """
    for point in grid_points(grid) if grid else [{}]:
        try:
            _point_scenario(scenario, point, payloads, seeds).build_controller()
        except (ValueError, TypeError, KeyError, ArithmeticError) as exc:
            where = ', '.join(f'{k}={v}' for k, v in point.items()) or 'the scenario'
            raise ConfigError(f'{where}: {exc}', key='--grid') from None


def run_point(scenario: str, point: dict[str, str], payloads: list[float] | None = None,
              seeds: int = 1) -> list[Row]:
    """One grid point: one batched run, one row per (payload, seed)."""
    sc = _point_scenario(scenario, point, payloads, seeds)
    _res, met = sc.run()
    pl = sc.run_payloads()
    rows = []
    for i, m in enumerate(pl):
        row: Row = dict(point)
        row['payload'] = float(m)
        row['seed'] = i % sc.batch
        for key in METRIC_KEYS:
            row[key] = float(np.asarray(met[key], dtype=float).reshape(-1)[i])
        rows.append(row)
    return rows


@contextlib.contextmanager
def connect(scheduler: str, timeout: float = 10.0) -> Iterator[Any]:
    """A dask.distributed ``Client`` of the scheduler at ``scheduler``.

    Raises
    ------
    ConfigError
        (key ``--scheduler``) when dask.distributed is missing, the address is malformed or
        no scheduler answers there within ``timeout`` seconds.
    """
    import gc
    distributed = require_distributed()
    error = None
    try:
        client = distributed.Client(scheduler, timeout=timeout)
    except ValueError as exc:
        error = ConfigError(f'{scheduler!r} is not a scheduler address ({exc}); expected '
                            'e.g. tcp://127.0.0.1:8786', key='--scheduler')
    except (OSError, TimeoutError) as exc:
        error = ConfigError(f'no dask scheduler answered at {scheduler} within {timeout:g} s '
                            f'({exc})', key='--scheduler')
    if error is not None:
        # the half-made Client closed now: left to the garbage collector, its close ran
        # inside a later Client's start and deadlocked on distributed's loop lock
        gc.collect()
        raise error
    with client:
        yield client


def sweep(scenario: str, grid: dict[str, list[str]], payloads: list[float] | None = None,
          seeds: int = 1, scheduler: str | None = None,
          progress: Callable[[int, int], None] | None = None) -> list[Row]:
    """Every grid point's rows, in the grid's order (in-process or on a dask cluster)."""
    points = grid_points(grid) if grid else [{}]
    n = len(points)
    results: list[list[Row] | None] = [None] * n
    if scheduler is None:
        for i, p in enumerate(points):
            results[i] = run_point(scenario, p, payloads, seeds)
            if progress:
                progress(i + 1, n)
    else:
        as_completed = require_distributed().as_completed
        with connect(scheduler) as client:
            futures = [client.submit(run_point, str(Path(scenario).resolve())
                                     if Path(scenario).exists() else scenario, p, payloads,
                                     seeds, key=f'flexarm-sweep-{i}-{id(points)}', pure=False)
                       for i, p in enumerate(points)]
            index = {f.key: i for i, f in enumerate(futures)}
            for done, fut in enumerate(as_completed(futures), 1):
                results[index[fut.key]] = fut.result()
                if progress:
                    progress(done, n)
    return [row for rows in results for row in (rows or [])]


def check_table_path(path: str | Path) -> Path:
    """``path`` if a table can be written there (``.csv``, not a directory), else ConfigError."""
    p = Path(path)
    if p.suffix != '.csv':
        raise ConfigError(f'only .csv tables are written, got {p.name!r}', key='--out')
    if p.is_dir():
        raise ConfigError(f'{p} is a directory', key='--out')
    return p


def write_table(rows: list[Row], path: str | Path) -> Path:
    """The rows as CSV (``.csv``), one column per key."""
    p = check_table_path(path)
    if not rows:
        raise ConfigError('the sweep produced no rows', key='--out')
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open('w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return p


__all__ = ['check_points', 'check_table_path', 'connect', 'grid_points', 'parse_grid', 'run_point',
           'sweep', 'write_table']


@contextlib.contextmanager
def local_cluster(workers: int = 2, timeout: float = 120.0) -> Iterator[str]:
    """A dask.distributed cluster on localhost: dask's own scheduler and worker processes.

    Starts ``dask scheduler`` on a free port and ``dask worker`` with ``workers`` worker
    processes of one thread each, waits until they have registered, yields the scheduler's
    address (``tcp://127.0.0.1:PORT``, for ``--scheduler``) and ends both processes on exit.

    Raises
    ------
    RuntimeError
        When the workers have not registered within ``timeout`` seconds.
    """
    import asyncio
    import socket
    import subprocess
    import sys
    import time
    Client = require_distributed().Client
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    addr = f'tcp://127.0.0.1:{port}'
    quiet = {'stdout': subprocess.DEVNULL, 'stderr': subprocess.DEVNULL}
    procs = [subprocess.Popen([sys.executable, '-m', 'distributed.cli.dask_scheduler',
                               '--host', '127.0.0.1', '--port', str(port), '--no-dashboard',
                               '--dashboard-address', '127.0.0.1:0'], **quiet)]
    try:
        procs.append(subprocess.Popen([sys.executable, '-m', 'distributed.cli.dask_worker',
                                       addr, '--nworkers', str(workers), '--nthreads', '1',
                                       '--host', '127.0.0.1', '--no-dashboard',
                                       '--dashboard-address', '127.0.0.1:0'], **quiet))
        deadline = time.monotonic() + timeout
        # the scheduler's port first, by a plain TCP connect: a dask Client that fails half
        # made is closed by the garbage collector later, and its close inside the next
        # Client's start deadlocked on distributed's loop lock (seen: the suite hung in
        # Client.__del__ -> LoopRunner.stop under LoopRunner.start)
        while True:
            try:
                with socket.create_connection(('127.0.0.1', port), timeout=1.0):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise RuntimeError(f'the dask scheduler did not listen within '
                                       f'{timeout:g} s') from None
                time.sleep(0.2)
        # then one client, for as long as is left, that waits for the workers
        left = max(deadline - time.monotonic(), 10.0)
        with Client(addr, timeout=left) as c:
            try:
                c.wait_for_workers(workers, timeout=left)
            except (TimeoutError, asyncio.TimeoutError):
                raise RuntimeError(f'the {workers} dask workers did not register within '
                                   f'{timeout:g} s') from None
        yield addr
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(10)
