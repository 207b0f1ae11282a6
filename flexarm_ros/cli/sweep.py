"""``flexarm sweep``: the batched simulator over a grid of scenario keys, as a table."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from flexarm_core.errors import ConfigError
from flexarm_core.study.sweep import (check_points, check_table_path, connect, parse_grid, sweep,
                                      write_table)


def _sweep(args: argparse.Namespace) -> int:
    grid = parse_grid(args.grid)
    check_table_path(args.out)                     # refused before the sweep runs
    try:
        payloads = [float(v) for v in args.payloads.split(',')] if args.payloads else None
    except ValueError as exc:
        raise ConfigError(f'{args.payloads!r}: {exc}', key='--payloads') from None
    check_points(args.scenario, grid, payloads, args.seeds)
    if args.scheduler is not None:
        with connect(args.scheduler):              # reachable before the sweep runs
            pass

    def progress(done: int, total: int) -> None:
        print(f'\rsweep: {done}/{total} points', end='' if done < total else '\n',
              file=sys.stderr, flush=True)
    rows = sweep(args.scenario, grid, payloads, args.seeds, args.scheduler, progress)
    path = write_table(rows, args.out)
    print(f'wrote {path}: {len(rows)} rows')
    return 0


def register(sub: Any) -> None:
    """Add ``sweep`` to the ``flexarm`` parser."""
    p = sub.add_parser('sweep', help='run a scenario over a grid of keys, write a CSV table')
    p.add_argument('scenario', help='scenario YAML or name in config/scenarios')
    p.add_argument('--grid', action='append', default=[], metavar='KEY=V1,V2,...',
                   help='a dotted scenario key and its values (repeatable: the product)')
    p.add_argument('--payloads', help='comma-separated payloads (kg) for every point')
    p.add_argument('--seeds', type=int, default=1, help='noise seeds per payload')
    p.add_argument('--scheduler', help='address of a dask scheduler (default: in-process)')
    p.add_argument('--out', default='sweep.csv', help='table to write (.csv)')
    p.set_defaults(func=_sweep)
